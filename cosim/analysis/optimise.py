"""The parameter optimisation of thesis ch. IV: follow the reference model eq. 4.43.

Cost: the integral-squared error between the body displacement x2 and the reference
model's output for a unit road step, over HORIZON seconds,

    J = integral_0^T (x2(t) - x2_ref(t))^2 dt        [s, for a unit step; m^2 s for a step of 1 m]

computed exactly from the linear loop (finite-horizon Gramian of the error system via
a Lyapunov equation). The search is scipy's differential evolution on log J within the
bounds below, then polished by L-BFGS-B; it is deterministic for a given seed.

The search admits only loops whose every pole has settled to 2 % (e^-4) within the
horizon, Re(p) <= -4/T. J over T cannot see what happens after T, and J barely sees the
wheel hop at all (x2 hardly moves at sqrt(K1/M1), the invariant point): without the bound
the optimum of the "constant" reading puts the wheel-hop poles on the imaginary axis
(Re = +0.5 /s over 3 s), a loop that never settles. With it that optimum sits on the
bound, a lightly damped wheel hop: the thesis's "high resonant peak".

The reference model has two readings (SPEC 5.7, ``linear.REFERENCE_MODELS``); each stage
ships as ``Stage.configuration`` for the shipped reading and with the reading's name
appended for the other (``stage_configuration``).

The thesis's stages (ch. IV): (tau, C1) with every feedback gain zero, then C6 and C3,
then C2 and C5, then C4. Each stage frees its own parameters and holds those of the
earlier stages. From stage two on, the actuator of stage one is the thesis's own
result (tau = 0.0012 s, C1 = 84 lb s/ft) unless ``own_stage_one`` is set: the thesis
built its kept design on those values, and ch. V and the hydraulic actuator use them.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np
import scipy.linalg
import scipy.optimize
import scipy.signal

from cosim.analysis.defaults import HORIZON, READINGS, SHIPPED_READING, VERIFY_STEP
from cosim.analysis.linear import LinearModel, NAMES, OUTPUTS, SYMBOL_FIELDS, reference_model
from cosim.errors import ConfigurationError
from cosim.runtime.master import simulate


# Search bounds in thesis units, and why (see docs/thesis.md, "Gain optimisation").
BOUNDS = {
    "tau": (0.001, 0.05),  # s: below 1 ms the neglected solenoid and valve dynamics (ch. III) would matter
    "C1": (0.0, 1000.0),  # lb s/ft: C1 = A^2 / (L + Cp) cannot be negative
    "C2": (-2.0, 2.0),  # lb s^2/ft: |C2| < M1, or the wheel-acceleration loop outweighs the wheel's inertia
    "C3": (-1360.0, 1360.0),  # lb s/ft: within 10 B
    "C4": (-20.0, 20.0),  # lb s^2/ft: |C4| < M2, likewise for the body
    "C5": (-1360.0, 1360.0),  # lb s/ft: within 10 B
    "C6": (-1370.0, 1300.0),  # lb/ft: K2 - C6 > 0 keeps a static spring (a0 > 0); at most doubles K2
}

THESIS_STAGE_ONE = {"tau": 0.0012, "C1": 84.0}
MAX_HORIZON = 60.0  # s: far beyond any loop's settling; a longer one only costs time
SETTLED = 4.0  # every loop pole has Re(p) <= -SETTLED / horizon: settled to e^-4 (2 %) within the horizon


@dataclass(frozen=True)
class Stage:
    """One stage of the thesis's optimisation and the configuration that ships its result."""

    number: int
    configuration: str
    free: tuple[str, ...]
    summary: str
    thesis: Mapping[str, float] = field(default_factory=dict)  # the thesis's published values, if any


STAGES = (
    Stage(1, "thesis-ch4-stage1", ("tau", "C1"), "actuator (tau, C1), all feedback gains zero", THESIS_STAGE_ONE),
    Stage(2, "thesis-ch4-optimised", ("C6", "C3"), "adds deflection C6 and wheel-velocity C3 feedback; "
          "the thesis's kept design"),
    Stage(3, "thesis-ch4-stage3", ("C2", "C5"), "adds wheel-acceleration C2 and body-velocity C5 feedback"),
    Stage(4, "thesis-ch4-stage4", ("C4",), "adds body-acceleration C4 feedback"),
)
FEEDBACK = ("C2", "C3", "C4", "C5", "C6")


@dataclass(frozen=True)
class StageResult:
    stage: Stage
    values: dict[str, float]  # tau, C1..C6 in thesis units after the stage
    cost: float  # J of the analytic loop
    model: LinearModel
    evaluations: int


def stage_configuration(stage: Stage, reading: str = SHIPPED_READING) -> str:
    """The configuration that ships ``stage`` optimised against ``reading`` of eq. 4.43."""
    return stage.configuration if reading == SHIPPED_READING else f"{stage.configuration}-{reading}"


def reading_of(configuration: str) -> str:
    """The reading of eq. 4.43 that ``configuration`` follows: the one its name ends with, else the shipped."""
    return next((r for r in READINGS if r != SHIPPED_READING and configuration.endswith(f"-{r}")), SHIPPED_READING)


def reference_state_space(reading: str = SHIPPED_READING) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """(a, b, c, d) of the reference model eq. 4.43 in ``reading`` (unit DC gain)."""
    reference = reference_model(reading)
    a, b, c, d = scipy.signal.tf2ss(reference.numerator, reference.denominator)
    return a, b[:, 0], c[0], float(d[0, 0])


def settles(model: LinearModel, horizon: float = HORIZON) -> bool:
    """Whether every pole of the loop has Re(p) <= -SETTLED / horizon."""
    return bool(np.max(np.linalg.eigvals(model.a).real) <= -SETTLED / horizon)


def model_target(model: LinearModel, output: str = "body.z"):
    """(a, b, c, d) of ``output`` of another loop, as a target instead of eq. 4.43."""
    row = OUTPUTS.index(output)
    return model.a, model.b, model.c[row], float(model.d[row])


def tracking_cost(model: LinearModel, target=None, horizon: float = HORIZON) -> float:
    """J: integral over [0, horizon] of (x2 - target)^2 for unit road steps (exact).

    The error e(t) = d + h exp(M t) z0 splits into its final value d and a transient
    from the initial state z0 of the joined system M = diag(loop, target); the
    transient's Gramian W = P - exp(M T) P exp(M T)' follows from M P + P M' = -z0 z0'.
    """
    a_t, b_t, c_t, d_t = target if target is not None else reference_state_space()
    row = OUTPUTS.index("body.z")
    joined = scipy.linalg.block_diag(model.a, a_t)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            final_loop = -np.linalg.solve(model.a, model.b)
            final_target = -np.linalg.solve(a_t, b_t)
            z0 = -np.concatenate([final_loop, final_target])
            h = np.concatenate([model.c[row], -c_t])
            d = (model.c[row] @ final_loop + model.d[row]) - (c_t @ final_target + d_t)
            gramian = scipy.linalg.solve_continuous_lyapunov(joined, -np.outer(z0, z0))
            transition = scipy.linalg.expm(joined * horizon)
            w = gramian - transition @ gramian @ transition.T
            integral = np.linalg.solve(joined, (transition - np.eye(len(z0))) @ z0)
            cost = h @ w @ h + d * d * horizon + 2.0 * d * (h @ integral)
        except (np.linalg.LinAlgError, ValueError):
            return math.inf
    # An integral of a square: a value below zero is rounding around a perfect match.
    return max(float(cost), 0.0) if np.isfinite(cost) else math.inf


def optimise_parameters(model: LinearModel, free: tuple[str, ...], target=None, horizon: float = HORIZON,
                        bounds: Mapping[str, tuple[float, float]] = BOUNDS, seed: int = 1):
    """Minimise tracking_cost over the thesis-unit parameters ``free`` among the loops that settle
    within the horizon; return (model, cost, evaluations)."""
    box = [bounds[name] for name in free]

    def log_cost(x: np.ndarray) -> float:
        trial = model.with_thesis_values(**dict(zip(free, x)))
        if not settles(trial, horizon):
            return 1e3
        cost = tracking_cost(trial, target, horizon)
        # log(0) of a perfect match is kept finite.
        return math.log(cost + 1e-30) if cost < math.inf else 1e3

    result = scipy.optimize.differential_evolution(log_cost, box, seed=seed, tol=1e-8, atol=0.0, maxiter=400,
                                                   popsize=20, polish=True, init="sobol")
    best = model.with_thesis_values(**dict(zip(free, result.x)))
    return best, tracking_cost(best, target, horizon), int(result.nfev)


def optimise_stages(base: LinearModel, stages=STAGES, own_stage_one: bool = False, horizon: float = HORIZON,
                    reading: str = SHIPPED_READING,
                    progress: Callable[[str], None] = lambda message: None) -> list[StageResult]:
    """Run the thesis's stages from ``base`` (its plant and actuator gain; feedback zeroed),
    following ``reading`` of eq. 4.43.

    Raises:
        ConfigurationError: for a horizon outside (0, MAX_HORIZON] s.
    """
    if not (math.isfinite(horizon) and 0 < horizon <= MAX_HORIZON):
        raise ConfigurationError(f"horizon = {horizon!r} s: expected a number in (0, {MAX_HORIZON:g}] s")
    model = base.with_thesis_values(**{name: 0.0 for name in ("C1", *FEEDBACK)})
    target = reference_state_space(reading)
    results = []
    for stage in stages:
        progress(f"stage {stage.number}: optimising {', '.join(stage.free)}")
        optimum, cost, evaluations = optimise_parameters(model, stage.free, target=target, horizon=horizon)
        results.append(StageResult(stage, optimum.thesis_values(), cost, optimum, evaluations))
        model = optimum
        if stage.number == 1 and not own_stage_one:
            model = optimum.with_thesis_values(**THESIS_STAGE_ONE)
    return results


def si_overrides(model: LinearModel, names: tuple[str, ...] = ("tau", "C1", *FEEDBACK)) -> dict[str, float]:
    """``instance.variable`` SI values of the thesis symbols ``names`` of ``model``."""
    return {NAMES[SYMBOL_FIELDS[name][0]]: getattr(model.parameters, SYMBOL_FIELDS[name][0]) for name in names}


@dataclass(frozen=True)
class Tracking:
    """A co-simulated unit road step beside the reference model, and its cost J."""

    time: np.ndarray
    body: np.ndarray  # x2 / step height
    reference: np.ndarray
    cost: float


def cosimulated_tracking(system, configuration: str, overrides: Mapping[str, float] | None = None,
                         horizon: float = HORIZON, step_size: float = VERIFY_STEP, height: float = 0.1016,
                         reading: str = SHIPPED_READING) -> Tracking:
    """Co-simulate the FMUs over a road step of ``height`` at t = 0; J normalised to a unit step."""
    road = {"road.profile": "step", "road.height": height, "road.time": 0.0}
    result = simulate(system, configuration, {**(overrides or {}), **road}, stop_time=horizon, step_size=step_size)
    time = result["time"]
    a, b, c, d = reference_state_space(reading)
    _, reference, _ = scipy.signal.lsim((a, b[:, None], c[None, :], [[d]]), np.ones_like(time), time)
    body = result["plant.body.z"] / height
    return Tracking(time, body, reference, float(np.trapezoid((body - reference) ** 2, time)))


def stage_description(result: StageResult, horizon: float = HORIZON, reading: str = SHIPPED_READING) -> str:
    """The description attribute of a stage's shipped configuration."""
    values = ", ".join(f"{name} = {result.values[name]:.6g}" for name in ("tau", "C1", *FEEDBACK))
    summary = result.stage.summary if reading == SHIPPED_READING else result.stage.summary.split(";")[0]
    return (f"Thesis ch. IV optimisation stage {result.stage.number} ({summary}), found by "
            f"'suspension optimise --reading {reading}' (eq. 4.43 with {reference_model(reading).summary}): "
            f"{values} (thesis units: s, lb s/ft, lb s2/ft, lb/ft); J = {result.cost:.6g} s over {horizon:g} s, "
            f"every pole settled to 2 % within it; road: +4 in step at 0.1 s")


def format_stage_table(results: list[StageResult], cosimulated: list[float], thesis_stage_one_cost: float) -> str:
    """Markdown table: each stage's values (thesis units) and its analytic and co-simulated cost."""
    header = ("| stage | frees | tau [ms] | C1 | C2 | C3 | C4 | C5 | C6 | J analytic [s] | J co-simulated [s] |\n"
              "|---|---|---|---|---|---|---|---|---|---|---|")
    rows = []
    for result, cosim in zip(results, cosimulated):
        v = result.values
        cells = [f"{v['tau'] * 1000:.4g}", *(f"{v[name]:.4g}" for name in ("C1", *FEEDBACK))]
        rows.append(f"| {result.stage.number} | {', '.join(result.stage.free)} | {' | '.join(cells)} | "
                    f"{result.cost:.5g} | {cosim:.5g} |")
        if result.stage.number == 1:
            thesis = result.stage.thesis
            rows.append(f"| 1 (thesis) | tau, C1 | {thesis['tau'] * 1000:.4g} | {thesis['C1']:.4g} | 0 | 0 | 0 | 0 | 0 "
                        f"| {thesis_stage_one_cost:.5g} | |")
    return "\n".join([header, *rows])
