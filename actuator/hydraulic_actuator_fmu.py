"""FMU wrapper of the hydraulic actuator: maps connectors to :mod:`actuator.hydraulic_actuator`."""

from actuator.hydraulic_actuator import INPUTS, OUTPUTS, HydraulicActuator, HydraulicActuatorParameters
from cosim.fmi_slave import DeclaredSlave


class HydraulicActuatorFmu(DeclaredSlave):
    """Solenoid, four-way open-centre spool valve and ram (thesis ch. III), same connectors as LinearActuator."""

    model_name = "HydraulicActuator"
    parameters_class = HydraulicActuatorParameters
    inputs = INPUTS
    outputs = OUTPUTS
    description = ("Electrohydraulic actuator: solenoid, underlapped four-way spool valve with orifice flow, "
                   "compressible chambers with leakage, ram force A (pA - pB) (SI units, absolute pressures)")

    def create_model(self, parameters):
        return HydraulicActuator(parameters)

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
