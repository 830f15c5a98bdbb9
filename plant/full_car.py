"""Full car: the 7-DOF ride model, a rigid body on four wheel stations.

Coordinates are vertical displacements from static equilibrium, positive up (SPEC section 1),
and small angles in the vehicle axes of ISO 8855 (x forward, y to the left, z up): the body's
heave z at its centre of gravity, its pitch theta (positive nose down) and roll phi (positive
left side up), and the four wheels' hops w_i. Corner i (``fl``, ``fr``, ``rl``, ``rr``) sits at
x_i = a (front) or -b (rear) and y_i = +t/2 (left) or -t/2 (right); its body point moves by

    p_i = z - x_i theta + y_i phi,

and with the deflection Y_i = p_i - w_i, each corner has the quarter car's station: suspension
spring K2 and damper B between the body point and the wheel, the actuator force F_i in parallel
(pushing the body up and the wheel down), the tire K1 under the wheel. An anti-roll bar of
stiffness k per axle adds the force -k (Y_left - Y_right) on the left body point and its opposite
on the right one (and the reverse on the wheels). With S_i the force of corner i on the body::

    S_i     = -K2 Y_i - B Y_i' + F_i - (anti-roll bar)
    m z''   = sum S_i
    Iy th'' = -sum x_i S_i
    Ix ph'' = sum y_i S_i
    m1 w_i'' = f_tire,i - S_i,     f_tire,i = K1 (x0_i - w_i)  (or, with lift-off,
               max(K1 (x0_i - w_i), -W_i), W_i the corner's static tire load)

The static loads follow from the centre of gravity on the car's centre line: each front
corner carries m b / (2 L) of the body, each rear one m a / (2 L) (L = a + b). Between
contact changes the model is linear and is stepped exactly for the polynomial inputs of a
communication step (:mod:`plant.linear_step`); with lift-off each tire's contact changes are
located inside the step.

Each corner reports the quarter car's outputs of its body point and wheel (``fl.body.a``, ...),
with the same derivative outputs, so that the actuators and controllers of a quarter car connect
to it unchanged; the body reports heave, pitch and roll with their rates and accelerations.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from fmu_runtime.declarations import (INPUT, LBF_PER_FT, OUTPUT, Variable, derivative_name, parameter,
                                      validate_fields, with_derivatives)
from fmu_runtime.vehicle import (BODY_MASS, CORNERS, FRONT, FRONT_DISTANCE, FRONT_TRACK, PITCH_INERTIA,
                                 REAR_DISTANCE, REAR_TRACK, ROLL_INERTIA, WHEEL_MASS, body_point_rows,
                                 corner_positions)
from plant.linear_step import ORDER, LocatedSteps
from plant.quarter_car import MAX_SUBSTEP, OUTPUTS as CORNER_OUTPUTS, STANDARD_GRAVITY

STATES = 14  # q = [z, theta, phi, w_fl, w_fr, w_rl, w_rr] and q'
_Q = 7
_ORDERS = 5  # a coordinate and its first four time derivatives


def corner_inputs(corner: str) -> tuple[Variable, ...]:
    """The quarter car's inputs under the corner's prefix, with their derivative inputs."""
    return with_derivatives((
        Variable(f"{corner}.road.z", INPUT, "m", f"Road elevation under the {corner} tire (x0), positive up"),
        Variable(f"{corner}.actuator.force", INPUT, "N", f"Actuator force of the {corner} corner (F), positive "
                                                          "pushes the body up and the wheel down"),
    ))


def _prefixed(corner: str, variable: Variable) -> Variable:
    """A quarter-car output of ``corner``. What it depends on directly: the wheel's acceleration and
    the tire's force and contact on the corner's own inputs, as in the quarter car; the body point's
    acceleration on every corner's force (through heave, pitch and roll), and every derivative
    output on every corner's inputs of the quarter car's kinds."""
    def named(name: str, at: str = corner) -> str:
        base, order = name, 0
        while base.startswith("der("):
            base, order = base[4:-1], order + 1
        return derivative_name(f"{at}.{base}", order)

    corners = (corner,) if variable.name in ("wheel.a", "tire.force", "tire.contact") else CORNERS
    depends_on = tuple(named(n, c) for c in corners for n in variable.depends_on)
    return Variable(named(variable.name), variable.causality, variable.unit,
                    f"{corner}: {variable.description}".replace(" (x1)", "").replace(" (x2)", ""),
                    depends_on=depends_on, derivatives=tuple(named(n) for n in variable.derivatives))


INPUTS = tuple(v for corner in CORNERS for v in corner_inputs(corner))
BODY_OUTPUTS = (
    Variable("heave.z", OUTPUT, "m", "Body heave at the centre of gravity (z), positive up",
             derivatives=("heave.v", "heave.a")),
    Variable("heave.v", OUTPUT, "m/s", "Heave velocity (z')", derivatives=("heave.a",)),
    Variable("heave.a", OUTPUT, "m/s2", "Heave acceleration (z'')",
             depends_on=tuple(f"{c}.actuator.force" for c in CORNERS)),
    Variable("pitch.angle", OUTPUT, "rad", "Pitch angle (theta), positive nose down",
             derivatives=("pitch.rate", "pitch.acceleration")),
    Variable("pitch.rate", OUTPUT, "rad/s", "Pitch rate (theta')", derivatives=("pitch.acceleration",)),
    Variable("pitch.acceleration", OUTPUT, "rad/s2", "Pitch acceleration (theta'')",
             depends_on=tuple(f"{c}.actuator.force" for c in CORNERS)),
    Variable("roll.angle", OUTPUT, "rad", "Roll angle (phi), positive left side up",
             derivatives=("roll.rate", "roll.acceleration")),
    Variable("roll.rate", OUTPUT, "rad/s", "Roll rate (phi')", derivatives=("roll.acceleration",)),
    Variable("roll.acceleration", OUTPUT, "rad/s2", "Roll acceleration (phi'')",
             depends_on=tuple(f"{c}.actuator.force" for c in CORNERS)),
)
OUTPUTS = BODY_OUTPUTS + tuple(_prefixed(corner, v) for corner in CORNERS for v in CORNER_OUTPUTS)
OUTPUT_NAMES = tuple(v.name for v in OUTPUTS)
# the order FullCar.outputs computes them in: heave, pitch, roll (each with its rate and acceleration),
# then per corner the wheel's z, v, a, the body point's, the stroke and its rate, the tire force and
# contact, the derivative outputs
_ORDERED_OUTPUTS = ("heave.z", "heave.v", "heave.a", "pitch.angle", "pitch.rate", "pitch.acceleration",
                    "roll.angle", "roll.rate", "roll.acceleration") + tuple(
    name for c in CORNERS for name in (
        f"{c}.wheel.z", f"{c}.wheel.v", f"{c}.wheel.a", f"{c}.body.z", f"{c}.body.v", f"{c}.body.a",
        f"{c}.suspension.deflection", f"{c}.suspension.velocity", f"{c}.tire.force", f"{c}.tire.contact",
        f"der({c}.wheel.a)", f"der(der({c}.wheel.a))", f"der({c}.body.a)", f"der(der({c}.body.a))",
        f"der({c}.suspension.velocity)", f"der(der({c}.suspension.velocity))"))


_NONE = np.zeros(4)  # a rate not given
# The 24 inputs as one vector, in this order: the roads, the forces, the roads' first and second
# derivatives, the forces' (a wrapper reads them so, in one call). The step's input coefficients
# [c0 | c1 | c2] of u = [x0 (4), F (4), 1] are that vector extended by [1, 0], picked by
# _COEFFICIENTS: c0 = [roads, forces, 1], c1 = [roads', forces', 0], c2 = [roads'', forces'', 0].
_ROADS = tuple(f"{c}.road.z" for c in CORNERS)
_FORCES = tuple(f"{c}.actuator.force" for c in CORNERS)
INPUT_ORDER = (*_ROADS, *_FORCES, *(derivative_name(n, k) for names in (_ROADS, _FORCES) for k in (1, 2)
                                     for n in names))
_COEFFICIENTS = np.array([*range(8), 24, *range(8, 12), *range(16, 20), 25, *range(12, 16), *range(20, 24), 25])
_TIRE_FORCES = [_ORDERED_OUTPUTS.index(f"{c}.tire.force") for c in CORNERS]
_CONTACTS = [_ORDERED_OUTPUTS.index(f"{c}.tire.contact") for c in CORNERS]


@dataclass(frozen=True)
class FullCarParameters:
    """Full-car parameters in SI units: at each corner the thesis's wheel station (ch. II), the
    body four of its M2; the geometry (a, b, tracks) and the pitch and roll inertias are the
    passenger car of Ikenaga, Lewis, Campos and Davis (2000), :data:`fmu_runtime.vehicle.GEOMETRY_SOURCE`."""

    body_mass: float = parameter("body.mass", BODY_MASS, "kg", "Body (sprung) mass m: four times the thesis's "
                                 "M2, so that a corner carries M2 on average", minimum=0.0, exclusive=True)
    pitch_inertia: float = parameter("body.pitch_inertia", PITCH_INERTIA, "kg.m2", "Body pitch moment of inertia about "
                                     "the centre of gravity (Iy)", minimum=0.0, exclusive=True)
    roll_inertia: float = parameter("body.roll_inertia", ROLL_INERTIA, "kg.m2", "Body roll moment of inertia about the "
                                    "centre of gravity (Ix)", minimum=0.0, exclusive=True)
    front_distance: float = parameter("cg.front", FRONT_DISTANCE, "m", "Centre of gravity to the front axle (a)",
                                      minimum=0.0, exclusive=True)
    rear_distance: float = parameter("cg.rear", REAR_DISTANCE, "m", "Centre of gravity to the rear axle (b)",
                                     minimum=0.0, exclusive=True)
    front_track: float = parameter("track.front", FRONT_TRACK, "m", "Front track width", minimum=0.0, exclusive=True)
    rear_track: float = parameter("track.rear", REAR_TRACK, "m", "Rear track width", minimum=0.0, exclusive=True)
    front_wheel_mass: float = parameter("front.wheel.mass", WHEEL_MASS, "kg", "Wheel and axle mass of a front "
                                        "corner (M1)", minimum=0.0, exclusive=True)
    rear_wheel_mass: float = parameter("rear.wheel.mass", WHEEL_MASS, "kg", "Wheel and axle mass of a rear corner "
                                       "(M1)", minimum=0.0, exclusive=True)
    front_spring_stiffness: float = parameter("front.spring.stiffness", 1370 * LBF_PER_FT, "N/m",
                                              "Suspension spring stiffness of a front corner (K2)",
                                              minimum=0.0, exclusive=True)
    rear_spring_stiffness: float = parameter("rear.spring.stiffness", 1370 * LBF_PER_FT, "N/m",
                                             "Suspension spring stiffness of a rear corner (K2)",
                                             minimum=0.0, exclusive=True)
    front_damper_damping: float = parameter("front.damper.damping", 136 * LBF_PER_FT, "N.s/m",
                                            "Shock absorber damping of a front corner (B)", minimum=0.0)
    rear_damper_damping: float = parameter("rear.damper.damping", 136 * LBF_PER_FT, "N.s/m",
                                           "Shock absorber damping of a rear corner (B)", minimum=0.0)
    front_tire_stiffness: float = parameter("front.tire.stiffness", 10680 * LBF_PER_FT, "N/m",
                                            "Tire radial stiffness of a front corner (K1)", minimum=0.0,
                                            exclusive=True)
    rear_tire_stiffness: float = parameter("rear.tire.stiffness", 10680 * LBF_PER_FT, "N/m",
                                           "Tire radial stiffness of a rear corner (K1)", minimum=0.0, exclusive=True)
    front_antiroll: float = parameter("antiroll.front", 0.0, "N/m", "Front anti-roll bar: the force k (Y_left - "
                                      "Y_right) it puts between the two front stations (0: none)", minimum=0.0)
    rear_antiroll: float = parameter("antiroll.rear", 0.0, "N/m", "Rear anti-roll bar, as the front one",
                                     minimum=0.0)
    tire_liftoff: bool = parameter("tire.liftoff", False, "", "Unilateral tires (ch. V): a wheel leaves the road "
                                   "when its total tire load, static plus K1 (x0 - w), would pull")
    gravity: float = parameter("gravity", STANDARD_GRAVITY, "m/s2", "Gravitational acceleration (g), for the "
                               "static tire loads of tire.liftoff", minimum=0.0, maximum=100.0)

    def __post_init__(self):
        validate_fields(self)

    @property
    def wheelbase(self) -> float:
        return self.front_distance + self.rear_distance

    def per_corner(self, front: float, rear: float) -> np.ndarray:
        return np.array([front if f else rear for f in FRONT])

    def positions(self) -> tuple[np.ndarray, np.ndarray]:
        """x_i and y_i of the corners [m]."""
        x, y = corner_positions(self.front_distance, self.rear_distance, self.front_track, self.rear_track)
        return np.array(x), np.array(y)

    def body_points(self) -> np.ndarray:
        """(4, 3): each corner's body point as gains on [z, theta, phi] (fmu_runtime.vehicle.body_point_rows)."""
        return np.array(body_point_rows(*self.positions()))

    def body_shares(self) -> np.ndarray:
        """The body mass each corner carries at rest [kg]: m b / (2 L) front, m a / (2 L) rear."""
        return self.body_mass / (2 * self.wheelbase) * self.per_corner(self.rear_distance, self.front_distance)

    def static_loads(self) -> np.ndarray:
        """Each tire's load at rest, (corner's body share + M1) g [N]."""
        return (self.body_shares() + self.per_corner(self.front_wheel_mass, self.rear_wheel_mass)) * self.gravity


def matrices(p: FullCarParameters, contact: tuple[bool, ...] = (True,) * 4) -> tuple[np.ndarray, np.ndarray]:
    """A, B of x' = A x + B u, x = [q, q'], q = [z, theta, phi, w_fl, w_fr, w_rl, w_rr],
    u = [x0 (4), F (4), 1], with the tires of ``contact`` on the road and the others airborne
    (no tire force; the static tire load missing from the wheel, the 1 input's column)."""
    body = p.body_points()  # p = body @ [z, theta, phi]
    deflection = np.hstack([body, -np.eye(4)])  # Y = D q
    springs = np.diag(p.per_corner(p.front_spring_stiffness, p.rear_spring_stiffness))
    for left, right, k in ((0, 1, p.front_antiroll), (2, 3, p.rear_antiroll)):
        springs[np.ix_([left, right], [left, right])] += k * np.array([[1.0, -1.0], [-1.0, 1.0]])
    dampers = np.diag(p.per_corner(p.front_damper_damping, p.rear_damper_damping))
    tires = p.per_corner(p.front_tire_stiffness, p.rear_tire_stiffness) * np.asarray(contact, dtype=float)
    wheels = np.vstack([np.zeros((3, 4)), np.eye(4)])  # a wheel force into q
    mass = np.diag([p.body_mass, p.pitch_inertia, p.roll_inertia,
                    *p.per_corner(p.front_wheel_mass, p.rear_wheel_mass)])
    inverse = np.linalg.inv(mass)
    stiffness = deflection.T @ springs @ deflection + wheels @ np.diag(tires) @ wheels.T
    damping = deflection.T @ dampers @ deflection
    airborne = ~np.asarray(contact)
    inputs = np.hstack([wheels * tires, deflection.T, wheels @ (-(p.static_loads() * airborne))[:, None]])
    a = np.block([[np.zeros((_Q, _Q)), np.eye(_Q)], [-inverse @ stiffness, -inverse @ damping]])
    b = np.vstack([np.zeros((_Q, 9)), inverse @ inputs])
    return a, b


class FullCar:
    """The full car's state and its exact step for polynomial inputs over the step."""

    def __init__(self, parameters: FullCarParameters):
        self.parameters = parameters
        self.x = np.zeros(STATES)
        self.contact = (True,) * 4  # each tire's mode; always in contact without lift-off
        self.liftoff = bool(parameters.tire_liftoff)
        self._body = parameters.body_points()
        self._tires = parameters.per_corner(parameters.front_tire_stiffness, parameters.rear_tire_stiffness)
        self._loads = parameters.static_loads()
        self._tolerance = 1e-9 * max(float(self._loads.max()), 1.0)  # N of tire load: a contact change needs more
        self._system = functools.lru_cache(maxsize=16)(functools.partial(matrices, parameters))
        self._located = LocatedSteps(self._system, self.tire_loads, roads=4, max_substep=MAX_SUBSTEP)
        self._output_maps = functools.lru_cache(maxsize=16)(self._maps_of)
        self._of_state: dict[tuple[bool, ...], np.ndarray] = {}  # per contact mode, for the current x

    def get_state(self) -> dict:
        """The complete internal state as plain values."""
        return {"state": [float(v) for v in self.x], "contact": list(self.contact)}

    def set_state(self, state: dict) -> None:
        self.x = np.array(state["state"], dtype=float)
        self.contact = tuple(bool(c) for c in state.get("contact", (True,) * 4))
        self._of_state.clear()

    def tire_loads(self, x: np.ndarray, road: np.ndarray) -> np.ndarray:
        """The total tire loads W_i + K1 (x0_i - w_i) of the linear springs [N]."""
        return self._loads + self._tires * (road - x[3:_Q])

    def contact_at(self, road: np.ndarray) -> tuple[bool, ...]:
        """Each tire's mode for the current state and road: it changes only once its load has
        crossed zero by more than a rounding tolerance."""
        if not self.liftoff:
            return (True,) * 4
        loads = self.tire_loads(self.x, road)
        return tuple(bool(load >= -self._tolerance if touching else load > self._tolerance)
                     for load, touching in zip(loads, self.contact))

    @staticmethod
    def input_vector(road, force, road_rates=(None, None), force_rates=(None, None)) -> np.ndarray:
        """The 24 inputs in INPUT_ORDER; rates None are 0 (held inputs)."""
        rates = [_NONE if r is None else r for r in (*road_rates, *force_rates)]
        return np.concatenate([np.asarray(road, dtype=float), np.asarray(force, dtype=float), *rates])

    @staticmethod
    def coefficients(inputs: np.ndarray) -> np.ndarray:
        """[c0 | c1 | c2] of u = [x0 (4), F (4), 1] from the 24 inputs in INPUT_ORDER."""
        return np.concatenate([inputs, (1.0, 0.0)])[_COEFFICIENTS]

    def step(self, road, force, step_size: float, road_rates=(None, None), force_rates=(None, None)) -> None:
        """Advance by ``step_size`` for the road elevation and force polynomials of the four
        corners, u + r s + q s^2 / 2 with ``*_rates`` = (r, q) (None: 0)."""
        self.step_with(self.input_vector(road, force, road_rates, force_rates), step_size)

    def step_with(self, inputs: np.ndarray, step_size: float) -> None:
        """:meth:`step` for the 24 inputs in INPUT_ORDER."""
        self._of_state.clear()
        if not self.liftoff:  # one exact step in contact, its transition kept by LocatedSteps
            self.x = self.stepped(self.x, inputs, step_size)
            return
        self.contact = self.contact_at(inputs[:4])  # a road jump at the communication point acts at once
        self.contact, self.x = self._located.step(self.contact, self.x, self.coefficients(inputs), step_size)

    def stepped(self, x: np.ndarray, inputs: np.ndarray, step_size: float) -> np.ndarray:
        """The state after an exact step from ``x`` in the current contact mode, without lift-off
        (nothing changes in the car), for the 24 inputs in INPUT_ORDER."""
        return self._located.propagate(self.contact, x, self.coefficients(inputs), step_size)

    def outputs(self, road, force, road_rates=(None, None), force_rates=(None, None)) -> dict[str, float]:
        """Every output (SI) for the current state and the given inputs and input derivatives."""
        return self.outputs_with(self.input_vector(road, force, road_rates, force_rates))

    def outputs_with(self, inputs: np.ndarray, state: np.ndarray | None = None) -> dict[str, float]:
        """:meth:`outputs` for the 24 inputs in INPUT_ORDER (and ``state`` in place of the car's own,
        if given). The state's part is computed once per state and contact mode (a master reads the
        outputs up to three times per step)."""
        contact = self.contact_at(inputs[:4])
        of_state, of_inputs, constant = self._output_maps(contact)
        if state is not None:
            held = of_state @ state + constant
        else:
            held = self._of_state.get(contact)
            if held is None:
                held = self._of_state[contact] = of_state @ self.x + constant
        values = held + of_inputs @ inputs
        if self.liftoff:
            values[_TIRE_FORCES] = np.maximum(values[_TIRE_FORCES], -self._loads)
        values[_CONTACTS] = contact
        return dict(zip(_ORDERED_OUTPUTS, values.tolist()))

    def _maps_of(self, contact: tuple[bool, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The outputs (``_ORDERED_OUTPUTS``, contact and the lift-off limit of the tire forces
        aside) as an affine map of the state and of the 24 inputs in INPUT_ORDER, for the tires of
        ``contact`` on the road: (of the state, of the inputs, constant), each column
        :meth:`_linear_outputs` of a unit vector of the state or of the coefficients [c0 | c1 | c2]."""
        n_coefficients = 9 * (ORDER + 1)
        of_state = np.column_stack([self._linear_outputs(contact, x, np.zeros(n_coefficients))
                                    for x in np.eye(STATES)])
        of_coefficients = np.column_stack([self._linear_outputs(contact, np.zeros(STATES), c)
                                           for c in np.eye(n_coefficients)])
        of_inputs = np.zeros((of_coefficients.shape[0], len(INPUT_ORDER) + 2))  # the inputs, 1, 0
        np.add.at(of_inputs.T, _COEFFICIENTS, of_coefficients.T)
        return of_state, of_inputs[:, :len(INPUT_ORDER)], of_inputs[:, len(INPUT_ORDER)]

    def _linear_outputs(self, contact: tuple[bool, ...], x: np.ndarray, c: np.ndarray) -> np.ndarray:
        """The outputs in ``_ORDERED_OUTPUTS`` order for state ``x`` and input coefficients ``c``:
        each coordinate's first four time derivatives from x' = A x + B u, the body points through
        the geometry, the tire forces K1 (x0 - w) (not limited), the contacts 0."""
        a, b = self._system(contact)
        motion = np.empty((_Q, _ORDERS))  # each coordinate and its first four derivatives
        motion[:, 0], motion[:, 1] = x[:_Q], x[_Q:]
        derivative = x
        for order in range(ORDER + 1):  # the state's first, second and third derivatives
            derivative = a @ derivative + b @ c[9 * order:9 * order + 9]
            motion[:, 2 + order] = derivative[_Q:]
        point, wheel = self._body @ motion[:3], motion[3:]  # the body points' and the wheels', (4, 5) each
        tire = self._tires * (c[:4] - motion[3:, 0])
        stroke = point - wheel
        corners = np.zeros((4, 16))
        corners[:, 0:3], corners[:, 3:6], corners[:, 6:8] = wheel[:, :3], point[:, :3], stroke[:, :2]
        corners[:, 8] = tire
        corners[:, 10:12], corners[:, 12:14], corners[:, 14:16] = wheel[:, 3:], point[:, 3:], stroke[:, 2:4]
        values = np.empty(9 + corners.size)
        values[:9], values[9:] = motion[:3, :3].ravel(), corners.ravel()
        return values
