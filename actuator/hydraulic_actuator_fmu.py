"""FMU wrapper of the hydraulic actuator: maps connectors to :mod:`actuator.hydraulic_actuator`."""

from actuator.actuator_fmu import ActuatorFmu
from actuator.hydraulic_actuator import INPUTS, OUTPUTS, HydraulicActuator, HydraulicActuatorParameters


class HydraulicActuatorFmu(ActuatorFmu):
    """Solenoid, four-way open-centre spool valve and ram (thesis ch. III), same connectors as LinearActuator."""

    model_name = "HydraulicActuator"
    parameters_class = HydraulicActuatorParameters
    inputs = INPUTS
    outputs = OUTPUTS
    description = ("Electrohydraulic actuator: solenoid, underlapped four-way spool valve with orifice flow, "
                   "compressible chambers with leakage, ram force A (pA - pB) (SI units, absolute pressures)")

    def create_model(self, parameters):
        return HydraulicActuator(parameters)
