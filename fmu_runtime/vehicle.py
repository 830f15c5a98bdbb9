"""The whole car's corners and geometry, shared by the FullCar and the VehicleController.

Vehicle axes of ISO 8855 (x forward, y to the left, z up). Corner i of ``fl``, ``fr``, ``rl``,
``rr`` sits at x_i = a (front) or -b (rear) from the centre of gravity and y_i = +t/2 (left) or
-t/2 (right), t its axle's track; its body point moves by p_i = z - x_i theta + y_i phi for the
body's heave z, pitch theta (nose down) and roll phi (left side up). The default geometry and
inertias are the passenger car of Ikenaga, Lewis, Campos and Davis (2000), :data:`GEOMETRY_SOURCE`.

Standard library only, as everything an FMU carries in this package.
"""

from __future__ import annotations

from fmu_runtime.declarations import SLUG

CORNERS = ("fl", "fr", "rl", "rr")
FRONT, LEFT = (True, True, False, False), (True, False, True, False)

# Where the default geometry and inertias come from (plant/README.md quotes the whole set).
GEOMETRY_SOURCE = ("S. Ikenaga, F. L. Lewis, J. Campos, L. Davis, \"Active suspension control of ground vehicle "
                   "based on a full-vehicle model\", Proc. 2000 American Control Conference, its table of "
                   "the vehicle's parameters")
# the defaults of that source [kg.m2, m]; the masses are the thesis's wheel station (ch. II), the body
# four of its M2 (so that a corner carries M2 on average)
BODY_MASS, WHEEL_MASS = 80 * SLUG, 2 * SLUG
PITCH_INERTIA, ROLL_INERTIA = 2460.0, 460.0
FRONT_DISTANCE, REAR_DISTANCE = 1.011, 1.803
FRONT_TRACK, REAR_TRACK = 1.522, 1.510


def corner_positions(front_distance: float, rear_distance: float, front_track: float,
                     rear_track: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """x_i and y_i of the four corners [m], in CORNERS order."""
    x = tuple(front_distance if front else -rear_distance for front in FRONT)
    y = tuple((0.5 if left else -0.5) * (front_track if front else rear_track) for front, left in zip(FRONT, LEFT))
    return x, y


def body_point_rows(x: tuple[float, ...], y: tuple[float, ...]) -> tuple[tuple[float, float, float], ...]:
    """Row i: the corner's body point p_i as gains on [z, theta, phi], (1, -x_i, y_i). Its transpose
    maps the four corners' vertical forces on the body to the heave force and the pitch and roll
    moments they make."""
    return tuple((1.0, -xi, yi) for xi, yi in zip(x, y))
