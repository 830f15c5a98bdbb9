"""The thesis's general linear feedback law (eq. 4.8-4.20, Fig. 8)::

    G_nom i = C2 x1'' + C3 x1' + C4 x2'' + C5 x2' - C6 (x1 - x2)

G_nom is the actuator gain the controller assumes; with the actuator's gain equal to
it, the actuator's force target is exactly the right-hand side. The law is static:
the current depends directly on every input (direct feed-through), with no state.
Being linear, it maps the sensors' input derivatives to the current's derivatives
by the same gains: der(current) and der(der(current)).
"""

from __future__ import annotations

from dataclasses import dataclass

from fmu_runtime.declarations import LBF_PER_FT, LBF_PER_MA, parameter, validate_fields


@dataclass(frozen=True)
class FeedbackParameters:
    """Feedback gains in SI units; by default the thesis's ch. IV initial design (C2 = -0.5
    lb s^2/ft, C3 = -185 lb s/ft, C4 = 0, C5 = -80 lb s/ft, C6 = 970 lb/ft), so that the FMU
    opened on its own controls."""

    wheel_acceleration: float = parameter("gain.wheel_acceleration", -0.5 * LBF_PER_FT, "N.s2/m",
                                          "Wheel acceleration gain (C2)")
    wheel_velocity: float = parameter("gain.wheel_velocity", -185 * LBF_PER_FT, "N.s/m", "Wheel velocity gain (C3)")
    body_acceleration: float = parameter("gain.body_acceleration", 0.0, "N.s2/m",
                                         "Body acceleration gain (C4)")
    body_velocity: float = parameter("gain.body_velocity", -80 * LBF_PER_FT, "N.s/m", "Body velocity gain (C5)")
    deflection: float = parameter("gain.deflection", 970 * LBF_PER_FT, "N/m",
                                  "Suspension deflection gain (C6), acting on x1 - x2")
    actuator_gain: float = parameter("actuator_gain", 360 * LBF_PER_MA, "N/A",
                                     "Actuator gain the law assumes (G_nom)", minimum=0.0, exclusive=True)

    def __post_init__(self):
        validate_fields(self)


class FeedbackController:
    """Evaluates the feedback law; it has no state."""

    def __init__(self, parameters: FeedbackParameters):
        self.parameters = parameters
        p, g = parameters, parameters.actuator_gain
        # per unit of G_nom, as plain floats: this runs three times per communication point
        self._gains = (-p.deflection / g, p.wheel_velocity / g, p.wheel_acceleration / g, p.deflection / g,
                       p.body_velocity / g, p.body_acceleration / g)

    def sensor_gains(self) -> tuple[float, ...]:
        """The law's gains [A per unit] on the sensors, in SENSORS order."""
        return self._gains

    def current(self, wheel_z: float, wheel_v: float, wheel_a: float,
                body_z: float, body_v: float, body_a: float) -> float:
        """The commanded current i [A]."""
        k1, k2, k3, k4, k5, k6 = self._gains
        return k1 * wheel_z + k2 * wheel_v + k3 * wheel_a + k4 * body_z + k5 * body_v + k6 * body_a

    def current_derivatives(self, sensors, rates, second) -> tuple[float, float]:
        """(i', i'') from the sensors' first and second derivatives: the linear law applied to them."""
        return self.current(*rates), self.current(*second)
