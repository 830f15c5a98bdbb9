"""The connectors every controller shares (SPEC section 3): the six sensor inputs, with their
input derivatives, and the commanded current with its derivatives.

A controller is a law of the sensors; a new law keeps these names, so that an SSP variant swaps
it for another without touching the connections.
"""

from __future__ import annotations

from fmu_runtime.declarations import INPUT, OUTPUT, Variable, derivative_name, with_derivatives

SENSORS = ("wheel.z", "wheel.v", "wheel.a", "body.z", "body.v", "body.a")
SENSOR_VARIABLES = (
    Variable("wheel.z", INPUT, "m", "Measured wheel displacement (x1)"),
    Variable("wheel.v", INPUT, "m/s", "Measured wheel velocity (x1')"),
    Variable("wheel.a", INPUT, "m/s2", "Measured wheel acceleration (x1'')"),
    Variable("body.z", INPUT, "m", "Measured body displacement (x2)"),
    Variable("body.v", INPUT, "m/s", "Measured body velocity (x2')"),
    Variable("body.a", INPUT, "m/s2", "Measured body acceleration (x2'')"),
)
INPUTS = with_derivatives(SENSOR_VARIABLES)
SENSOR_RATES = tuple(derivative_name(n) for n in SENSORS)
SENSOR_SECOND = tuple(derivative_name(n, 2) for n in SENSORS)
OUTPUTS = (
    Variable("current", OUTPUT, "A", "Commanded valve current (i)", depends_on=SENSORS),
    Variable("der(current)", OUTPUT, "A/s", "Current rate, the law applied to the sensors' rates",
             depends_on=SENSOR_RATES),
    Variable("der(der(current))", OUTPUT, "A/s2", "Second derivative of the current", depends_on=SENSOR_SECOND),
)


# Y' = x2' - x1', the suspension's stroke velocity, as a linear law on the sensors (SENSORS order)
STROKE_VELOCITY = (0.0, -1.0, 0.0, 0.0, 1.0, 0.0)


def linear_current(gains: tuple[float, ...], values: tuple[float, ...]) -> float:
    """The one linear law of the controllers: ``gains`` [per unit] on the sensor values (or on
    their derivatives), in SENSORS order; with gains in A per unit, the current."""
    k1, k2, k3, k4, k5, k6 = gains
    x1, v1, a1, x2, v2, a2 = values
    return k1 * x1 + k2 * v1 + k3 * a1 + k4 * x2 + k5 * v2 + k6 * a2
