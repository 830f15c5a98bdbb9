"""The FMU side common to both actuators: the same connectors to a core with the same step.

``LinearActuator`` and ``HydraulicActuator`` both take current and stroke velocity with
their input derivatives (internal ``der()`` variables), and both report ``values()`` (without the derivative outputs)
and ``outputs(...)`` (with them); this base class maps the connectors once for both.
"""

from fmu_runtime.fmi_slave import DeclaredSlave


class ActuatorFmu(DeclaredSlave):
    """Base of the actuator FMU wrappers; subclasses name the core and its declarations."""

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
