"""``suspension report`` (the main job of ``make run``): the thesis's ch. II-V results from the FMUs.

Writes ``report.md`` and its plots into one folder: the road-step responses, the passive
frequency response (thesis Fig. 3), the ch. IV design stages (Figs. 10-13) with a table
per stage, the invariant point, the ch. III hydraulic actuator and ch. V (lift-off, the
asymmetric actuator, force cancellation: Figs. 17, 19-22), each co-simulated on the
built FMUs beside the analytic loop and the thesis's numbers, then the trade-off study beyond the
thesis, the whole car (cosim.report.full_car) and what a user of another FMI tool gets
(cosim.report.importers). Sine dwells are cached in
``<out>/cache``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from cosim.analysis.defaults import DWELL_STEP, FREQUENCY_RANGE, HORIZON, VERIFY_STEP
from cosim.analysis.frequency_response import FrequencyResponse, frequencies, measure
import numpy as np
import scipy.signal

from cosim.analysis.defaults import READINGS, SHIPPED_READING
from cosim.analysis.linear import LinearModel, decibels, reference_model
from cosim.analysis.optimise import (STAGES, THESIS_STAGE_ONE, Tracking, cosimulated_tracking, reading_of,
                                     reference_state_space, stage_configuration, tracking_cost)
from cosim.analysis.parallel import Engine
from cosim.analysis.step_response import format_table
from cosim.errors import ConfigurationError
from cosim.files import atomic_output
from cosim.report.beyond import write_beyond
from cosim.report.chapter5 import NONLINEAR_FIGURES, nonlinear_section
from cosim.report.full_car_study import write_study
from cosim.report.full_car import full_car_section
from cosim.report.hydraulic import hydraulic_section
from cosim.report.importers import importers_section
from cosim.report.plots import plot_frequency_responses, plot_tracking, save_figure
from cosim.report.step_response import write_step_responses
from cosim.runtime.system import load_system

REPORT_POINTS = 25  # frequencies per response over the default range (0.5-500 rad/s)
HIGH_BAND = 30.0  # rad/s: peaks below are the body's, above the wheel hop's
HIGH_PEAK = 11.0  # dB: a wheel-hop peak of |X2/X0| rising this far above the valley below it is "high" (the
# thesis: "rises approximately 22 db"; half of that still reads as a high peak, a shallow maximum does not)

# What the thesis says of each configuration, for the table (ch. II, IV; SPEC 5.8-5.9).
THESIS_REMARKS = {
    "passive": "body mode 8.3 rad/s (8.05 for its own parameters, SPEC 5.8), wheel hop ~75 rad/s",
    "thesis-ch4-initial": "eq. 4.42 (C4 = C6 = 0): ~7.6 rad/s, damping ~0.8",
    "thesis-ch4-stage1": "tau = 1.2 ms, C1 = 84 lb s/ft",
    "thesis-ch4-optimised": "Fig. 10: good time-domain match, high resonant peak at wheel hop",
    "thesis-ch4-optimised-scaled": "stage 2 against eq. 4.43 scaled by 750 (SPEC 5.7)",
    "thesis-ch4-stage3": "Fig. 12: low frequencies kept, resonant peak slightly higher",
    "thesis-ch4-stage4": "Fig. 13: wheel-hop peak lower, low frequencies much worse",
}


@dataclass
class Design:
    """One configuration of the report, analysed and co-simulated."""

    configuration: str
    model: LinearModel
    cost: float
    tracking: Tracking
    response: FrequencyResponse | None = None


def write_report(ssp: Path, out_dir: Path, workers: int | None = None, scheduler: str | None = None) -> Path:
    """Co-simulate everything the report shows and write ``out_dir/report.md``; the studies run on
    one engine of ``workers`` local processes or the cluster at ``scheduler`` (cosim.analysis.parallel),
    started only if a study is not cached."""
    with Engine(workers, scheduler, report=print) as engine:
        return _write_report(ssp, out_dir, engine)


def _write_report(ssp: Path, out_dir: Path, engine: Engine) -> Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    steps, written = write_step_responses(ssp, ["passive", "thesis-ch4-initial", "thesis-ch4-optimised"], 0.1016, 0.1,
                                          3.0, 1e-3, out_dir)
    print(format_table(steps))
    for path in written:
        print(f"wrote {path}")
    designs = analyse(ssp, engine, out_dir / "cache")
    invariant = {name: _invariant_point(ssp, name, design.model, out_dir / "cache")
                 for name, design in designs.items()}
    figures = _figures(designs)
    for file, figure in figures.items():
        save_figure(figure, out_dir / file)
    print("report: the hydraulic actuator (ch. III)")
    hydraulic = hydraulic_section(ssp, out_dir)
    print("report: large steps with tire lift-off (ch. V)")
    nonlinear = nonlinear_section(ssp, out_dir, engine, out_dir / "cache")
    print("report: beyond the thesis, the trade-off study on an ISO 8608 road")
    beyond = write_beyond(ssp, out_dir, engine)
    whole_car = full_car_section(ssp, out_dir)
    print("report: the whole car, corner controllers against central ones on a two-track road")
    whole_car += write_study(ssp, out_dir, engine)
    importers = importers_section(ssp, out_dir)
    sections = (_header(format_table(steps)), _passive_section(designs["passive"]), readings_section(designs),
                _stage_section(designs),
                _invariant_section(invariant, designs["passive"]), _accuracy_section(designs), hydraulic,
                _differences_section(designs), nonlinear, beyond, whole_car, importers)
    path = out_dir / "report.md"
    with atomic_output(path) as partial:
        partial.write_text("\n".join(line for section in sections for line in section))
    print(f"wrote {path} and {len(figures) + 2 + NONLINEAR_FIGURES + 2 + 2} figures")
    return path


def analyse(ssp: Path, engine: Engine, cache: Path | None) -> dict[str, Design]:
    """Every configuration of the report: its linear loop and J, a co-simulated road step, a sine dwell."""
    names = ["passive", "thesis-ch4-initial", *(stage.configuration for stage in STAGES),
             *(stage_configuration(STAGES[1], r) for r in READINGS if r != SHIPPED_READING)]
    designs = {}
    with load_system(ssp) as system:
        missing = [name for name in names if name not in system.configurations]
        if missing:
            raise ConfigurationError(f"{ssp} lacks the configurations {', '.join(missing)}; rebuild it with "
                                     "'suspension build'")
        for name in names:
            model = LinearModel.of(system, name)
            print(f"report: road step of {name} against the reference model")
            reading = reading_of(name)
            designs[name] = Design(name, model, tracking_cost(model, reference_state_space(reading)),
                                   cosimulated_tracking(system, name, step_size=VERIFY_STEP, reading=reading))
    omega = frequencies(*FREQUENCY_RANGE[:2], REPORT_POINTS)
    for name, design in designs.items():
        design.response = measure(ssp, name, omega=omega, step_size=DWELL_STEP, cache=cache, engine=engine)
    return designs


def wheel_hop_rise(model: LinearModel) -> tuple[float, float, float] | None:
    """(peak dB, rad/s, rise dB) of the wheel-hop maximum of |X2/X0| and how far it rises above the
    lowest |X2/X0| between 10 rad/s and it; None without a maximum there."""
    hop = model.peaks(HIGH_BAND)["hop"]
    if hop is None:
        return None
    below = decibels(model.body_response(np.geomspace(10.0, hop[1], 2000)))
    return hop[0], hop[1], hop[0] - float(below.min())


def agrees_with_thesis(model: LinearModel) -> bool:
    """The thesis's remarks on its stage-2 design: the deflection feedback opposes the spring force
    (C6 > 0) and |X2/X0| has a high resonant peak at wheel hop (rising at least HIGH_PEAK)."""
    rise = wheel_hop_rise(model)
    return model.thesis_values()["C6"] > 0 and rise is not None and rise[2] >= HIGH_PEAK


def step_overshoot(reading: str) -> float:
    """Overshoot of the reference model's unit step response."""
    reference = reference_model(reading)
    _, response = scipy.signal.step((reference.numerator, reference.denominator), T=np.linspace(0, 3, 30001))
    return max(float(response.max() - 1.0), 0.0)


def readings_section(designs: dict[str, Design]) -> list[str]:
    """Both readings of eq. 4.43, their stage-2 designs against the thesis's remarks, and which one ships."""
    lines = [
        "## The reference model eq. 4.43: two readings (SPEC 5.7)", "",
        "Eq. 4.43 as printed has DC gain 1/750. Read with its constant 3200 as 2400000 ('constant') or scaled by 750 "
        "('scaled'), it has unit gain. `suspension optimise --reading R` runs the staged search against either; "
        "both stage-2 designs (C6, C3 on the thesis's stage-one actuator) are here. The thesis says of its design "
        "that the deflection feedback 'opposes the spring force' (C6 > 0) and that Fig. 10 has a 'high resonant "
        f"peak' at wheel hop that 'rises approximately 22 db' yet 'remains at -20 db'. A design agrees when C6 > 0 "
        f"and its wheel-hop maximum of |X2/X0| rises at least {HIGH_PEAK:g} dB above the valley below it.", "",
        "| reading | reference zeros | reference step overshoot | configuration | C3 [lb s/ft] | C6 [lb/ft] | J [s] "
        "| poles [1/s] | wheel-hop peak of X2/X0 | rise | agrees with the thesis |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    verdicts = {}
    for reading in READINGS:
        name = stage_configuration(STAGES[1], reading)
        design = designs[name]
        v = design.model.thesis_values()
        rise = wheel_hop_rise(design.model)
        verdicts[reading] = agrees_with_thesis(design.model)
        zeros = ", ".join(_pole(z) for z in reference_model(reading).zeros() if z.imag >= 0)
        poles = ", ".join(_pole(p) for p in design.model.description()["poles"] if p.imag >= 0)
        peak = "none" if rise is None else f"{rise[0]:.1f} dB at {rise[1]:.3g} rad/s"
        lines.append(f"| {reading}{' (shipped)' if reading == SHIPPED_READING else ''} | {zeros} | "
                     f"{step_overshoot(reading):.1%} | {name} | {v['C3']:.1f} | {v['C6']:.1f} | {design.cost:.4g} | "
                     f"{poles} | {peak} | {'-' if rise is None else f'{rise[2]:.1f} dB'} | "
                     f"{'yes' if verdicts[reading] else 'no'} |")
    agreeing = [r for r, ok in verdicts.items() if ok]
    shipped = (f"Only the '{agreeing[0]}' reading's design agrees" if len(agreeing) == 1 else
               f"{len(agreeing)} readings' designs agree")
    return lines + [
        "", f"{shipped}; `thesis-ch4-optimised` ships the '{SHIPPED_READING}' reading"
        + ("" if agreeing == [SHIPPED_READING] else " (which the remarks do not single out)")
        + ", and stages 3 and 4, ch. V and the hydraulic variant build on it. The search admits only loops that "
        "settle to 2 % within the 3 s horizon (every pole at Re <= -4/3 1/s): J barely sees the wheel hop, and "
        "without that bound the 'constant' optimum puts the wheel-hop poles on the imaginary axis. That optimum "
        "lies on the bound, a lightly damped wheel hop, the high peak the thesis describes.", "",
        "![both readings](readings_frequency_response.png)", "",
    ]


def _figures(designs: dict[str, Design]) -> dict:
    def response(name: str, title: str):
        return plot_frequency_responses([designs[name].response], title)

    return {
        "fig3_passive.png": response("passive", "Fig. 3: passive car, |X/X0| (sine dwell, 1 ms)"),
        "fig10_stage2.png": response("thesis-ch4-optimised", "Fig. 10: stage 2 (C6, C3), thesis-ch4-optimised"),
        "readings_frequency_response.png": plot_frequency_responses(
            [designs[stage_configuration(STAGES[1], r)].response for r in READINGS],
            "stage 2 against each reading of eq. 4.43", reference=READINGS),
        "fig11_step.png": plot_tracking({n: d.tracking for n, d in designs.items()
                                         if n != "passive" and reading_of(n) == SHIPPED_READING},
                                        "Fig. 11: body response to a unit road step against eq. 4.43"),
        "fig12_stage3.png": response("thesis-ch4-stage3", "Fig. 12: stage 3 (C2, C5 added)"),
        "fig13_stage4.png": response("thesis-ch4-stage4", "Fig. 13: stage 4 (C4 added)"),
        "stages_frequency_response.png": plot_frequency_responses(
            [d.response for n, d in designs.items() if n != "passive" and d.response
             and reading_of(n) == SHIPPED_READING],
            "ch. IV design stages, co-simulated and analytic"),
    }


def _invariant_point(ssp: Path, name: str, model: LinearModel, cache: Path) -> tuple[float, float, float]:
    """(omega1, co-simulated |X2/X0| dB, analytic dB) at omega1 = sqrt(K1/M1)."""
    p = model.parameters
    omega1 = math.sqrt(p.tire / p.wheel_mass)
    response = measure(ssp, name, omega=[omega1], step_size=DWELL_STEP, workers=1, cache=cache, progress=False)
    return omega1, float(decibels(response.body[0])), float(decibels(response.analytic_body[0]))


def _header(step_table: str) -> list[str]:
    return [
        "# Active suspension: thesis ch. II-V reproduced on the FMUs",
        "",
        "Made by `suspension report` (`make run`): every curve marked co-simulated comes from the built FMUs "
        "in `fmus/ActiveSuspension.ssp`, run by the project's fmpy master; the analytic curves are the linear "
        "loop of the same parameters (eq. 4.21); the reference model is eq. 4.43 with unit DC gain, in the reading "
        f"'{SHIPPED_READING}' unless a row says otherwise (see 'two readings').",
        "",
        "## Road step (+4 in at 0.1 s, 1 ms step)",
        "",
        "![road-step responses](step_response.png)",
        "",
        "```",
        step_table,
        "```",
        "",
    ]


def _passive_section(passive: Design) -> list[str]:
    poles = ", ".join(_pole(p) for p in passive.model.description()["poles"] if p.imag >= 0)
    return [
        "## Passive car (thesis Fig. 3)",
        "",
        f"Poles {poles} 1/s (thesis, corrected: -2.82 ± 7.54j and -34.6 ± 66.7j). The plant integrates its "
        "inputs exactly, and the road enters each step as the Taylor polynomial of its elevation, rate and "
        f"acceleration, so at {DWELL_STEP * 1000:g} ms the largest difference from eq. 2.4 (corrected) up to "
        f"100 rad/s is {passive.response.max_difference_db():.4f} dB.",
        "",
        "![passive frequency response](fig3_passive.png)",
        "",
    ]


def _stage_section(designs: dict[str, Design]) -> list[str]:
    lines = [
        "## Ch. IV design stages",
        "",
        f"Cost J = ∫ (x2 − x2,ref)² dt over {HORIZON:g} s for a unit road step (s); 'analytic' from the linear "
        f"loop, 'co-simulated' from the FMUs at {VERIFY_STEP * 1000:g} ms. Gains in thesis units (tau in ms, "
        "C1, C3, C5 in lb s/ft, C2, C4 in lb s²/ft, C6 in lb/ft). Body mode: the two poles nearest the origin "
        "(for two real poles the equivalent ωn = √(p1 p2)). Peaks in dB @ rad/s: the largest |X2/X0|, the "
        f"wheel-hop resonance of |X2/X0| (its local maximum between {HIGH_BAND:g} and 300 rad/s; none when "
        "|X2/X0| only falls there) and the largest |X1/X0|.",
        "",
        "| configuration | tau | C1 | C2 | C3 | C4 | C5 | C6 | J analytic | J co-sim | body ωn [rad/s] | ζ "
        "| peak X2/X0 | wheel-hop X2/X0 | peak X1/X0 | thesis |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, design in designs.items():
        v = design.model.thesis_values()
        mode = design.model.low_frequency_mode()
        shown = {key: _peak(value) for key, value in design.model.peaks(HIGH_BAND).items()}
        gains = " | ".join(f"{v[k]:.4g}" for k in ("C1", "C2", "C3", "C4", "C5", "C6"))
        lines.append(f"| {name} | {v['tau'] * 1000:.4g} | {gains} | {design.cost:.4g} | {design.tracking.cost:.4g} "
                     f"| {mode['natural_frequency']:.3g} | {mode['damping_ratio']:.3g} | {shown['body']} "
                     f"| {shown['hop']} | {shown['wheel']} | {THESIS_REMARKS.get(name, '')} |")
    ours = designs["thesis-ch4-stage1"]
    return lines + [
        "",
        f"The thesis's own stage-one actuator (tau = 1.2 ms, C1 = 84 lb s/ft, gains zero) costs J = "
        f"{_thesis_stage_one_cost(ours):.4g} against {ours.cost:.4g} at our optimum; stages 2-4 "
        "are built on the thesis's values, as the thesis built its kept design (see README, Gain optimisation).",
        "",
        *(f"![{figure}]({figure}.png)\n" for figure in ("fig10_stage2", "fig11_step", "fig12_stage3",
                                                         "fig13_stage4", "stages_frequency_response")),
    ]


def _thesis_stage_one_cost(stage_one: Design) -> float:
    return tracking_cost(stage_one.model.with_thesis_values(**THESIS_STAGE_ONE))


def _invariant_section(invariant: dict[str, tuple[float, float, float]], passive: Design) -> list[str]:
    ratio = decibels(passive.model.parameters.wheel_mass / passive.model.parameters.body_mass)
    return [
        "## Invariant point (eq. 4.44)",
        "",
        f"At ω1 = √(K1/M1) every force between the masses leaves |X2/X0| = M1/M2 = {ratio:.4f} dB.",
        "",
        "| configuration | ω1 [rad/s] | co-simulated [dB] | analytic [dB] |",
        "|---|---|---|---|",
        *(f"| {name} | {w:.4f} | {cosim:.4f} | {analytic:.4f} |" for name, (w, cosim, analytic) in invariant.items()),
        "",
    ]


def _accuracy_section(designs: dict[str, Design]) -> list[str]:
    measured = {name: d for name, d in designs.items() if d.response is not None}
    largest = max(measured.values(), key=lambda d: d.response.max_difference_db())
    return [
        "## Co-simulated against analytic",
        "",
        "Largest |difference| of |X2/X0| and |X1/X0| up to 100 rad/s:",
        "",
        "| configuration | step [ms] | max difference [dB] |",
        "|---|---|---|",
        *(f"| {name} | {d.response.step_size * 1000:g} | {d.response.max_difference_db():.3f} |"
          for name, d in measured.items()),
        "",
        f"The largest is {largest.response.max_difference_db():.3f} dB ({largest.configuration}). The FMUs "
        "exchange each signal with its first two time derivatives (the default taylor2 coupling), so the "
        "coupling error is third order in the step; with inputs held over the step (gauss-seidel) it was first "
        "order, 0.9 dB (thesis-ch4-optimised) to 6.5 dB (thesis-ch4-initial) at 1 ms.",
        "",
    ]


def _differences_section(designs: dict[str, Design]) -> list[str]:
    kept = designs["thesis-ch4-optimised"].model
    passive = designs["passive"].model.peaks(HIGH_BAND)
    ours = designs["thesis-ch4-stage1"]
    values = ours.model.thesis_values()
    rise = wheel_hop_rise(kept)
    zeros = designs["thesis-ch4-initial"].model.description()["zeros"]
    pair = next((z for z in zeros if z.imag > 0), None)
    numerator = ("real zeros " + ", ".join(f"{z.real:.3g}" for z in zeros)) if pair is None else \
        f"{abs(pair):.1f} rad/s with damping {-pair.real / abs(pair):.2f} (zeros {_pole(pair)})"
    stage3, stage4 = (designs[name].model.peaks(HIGH_BAND) for name in ("thesis-ch4-stage3", "thesis-ch4-stage4"))
    return [
        "## Differences from the thesis (ch. II-IV)",
        "",
        f"- Stage 1: our (tau, C1) optimum is tau = {values['tau'] * 1000:.3g} ms (the lower bound is "
        f"1 ms), C1 = {values['C1']:.3g} lb s/ft, not 1.2 ms and 84; the thesis's point costs "
        f"{(_thesis_stage_one_cost(ours) / ours.cost - 1) * 100:.1f} % more. The thesis's performance "
        "index (a quadratic form in its state vector) and horizon are not given, so ours, the squared "
        "body-displacement error over 3 s, can rank flat optima differently.",
        "- Stage 2: the thesis does not print its C6 and C3; ours are found again on its stage-one actuator. "
        + ("Its |X2/X0| has no wheel-hop maximum." if rise is None else
           f"Its |X2/X0| peaks at {rise[0]:.1f} dB at {rise[1]:.3g} rad/s, {rise[2]:.1f} dB above the valley "
           "below (the thesis: a rise of about 22 dB that 'remains at -20 db')")
        + f"; the wheel's |X1/X0| peaks at {_peak(kept.peaks(HIGH_BAND)['wheel'])}, "
        f"{kept.peaks(HIGH_BAND)['wheel'][0] - passive['wheel'][0]:.1f} dB above the passive car's largest.",
        f"- Stages 3 and 4: the wheel-hop maximum of |X2/X0| is {_peak(stage3['hop'])} with C2 and C5 (the thesis: "
        f"'a slight increase in the resonant peak') and {_peak(stage4['hop'])} with C4 added (the thesis: C4 "
        "'reduced the high frequency resonance peak, but greatly deteriorated the low frequency component').",
        f"- The initial design's numerator (thesis: C2 = -0.5, C3 = -185, C6 = 970 put it near wheel hop, 'about "
        f"73 rad/sec and a damping ratio of .3'): from `suspension describe` (eq. 4.21) it is {numerator}.",
        "- The thesis's body frequency 8.3 rad/s is 8.05 rad/s for its own parameters (SPEC 5.8), and eq. 2.4 "
        "as printed has wrong coefficients (SPEC 5.1-5.2); the figures here use the corrected forms.",
        "- The thesis's 7.6 rad/s and damping 0.8 for the initial design come from eq. 4.42 with C4 = C6 = 0; "
        "with the initial C6 = 970 lb/ft the two body poles are real.",
        "",
    ]


def _peak(peak: tuple[float, float] | None) -> str:
    return "none" if peak is None else f"{peak[0]:.1f} dB at {peak[1]:.3g} rad/s"


def _pole(p: complex) -> str:
    return f"{p.real:.2f}" if p.imag == 0 else f"{p.real:.2f} ± {abs(p.imag):.2f}j"
