"""Quarter car: body and wheel masses, suspension spring and damper, tire.

Coordinates are vertical, positive up, from static equilibrium (SPEC section 1)::

    M2 x2'' = K2 (x1 - x2) + B (x1' - x2') + F
    M1 x1'' = f_tire - K2 (x1 - x2) - B (x1' - x2') - F
    f_tire  = K1 (x0 - x1)                          linear tire (default)
    f_tire  = max(K1 (x0 - x1), -(M1 + M2) g)       with lift-off (ch. V, ``tire.liftoff``)

Over a communication step the road elevation x0 and the actuator force F are the
Taylor polynomials u + der(u) s + der(der(u)) s^2 / 2 of their values and the input
derivatives a master sets (fmi2SetRealInputDerivatives; held values when it sets none). Each mode (tire in contact, wheel
airborne) is linear, and its exact solution for polynomial inputs is the matrix
exponential of the system augmented by the polynomial's chain of integrators, cached
per step size. With lift-off, the step is cut into sub-steps of at most
:data:`MAX_SUBSTEP`, and a contact change inside a sub-step is located on the exact
solution (Brent's method on the tire load) and the step continues in the other mode
from there: results do not depend on where communication points fall.

Besides the states and accelerations, the plant reports the first and second time
derivatives of its accelerations and of the stroke velocity at the current instant
(``der(body.a)``, ``der(der(body.a))``, ...), exact for the current state and input
derivatives: a master feeds them to the derivative inputs of the next component.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from fmu_runtime.declarations import (INPUT, LBF_PER_FT, OUTPUT, SLUG, Variable, derivative_name, parameter,
                                      validate_fields, with_derivatives)
from fmu_runtime.roots import brentq
from fmu_runtime.taylor import shifted, taylor_value
from plant.linear_step import augmented
from plant.matrix_exponential import expm

INPUTS = with_derivatives((
    Variable("road.z", INPUT, "m", "Road elevation under the tire (x0), positive up"),
    Variable("actuator.force", INPUT, "N", "Actuator force (F), positive pushes the body up and the wheel down"),
))
_VALUES = ("road.z", "actuator.force")
_RATES = tuple(derivative_name(n) for n in _VALUES)
_SECOND = tuple(derivative_name(n, 2) for n in _VALUES)
OUTPUTS = (
    Variable("wheel.z", OUTPUT, "m", "Wheel (axle) displacement from static equilibrium (x1), positive up",
             derivatives=("wheel.v", "wheel.a")),
    Variable("wheel.v", OUTPUT, "m/s", "Wheel velocity (x1')", derivatives=("wheel.a", "der(wheel.a)")),
    Variable("wheel.a", OUTPUT, "m/s2", "Wheel acceleration (x1'')", depends_on=("road.z", "actuator.force")),
    Variable("body.z", OUTPUT, "m", "Body displacement from static equilibrium (x2), positive up",
             derivatives=("body.v", "body.a")),
    Variable("body.v", OUTPUT, "m/s", "Body velocity (x2')", derivatives=("body.a", "der(body.a)")),
    Variable("body.a", OUTPUT, "m/s2", "Body acceleration (x2'')", depends_on=("actuator.force",)),
    Variable("suspension.deflection", OUTPUT, "m", "Suspension stroke Y = x2 - x1",
             derivatives=("suspension.velocity", "der(suspension.velocity)")),
    Variable("suspension.velocity", OUTPUT, "m/s", "Suspension stroke velocity Y' = x2' - x1'"),
    Variable("tire.force", OUTPUT, "N", "Dynamic tire force f_tire = K1 (x0 - x1), with tire.liftoff "
             "max(K1 (x0 - x1), -(M1 + M2) g); positive pushes the wheel up",
             depends_on=("road.z",)),
    Variable("tire.contact", OUTPUT, "1", "1 while the tire touches the road, 0 airborne (always 1 without "
             "tire.liftoff)", depends_on=("road.z",)),
    Variable("der(wheel.a)", OUTPUT, "m/s3", "Wheel jerk x1'''", depends_on=_VALUES + _RATES),
    Variable("der(der(wheel.a))", OUTPUT, "m/s4", "Second derivative of the wheel acceleration",
             depends_on=_VALUES + _RATES + _SECOND),
    Variable("der(body.a)", OUTPUT, "m/s3", "Body jerk x2'''", depends_on=_VALUES + _RATES),
    Variable("der(der(body.a))", OUTPUT, "m/s4", "Second derivative of the body acceleration",
             depends_on=_VALUES + _RATES + _SECOND),
    Variable("der(suspension.velocity)", OUTPUT, "m/s2", "Stroke acceleration Y'' = x2'' - x1''",
             depends_on=_VALUES),
    Variable("der(der(suspension.velocity))", OUTPUT, "m/s3", "Stroke jerk Y'''", depends_on=_VALUES + _RATES),
)
STANDARD_GRAVITY = 9.80665  # m/s2
MAX_SUBSTEP = 2.5e-4  # s: contact changes are looked for at least this often inside a step
_MAX_EVENTS = 64  # contact changes located in one sub-step before the rest of it is taken as it is
OUTPUT_NAMES = tuple(v.name for v in OUTPUTS)


@dataclass(frozen=True)
class QuarterCarParameters:
    """Quarter-car parameters in SI units; thesis values (ch. II) by default."""

    body_mass: float = parameter("body.mass", 20 * SLUG, "kg", "Body mass of one wheel station (M2)",
                                 minimum=0.0, exclusive=True)
    wheel_mass: float = parameter("wheel.mass", 2 * SLUG, "kg", "Wheel and axle mass (M1)",
                                  minimum=0.0, exclusive=True)
    spring_stiffness: float = parameter("spring.stiffness", 1370 * LBF_PER_FT, "N/m",
                                        "Suspension spring stiffness (K2)", minimum=0.0, exclusive=True)
    damper_damping: float = parameter("damper.damping", 136 * LBF_PER_FT, "N.s/m",
                                      "Shock absorber damping (B)", minimum=0.0)
    tire_stiffness: float = parameter("tire.stiffness", 10680 * LBF_PER_FT, "N/m",
                                      "Tire radial stiffness (K1)", minimum=0.0, exclusive=True)
    tire_liftoff: bool = parameter("tire.liftoff", False, "", "Unilateral tire (ch. V): the wheel leaves the "
                                   "road when the total tire load (M1 + M2) g + K1 (x0 - x1) would pull")
    gravity: float = parameter("gravity", STANDARD_GRAVITY, "m/s2", "Gravitational acceleration (g), used by "
                               "tire.liftoff", minimum=0.0, maximum=100.0)

    def __post_init__(self):
        validate_fields(self)

    @property
    def weight(self) -> float:
        """(M1 + M2) g, the static tire load [N]."""
        return (self.wheel_mass + self.body_mass) * self.gravity


def airborne_state_space(p: QuarterCarParameters) -> tuple[np.ndarray, np.ndarray]:
    """A, B of the airborne wheel, x' = A x + B [x0, F, 1]: no tire force, and the tire load
    of static equilibrium, (M1 + M2) g, missing from the wheel."""
    a, b = state_space(p)
    a = a.copy()
    a[1, 0] += p.tire_stiffness / p.wheel_mass
    b_airborne = np.zeros((4, 3))
    b_airborne[1] = (0.0, -1.0 / p.wheel_mass, -p.weight / p.wheel_mass)
    b_airborne[3] = (0.0, 1.0 / p.body_mass, 0.0)
    return a, b_airborne


def state_space(p: QuarterCarParameters) -> tuple[np.ndarray, np.ndarray]:
    """Continuous matrices A, B of x' = A x + B u, x = [x1, x1', x2, x2'], u = [x0, F]."""
    return contact_matrices(p.wheel_mass, p.body_mass, p.tire_stiffness, p.spring_stiffness, p.damper_damping)


def contact_matrices(wheel_mass: float, body_mass: float, tire_stiffness: float, spring_stiffness: float,
                     damper_damping: float) -> tuple[np.ndarray, np.ndarray]:
    """A, B of the quarter car with the tire on the road (eqs. 4.40-4.41 corrected, SPEC 5.3-5.4),
    x = [x1, x1', x2, x2'], u = [x0, F]: the one statement of the plant's linear dynamics, which
    the FMU steps and the analysis (cosim.analysis.linear) closes the loop around."""
    m1, m2, k1, k2, b = wheel_mass, body_mass, tire_stiffness, spring_stiffness, damper_damping
    a = np.array([
        [0.0, 1.0, 0.0, 0.0],
        [-(k1 + k2) / m1, -b / m1, k2 / m1, b / m1],
        [0.0, 0.0, 0.0, 1.0],
        [k2 / m2, b / m2, -k2 / m2, -b / m2],
    ])
    b_matrix = np.array([[0.0, 0.0], [k1 / m1, -1.0 / m1], [0.0, 0.0], [0.0, 1.0 / m2]])
    return a, b_matrix


class QuarterCar:
    """The quarter car's state and its exact step for polynomial inputs over the step."""

    def __init__(self, parameters: QuarterCarParameters):
        self.parameters = parameters
        self.a, self.b = state_space(parameters)
        self._x = (0.0, 0.0, 0.0, 0.0)  # x1, x1', x2, x2' as plain floats
        self._rows = functools.lru_cache(maxsize=1)(self._rows_of)  # the one step size of a run
        self._spring, self._damper, self._tire = (parameters.spring_stiffness, parameters.damper_damping,
                                                  parameters.tire_stiffness)
        self._wheel_mass, self._body_mass = parameters.wheel_mass, parameters.body_mass
        self.liftoff = bool(parameters.tire_liftoff)
        self.weight = parameters.weight
        self.contact = True  # the tire's mode; always True without lift-off
        self._tolerance = 1e-9 * max(self.weight, 1.0)  # N of tire load: a contact change needs more
        if self.liftoff:
            contact_b = np.hstack([self.b, np.zeros((4, 1))])  # inputs [x0, F, 1] in both modes
            self._modes = {True: augmented(self.a, contact_b), False: augmented(*airborne_state_space(parameters))}
            # a few (mode, duration) pairs recur: the step, its sub-steps and the remainder after an event
            self._cached_transition = functools.lru_cache(maxsize=8)(self._transition_matrix)

    def discretisation(self, step_size: float) -> tuple[np.ndarray, np.ndarray]:
        """Ad and Bd = [B0 | B1 | B2] of the exact step over ``step_size`` seconds in contact with
        the road: x(h) = Ad x + B0 u + B1 u' + B2 u'' for u(s) = u + u' s + u'' s^2 / 2, u = [x0, F]."""
        exponential = expm(augmented(self.a, self.b) * step_size)
        return exponential[:4, :4].copy(), exponential[:4, 4:].copy()

    @property
    def state(self) -> np.ndarray:
        """[x1, x1', x2, x2'] in m and m/s."""
        return np.array(self._x)

    @state.setter
    def state(self, value) -> None:
        self._x = tuple(float(x) for x in value)

    def get_state(self) -> dict:
        """The complete internal state as plain values (the discretisations are a cache
        that a restored model recomputes bit for bit)."""
        return {"state": list(self._x), "contact": self.contact}

    def set_state(self, state: dict) -> None:
        self.state = state["state"]
        self.contact = bool(state.get("contact", True))

    def tire_load(self, road_z: float, state=None) -> float:
        """The total tire load (M1 + M2) g + K1 (x0 - x1) of the linear spring [N]; the tire
        is in contact while it is positive."""
        x1 = self._x[0] if state is None else state[0]
        return self.weight + self._tire * (road_z - x1)

    def contact_at(self, road_z: float) -> bool:
        """The tire's mode for the current state and road: it changes only once the load
        has crossed zero by more than a rounding tolerance."""
        if not self.liftoff:
            return True
        load = self.tire_load(road_z)
        if self.contact:
            return load >= -self._tolerance
        return load > self._tolerance

    def step(self, road_z: float, force: float, step_size: float,
             road_rates: tuple[float, float] = (0.0, 0.0), force_rates: tuple[float, float] = (0.0, 0.0)) -> None:
        """Advance the state by ``step_size`` for the road elevation and force polynomials
        u + r s + q s^2 / 2 with ``*_rates`` = (r, q); held values by default."""
        if self.liftoff:
            self._step_unilateral((road_z, *road_rates), (force, *force_rates), step_size)
            return
        rows = self._rows(step_size)
        x1, v1, x2, v2 = self._x
        a, b, c, d = rows  # written out: a generator costs more than the arithmetic here
        if road_rates == force_rates == (0.0, 0.0):  # held inputs
            self._x = (a[0] * x1 + a[1] * v1 + a[2] * x2 + a[3] * v2 + a[4] * road_z + a[5] * force,
                       b[0] * x1 + b[1] * v1 + b[2] * x2 + b[3] * v2 + b[4] * road_z + b[5] * force,
                       c[0] * x1 + c[1] * v1 + c[2] * x2 + c[3] * v2 + c[4] * road_z + c[5] * force,
                       d[0] * x1 + d[1] * v1 + d[2] * x2 + d[3] * v2 + d[4] * road_z + d[5] * force)
            return
        (r1, q1), (r2, q2) = road_rates, force_rates
        self._x = (a[0] * x1 + a[1] * v1 + a[2] * x2 + a[3] * v2 + a[4] * road_z + a[5] * force
                   + a[6] * r1 + a[7] * r2 + a[8] * q1 + a[9] * q2,
                   b[0] * x1 + b[1] * v1 + b[2] * x2 + b[3] * v2 + b[4] * road_z + b[5] * force
                   + b[6] * r1 + b[7] * r2 + b[8] * q1 + b[9] * q2,
                   c[0] * x1 + c[1] * v1 + c[2] * x2 + c[3] * v2 + c[4] * road_z + c[5] * force
                   + c[6] * r1 + c[7] * r2 + c[8] * q1 + c[9] * q2,
                   d[0] * x1 + d[1] * v1 + d[2] * x2 + d[3] * v2 + d[4] * road_z + d[5] * force
                   + d[6] * r1 + d[7] * r2 + d[8] * q1 + d[9] * q2)

    # -- the unilateral tire: piecewise exact, with located contact changes -------------------
    #
    # Inputs are the coefficients c = [c0 | c1 | c2] of [x0, F, 1] (c0 + c1 s + c2 s^2 / 2),
    # a 9-vector, re-expanded at the start of every sub-step and contact change.

    def _step_unilateral(self, road: tuple, force: tuple, step_size: float) -> None:
        self.contact = self.contact_at(road[0])  # a road jump at the communication point acts at once
        coefficients = np.array([road[0], force[0], 1.0, road[1], force[1], 0.0, road[2], force[2], 0.0])
        x = np.array(self._x)
        count = max(1, math.ceil(step_size / MAX_SUBSTEP - 1e-9))
        for _ in range(count):
            x = self._advance_located(x, coefficients, step_size / count)
            coefficients = np.concatenate(shifted(*np.split(coefficients, 3), step_size / count))
        self._x = tuple(float(v) for v in x)

    def _rows_of(self, step_size: float) -> tuple[tuple[float, ...], ...]:
        """Ad | B0 B1 B2 of the step in contact as rows of plain floats: NumPy costs more than it
        saves on 4 x 10."""
        ad, bd = self.discretisation(step_size)
        return tuple(tuple(float(x) for x in (*ad[i], *bd[i])) for i in range(4))

    def _transition_matrix(self, contact: bool, duration: float) -> np.ndarray:
        """[Ad | B0 B1 B2] of one mode over ``duration`` seconds."""
        return expm(self._modes[contact] * duration)[:4, :]

    def _transition(self, contact: bool, duration: float, cache: bool = True) -> np.ndarray:
        """_transition_matrix, kept for the durations that recur (``cache``), not for located events."""
        return self._cached_transition(contact, duration) if cache else self._transition_matrix(contact, duration)

    def _propagate(self, x: np.ndarray, coefficients: np.ndarray, duration: float, cache: bool = True) -> np.ndarray:
        matrix = self._transition(self.contact, duration, cache)
        return matrix[:, :4] @ x + matrix[:, 4:] @ coefficients

    def _margin(self, x: np.ndarray, coefficients: np.ndarray, elapsed: float) -> float:
        """How far the state is inside the current mode [N]: the tire load in contact, its
        negative airborne, with the road at ``elapsed`` seconds into the polynomial."""
        road = taylor_value(coefficients[0], coefficients[3], coefficients[6], elapsed)
        load = self.tire_load(road, x)
        return load if self.contact else -load

    def _advance_located(self, x: np.ndarray, coefficients: np.ndarray, duration: float) -> np.ndarray:
        """Advance over ``duration``, switching mode at each located contact change."""
        remaining = duration
        for _ in range(_MAX_EVENTS):
            end = self._propagate(x, coefficients, remaining, cache=remaining == duration)
            if self._margin(end, coefficients, remaining) >= 0.0:
                return end
            start = self._margin(x, coefficients, 0.0)
            if start > 0.0:  # the load crosses zero inside: locate it on the exact solution
                crossing = brentq(lambda t: self._margin(self._propagate(x, coefficients, t, cache=False),
                                                         coefficients, t),
                                  0.0, remaining, xtol=1e-15, rtol=4 * np.finfo(float).eps)
                x = self._propagate(x, coefficients, crossing, cache=False)
                coefficients = np.concatenate(shifted(*np.split(coefficients, 3), crossing))
                remaining -= crossing
            self.contact = not self.contact  # at or on the boundary, leaving the mode
            if remaining <= 0.0:
                return x
        return self._propagate(x, coefficients, remaining, cache=False)

    @property
    def coordinates(self) -> tuple[float, float, float, float]:
        """The state (x1, x1', x2, x2') as plain floats."""
        return self._x

    def values(self, road_z: float, force: float, state: tuple | None = None) -> dict[str, float]:
        """The outputs other than the derivative outputs, for the current state (or ``state``,
        as :attr:`coordinates`) and inputs."""
        x1, v1, x2, v2 = self._x if state is None else state
        suspension = self._spring * (x1 - x2) + self._damper * (v1 - v2)
        tire = self._tire * (road_z - x1)
        contact = 1.0
        if self.liftoff:
            contact = 1.0 if self.contact_at(road_z) else 0.0
            tire = max(tire, -self.weight)
        return {"wheel.z": x1, "wheel.v": v1, "wheel.a": (tire - suspension - force) / self._wheel_mass,
                "body.z": x2, "body.v": v2, "body.a": (suspension + force) / self._body_mass,
                "suspension.deflection": x2 - x1, "suspension.velocity": v2 - v1,
                "tire.force": tire, "tire.contact": contact}

    def outputs(self, road_z: float, force: float, road_rates: tuple[float, float] = (0.0, 0.0),
                force_rates: tuple[float, float] = (0.0, 0.0), state: tuple | None = None) -> dict[str, float]:
        """All outputs (SI) for the current state (or ``state``) and the given inputs and input
        derivatives: :meth:`values`, and the first and second time derivatives of the accelerations
        and the stroke velocity (airborne, the tire force is constant)."""
        out = self.values(road_z, force, state)
        _, v1, _, v2 = self._x if state is None else state
        (road_rate, road_second), (force_rate, force_second) = road_rates, force_rates
        m1, m2, k1, k2, b = self._wheel_mass, self._body_mass, self._tire, self._spring, self._damper
        a1, a2, contact = out["wheel.a"], out["body.a"], out["tire.contact"]
        suspension_rate = k2 * (v1 - v2) + b * (a1 - a2)
        tire_rate = k1 * (road_rate - v1) if contact else 0.0
        j1, j2 = (tire_rate - suspension_rate - force_rate) / m1, (suspension_rate + force_rate) / m2
        suspension_second = k2 * (a1 - a2) + b * (j1 - j2)
        tire_second = k1 * (road_second - a1) if contact else 0.0
        s1, s2 = (tire_second - suspension_second - force_second) / m1, (suspension_second + force_second) / m2
        out.update({"der(wheel.a)": j1, "der(der(wheel.a))": s1, "der(body.a)": j2, "der(der(body.a))": s2,
                    "der(suspension.velocity)": a2 - a1, "der(der(suspension.velocity))": j2 - j1})
        return out

