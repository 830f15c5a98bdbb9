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

from controller.sensors import linear_current
from fmu_runtime.declarations import LBF_PER_FT, LBF_PER_MA, parameter, validate_fields

THESIS_GAINS = ("c2", "c3", "c4", "c5", "c6")  # eq. 4.20's gains, the names the linear analysis gives them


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


def sensor_gains(c2: float, c3: float, c4: float, c5: float, c6: float, actuator_gain: float) -> tuple[float, ...]:
    """Eq. 4.20 as gains [A per unit] on the sensors (controller.sensors.SENSORS order): the one
    statement of which thesis gain acts on which sensor."""
    g = actuator_gain
    return (-c6 / g, c3 / g, c2 / g, c6 / g, c5 / g, c4 / g)


def thesis_gains(gains: tuple[float, ...], actuator_gain: float) -> dict[str, float]:
    """The inverse of :func:`sensor_gains`: C2..C6 (keys THESIS_GAINS) of a linear law with ``gains``
    [A per unit, SENSORS order] on a controller that assumes ``actuator_gain``.

    Raises:
        ValueError: for a law whose gains on x1 and x2 are not opposite (it feeds back more than the
            deflection x1 - x2, which eq. 4.20 cannot say).
    """
    k_x1, k_v1, k_a1, k_x2, k_v2, k_a2 = gains
    if abs(k_x1 + k_x2) > 1e-12 * max(abs(k_x1), abs(k_x2)):
        raise ValueError(f"gains {k_x1!r} A/m on x1 and {k_x2!r} A/m on x2 are not opposite: not a law of eq. 4.20")
    g = actuator_gain
    return {"c2": g * k_a1, "c3": g * k_v1, "c4": g * k_a2, "c5": g * k_v2, "c6": g * k_x2}


class FeedbackController:
    """Evaluates the feedback law; it has no state."""

    def __init__(self, parameters: FeedbackParameters):
        self.parameters = p = parameters
        # per unit of G_nom, as plain floats: this runs three times per communication point
        self._gains = sensor_gains(p.wheel_acceleration, p.wheel_velocity, p.body_acceleration, p.body_velocity,
                                   p.deflection, p.actuator_gain)

    def sensor_gains(self) -> tuple[float, ...]:
        """The law's gains [A per unit] on the sensors, in SENSORS order."""
        return self._gains

    def current(self, *sensors: float) -> float:
        """The commanded current i [A] from the six sensor values, in SENSORS order."""
        return linear_current(self._gains, sensors)

    def current_derivatives(self, sensors, rates, second) -> tuple[float, float]:
        """(i', i'') from the sensors' first and second derivatives: the linear law applied to them."""
        return linear_current(self._gains, rates), linear_current(self._gains, second)
