"""Designs beyond the thesis: LQR and H-infinity state feedback, skyhook settings.

The design model is the linear loop's plant (cosim.analysis.linear: the corrected eqs.
4.40-4.41) in the state that the StateFeedbackController estimates, with the actuator's force
as its input,

    x = [x1 - x0, x1', x2 - x1, x2'],   input u = F,   disturbance w = x0',

so that a random road of waviness 2 (ISO 8608), whose elevation rate is white noise, is the
disturbance the LQR's stochastic reading assumes. The actuator enters through its steady state
F = -C1 Y' + G i (eq. 4.4), so that i = (u + C1 Y') / G: its lag (tau = 1.2 ms) lies far above the
suspension's modes. A gain on the force state F itself is left at 0: it would close a loop of
time constant tau / (1 + G k5), faster than the co-simulation's 1 ms step can hold (the run
diverges), for nothing the suspension's modes would feel. The performance outputs, in SI:

    z = [x2'' (comfort), K1 (x0 - x1) (dynamic tire load), x2 - x1 (travel), F (actuator force)]

LQR minimises the integral of q_comfort x2''^2 + q_tire (K1 (x0 - x1))^2 + q_travel (x2 - x1)^2
+ q_force F^2 (control.lqr). H-infinity (full-information state feedback) bounds the peak gain
from x0' to the same outputs, each scaled by the square root of its weight: the smallest gamma for
which the game Riccati equation has a stabilising solution (bisection), then the gain at
``margin`` times that gamma; python-control's linfnorm (slycot's AB13DD) measures the closed
loop's H-infinity norm, which must come out below the gamma designed for.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from scipy.linalg import solve_continuous_are

from controller.skyhook_controller import SkyhookParameters
from controller.state_feedback_controller import StateFeedbackParameters
from cosim.analysis.defaults import DESIGN_WEIGHTS, HINF_MARGIN
from cosim.analysis.linear import THESIS_MODELS, LinearModel, LinearParameters, decibels
from cosim.analysis.random_road import RandomRoad, analytic_rms
from cosim.errors import ConfigurationError
from cosim.runtime.configurations import choose_components, write_configuration
from fmu_runtime.declarations import parameter_set
from plant.quarter_car import contact_matrices

PERFORMANCE = ("comfort", "tire_load", "travel", "force")


@dataclass(frozen=True)
class Weights:
    """Weights of the performance outputs, SI: s4/m2 on x2'', 1/N2 on the tire load, 1/m2 on the
    travel, 1/N2 on the actuator force (that one must be positive: the design needs a cost on effort).

    The defaults (cosim.analysis.defaults.DESIGN_WEIGHTS) weigh 1 m/s2 of body acceleration as 10 %
    of the thesis car's static wheel load (314.6 N), 5 cm of travel and 2 kN of force."""

    comfort: float = DESIGN_WEIGHTS["comfort"]
    tire_load: float = DESIGN_WEIGHTS["tire_load"]
    travel: float = DESIGN_WEIGHTS["travel"]
    force: float = DESIGN_WEIGHTS["force"]

    def __post_init__(self):
        check_weights(self, PERFORMANCE)

    def vector(self) -> np.ndarray:
        return np.array([getattr(self, name) for name in PERFORMANCE])


def check_weights(weights, names) -> None:
    """Every weight ``names`` of ``weights`` finite and >= 0, the one on ``force`` > 0 (a design
    needs a cost on effort).

    Raises:
        ConfigurationError: naming the first weight out of its range.
    """
    for name in names:
        value = getattr(weights, name)
        if not (math.isfinite(value) and value >= 0.0) or (name == "force" and value == 0.0):
            allowed = "(0, inf)" if name == "force" else "[0, inf)"
            raise ConfigurationError(f"weight {name} = {value!r}: expected a finite number in {allowed}")


def check_name(name: str) -> None:
    """A configuration's name: letters, digits, '-', '_' and '.', not starting with a sign.

    Raises:
        ConfigurationError: for another name.
    """
    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]*", name):
        raise ConfigurationError(f"configuration name {name!r}: expected letters, digits, '-', '_' and '.'")


@dataclass(frozen=True)
class DesignModel:
    """x' = a x + b_w w + b_u i, z = c x + d i (see the module's docstring)."""

    parameters: LinearParameters
    a: np.ndarray
    b_w: np.ndarray
    b_u: np.ndarray
    c: np.ndarray
    d: np.ndarray

    @classmethod
    def from_parameters(cls, p: LinearParameters) -> "DesignModel":
        """The plant's own matrices (plant.quarter_car.contact_matrices, states [x1, x1', x2, x2']) in
        the design state x = T [x1, x1', x2, x2'] + [-x0, 0, 0, 0]: the road's elevation cancels from
        the dynamics (a car on a raised road is at rest), its rate is the disturbance."""
        a_plant, b_plant = contact_matrices(p.wheel_mass, p.body_mass, p.tire, p.spring, p.damper)
        t = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [-1.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
        a = t @ a_plant @ np.linalg.inv(t)
        b_u = t @ b_plant[:, 1]
        b_w = np.array([-1.0, 0.0, 0.0, 0.0])  # d(x1 - x0)/dt = x1' - x0'
        c = np.array([a[3], [-p.tire, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], np.zeros(4)])  # x2'', tire load, travel, F
        d = np.array([b_u[3], 0.0, 0.0, 1.0])
        return cls(p, a, b_w, b_u, c, d)

    def closed_loop(self, gains: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(a, c) with u = -K x."""
        gains = np.asarray(gains, dtype=float)
        return self.a - np.outer(self.b_u, gains), self.c - np.outer(self.d, gains)

    def current_gains(self, gains: np.ndarray) -> np.ndarray:
        """The StateFeedbackController's K [A per state unit, in the order of its STATE] that asks
        for the force u = -K x through the actuator: i = (u + C1 (x2' - x1')) / G, no gain on F."""
        p = self.parameters
        k1, k2, k3, k4 = np.asarray(gains, dtype=float) / p.gain
        c1 = p.damping / p.gain
        return np.array([k1, k2 + c1, k3, k4 - c1, 0.0])


def lqr_gains(model: DesignModel, weights: Weights) -> np.ndarray:
    """K [N per state unit] of u = -K x minimising the weighted integral of z' W z."""
    import control

    w = np.diag(weights.vector())
    q = model.c.T @ w @ model.c
    r = np.array([[model.d @ w @ model.d]])
    n = (model.c.T @ w @ model.d)[:, None]
    gains, _, _ = control.lqr(model.a, model.b_u[:, None], q, r, n)
    return np.asarray(gains, dtype=float)[0]


@dataclass(frozen=True)
class HinfDesign:
    gains: np.ndarray  # N per state unit: u = -K x
    gamma: float  # the bound designed for
    gamma_min: float  # the smallest bound for which a stabilising solution exists (bisection)
    norm: float  # the closed loop's H-infinity norm from x0' to the weighted outputs (slycot AB13DD)


def hinf_gains(model: DesignModel, weights: Weights, margin: float = HINF_MARGIN) -> HinfDesign:
    """Full-information H-infinity state feedback at ``margin`` times the least achievable gamma."""
    if not margin > 1.0:
        raise ConfigurationError(f"margin = {margin!r}: expected a number above 1 (gamma above its least value)")
    root = np.sqrt(weights.vector())
    c1, d12 = root[:, None] * model.c, root * model.d
    # cross term D12' C1 removed by a change of input, as the Riccati equation's standard form needs
    r = float(d12 @ d12)
    cross = (d12 @ c1) / r
    a = model.a - np.outer(model.b_u, cross)
    q = c1.T @ c1 - r * np.outer(cross, cross)
    b_w, b_u = model.b_w[:, None], model.b_u[:, None]

    def solve(gamma: float) -> np.ndarray | None:
        try:
            x = solve_continuous_are(a, np.hstack([b_w, b_u]), q, np.diag([-gamma ** 2, r]))
        except (np.linalg.LinAlgError, ValueError):
            return None
        gains = (b_u.T @ x / r)[0] + cross
        closed = model.a - np.outer(model.b_u, gains)
        stable = np.max(np.linalg.eigvals(closed).real) < 0.0
        positive = np.min(np.linalg.eigvalsh(0.5 * (x + x.T))) >= -1e-9 * max(1.0, np.max(np.abs(x)))
        return gains if stable and positive and np.all(np.isfinite(x)) else None

    high = 1.0
    while solve(high) is None:
        high *= 4.0
        if high > 1e12:
            raise ConfigurationError("no H-infinity state feedback found for these weights (gamma beyond 1e12)")
    low = 0.0
    for _ in range(60):
        middle = 0.5 * (low + high)
        low, high = (low, middle) if solve(middle) is not None else (middle, high)
        if high - low < 1e-4 * high:
            break
    gamma = margin * high
    gains = solve(gamma)
    return HinfDesign(gains, gamma, high, hinf_norm(model, weights, gains))


def hinf_norm(model: DesignModel, weights: Weights, gains: np.ndarray) -> float:
    """The H-infinity norm of the closed loop from x0' to the weighted outputs (python-control's
    linfnorm, which calls slycot)."""
    import control

    a, c = model.closed_loop(gains)
    root = np.sqrt(weights.vector())
    system = control.ss(a, model.b_w[:, None], root[:, None] * c, np.zeros((len(PERFORMANCE), 1)))
    norm, _ = control.linfnorm(system)
    return float(norm)


def state_feedback_values(model: DesignModel, gains: np.ndarray) -> dict[str, tuple[Any, str]]:
    """The StateFeedbackController's parameter set for the force gains ``gains`` (u = -K x), its
    estimate on the design's plant (checked against the parameters' ranges)."""
    p = model.parameters
    k1, k2, k3, k4, k5 = (float(k) for k in model.current_gains(gains))
    return parameter_set(StateFeedbackParameters(k1, k2, k3, k4, k5, body_mass=p.body_mass, wheel_mass=p.wheel_mass,
                                                 spring=p.spring, damper=p.damper, tire=p.tire))


def skyhook_values(sky: float, ground: float, blend: float, mode: str, p: LinearParameters,
                   replaced: float = 0.0) -> dict[str, tuple[Any, str]]:
    """The SkyhookController's parameter set on the actuator of ``p``: G, and the actuator's C1
    cancelled with ``replaced`` (0 to 1) of the shock absorber B.

    Raises:
        ConfigurationError: for ``replaced`` outside [0, 1]; ParameterError for a value the
            controller refuses.
    """
    if not (math.isfinite(replaced) and 0.0 <= replaced <= 1.0):
        raise ConfigurationError(f"replaced = {replaced!r}: expected the part of the shock absorber B cancelled, "
                                 "a number in [0, 1]")
    return parameter_set(SkyhookParameters(float(sky), float(ground), float(blend), mode, p.gain,
                                           p.damping + replaced * p.damper))


def controller_overrides(values: Mapping[str, tuple[Any, str]]) -> dict[str, Any]:
    """A controller's parameter set as ``controller.*`` values, to run or analyse it."""
    return {f"controller.{name}": value for name, (value, _) in values.items()}


def design_model(values: Mapping[str, Any], models: Mapping[str, str] = THESIS_MODELS) -> DesignModel:
    """The design model of a configuration's plant and actuator (its controller is ignored), the
    FMUs it runs ``models`` (System.models)."""
    return DesignModel.from_parameters(LinearModel.plant_parameters(values, models))


# -- writing a design as a configuration ---------------------------------------------------------

CONTROLLER_MODELS = {"lqr": "StateFeedbackController", "hinf": "StateFeedbackController",
                     "skyhook": "SkyhookController"}


def write_design(folder: Path, name: str, base: Path, model: str, controller: Mapping[str, tuple[Any, str]],
                 road: RandomRoad, description: str) -> Path:
    """Write the configuration ``folder/name``: the car and actuator of the configuration folder
    ``base``, the controller ``model`` with the parameter set ``controller``, the random ``road``;
    and record in ``folder``'s ``../components.toml`` that it runs ``model`` as its controller."""
    check_name(name)
    target = write_configuration(base, folder / name, description, {},
                                 {"controller": controller, "road": road.parameter_set()})
    choose_components(folder.parent, name, {"controller": model})
    return target


def describe_design(model: LinearModel, road: RandomRoad) -> str:
    """The closed loop's poles, its invariant point and its RMS values on ``road`` from the PSD."""
    p = model.parameters
    invariant = math.sqrt(p.tire / p.wheel_mass)
    rms = analytic_rms(model, road)
    poles = ", ".join(f"{pole.real:.2f}{pole.imag:+.2f}j" if pole.imag else f"{pole.real:.2f}"
                      for pole in model.description()["poles"] if pole.imag >= 0)
    return "\n".join([
        f"closed-loop poles [1/s]: {poles}",
        f"|X2/X0| at the invariant point sqrt(K1/M1) = {invariant:.2f} rad/s: "
        f"{float(decibels(model.body_response(np.array([invariant])))[0]):.2f} dB",
        f"on {road.label()}, from the PSD: a_w = {rms['weighted_rms_body_acceleration']:.4g} m/s2, "
        f"RMS tire load {100 * rms['rms_tire_load']:.3g} % of static, RMS travel {1000 * rms['rms_travel']:.3g} mm, "
        f"RMS force {rms['rms_force']:.4g} N"])
