"""The FMU side common to every controller: the shared connectors (controller.sensors) mapped
to a core once for all.

A controller core has ``current(sensors)``, the current from the six sensor values (in
``SENSORS`` order), and ``current_derivatives(sensors, rates, second)``, the current's first and
second time derivatives from the sensors' (a linear law applies itself to them).
"""

from controller.sensors import INPUTS, OUTPUTS, SENSOR_RATES, SENSOR_SECOND, SENSORS
from fmu_runtime.fmi_slave import DeclaredSlave


class ControllerFmu(DeclaredSlave):
    """Base of the controller FMU wrappers; subclasses name the core and its parameters."""

    inputs = INPUTS
    outputs = OUTPUTS

    def advance(self, time, step_size):
        pass  # a static law: nothing to integrate

    def evaluate_outputs(self):
        v = self.input_values
        return {"current": self.model.current(tuple(v[name] for name in SENSORS))}

    def evaluate_all(self):
        v = self.input_values
        sensors = tuple(v[name] for name in SENSORS)
        first, second = self.model.current_derivatives(sensors, tuple(v[name] for name in SENSOR_RATES),
                                                       tuple(v[name] for name in SENSOR_SECOND))
        return {"current": self.model.current(sensors), "der(current)": first, "der(der(current))": second}
