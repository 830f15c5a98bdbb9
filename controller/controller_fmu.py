"""The FMU side common to every controller: the shared connectors (controller.sensors) mapped
to a core once for all.

A controller core has ``current(x1, x1', x1'', x2, x2', x2'')``, the current from the six sensor
values (in ``SENSORS`` order), and ``current_derivatives(sensors, rates, second)``, the current's
first and second time derivatives from the sensors' (a linear law applies itself to them).
"""

from operator import itemgetter

from controller.sensors import INPUTS, OUTPUTS, SENSOR_RATES, SENSOR_SECOND, SENSORS
from fmu_runtime.fmi_slave import DeclaredSlave

# the sensor values, their rates and second derivatives out of the inputs, as tuples in one C call:
# this runs at every communication point
_SENSOR_VALUES, _RATES, _SECOND = itemgetter(*SENSORS), itemgetter(*SENSOR_RATES), itemgetter(*SENSOR_SECOND)


class ControllerFmu(DeclaredSlave):
    """Base of the controller FMU wrappers; subclasses name the core and its parameters."""

    inputs = INPUTS
    outputs = OUTPUTS

    def advance(self, time, step_size):
        pass  # a static law: nothing to integrate

    def output_mode(self):  # a linear law (sensor_gains) is affine, with no state
        return None if self.model.sensor_gains() is None else 0

    def evaluate_outputs(self):
        return {"current": self.model.current(*_SENSOR_VALUES(self.input_values))}

    def evaluate_all(self):
        v = self.input_values
        sensors = _SENSOR_VALUES(v)
        first, second = self.model.current_derivatives(sensors, _RATES(v), _SECOND(v))
        return {"current": self.model.current(*sensors), "der(current)": first, "der(der(current))": second}
