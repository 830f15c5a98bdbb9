"""The FMU side common to every actuator: the shared connectors (actuator.connectors) mapped to a
core with the same step, once for all.

An actuator core has ``step(current, stroke_velocity, step_size, current_derivatives,
stroke_derivatives)``, ``values()`` (the outputs without the derivative outputs) and
``outputs(current, stroke_velocity, current_derivatives, stroke_derivatives)`` (with them).
"""

from actuator.connectors import INPUTS, OUTPUTS
from fmu_runtime.fmi_slave import DeclaredSlave


class ActuatorFmu(DeclaredSlave):
    """Base of the actuator FMU wrappers; subclasses name the core and its parameters (and
    outputs of their own, with connectors.outputs_with)."""

    inputs = INPUTS
    outputs = OUTPUTS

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
