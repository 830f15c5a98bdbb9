"""State feedback u = -K x on the quarter car's state, estimated from the sensors.

The state is the one a suspension's LQR or H-infinity design uses (road velocity the white
disturbance, so that a random road of waviness 2 enters as white noise)::

    x = [x1 - x0, x1', x2 - x1, x2', F]      tire deflection, wheel velocity, suspension travel,
                                             body velocity, actuator force
    i = -(k1 (x1 - x0) + k2 x1' + k3 (x2 - x1) + k4 x2' + k5 F)

The sensors give x1', x2' and x2 - x1 directly. The two others are estimated from the sensors
through the model's force balances (SPEC section 1), with the plant parameters the controller
is given (``model.*``), exact when they are the plant's:

    x1 - x0 = -(M1 x1'' + M2 x2'') / K1                 the two masses' balance on the tire
    F       = M2 x2'' - K2 (x1 - x2) - B (x1' - x2')    the body's balance

The law is static and linear in the sensors (``sensor_gains``), so its derivatives are the law
applied to the sensors' derivatives. The gains come from ``suspension design lqr`` or
``suspension design hinf`` (cosim.analysis.design), which write them as a configuration.
"""

from __future__ import annotations

from dataclasses import dataclass

from controller.sensors import SENSORS, linear_current
from fmu_runtime.declarations import LBF_PER_FT, SLUG, parameter, validate_fields

STATE = ("tire.deflection", "wheel.velocity", "suspension.travel", "body.velocity", "actuator.force")


@dataclass(frozen=True)
class StateFeedbackParameters:
    """Gains K (SI) and the plant model the estimate uses: by default the shipped ``lqr-balanced``
    design on the thesis's quarter car and optimised actuator, so that the FMU opened on its own controls."""

    tire_deflection: float = parameter("state_gain.tire_deflection", -0.0370940, "A/m", "Gain on x1 - x0 (k1)",
                                       minimum=-1e6, maximum=1e6)
    wheel_velocity: float = parameter("state_gain.wheel_velocity", 0.000903351, "A.s/m", "Gain on x1' (k2)",
                                      minimum=-1e6, maximum=1e6)
    travel: float = parameter("state_gain.travel", -0.00845274, "A/m", "Gain on x2 - x1 (k3)",
                              minimum=-1e6, maximum=1e6)
    body_velocity: float = parameter("state_gain.body_velocity", -0.000602303, "A.s/m", "Gain on x2' (k4)",
                                     minimum=-1e6, maximum=1e6)
    force: float = parameter("state_gain.force", 0.0, "A/N", "Gain on the actuator force F (k5)",
                             minimum=-1.0, maximum=1.0)
    body_mass: float = parameter("model.body.mass", 20 * SLUG, "kg", "Body mass the estimate assumes (M2)",
                                 minimum=0.0, exclusive=True, maximum=1e5)
    wheel_mass: float = parameter("model.wheel.mass", 2 * SLUG, "kg", "Wheel mass the estimate assumes (M1)",
                                  minimum=0.0, exclusive=True, maximum=1e5)
    spring: float = parameter("model.spring.stiffness", 1370 * LBF_PER_FT, "N/m",
                              "Suspension spring the estimate assumes (K2)", minimum=0.0, maximum=1e8)
    damper: float = parameter("model.damper.damping", 136 * LBF_PER_FT, "N.s/m",
                              "Shock absorber the estimate assumes (B)", minimum=0.0, maximum=1e7)
    tire: float = parameter("model.tire.stiffness", 10680 * LBF_PER_FT, "N/m", "Tire spring the estimate assumes (K1)",
                            minimum=0.0, exclusive=True, maximum=1e9)

    def __post_init__(self):
        validate_fields(self)

    @property
    def gains(self) -> tuple[float, ...]:
        """K on STATE."""
        return (self.tire_deflection, self.wheel_velocity, self.travel, self.body_velocity, self.force)


def state_from_sensors(parameters: StateFeedbackParameters) -> tuple[tuple[float, ...], ...]:
    """The estimate as a matrix: row j gives STATE[j] as gains on the sensors (SENSORS order)."""
    p = parameters
    return (
        (0.0, 0.0, -p.wheel_mass / p.tire, 0.0, 0.0, -p.body_mass / p.tire),  # x1 - x0
        (0.0, 1.0, 0.0, 0.0, 0.0, 0.0),  # x1'
        (-1.0, 0.0, 0.0, 1.0, 0.0, 0.0),  # x2 - x1
        (0.0, 0.0, 0.0, 0.0, 1.0, 0.0),  # x2'
        (-p.spring, -p.damper, 0.0, p.spring, p.damper, p.body_mass),  # F
    )


class StateFeedbackController:
    """Evaluates i = -K x(sensors); it has no state."""

    def __init__(self, parameters: StateFeedbackParameters):
        self.parameters = parameters
        rows = state_from_sensors(parameters)
        self._gains = tuple(-sum(k * row[j] for k, row in zip(parameters.gains, rows)) for j in range(len(SENSORS)))

    def sensor_gains(self) -> tuple[float, ...]:
        """The law's gains [A per unit] on the sensors, in SENSORS order."""
        return self._gains

    def current(self, *sensors: float) -> float:
        """The commanded current i [A] from the six sensor values, in SENSORS order."""
        return linear_current(self._gains, sensors)

    def current_derivatives(self, sensors, rates, second) -> tuple[float, float]:
        """(i', i'') from the sensors' first and second derivatives."""
        return linear_current(self._gains, rates), linear_current(self._gains, second)
