"""The report's ch. III section: the physical actuator, sized, checked and swapped into the system."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from fmpy import simulate_fmu

from actuator.hydraulic_sizing import THESIS_CH4, size
from cosim.analysis.actuator_sizing import HYDRAULIC_CONFIGURATION, assess
from cosim.analysis.metrics import step_metrics
from cosim.report.plots import plot_step_responses, save_figure
from cosim.runtime.master import simulate
from cosim.runtime.system import load_system
from fmu_runtime.declarations import INCH, LBF_PER_FT, LBF_PER_MA

STEPS = (0.01, 0.1016)  # m: a small step and the thesis's +4 in (-4 in mirrors it until the tire can lift off)
FREQUENCIES = (1.0, 10.0, 100.0)  # Hz, for the small-signal check


def small_signal(fmu: Path, kind: str, frequency: float, amplitude: float) -> complex:
    """Force per unit input of the built HydraulicActuator.fmu alone (fmpy), at ``frequency`` [Hz]."""
    omega, step = 2 * math.pi * frequency, 1e-4
    stop = 0.1 + 3.0 / frequency if frequency >= 1 else 3.0
    time = np.arange(0.0, stop + step / 2, step)
    signal = amplitude * np.sin(omega * time)
    names = ("current", "stroke.velocity")  # held over each step, as a plain importer does
    inputs = np.zeros(len(time), dtype=[("time", float)] + [(name, float) for name in names])
    inputs["time"] = time
    inputs["current" if kind == "current" else "stroke.velocity"] = signal
    result = simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=stop, step_size=step, output_interval=step,
                          input=inputs, output=["force"])
    keep = result["time"] >= stop - 2.0 / frequency
    t = result["time"][keep]
    basis = np.column_stack([np.sin(omega * t), np.cos(omega * t), np.ones_like(t)])
    (a, b, _), *_ = np.linalg.lstsq(basis, result["force"][keep], rcond=None)
    return complex(a, b) / amplitude


def hydraulic_section(ssp: Path, out_dir: Path) -> list[str]:
    """Markdown lines of the ch. III section; writes ``hydraulic_step.png``."""
    sizing = size(**THESIS_CH4)
    p, linear = sizing.parameters, sizing.parameters.linearised()
    lines = [
        "## Ch. III: the electrohydraulic actuator",
        "",
        "`suspension size-actuator` turns the ch. IV actuator (tau = 1.2 ms, C1 = 84 lb s/ft, G = 360 lb/mA) "
        "into the physical valve and ram of ch. III through eqs. 4.5-4.7, for a 1 in² ram, 14 MPa above "
        "return and k0 = 0.0008 in/mA. `thesis-ch4-optimised-hydraulic` runs it with the ch. IV gains.",
        "",
        "| quantity | value |",
        "|---|---|",
        f"| ram area A | {p.ram_area * 1e4:.4g} cm² ({p.ram_area / INCH ** 2:.3g} in²) |",
        f"| chamber volume V (each) | {p.chamber_volume * 1e3:.4g} l, a {sizing.chamber_length:.3g} m fluid column |",
        f"| spool underlap U | {p.underlap * 1000:.4g} mm ({p.underlap / INCH:.4g} in) |",
        f"| port width w (each edge) | {p.port_width * 1000:.4g} mm |",
        f"| flow gain Cx, pressure coefficient Cp | {linear['flow_gain']:.4g} m²/s, "
        f"{linear['pressure_coefficient']:.4g} m³/(s Pa) |",
        f"| rated current (full spool travel 0.015 in) | {sizing.rated_current * 1000:.4g} mA |",
        f"| force limit A (Ps - Pr) | {sizing.force_limit / 1000:.4g} kN, reached by G i at "
        f"{sizing.saturation_current * 1000:.3g} mA |",
        f"| linearised tau, C1, G | {linear['time_constant'] * 1000:.4g} ms, {linear['damping'] / LBF_PER_FT:.4g} "
        f"lb s/ft, {linear['gain'] / LBF_PER_MA:.4g} lb/mA |",
        "",
        "| requirement | the design needs | common hardware | within it |",
        "|---|---|---|---|",
        *(f"| {q} | {v} | {o} | {'yes' if ok else '**no**'} |" for q, v, o, ok in assess(sizing)),
        "",
        f"How realistic the thesis's actuator is: an open-centre valve of effective damping C1 spends about "
        f"2 F_limit² / C1 at the centre whatever the ram and pressure chosen; for the force limit of "
        f"{sizing.force_limit / 1000:.3g} kN chosen here, that is {2 * sizing.force_limit ** 2 / THESIS_CH4['damping'] / 1e3:.3g} "
        "kW and hundreds of litres a minute, through metering ports tens of centimetres wide. C1 = 84 lb s/ft is "
        "too small for a valve a car could feed; and tau = 1.2 ms asks for a litre of oil per chamber, where a "
        "compact ram would give a much shorter lag and the neglected solenoid dynamics (ch. III) would set it.",
        "",
    ]
    fmu = ssp.parent / "HydraulicActuator.fmu"
    if fmu.is_file():
        lines += _small_signal_lines(fmu, sizing, linear)
    with load_system(ssp) as system:
        results = {}
        for height in STEPS:
            road = {"road.height": height}
            results[height] = {name: simulate(system, name, road, stop_time=2.0, step_size=1e-3)
                               for name in ("thesis-ch4-optimised", HYDRAULIC_CONFIGURATION)}
    save_figure(plot_step_responses(results[0.1016], "+4 in road step: linear against hydraulic actuator, 1 ms"),
                out_dir / "hydraulic_step.png")
    lines += ["Road steps at 0.1 s, co-simulated at 1 ms, linear actuator against the hydraulic one (the valve is "
              "symmetric and the tire cannot lift off yet, so -4 in mirrors +4 in):", "",
              "| step | actuator | peak body acc. [m/s²] | J = ∫ x2''² dt [m²/s³] | peak deflection [mm] | "
              "peak force [kN] | peak supply flow [l/min] |", "|---|---|---|---|---|---|---|"]
    for height, pair in results.items():
        for name, result in pair.items():
            m = step_metrics(result)
            flow = (f"{np.max(result['actuator.supply.flow']) * 60000:.4g}"
                    if "actuator.supply.flow" in result.columns else "")
            lines.append(f"| {height * 1000:+.1f} mm | {'hydraulic' if 'hydraulic' in name else 'linear'} | "
                         f"{m.peak_body_acceleration:.4g} | {m.integral_square_body_acceleration:.4g} | "
                         f"{m.peak_suspension_deflection * 1000:.4g} | "
                         f"{np.max(np.abs(result['actuator.force'])) / 1000:.4g} | {flow} |")
    lines += ["", *agreement_lines(results, sizing.force_limit), "", "![hydraulic step](hydraulic_step.png)", ""]
    return lines


AGREE = 0.02  # the two actuators agree when J and the peak body acceleration differ by at most 2 %


def agreement_lines(results: dict, force_limit: float) -> list[str]:
    """Per road step, whether the hydraulic actuator agrees with the linear one (within AGREE), and
    whether the linear one asks for more than the ram's force limit A (Ps - Pr), computed."""
    sentences = []
    for height, pair in results.items():
        linear, hydraulic = (step_metrics(pair[name]) for name in ("thesis-ch4-optimised", HYDRAULIC_CONFIGURATION))
        j = hydraulic.integral_square_body_acceleration / linear.integral_square_body_acceleration - 1.0
        peak = hydraulic.peak_body_acceleration / linear.peak_body_acceleration - 1.0
        asked = float(np.max(np.abs(pair["thesis-ch4-optimised"]["actuator.force"])))
        if max(abs(j), abs(peak)) <= AGREE:
            verdict = "the two actuators agree"
        elif asked > force_limit:
            verdict = (f"the linear actuator applies up to {asked / 1000:.3g} kN, beyond the ram's limit A (Ps - Pr) = "
                       f"{force_limit / 1000:.3g} kN, and the hydraulic one lets "
                       + ("more" if j > 0 else "less") + " acceleration through")
        elif j > 0:
            verdict = (f"the hydraulic actuator lets more acceleration through within its force limit (the linear "
                       f"one applies up to {asked / 1000:.3g} kN of {force_limit / 1000:.3g}): the orifice law's "
                       "square root lowers its force as the load pressure rises")
        else:
            verdict = "the hydraulic actuator lets less acceleration through"
        sentences.append(f"For the {height * 1000:.1f} mm step {verdict} (J {j:+.1%}, peak body acceleration "
                         f"{peak:+.1%}; agreement means within {AGREE:.0%}).")
    return [" ".join(sentences)]


def _small_signal_lines(fmu: Path, sizing, linear: dict[str, float]) -> list[str]:
    p = sizing.parameters
    lines = ["Small signal of the built HydraulicActuator.fmu under fmpy, at 10 % of rated current (and a "
             "stroke velocity of 10 % of rated flow), against the linear G/(tau s + 1) and -C1/(tau s + 1):", "",
             "| input | frequency [Hz] | magnitude ratio | phase difference [deg] |", "|---|---|---|---|"]
    speed = 0.1 * linear["flow_gain"] * p.spool_travel / p.ram_area
    for kind, amplitude, static in (("current", 0.1 * sizing.rated_current, linear["gain"]),
                                    ("stroke velocity", speed, -linear["damping"])):
        for frequency in FREQUENCIES:
            measured = small_signal(fmu, "current" if kind == "current" else "stroke", frequency, amplitude)
            ratio = measured / (static / (1 + 2j * math.pi * frequency * linear["time_constant"]))
            lines.append(f"| {kind} | {frequency:g} | {abs(ratio):.4f} | {math.degrees(np.angle(ratio)):+.2f} |")
    return lines + [""]
