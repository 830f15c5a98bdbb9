"""Quarter car: body and wheel masses, suspension spring and damper, tire.

Coordinates are vertical, positive up, from static equilibrium (SPEC section 1)::

    M2 x2'' = K2 (x1 - x2) + B (x1' - x2') + F
    M1 x1'' = f_tire - K2 (x1 - x2) - B (x1' - x2') - F
    f_tire  = K1 (x0 - x1)                          linear tire (default)
    f_tire  = max(K1 (x0 - x1), -(M1 + M2) g)       with lift-off (ch. V, ``tire.liftoff``)

The road elevation x0 and the actuator force F are inputs held over a communication
step; for held inputs each mode (tire in contact, wheel airborne) is linear and is
integrated exactly (zero-order hold by the matrix exponential), with the discretisation
cached per step size. With lift-off, the step is cut into sub-steps of at most
:data:`MAX_SUBSTEP`, and a contact change inside a sub-step is located on the exact
solution (Brent's method on the tire load) and the step continues in the other mode
from there: results do not depend on where communication points fall.
"""

from __future__ import annotations

from dataclasses import dataclass

import math

import numpy as np
from scipy.linalg import expm
from scipy.optimize import brentq

from cosim.declarations import INPUT, LBF_PER_FT, OUTPUT, SLUG, Variable, parameter, validate_fields

INPUTS = (
    Variable("road.z", INPUT, "m", "Road elevation under the tire (x0), positive up"),
    Variable("actuator.force", INPUT, "N", "Actuator force (F), positive pushes the body up and the wheel down"),
)
OUTPUTS = (
    Variable("wheel.z", OUTPUT, "m", "Wheel (axle) displacement from static equilibrium (x1), positive up"),
    Variable("wheel.v", OUTPUT, "m/s", "Wheel velocity (x1')"),
    Variable("wheel.a", OUTPUT, "m/s2", "Wheel acceleration (x1'')", depends_on=("road.z", "actuator.force")),
    Variable("body.z", OUTPUT, "m", "Body displacement from static equilibrium (x2), positive up"),
    Variable("body.v", OUTPUT, "m/s", "Body velocity (x2')"),
    Variable("body.a", OUTPUT, "m/s2", "Body acceleration (x2'')", depends_on=("actuator.force",)),
    Variable("suspension.deflection", OUTPUT, "m", "Suspension stroke Y = x2 - x1"),
    Variable("suspension.velocity", OUTPUT, "m/s", "Suspension stroke velocity Y' = x2' - x1'"),
    Variable("tire.force", OUTPUT, "N", "Dynamic tire force f_tire = K1 (x0 - x1), with tire.liftoff "
             "max(K1 (x0 - x1), -(M1 + M2) g); positive pushes the wheel up",
             depends_on=("road.z",)),
    Variable("tire.contact", OUTPUT, "1", "1 while the tire touches the road, 0 airborne (always 1 without "
             "tire.liftoff)", depends_on=("road.z",)),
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
    m1, m2, k1, k2, b = p.wheel_mass, p.body_mass, p.tire_stiffness, p.spring_stiffness, p.damper_damping
    a = np.array([
        [0.0, 1.0, 0.0, 0.0],
        [-(k1 + k2) / m1, -b / m1, k2 / m1, b / m1],
        [0.0, 0.0, 0.0, 1.0],
        [k2 / m2, b / m2, -k2 / m2, -b / m2],
    ])
    b_matrix = np.array([[0.0, 0.0], [k1 / m1, -1.0 / m1], [0.0, 0.0], [0.0, 1.0 / m2]])
    return a, b_matrix


class QuarterCar:
    """The quarter car's state and its exact step for inputs held over the step."""

    _CACHE_SIZE = 8

    def __init__(self, parameters: QuarterCarParameters):
        self.parameters = parameters
        self.a, self.b = state_space(parameters)
        self._x = (0.0, 0.0, 0.0, 0.0)  # x1, x1', x2, x2' as plain floats
        self._discretisations: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        self._rows: dict[float, tuple] = {}
        self._spring, self._damper, self._tire = (parameters.spring_stiffness, parameters.damper_damping,
                                                  parameters.tire_stiffness)
        self._wheel_mass, self._body_mass = parameters.wheel_mass, parameters.body_mass
        self.liftoff = bool(parameters.tire_liftoff)
        self.weight = parameters.weight
        self.contact = True  # the tire's mode; always True without lift-off
        self._tolerance = 1e-9 * max(self.weight, 1.0)  # N of tire load: a contact change needs more
        if self.liftoff:
            contact_b = np.hstack([self.b, np.zeros((4, 1))])  # inputs [x0, F, 1] in both modes
            self._modes = {True: _augmented(self.a, contact_b), False: _augmented(*airborne_state_space(parameters))}
            self._transitions: dict[tuple[bool, float], np.ndarray] = {}

    def discretisation(self, step_size: float) -> tuple[np.ndarray, np.ndarray]:
        """Ad, Bd of the zero-order-hold discretisation for ``step_size`` seconds (cached),
        in contact with the road."""
        cached = self._discretisations.get(step_size)
        if cached is None:
            augmented = np.zeros((6, 6))
            augmented[:4, :4] = self.a
            augmented[:4, 4:] = self.b
            exponential = expm(augmented * step_size)
            cached = exponential[:4, :4].copy(), exponential[:4, 4:].copy()
            if len(self._discretisations) >= self._CACHE_SIZE:
                self._discretisations.clear()
            self._discretisations[step_size] = cached
        return cached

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

    def step(self, road_z: float, force: float, step_size: float) -> None:
        """Advance the state by ``step_size`` with road elevation and force held."""
        if self.liftoff:
            self._step_unilateral(road_z, force, step_size)
            return
        rows = self._rows.get(step_size)
        if rows is None:  # Ad | Bd as rows of plain floats: NumPy costs more than it saves on 4 x 6
            ad, bd = self.discretisation(step_size)
            rows = tuple(tuple(float(x) for x in (*ad[i], *bd[i])) for i in range(4))
            self._rows = {step_size: rows}
        x1, v1, x2, v2 = self._x
        a, b, c, d = rows  # written out: a generator costs more than the arithmetic here
        self._x = (a[0] * x1 + a[1] * v1 + a[2] * x2 + a[3] * v2 + a[4] * road_z + a[5] * force,
                   b[0] * x1 + b[1] * v1 + b[2] * x2 + b[3] * v2 + b[4] * road_z + b[5] * force,
                   c[0] * x1 + c[1] * v1 + c[2] * x2 + c[3] * v2 + c[4] * road_z + c[5] * force,
                   d[0] * x1 + d[1] * v1 + d[2] * x2 + d[3] * v2 + d[4] * road_z + d[5] * force)

    # -- the unilateral tire: piecewise exact, with located contact changes -------------------

    def _step_unilateral(self, road_z: float, force: float, step_size: float) -> None:
        self.contact = self.contact_at(road_z)  # a road jump at the communication point acts at once
        inputs = np.array([road_z, force, 1.0])
        x = np.array(self._x)
        count = max(1, math.ceil(step_size / MAX_SUBSTEP - 1e-9))
        for _ in range(count):
            x = self._advance_located(x, inputs, road_z, step_size / count)
        self._x = tuple(float(v) for v in x)

    def _transition(self, contact: bool, duration: float, cache: bool = True) -> np.ndarray:
        """[Ad | Bd] of one mode over ``duration`` seconds, inputs [x0, F, 1]."""
        key = (contact, duration)
        matrix = self._transitions.get(key) if cache else None
        if matrix is None:
            matrix = expm(self._modes[contact] * duration)[:4, :]
            if cache:
                if len(self._transitions) >= self._CACHE_SIZE:
                    self._transitions.clear()
                self._transitions[key] = matrix
        return matrix

    def _propagate(self, x: np.ndarray, inputs: np.ndarray, duration: float, cache: bool = True) -> np.ndarray:
        matrix = self._transition(self.contact, duration, cache)
        return matrix[:, :4] @ x + matrix[:, 4:] @ inputs

    def _margin(self, x: np.ndarray, road_z: float) -> float:
        """How far the state is inside the current mode [N]: the tire load in contact, its
        negative airborne."""
        load = self.tire_load(road_z, x)
        return load if self.contact else -load

    def _advance_located(self, x: np.ndarray, inputs: np.ndarray, road_z: float, duration: float) -> np.ndarray:
        """Advance over ``duration``, switching mode at each located contact change."""
        remaining = duration
        for _ in range(_MAX_EVENTS):
            end = self._propagate(x, inputs, remaining, cache=remaining == duration)
            if self._margin(end, road_z) >= 0.0:
                return end
            start = self._margin(x, road_z)
            if start > 0.0:  # the load crosses zero inside: locate it on the exact solution
                crossing = brentq(lambda t: self._margin(self._propagate(x, inputs, t, cache=False), road_z),
                                  0.0, remaining, xtol=1e-15, rtol=4 * np.finfo(float).eps)
                x = self._propagate(x, inputs, crossing, cache=False)
                remaining -= crossing
            self.contact = not self.contact  # at or on the boundary, leaving the mode
            if remaining <= 0.0:
                return x
        return self._propagate(x, inputs, remaining, cache=False)

    def outputs(self, road_z: float, force: float) -> dict[str, float]:
        """All outputs (SI) for the current state and the given inputs."""
        x1, v1, x2, v2 = self._x
        suspension = self._spring * (x1 - x2) + self._damper * (v1 - v2)
        tire = self._tire * (road_z - x1)
        contact = 1.0
        if self.liftoff:
            tire = max(tire, -self.weight)
            contact = 1.0 if self.contact_at(road_z) else 0.0
        return {
            "wheel.z": x1, "wheel.v": v1, "wheel.a": (tire - suspension - force) / self._wheel_mass,
            "body.z": x2, "body.v": v2, "body.a": (suspension + force) / self._body_mass,
            "suspension.deflection": x2 - x1, "suspension.velocity": v2 - v1,
            "tire.force": tire, "tire.contact": contact,
        }


def _augmented(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """[[A, B], [0, 0]]: its exponential over h holds [Ad, Bd] of a zero-order hold."""
    states, inputs = b.shape
    augmented = np.zeros((states + inputs, states + inputs))
    augmented[:states, :states] = a
    augmented[:states, states:] = b
    return augmented
