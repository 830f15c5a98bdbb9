"""The report's ch. V section: lift-off, the asymmetric actuator and force cancellation, from the FMUs."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from cosim.analysis.chapter5 import (CANCELLATION_HEIGHT, HEIGHTS, STOP_TIME, THESIS_GAINS, THESIS_REDUCTIONS, StepRun,
                                     asymmetric_overrides, format_study, gain_margin, simulate_step, step_study)
from cosim.analysis.defaults import ASYMMETRIC, CANCELLATION, CANCELLATION_BUMP, CANCELLATION_DIP, CH5_BASE, CH5_STEP
from cosim.analysis.metrics import running_integral_square
from cosim.analysis.parallel import Engine
from cosim.report.asymmetric_map import map_section
from cosim.report.characteristics import characteristics_section
from cosim.report.plots import plot_body_accelerations, plot_body_and_axle, plot_integral_square, save_figure
from cosim.runtime.parameters import parameter_values
from cosim.runtime.system import load_system
from fmu_runtime.declarations import INCH, LBF, LBF_PER_FT, LBF_PER_MA

NONLINEAR_FIGURES = 9  # PNG files the section writes, the map, the characteristics and Fig. 5 included

# What the thesis says of Figs. 19-22 (ch. V), for the cancellation table.
CANCELLATION_REMARKS = {
    "passive": "Fig. 19: the passive response",
    CANCELLATION_DIP: "Fig. 20: the dip absorbed almost entirely; the bump rises ~6 in, 3 in steady state",
    CANCELLATION_BUMP: "the mirror case (limits for the bump)",
    CANCELLATION: "Fig. 21: little improvement over passive for both signs",
}


WINDOWS = (3.0, 10.0, 40.0)  # s: the thesis's 3 s runs, and longer ones while the body still drifts
LITTLE = 0.10  # a relative ISE change within 10 % counts as "little" (better or worse)


def nonlinear_section(ssp: Path, out_dir: Path, engine: Engine, cache: Path | None = None) -> list[str]:
    """Markdown lines of the ch. V section; writes its figures into ``out_dir``."""
    cancellations = ("passive", CANCELLATION_DIP, CANCELLATION_BUMP, CANCELLATION)
    with load_system(ssp) as system:
        study = step_study(system, [CH5_BASE, ASYMMETRIC, "passive"], HEIGHTS)
        steps = (CANCELLATION_HEIGHT, -CANCELLATION_HEIGHT)
        cancelled = step_study(system, cancellations, steps)
        thesis_gains = asymmetric_overrides(THESIS_GAINS["negative"] * LBF_PER_MA, THESIS_GAINS["positive"] * LBF_PER_MA)
        with_thesis_gains = {h: simulate_step(system, CH5_BASE, h, overrides=thesis_gains) for h in THESIS_REDUCTIONS}
        halved = {h: simulate_step(system, CH5_BASE, h, CH5_STEP / 2) for h in THESIS_REDUCTIONS}
        values = {name: parameter_values(system, name) for name in (CH5_BASE, ASYMMETRIC, *cancellations)}
        long_runs = [simulate_step(system, name, h, stop_time=WINDOWS[-1]) for name in ("passive", CANCELLATION_DIP,
                                                                                         CANCELLATION) for h in steps]
    margin = gain_margin(values[CH5_BASE])

    def runs(configurations, heights, source=study):
        return [r for r in source if r.configuration in configurations and r.height in heights]

    figures = {
        "ch5_integral_square.png": plot_integral_square(
            runs((CH5_BASE, ASYMMETRIC), THESIS_REDUCTIONS), "J(t) with the symmetric and the asymmetric actuator "
            "(thesis Fig. 17), tire lift-off on"),
        "ch5_passive.png": plot_body_and_axle(runs(("passive",), steps, cancelled),
                                              "passive car, 3 in road steps (thesis Fig. 19)"),
        "ch5_cancellation_dip.png": plot_body_and_axle(runs((CANCELLATION_DIP,), steps, cancelled),
                                                       f"{CANCELLATION_DIP}: limits for the dip (thesis Fig. 20)"),
        "ch5_cancellation.png": plot_body_and_axle(runs((CANCELLATION,), steps, cancelled),
                                                   f"{CANCELLATION}: limits for both steps (thesis Fig. 21)"),
        "ch5_body_acceleration.png": plot_body_accelerations(runs(("passive", CANCELLATION), steps, cancelled),
                                                             "body acceleration, passive and active (thesis Fig. 22)"),
    }
    for name, figure in figures.items():
        save_figure(figure, out_dir / name)
    save_figure(plot_body_and_axle(runs((CANCELLATION,), steps, long_runs),
                                   f"{CANCELLATION} over {WINDOWS[-1]:g} s"), out_dir / "ch5_cancellation_long.png")
    return [*_study_lines(study), *characteristics_section(ssp, out_dir),
            *_asymmetric_lines(study, values, with_thesis_gains, margin, halved),
            *map_section(ssp, out_dir, engine, cache),
            *_cancellation_lines(cancelled, values), *window_lines(long_runs),
            *_difference_lines(study, margin, cancelled, values[ASYMMETRIC], long_runs)]


def _j(runs: list[StepRun], configuration: str, height: float) -> float:
    return next(r for r in runs if r.configuration == configuration and r.height == height) \
        .metrics.integral_square_body_acceleration


def _study_lines(study: list[StepRun]) -> list[str]:
    return [
        "", "## Chapter V: large road steps with tire lift-off", "",
        "Every run below has the unilateral tire on (`plant.tire.liftoff`): the wheel leaves the road when the "
        "total tire load (M1 + M2) g + K1 (x0 - x1) would pull, and the plant locates each contact change inside "
        "the communication step. J is the integral of body acceleration squared over the 3 s run, co-simulated at "
        f"{CH5_STEP * 1000:g} ms. 'J change' is against {CH5_BASE} (the symmetric actuator, G = 360 lb/mA) over the same "
        "step. Y is the suspension deflection, 'airborne' the time without tire contact.", "",
        "```", format_study(study, CH5_BASE), "```",
    ]


def _asymmetric_lines(study, values, with_thesis_gains, margin: float, halved) -> list[str]:
    asymmetric = values[ASYMMETRIC]
    g_neg, g_pos = asymmetric["actuator.gain_negative"] / LBF_PER_MA, asymmetric["actuator.gain_positive"] / LBF_PER_MA
    lines = [
        "", "### The asymmetric actuator (Figs. 16-17)", "",
        "The thesis adjusted two potentiometers on the analog computer: the total actuator gain (both current signs) "
        "and the gain of positive currents alone. `suspension optimise-ch5` does the same two-parameter search "
        f"(Nelder-Mead from the symmetric actuator) on {CH5_BASE} with lift-off, minimising J(+4 in) + J(-4 in): the "
        "two step signs are combined by adding their J, as one integrator fed by both runs would.", "",
        "| | G_neg [lb/mA] | G_pos [lb/mA] | J change, +4 in | J change, -4 in |",
        "|---|---|---|---|---|",
        f"| thesis (Fig. 16-17) | {THESIS_GAINS['negative']:.0f} | {THESIS_GAINS['positive']:.0f} | "
        f"{THESIS_REDUCTIONS[4 * INCH]:+.0%} | {THESIS_REDUCTIONS[-4 * INCH]:+.0%} |",
        f"| ours, {ASYMMETRIC} | {g_neg:.1f} | {g_pos:.1f} | "
        f"{_j(study, ASYMMETRIC, 4 * INCH) / _j(study, CH5_BASE, 4 * INCH) - 1:+.1%} | "
        f"{_j(study, ASYMMETRIC, -4 * INCH) / _j(study, CH5_BASE, -4 * INCH) - 1:+.1%} |",
    ]
    thesis_j = {h: run.metrics.integral_square_body_acceleration for h, run in with_thesis_gains.items()}
    lines.append(f"| the thesis's gains in our loop | {THESIS_GAINS['negative']:.0f} | {THESIS_GAINS['positive']:.0f} | "
                 + " | ".join(_change(thesis_j[h], _j(study, CH5_BASE, h)) for h in THESIS_REDUCTIONS) + " |")
    lines += [
        "", f"Our {CH5_BASE} loop turns unstable when the actuator gain exceeds {margin:.3f} times G "
        f"({margin * 360:.0f} lb/mA, from the poles of the linear loop), so the thesis's G_pos = "
        f"{THESIS_GAINS['positive']:.0f} lb/mA is out of its reach. The map below measures what other (C3, C6) "
        "can reach.",
        "", _road_holding(study),
        "", "Accuracy of these J: the default coupling's error is third order in the step (issue 9); halving the "
        "step changes J of " + CH5_BASE + " by "
        + ", ".join(f"{halved[h].metrics.integral_square_body_acceleration / _j(study, CH5_BASE, h) - 1:+.3%}"
                    f" ({h / INCH:+.0f} in)" for h in halved)
        + ". For a third-order error that puts each J within 8/7 of that change of the step-free value, well "
        "below the changes between configurations.",
        "", "![J(t)](ch5_integral_square.png)",
    ]
    return lines


def _airborne(runs: list[StepRun], configuration: str) -> float:
    return max(r.metrics.airborne_time for r in runs if r.configuration == configuration and abs(r.height) == 4 * INCH)


def _road_holding(study: list[StepRun]) -> str:
    """What J leaves out: how long the wheel is off the road with the asymmetric actuator."""
    ours, base = _airborne(study, ASYMMETRIC), _airborne(study, CH5_BASE)
    more = ours > base * (1 + LITTLE)
    return (f"J weighs body acceleration only: over the +-4 in steps the wheel of {ASYMMETRIC} is off the road "
            f"up to {ours:.2f} s of the {STOP_TIME:g} s run, against {base:.2f} s with the symmetric actuator"
            + (", so the lower J is bought with road holding." if more else "."))


def _change(value: float, base: float) -> str:
    if not math.isfinite(value) or value > 1e3 * base:
        return f"unstable (J = {value:.3g} m2/s3)"
    return f"{value / base - 1:+.1%}"


def _cancellation_lines(cancelled: list[StepRun], values) -> list[str]:
    base = values[CH5_BASE]
    damping = (base["plant.damper.damping"] + base["actuator.damping"]) / LBF_PER_FT
    lines = [
        "", "### Force cancellation with saturation (Figs. 18-22)", "",
        f"The controller feeds back C6 = K2 = 1370 lb/ft, C3 = -(B + C1) = {-damping:.0f} lb s/ft and "
        f"C5 = B + C1 = {damping:.0f} lb s/ft, so that the actuator cancels the spring and damper forces on the "
        "body; the actuator force is limited to [F_min, F_max]. The limits were found by `suspension optimise-ch5`, "
        "minimising the body-displacement ISE (integral of x2^2: cancellation aims to hold the body at its inertial "
        "position; J alone only falls as the limits widen): first one limit per step sign with the other at 0 "
        "(the thesis's diode), then both together for both 3 in steps.", "",
        "| configuration | F_max [lb] | F_min [lb] | step | body max [in] | body min [in] | body at 3 s [in] | "
        "ISE x2 [in² s] | J [m²/s³] | peak x2'' [m/s²] | thesis |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for run in cancelled:
        v = values[run.configuration]
        z = run.result["plant.body.z"] / INCH
        upper, lower = (v.get("actuator.force_max"), v.get("actuator.force_min")) if run.configuration != "passive" \
            else (None, None)
        limits = ("-", "-") if upper is None else (f"{upper / LBF:.0f}", f"{lower / LBF:.0f}")
        m = run.metrics
        lines.append(f"| {run.configuration} | {limits[0]} | {limits[1]} | {run.height / INCH:+.0f} in | "
                     f"{z.max():.2f} | {z.min():.2f} | {z[-1]:.2f} | {run.body_displacement_ise / INCH ** 2:.3g} | "
                     f"{m.integral_square_body_acceleration:.3g} | {m.peak_body_acceleration:.3g} | "
                     f"{CANCELLATION_REMARKS[run.configuration] if run.height > 0 else ''} |")
    lines += ["", "![passive](ch5_passive.png)", "", "![cancellation, dip](ch5_cancellation_dip.png)", "",
              "![cancellation, both](ch5_cancellation.png)", "", "![body acceleration](ch5_body_acceleration.png)"]
    return lines


def _at(run: StepRun, time: float, values: np.ndarray) -> float:
    return float(np.interp(time, run.result["time"], values))


def judge(value: float, reference: float, threshold: float = LITTLE) -> str:
    """How ``value`` compares with ``reference`` (lower is better): within ``threshold`` is "little"."""
    change = value / reference - 1.0
    if abs(change) <= threshold:
        return f"little different from ({change:+.0%})"
    return f"{'better' if change < 0 else 'worse'} than ({change:+.0%})"


def window_lines(long_runs: list[StepRun]) -> list[str]:
    """The cancellation runs over WINDOWS: where the body is, and the ISE of x2 over each window."""
    header = " | ".join(f"body at {w:g} s [in]" for w in WINDOWS) + " | " + \
        " | ".join(f"ISE x2 over {w:g} s [in² s]" for w in WINDOWS)
    lines = ["", f"The thesis judged these runs over 3 s, while the body is still moving. Over {WINDOWS[-1]:g} s:", "",
             f"| configuration | step | {header} |", "|---|---|" + "---|" * (2 * len(WINDOWS))]
    ise = {}
    for run in long_runs:
        z = run.result["plant.body.z"]
        running = running_integral_square(run.result, "plant.body.z")
        ise[(run.configuration, run.height)] = [_at(run, w, running) / INCH ** 2 for w in WINDOWS]
        lines.append(f"| {run.configuration} | {run.height / INCH:+.0f} in | "
                     + " | ".join(f"{_at(run, w, z) / INCH:.2f}" for w in WINDOWS) + " | "
                     + " | ".join(f"{value:.3g}" for value in ise[(run.configuration, run.height)]) + " |")
    lines += ["", "What holds over which window (a change within 10 % counts as little):", ""]
    for name in (CANCELLATION_DIP, CANCELLATION):
        for index, window in enumerate(WINDOWS):
            both = sum(v[index] for (n, _), v in ise.items() if n == name)
            passive = sum(v[index] for (n, _), v in ise.items() if n == "passive")
            lines.append(f"- {name} over {window:g} s: ISE x2 of both steps {both:.3g} in² s, "
                         f"{judge(both, passive)} the passive car's {passive:.3g}.")
    lines += ["", f"![cancellation over {WINDOWS[-1]:g} s](ch5_cancellation_long.png)"]
    return lines


def _difference_lines(study, margin: float, cancelled, values: dict, long_runs: list[StepRun]) -> list[str]:
    def run_of(configuration, height):
        return next(r for r in cancelled if r.configuration == configuration and r.height == height)

    dip_bump = run_of(CANCELLATION_DIP, CANCELLATION_HEIGHT).result["plant.body.z"] / INCH
    dip_dip = run_of(CANCELLATION_DIP, -CANCELLATION_HEIGHT)
    passive_dip = run_of("passive", -CANCELLATION_HEIGHT)
    both = sum(run_of(CANCELLATION, s * CANCELLATION_HEIGHT).body_displacement_ise for s in (1, -1))
    passive = sum(run_of("passive", s * CANCELLATION_HEIGHT).body_displacement_ise for s in (1, -1))
    both_peak = max(run_of(CANCELLATION, s * CANCELLATION_HEIGHT).metrics.peak_body_acceleration for s in (1, -1))
    passive_peak = max(run_of("passive", s * CANCELLATION_HEIGHT).metrics.peak_body_acceleration for s in (1, -1))
    reductions = {h: _j(study, ASYMMETRIC, h) / _j(study, CH5_BASE, h) - 1 for h in THESIS_REDUCTIONS}
    dip_long = next(r for r in long_runs if r.configuration == CANCELLATION_DIP and r.height > 0)
    drift = [_at(dip_long, w, dip_long.result["plant.body.z"]) / INCH for w in WINDOWS]
    settled = abs(drift[-1] - drift[0]) <= 0.1  # in: the body has stopped moving after 3 s
    bump_to_dip = _j(study, CH5_BASE, 4 * INCH) / _j(study, CH5_BASE, -4 * INCH)
    g_neg, g_pos = values["actuator.gain_negative"] / LBF_PER_MA, values["actuator.gain_positive"] / LBF_PER_MA
    symmetric = THESIS_GAINS["symmetric"]
    rise = ("both gains rise above" if min(g_neg, g_pos) > symmetric else
            "both gains fall below" if max(g_neg, g_pos) < symmetric else "the gains straddle")
    like = {True: "as in the thesis", False: "unlike the thesis"}
    bump_more = reductions[4 * INCH] < reductions[-4 * INCH]
    return [
        "", "### Differences from the thesis (ch. V)", "",
        f"- Asymmetric gains: our optimum cuts J by {-reductions[4 * INCH]:.1%} (+4 in) and "
        f"{-reductions[-4 * INCH]:.1%} (-4 in) against the thesis's 33 % and 17 %, with G_neg = {g_neg:.0f} and "
        f"G_pos = {g_pos:.0f} lb/mA instead of 415 and 710. The search is limited by stability: our loop has a gain "
        f"margin of {margin:.2f}, and the thesis's 710 lb/mA makes it unstable. Here {rise} {symmetric:.0f} lb/mA "
        f"(in the thesis both rise); {like[g_pos > g_neg]}, the positive gain is the higher one (ratio "
        f"{g_pos / g_neg:.2f}, thesis {THESIS_GAINS['positive'] / THESIS_GAINS['negative']:.2f}); "
        f"{like[bump_more]}, the {'bump' if bump_more else 'dip'} gains more (adding the two J weights the bump, "
        f"whose J is {bump_to_dip:.1f} times the dip's).",
        f"- Cancellation, limits for the dip: the 3 in dip leaves the body within {abs(dip_dip.result['plant.body.z'].min()) / INCH:.2f} in "
        f"of its position (passive: {abs(passive_dip.result['plant.body.z'].min()) / INCH:.2f} in), and the 3 in bump "
        f"then lifts the body to {dip_bump.max():.1f} in with {dip_bump[-1]:.1f} in at 3 s; the thesis saw "
        "the dip absorbed almost entirely and a rise of about 6 in with 3 in steady state. "
        + ("The body has settled by 3 s" if settled else
           "That is no steady state: the body is at " + ", ".join(f"{z:.2f} in at {w:g} s" for z, w in
                                                                  zip(drift, WINDOWS)))
        + ". Here the body still "
        "follows part of the fall: while the wheel drops, the damper force B Y' adds to the spring's and exceeds "
        "F_max, so the actuator saturates until the wheel lands.",
        f"- Cancellation, limits for both steps: body-displacement ISE {both / INCH ** 2:.3g} in² s against "
        f"{passive / INCH ** 2:.3g} for the passive car, and peak body acceleration {both_peak:.3g} against "
        f"{passive_peak:.3g} m/s² over 3 s: the ISE is {judge(both, passive)} the passive car's and the peak "
        f"{judge(both_peak, passive_peak)} it; the thesis saw little improvement. Over longer windows see the "
        "table above.",
        "- The thesis's figures are images and its analog runs are not tabulated, so the comparison is with the "
        "numbers and remarks of its text.",
    ]
