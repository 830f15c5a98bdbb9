"""FMU wrapper of the whole car's central controller: maps connectors to :mod:`controller.vehicle_controller`."""

from operator import itemgetter

from controller.sensors import SENSOR_VARIABLES
from controller.vehicle_controller import VEHICLE_SENSORS, VehicleController, VehicleControllerParameters
from fmu_runtime.declarations import OUTPUT, Variable, derivative_name, with_derivatives
from fmu_runtime.fmi_slave import DeclaredSlave
from fmu_runtime.vehicle import CORNERS

INPUTS = with_derivatives(tuple(Variable(f"{corner}.{v.name}", v.causality, v.unit, f"{corner}: {v.description}")
                                for corner in CORNERS for v in SENSOR_VARIABLES))
CURRENTS = tuple(f"{corner}.current" for corner in CORNERS)
_RATES = tuple(derivative_name(n) for n in VEHICLE_SENSORS)
_SECOND = tuple(derivative_name(n, 2) for n in VEHICLE_SENSORS)
OUTPUTS = tuple(v for corner in CORNERS for v in (
    Variable(f"{corner}.current", OUTPUT, "A", f"Commanded valve current of the {corner} actuator",
             depends_on=VEHICLE_SENSORS),
    Variable(derivative_name(f"{corner}.current"), OUTPUT, "A/s", f"Rate of the {corner} current, the law "
             "applied to the sensors' rates", depends_on=_RATES),
    Variable(derivative_name(f"{corner}.current", 2), OUTPUT, "A/s2", f"Second derivative of the {corner} current",
             depends_on=_SECOND)))
_RATE_NAMES = tuple(derivative_name(n) for n in CURRENTS)
_SECOND_NAMES = tuple(derivative_name(n, 2) for n in CURRENTS)
# the 24 sensors, their rates and second derivatives out of the inputs in one C call each
_VALUES, _RATE_VALUES, _SECOND_VALUES = itemgetter(*VEHICLE_SENSORS), itemgetter(*_RATES), itemgetter(*_SECOND)


class VehicleControllerFmu(DeclaredSlave):
    """Central law of the whole car: modal skyhook or state feedback on the sensors of all four corners."""

    model_name = "VehicleController"
    parameters_class = VehicleControllerParameters
    inputs = INPUTS
    outputs = OUTPUTS
    description = ("Central controller of the whole car: the six sensors of each corner (fl, fr, rl, rr) in, four "
                   "valve currents out; modal skyhook on heave, pitch and roll with groundhook per wheel, or state "
                   "feedback on the car's state estimated by its force balances; i = (F + C_c Y') / G_nom (SI units)")

    def create_model(self, parameters):
        return VehicleController(parameters)

    def advance(self, time, step_size):
        pass  # a static law: nothing to integrate

    def output_mode(self):  # linear in the sensors, with no state
        return 0

    def evaluate_outputs(self):
        return dict(zip(CURRENTS, self.model.currents(_VALUES(self.input_values))))

    def evaluate_all(self):
        v, model = self.input_values, self.model
        return {**dict(zip(CURRENTS, model.currents(_VALUES(v)))),
                **dict(zip(_RATE_NAMES, model.currents(_RATE_VALUES(v)))),
                **dict(zip(_SECOND_NAMES, model.currents(_SECOND_VALUES(v))))}
