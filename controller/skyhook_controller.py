"""Skyhook, groundhook and their hybrid (Karnopp, Crosby and Allen 1974; Valasek et al. 1997) for
the active actuator.

The law asks for the force of a damper hung from an inertial "sky" on the body and of one from
the ground on the wheel, blended by alpha::

    F_d = -alpha c_sky x2' + (1 - alpha) c_ground x1'

F pushes the body up and the wheel down (SPEC section 1): -c_sky x2' on the body is the skyhook
damper, +c_ground x1' (a force -c_ground x1' on the wheel) the groundhook one. alpha = 1 is pure
skyhook (comfort), alpha = 0 pure groundhook (road holding).

``mode`` ``active`` applies F_d as it is. ``semi-active`` applies it only where a damper could,
that is where it dissipates, F_d Y' <= 0 with Y' = x2' - x1' (Karnopp's on-off law), and asks for
no force elsewhere.

The force is turned into current through the actuator's model F = -C1 Y' + G i (eq. 4.4,
steady state): i = (F_d + C_c Y') / G_nom, with G_nom the actuator gain the law assumes and C_c
the relative damping it cancels: the actuator's own C1 (0 leaves it acting as a passive damper),
plus whatever part of the shock absorber B the skyhook is to replace (the actuator then pushes
against that part of the damper's force, F = F_d + (C_c - C1) Y').

The law is static. Active, it is linear in the sensors (``sensor_gains``), and its derivatives
are the law applied to the sensors' derivatives; semi-active, it is that where the force is on
and 0 where it is off.
"""

from __future__ import annotations

from dataclasses import dataclass

from controller.sensors import STROKE_VELOCITY, linear_current
from fmu_runtime.declarations import LBF_PER_FT, LBF_PER_MA, parameter, validate_fields

MODES = ("active", "semi-active")


@dataclass(frozen=True)
class SkyhookParameters:
    """Skyhook law parameters (SI); by default pure active skyhook of 3000 N s/m on the thesis's actuator
    (tau = 1.2 ms, C1 = 84 lb s/ft cancelled, G = 360 lb/mA)."""

    sky_damping: float = parameter("damping.sky", 3000.0, "N.s/m", "Skyhook damping on the body velocity (c_sky)",
                                   minimum=0.0, maximum=1e6)
    ground_damping: float = parameter("damping.ground", 0.0, "N.s/m",
                                      "Groundhook damping on the wheel velocity (c_ground)", minimum=0.0, maximum=1e6)
    blend: float = parameter("blend", 1.0, "1", "Hybrid blend alpha: 1 skyhook only, 0 groundhook only",
                             minimum=0.0, maximum=1.0)
    mode: str = parameter("mode", "active", "", "active: the force as asked; semi-active: only where it "
                          "dissipates (Karnopp)", choices=MODES)
    actuator_gain: float = parameter("actuator_gain", 360 * LBF_PER_MA, "N/A",
                                     "Actuator gain the law assumes (G_nom)", minimum=0.0, exclusive=True)
    cancelled_damping: float = parameter("damping.cancelled", 84 * LBF_PER_FT, "N.s/m",
                                         "Relative damping the law cancels (C_c): the actuator's C1, plus any part of "
                                         "the shock absorber B the skyhook replaces", minimum=0.0, maximum=1e6)

    def __post_init__(self):
        validate_fields(self)


class SkyhookController:
    """Evaluates the skyhook law; it has no state."""

    def __init__(self, parameters: SkyhookParameters):
        self.parameters = p = parameters
        sky, ground = p.blend * p.sky_damping, (1.0 - p.blend) * p.ground_damping
        # force demand per sensor, in SENSORS order (x1, x1', x1'', x2, x2', x2'')
        self._force = (0.0, ground, 0.0, 0.0, -sky, 0.0)
        c1, g = p.cancelled_damping, p.actuator_gain
        # current: (F_d + C_c (x2' - x1')) / G_nom
        self._gains = (0.0, (ground - c1) / g, 0.0, 0.0, (c1 - sky) / g, 0.0)
        self._semi_active = p.mode == "semi-active"

    def sensor_gains(self) -> tuple[float, ...] | None:
        """The law's gains [A per unit] on the sensors, in SENSORS order; None when it is not
        linear (semi-active)."""
        return None if self._semi_active else self._gains

    def force_demand(self, sensors: tuple[float, ...]) -> float:
        """F_d [N], before the semi-active switch."""
        return linear_current(self._force, sensors)

    def on(self, sensors: tuple[float, ...]) -> bool:
        """Whether the force is applied: always when active; where F_d Y' <= 0 when semi-active."""
        return not self._semi_active or self.force_demand(sensors) * linear_current(STROKE_VELOCITY, sensors) <= 0.0

    def current(self, *sensors: float) -> float:
        """The commanded current i [A] from the six sensor values, in SENSORS order."""
        if self.on(sensors):
            return linear_current(self._gains, sensors)
        return self._cancellation(sensors)  # off: only the cancellation remains

    def current_derivatives(self, sensors, rates, second) -> tuple[float, float]:
        """(i', i'') from the sensors' first and second derivatives."""
        if self.on(sensors):
            return linear_current(self._gains, rates), linear_current(self._gains, second)
        scale = self.parameters.cancelled_damping / self.parameters.actuator_gain
        return scale * linear_current(STROKE_VELOCITY, rates), scale * linear_current(STROKE_VELOCITY, second)

    def _cancellation(self, sensors: tuple[float, ...]) -> float:
        """C_c Y' / G_nom: the current of the cancellation alone."""
        p = self.parameters
        return p.cancelled_damping * linear_current(STROKE_VELOCITY, sensors) / p.actuator_gain
