"""FMU wrapper of the hydraulic actuator: maps connectors to :mod:`actuator.hydraulic_actuator`."""

from actuator.actuator_fmu import ActuatorFmu
from actuator.connectors import outputs_with
from actuator.hydraulic_actuator import HYDRAULIC_OUTPUTS, HydraulicActuator, HydraulicActuatorParameters


class HydraulicActuatorFmu(ActuatorFmu):
    """Solenoid, four-way open-centre spool valve and ram (thesis ch. III), same connectors as LinearActuator."""

    model_name = "HydraulicActuator"
    parameters_class = HydraulicActuatorParameters
    outputs = outputs_with(HYDRAULIC_OUTPUTS)
    description = ("Electrohydraulic actuator: solenoid, underlapped four-way spool valve with orifice flow, "
                   "compressible chambers with leakage, ram force A (pA - pB) (SI units, absolute pressures)")

    def create_model(self, parameters):
        return HydraulicActuator(parameters)
