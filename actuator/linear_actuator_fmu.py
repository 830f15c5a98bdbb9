"""FMU wrapper of the linear actuator: maps connectors to :mod:`actuator.linear_actuator`."""

from actuator.linear_actuator import INPUTS, OUTPUTS, LinearActuator, LinearActuatorParameters
from cosim.fmi_slave import DeclaredSlave


class LinearActuatorFmu(DeclaredSlave):
    """First-order electrohydraulic actuator (eq. 4.4) with asymmetric gains and saturation."""

    model_name = "LinearActuator"
    parameters_class = LinearActuatorParameters
    inputs = INPUTS
    outputs = OUTPUTS
    description = "Linear electrohydraulic actuator tau F' + F = -C1 Y' + G(i) i with force limits (SI units)"

    def create_model(self, parameters):
        return LinearActuator(parameters)

    def advance(self, time, step_size):
        v = self.input_values  # named one by one: this runs at every step
        self.model.step(v["current"], v["stroke.velocity"], step_size, (v["der(current)"], v["der(der(current))"]),
                        (v["der(stroke.velocity)"], v["der(der(stroke.velocity))"]))

    def evaluate_outputs(self):
        return self.model.values()

    def evaluate_all(self):
        v = self.input_values
        return self.model.outputs(v["current"], v["stroke.velocity"], (v["der(current)"], v["der(der(current))"]),
                                  (v["der(stroke.velocity)"], v["der(der(stroke.velocity))"]))
