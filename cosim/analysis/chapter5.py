"""Thesis ch. V from the FMUs: large road steps with tire lift-off, the asymmetric actuator
and force cancellation with saturation.

* :func:`step_study` co-simulates +-3 in and +-4 in road steps for configurations, with
  the tire free to leave the road, and measures the integral-square body acceleration
  J(t) (Fig. 17), peaks and airborne time (``suspension step-study``).
* :func:`optimise_asymmetric` is the thesis's two-potentiometer search: a total actuator
  gain and a gain for positive currents only, minimising J(+4 in) + J(-4 in).
* :func:`tune_cancellation` sets the force limits of the cancelling controller
  (C6 = K2, C3 = -(B + C1), C5 = B + C1) for a dip, for a bump, and for both.

``suspension optimise-ch5 --write`` runs both searches and writes the configurations
``thesis-ch5-asymmetric``, ``thesis-ch5-cancellation-dip``, ``-bump`` and
``thesis-ch5-cancellation``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable, Iterable

import numpy as np
from scipy.optimize import brentq, minimize, minimize_scalar
from tqdm import tqdm

from cosim.analysis.defaults import (ASYMMETRIC, CANCELLATION, CANCELLATION_BUMP, CANCELLATION_DIP, CH5_BASE,
                                     CH5_STEP)
from cosim.analysis.linear import LinearModel
from cosim.analysis.metrics import StepMetrics, integral_square, step_metrics
from cosim.files import write_csv
from cosim.runtime.configurations import write_configuration
from cosim.runtime.master import simulate
from cosim.runtime.parameters import parameter_values
from cosim.runtime.results import Result
from fmu_runtime.declarations import INCH, LBF, LBF_PER_MA

STEP_TIME, STOP_TIME = 0.1, 3.0  # s
HEIGHTS = (3 * INCH, -3 * INCH, 4 * INCH, -4 * INCH)  # m, the thesis's road steps
LIFTOFF = {"plant.tire.liftoff": True}
THESIS_GAINS = {"negative": 415.0, "positive": 710.0, "symmetric": 360.0}  # lb/mA, Fig. 16
THESIS_REDUCTIONS = {4 * INCH: -0.33, -4 * INCH: -0.17}  # J against the symmetric actuator, Fig. 17
CANCELLATION_HEIGHT = 3 * INCH  # m, Figs. 19-22


def road_step(height: float, liftoff: bool = True) -> dict:
    """Overrides for a road step of ``height`` at STEP_TIME (with the tire free to lift off)."""
    return {"road.profile": "step", "road.height": height, "road.time": STEP_TIME, **(LIFTOFF if liftoff else {})}


@dataclass
class StepRun:
    """One configuration over one road step."""

    configuration: str
    height: float  # m
    result: Result

    @property
    def metrics(self) -> StepMetrics:
        return step_metrics(self.result)

    @property
    def body_displacement_ise(self) -> float:
        """Integral of x2^2 [m2 s]: how far the body left its inertial position."""
        return integral_square(self.result, "plant.body.z")


def simulate_step(system, configuration: str, height: float, step_size: float = CH5_STEP, stop_time: float = STOP_TIME,
                  overrides: dict | None = None, liftoff: bool = True) -> StepRun:
    """Co-simulate ``configuration`` over one road step."""
    result = simulate(system, configuration, {**road_step(height, liftoff), **(overrides or {})}, stop_time,
                      step_size)
    return StepRun(configuration, height, result)


def step_study(system, configurations: Iterable[str], heights: Iterable[float] = HEIGHTS, step_size: float = CH5_STEP,
               stop_time: float = STOP_TIME, liftoff: bool = True, progress: bool = False) -> list[StepRun]:
    """Every configuration over every road step."""
    cases = [(c, h) for c in configurations for h in heights]
    if progress:
        cases = tqdm(cases, desc="step study", unit="run", leave=False)
    return [simulate_step(system, c, h, step_size, stop_time, liftoff=liftoff) for c, h in cases]


def format_study(runs: list[StepRun], reference: str | None = None) -> str:
    """The study's table; ``J change`` is against ``reference`` over the same step."""
    reference_j = {run.height: run.metrics.integral_square_body_acceleration
                   for run in runs if run.configuration == reference}
    lines = [f"{'configuration':30s} {'step':>6s} {'J':>9s} {'J change':>9s} {'peak x2dd':>10s} "
             f"{'peak Y':>7s} {'airborne':>9s}",
             f"{'':30s} {'[in]':>6s} {'[m2/s3]':>9s} {'':>9s} {'[m/s2]':>10s} {'[in]':>7s} {'[s]':>9s}"]
    for run in runs:
        m = run.metrics
        base = reference_j.get(run.height)
        change = "" if base is None or run.configuration == reference else \
            f"{m.integral_square_body_acceleration / base - 1:+.1%}"
        lines.append(f"{run.configuration:30s} {run.height / INCH:+6.0f} {m.integral_square_body_acceleration:9.4g} "
                     f"{change:>9s} {m.peak_body_acceleration:10.4g} {m.peak_suspension_deflection / INCH:7.3f} "
                     f"{m.airborne_time:9.4f}")
    return "\n".join(lines)


def write_study_csv(runs: list[StepRun], path: Path) -> Path:
    """One row per run: configuration, step and the metrics (SI)."""
    columns = ["configuration", "step_height_m", "ise_body_acceleration_m2_s3", "peak_body_acceleration_m_s2",
               "peak_suspension_deflection_m", "airborne_time_s", "ise_body_displacement_m2_s"]
    return write_csv(path, columns, [[run.configuration, run.height, run.metrics.integral_square_body_acceleration,
                                      run.metrics.peak_body_acceleration, run.metrics.peak_suspension_deflection,
                                      run.metrics.airborne_time, run.body_displacement_ise] for run in runs])


# -- the asymmetric actuator (Figs. 16-17) ------------------------------------------------------

@dataclass(frozen=True)
class AsymmetricOptimum:
    """The two-parameter search's result; gains in N/A, J in m2/s3 per step height."""

    symmetric_gain: float
    gain_negative: float
    gain_positive: float
    symmetric: dict[float, float]  # J of the base configuration (G for both signs)
    optimum: dict[float, float]
    evaluations: int

    def reduction(self, height: float) -> float:
        return self.optimum[height] / self.symmetric[height] - 1.0


def asymmetric_overrides(gain_negative: float, gain_positive: float) -> dict:
    return {"actuator.gain_negative": gain_negative, "actuator.gain_positive": gain_positive}


def optimise_asymmetric(system, base: str = CH5_BASE, height: float = 4 * INCH, step_size: float = CH5_STEP,
                        report: Callable[[str], None] = print) -> AsymmetricOptimum:
    """Minimise J(+height) + J(-height) over the thesis's two potentiometers.

    The thesis adjusted the total actuator gain (both current signs, potentiometer 20) and
    the gain of positive currents only (potentiometer 21): G_neg = k G, G_pos = k p G.
    Nelder-Mead on (k, p) from (1, 1), i.e. from the symmetric actuator. A loop made
    unstable by too much gain gives a huge J and is left by the search.
    """
    gain = parameter_values(system, base)["actuator.gain"]
    evaluations = []

    def cost(x) -> float:
        k, p = x
        if k <= 0 or p <= 0:
            return math.inf
        total = 0.0
        for sign in (1, -1):
            run = simulate_step(system, base, sign * height, step_size,
                                overrides=asymmetric_overrides(k * gain, k * p * gain))
            total += run.metrics.integral_square_body_acceleration
        total = total if math.isfinite(total) else math.inf
        evaluations.append(total)
        report(f"  k = {k:.4f}, p = {p:.4f}: G_neg = {k * gain / LBF_PER_MA:6.1f}, G_pos = "
               f"{k * p * gain / LBF_PER_MA:6.1f} lb/mA, J(+) + J(-) = {total:.5g} m2/s3")
        return total

    result = minimize(cost, np.array([1.0, 1.0]), method="Nelder-Mead",
                      options={"xatol": 2e-3, "fatol": 1e-4, "initial_simplex": [[1.0, 1.0], [1.1, 1.0], [1.0, 1.1]]})
    k, p = result.x
    symmetric = {h: simulate_step(system, base, h, step_size).metrics.integral_square_body_acceleration
                 for h in (height, -height)}
    optimum = {h: simulate_step(system, base, h, step_size, overrides=asymmetric_overrides(k * gain, k * p * gain))
               .metrics.integral_square_body_acceleration for h in (height, -height)}
    return AsymmetricOptimum(gain, k * gain, k * p * gain, symmetric, optimum, len(evaluations))


def gain_margin(values: dict) -> float:
    """The factor on the actuator gain G (G_nom held) at which the linear loop turns unstable."""
    model = LinearModel.from_values(values)

    def growth(factor: float) -> float:
        scaled = LinearModel.from_parameters(replace(model.parameters, gain=model.parameters.gain * factor))
        return float(np.max(np.linalg.eigvals(scaled.a).real))

    if growth(1.0) >= 0:
        return 0.0
    high = 1.0
    while growth(high) < 0:
        high *= 1.5
        if high > 1e3:
            return math.inf
    return brentq(growth, 1.0, high, xtol=1e-6)


# -- force cancellation with saturation (Figs. 18-22) ------------------------------------------

def cancellation_gains(values: dict) -> dict:
    """Controller gains cancelling spring and damper: C6 = K2, C3 = -(B + C1), C5 = B + C1."""
    damping = values["plant.damper.damping"] + values["actuator.damping"]
    return {"controller.gain.deflection": values["plant.spring.stiffness"], "controller.gain.wheel_velocity": -damping,
            "controller.gain.body_velocity": damping, "controller.gain.wheel_acceleration": 0.0,
            "controller.gain.body_acceleration": 0.0}


def limits(force_max: float, force_min: float) -> dict:
    return {"actuator.force_max": force_max, "actuator.force_min": force_min}


@dataclass(frozen=True)
class CancellationTuning:
    """Force limits [N] of the cancelling actuator and the body-displacement ISE [m2 s] they give."""

    name: str  # configuration
    purpose: str
    force_max: float
    force_min: float
    cost: float


def tune_cancellation(system, base: str = CH5_BASE, height: float = CANCELLATION_HEIGHT, step_size: float = CH5_STEP,
                      report: Callable[[str], None] = print) -> list[CancellationTuning]:
    """The limits of Figs. 20 and 21, found by minimising the body-displacement ISE.

    Cancellation aims to hold the body at its inertial position (thesis ch. V), so the
    criterion is the integral of x2^2 (J itself only falls as the limits grow). As in the
    thesis, a limit is first set for one step sign with the other limit at 0 (the diode):
    F_max for the dip, F_min for the bump, each searched within twice the static spring
    force K2 |step|. Then both limits together for the sum over both steps, from a 5 x 5 grid
    polished by Nelder-Mead.
    """
    values = parameter_values(system, base)
    gains = cancellation_gains(values)
    bound = 2.0 * values["plant.spring.stiffness"] * height

    def ise(force_max: float, force_min: float, sign: int) -> float:
        run = simulate_step(system, base, sign * height, step_size, overrides={**gains, **limits(force_max, force_min)})
        return run.body_displacement_ise

    def one_sided(sign: int) -> tuple[float, float]:
        def cost(magnitude: float) -> float:
            value = ise(magnitude, 0.0, sign) if sign < 0 else ise(0.0, -magnitude, sign)
            report(f"  {'dip' if sign < 0 else 'bump'} limit {magnitude / LBF:7.1f} lb: ISE x2 = "
                   f"{value / INCH ** 2:.5g} in2 s")
            return value

        found = minimize_scalar(cost, bounds=(0.0, bound), method="bounded", options={"xatol": 1.0})
        return float(found.x), float(found.fun)

    dip, dip_cost = one_sided(-1)
    bump, bump_cost = one_sided(+1)

    def both(x) -> float:
        force_max, force_min = float(np.clip(x[0], 0.0, bound)), float(np.clip(x[1], -bound, 0.0))
        value = ise(force_max, force_min, 1) + ise(force_max, force_min, -1)
        report(f"  both: F_max {force_max / LBF:7.1f} lb, F_min {force_min / LBF:7.1f} lb: ISE x2 = "
               f"{value / INCH ** 2:.5g} in2 s")
        return value

    grid = [(fmax, fmin) for fmax in np.linspace(0.0, bound, 5) for fmin in np.linspace(-bound, 0.0, 5)]
    start = min(grid, key=both)
    polished = minimize(both, np.array(start), method="Nelder-Mead",
                        options={"xatol": 1.0, "fatol": 1e-6, "initial_simplex": [start, (start[0] + bound / 8, start[1]),
                                                                                   (start[0], start[1] - bound / 8)]})
    force_max, force_min = float(np.clip(polished.x[0], 0.0, bound)), float(np.clip(polished.x[1], -bound, 0.0))
    return [CancellationTuning(CANCELLATION_DIP, f"the {height / INCH:.0f} in dip (F_min = 0)", dip, 0.0, dip_cost),
            CancellationTuning(CANCELLATION_BUMP, f"the {height / INCH:.0f} in bump (F_max = 0)", 0.0, -bump, bump_cost),
            CancellationTuning(CANCELLATION, f"both {height / INCH:.0f} in steps", force_max, force_min,
                               float(polished.fun))]


def format_asymmetric(optimum: AsymmetricOptimum) -> str:
    lines = [f"G_neg = {optimum.gain_negative / LBF_PER_MA:.1f} lb/mA, G_pos = {optimum.gain_positive / LBF_PER_MA:.1f}"
             f" lb/mA (symmetric {optimum.symmetric_gain / LBF_PER_MA:.0f}; thesis 415 and 710), "
             f"{optimum.evaluations} evaluations"]
    for height, thesis in THESIS_REDUCTIONS.items():
        lines.append(f"  {height / INCH:+.0f} in: J {optimum.symmetric[height]:.5g} -> {optimum.optimum[height]:.5g}"
                     f" m2/s3, {optimum.reduction(height):+.1%} (thesis {thesis:+.0%})")
    return "\n".join(lines)


def format_cancellation(tunings: list[CancellationTuning]) -> str:
    return "\n".join(f"{t.name:30s} for {t.purpose}: F_max = {t.force_max / LBF:7.1f} lb, F_min = "
                     f"{t.force_min / LBF:7.1f} lb, ISE x2 = {t.cost / INCH ** 2:.4g} in2 s" for t in tunings)


def write_configurations(parameters_root: Path, base: str, values: dict, asymmetric: AsymmetricOptimum,
                         tunings: list[CancellationTuning]) -> list[Path]:
    """The ch. V configurations as copies of ``base`` with lift-off and the found values."""
    source = parameters_root / base
    written = [write_configuration(
        source, parameters_root / ASYMMETRIC,
        f"Thesis ch. V asymmetric actuator on {base}, found by 'suspension optimise-ch5': G_neg = "
        f"{asymmetric.gain_negative / LBF_PER_MA:.1f}, G_pos = {asymmetric.gain_positive / LBF_PER_MA:.1f} lb/mA "
        f"(thesis 415, 710), minimising J(+4 in) + J(-4 in); tire lift-off on",
        {**LIFTOFF, **asymmetric_overrides(asymmetric.gain_negative, asymmetric.gain_positive)})]
    gains = cancellation_gains(values)
    for tuning in tunings:
        written.append(write_configuration(
            source, parameters_root / tuning.name,
            f"Thesis ch. V force cancellation (C6 = K2, C3 = -(B + C1), C5 = B + C1) with force limits for "
            f"{tuning.purpose}, found by 'suspension optimise-ch5': F_max = {tuning.force_max / LBF:.1f} lb, "
            f"F_min = {tuning.force_min / LBF:.1f} lb; tire lift-off on",
            {**LIFTOFF, **gains, **limits(tuning.force_max, tuning.force_min)}))
    return written
