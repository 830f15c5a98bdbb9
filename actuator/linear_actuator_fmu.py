"""FMU wrapper of the linear actuator: maps connectors to :mod:`actuator.linear_actuator`."""

from actuator.actuator_fmu import ActuatorFmu
from actuator.linear_actuator import LinearActuator, LinearActuatorParameters


class LinearActuatorFmu(ActuatorFmu):
    """First-order electrohydraulic actuator (eq. 4.4) with asymmetric gains and saturation."""

    model_name = "LinearActuator"
    parameters_class = LinearActuatorParameters
    description = "Linear electrohydraulic actuator tau F' + F = -C1 Y' + G(i) i with force limits (SI units)"

    def create_model(self, parameters):
        return LinearActuator(parameters)

    def output_mode(self):
        return self.model.affine_mode()

    def output_state(self):
        return (self.model.force,)

    def set_output_state(self, state):
        self.model.force = float(state[0])

    def outputs_at(self, state, inputs):
        return self.model.free_outputs(state[0], *_arguments(inputs))

    def step_at(self, state, inputs, step_size):
        return (self.model.free_step(state[0], *_arguments(inputs), step_size),)

    def step_guard(self, step_size):
        p = self.model.parameters
        return (lambda state, inputs: self.model.free_step_terms(state[0], *_arguments(inputs), step_size),
                min(p.force_max, -p.force_min))


def _arguments(v) -> tuple:
    """current, stroke velocity and their rates from the inputs, as the core takes them."""
    return (v["current"], v["stroke.velocity"], (v["der(current)"], v["der(der(current))"]),
            (v["der(stroke.velocity)"], v["der(der(stroke.velocity))"]))
