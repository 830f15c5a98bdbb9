"""Quarter car: body and wheel masses, suspension spring and damper, linear tire.

Coordinates are vertical, positive up, from static equilibrium (SPEC section 1)::

    M2 x2'' = K2 (x1 - x2) + B (x1' - x2') + F
    M1 x1'' = K1 (x0 - x1) - K2 (x1 - x2) - B (x1' - x2') - F

The road elevation x0 and the actuator force F are inputs held over a communication
step; for held inputs the linear system is integrated exactly (zero-order hold by the
matrix exponential), with the discretisation cached per step size.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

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
    Variable("tire.force", OUTPUT, "N", "Dynamic tire force f_tire = K1 (x0 - x1), positive pushes the wheel up",
             depends_on=("road.z",)),
    Variable("tire.contact", OUTPUT, "1", "1 while the tire touches the road, 0 airborne (always 1: linear tire)",
             depends_on=("road.z",)),
)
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

    def __post_init__(self):
        validate_fields(self)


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

    def discretisation(self, step_size: float) -> tuple[np.ndarray, np.ndarray]:
        """Ad, Bd of the zero-order-hold discretisation for ``step_size`` seconds (cached)."""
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
        """The complete internal state as plain floats (the discretisations are a cache
        that a restored model recomputes bit for bit)."""
        return {"state": list(self._x)}

    def set_state(self, state: dict) -> None:
        self.state = state["state"]

    def step(self, road_z: float, force: float, step_size: float) -> None:
        """Advance the state by ``step_size`` with road elevation and force held."""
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

    def outputs(self, road_z: float, force: float) -> dict[str, float]:
        """All outputs (SI) for the current state and the given inputs."""
        x1, v1, x2, v2 = self._x
        suspension = self._spring * (x1 - x2) + self._damper * (v1 - v2)
        tire = self._tire * (road_z - x1)
        return {
            "wheel.z": x1, "wheel.v": v1, "wheel.a": (tire - suspension - force) / self._wheel_mass,
            "body.z": x2, "body.v": v2, "body.a": (suspension + force) / self._body_mass,
            "suspension.deflection": x2 - x1, "suspension.velocity": v2 - v1,
            "tire.force": tire, "tire.contact": 1.0,
        }
