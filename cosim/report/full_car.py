"""The report's whole-car section: the FullCar with four corners of the exchangeable FMUs over a
bump on the left track and a hump across both, passive against the active corners, and the modes
of each configuration's linear loop (cosim.analysis.full_car_linear)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from cosim.analysis.full_car_linear import FullCarLinearModel, energy_shares
from cosim.report.plots import save_figure
from cosim.runtime.master import simulate
from cosim.runtime.results import Result
from cosim.runtime.system import load_system
from cosim.runtime.full_car_instances import full_car_names
from plant.full_car import CORNERS, FullCarParameters

BODY_FIGURE, TIRE_FIGURE = "full_car_body.png", "full_car_tires.png"
STOP, STEP = 2.5, 1e-3  # s: the body's modes (about 1 Hz, damping 0.3 passive) have died down
SHOWN = ("full-car-passive", "full-car-thesis-ch4-optimised", "full-car-skyhook-comfort")
PASSIVE = SHOWN[0]


@dataclass(frozen=True)
class Scenario:
    name: str
    title: str
    road: dict


SCENARIOS = (
    Scenario("bump", "a 5 cm bump, 1 m long, under the left wheels at 72 km/h",
             {"road.profile": "bump", "road.side": "left", "road.height": 0.05, "road.length": 1.0,
              "road.speed": 20.0, "road.time": 0.1, "plant.tire.liftoff": True}),
    Scenario("hump", "a 7.5 cm hump, 4 m long, across both tracks at 36 km/h",
             {"road.profile": "hump", "road.height": 0.075, "road.length": 4.0, "road.speed": 10.0,
              "road.time": 0.1, "plant.tire.liftoff": True}),
)
_PEAKS = (("plant.heave.z", 1000.0, "heave [mm]"), ("plant.pitch.angle", 1000.0, "pitch [mrad]"),
          ("plant.roll.angle", 1000.0, "roll [mrad]"), ("plant.heave.a", 1.0, "heave acc. [m/s²]"))


def full_car_section(ssp: Path, out_dir: Path) -> list[str]:
    """Markdown lines of the section; writes its two figures."""
    print("report: the whole car over a bump and a hump")
    with load_system(ssp) as system:
        results = {(s.name, c): simulate(system, c, s.road, stop_time=STOP, step_size=STEP)
                   for s in SCENARIOS for c in SHOWN}
        modes = {c: FullCarLinearModel.of(system, c) for c in full_car_names(system)}
    static = FullCarParameters().static_loads()  # the configurations keep the car's defaults
    save_figure(plot_body(results), out_dir / BODY_FIGURE)
    save_figure(plot_tires(results, static), out_dir / TIRE_FIGURE)
    peaks = {key: _peaks(result, static) for key, result in results.items()}
    return [
        "## The whole car: four corners of the same FMUs",
        "",
        "`FullCar` (heave, pitch, roll and four wheels; the thesis's station at each corner, the geometry and "
        "inertias of Ikenaga et al. 2000) on `TwoTrackRoad`, with an actuator and a controller FMU at each "
        f"corner: ten FMUs co-simulated by this master at {STEP * 1e3:g} ms, the tires free to leave the road "
        f"(`plant.tire.liftoff`). Peaks over {STOP:g} s; the tire load is the dynamic tire force as a share of "
        "the wheel's static load (-100 %: the wheel is off the road).",
        "",
        *_peak_table(peaks),
        "",
        *_conclusions(peaks),
        "",
        f"![Heave, pitch and roll]({BODY_FIGURE})",
        "",
        f"![Tire loads]({TIRE_FIGURE})",
        "",
        "Modes of each configuration's linear loop (`suspension describe --configuration NAME`): each pole "
        "with its natural frequency and damping ratio, named by the coordinate that holds most of its kinetic "
        "energy (shares of 10 % and more), every mode below 30 Hz: the actuators' lag, above, is left out.",
        "",
        *_modes_table(modes),
        "",
    ]


def _peaks(result: Result, static: np.ndarray) -> dict[str, float]:
    peaks = {label: float(np.max(np.abs(result[name]))) * scale for name, scale, label in _PEAKS}
    loads = np.array([result[f"plant.{c}.tire.force"] / w for c, w in zip(CORNERS, static)])
    peaks["tire load [%]"] = 100.0 * float(np.max(np.abs(loads)))
    airborne = [float(np.sum(result[f"plant.{c}.tire.contact"] < 0.5)) for c in CORNERS]
    peaks["time off the road [ms]"] = max(airborne) * STEP * 1e3  # of the wheel off longest
    return peaks


# of the largest value of a quantity over the report's runs: below it, a value is the rounding of one that
# is zero by symmetry (the hump's roll: 1e-14 of the bump's), shown and drawn as 0
ROUNDING = 1e-9


def _peak_table(peaks: dict) -> list[str]:
    labels = list(next(iter(peaks.values())))
    largest = {k: max(abs(values[k]) for values in peaks.values()) for k in labels}
    lines = ["| road | configuration | " + " | ".join(label if label.startswith("time") else f"peak {label}"
                                                          for label in labels) + " |",
             "|---|---|" + "---|" * len(labels)]
    for (scenario, configuration), values in peaks.items():
        shown = [0.0 if abs(values[k]) <= ROUNDING * largest[k] else values[k] for k in labels]
        lines.append(f"| {scenario} | {configuration} | " + " | ".join(f"{v:.3g}" for v in shown) + " |")
    return lines


def _conclusions(peaks: dict) -> list[str]:
    """Sentences computed from the peak table: what each active corner set does to the passive car."""
    lines = []
    for scenario, measures in (("bump", ("roll [mrad]", "heave acc. [m/s²]", "tire load [%]")),
                               ("hump", ("pitch [mrad]", "heave acc. [m/s²]", "tire load [%]"))):
        passive = peaks[(scenario, PASSIVE)]
        parts = []
        for configuration in SHOWN[1:]:
            active = peaks[(scenario, configuration)]
            changes = ", ".join(f"{_change(passive[m], active[m])} peak {m.split(' [')[0]}" for m in measures)
            parts.append(f"{configuration.removeprefix('full-car-')} {changes}")
        lines.append(f"- **Over the {scenario}**, against the passive car: " + "; ".join(parts) + ".")
    off = "time off the road [ms]"
    for scenario in (s.name for s in SCENARIOS):
        times = {c: peaks[(scenario, c)][off] for c in SHOWN}
        if any(times.values()):
            longest = max(times, key=times.get)
            lines.append(f"- **Off the road over the {scenario}**: the wheel off the road longest is off it for "
                         + ", ".join(f"{t:.0f} ms ({c.removeprefix('full-car-')})" for c, t in times.items())
                         + f" in all; longest with {longest.removeprefix('full-car-')}.")
    return lines


def _change(before: float, after: float) -> str:
    ratio = after / before
    return f"{100 * (1 - ratio):.0f} % less" if ratio < 1 else f"{100 * (ratio - 1):.0f} % more"


def _modes_table(models: dict[str, FullCarLinearModel]) -> list[str]:
    lines = ["| configuration | mode | f [Hz] | damping ratio | kinetic energy |", "|---|---|---|---|---|"]
    for configuration, model in models.items():
        for mode in model.modes():
            if mode["natural_frequency"] > 2 * np.pi * 30:  # the actuators' lag, well above the ride band
                continue
            shares = energy_shares(mode, 0.1)
            kind = "" if mode["oscillates"] else " (real pole)"
            lines.append(f"| {configuration} | {mode['mode']}{kind} | {mode['frequency_hz']:.3g} | "
                         f"{mode['damping_ratio']:.3f} | {shares} |")
    return lines


def plot_body(results: dict) -> Figure:
    figure = Figure(figsize=(10, 8), layout="constrained")
    axes = figure.subplots(3, len(SCENARIOS), sharex=True, squeeze=False)
    largest = {name: max(float(np.max(np.abs(result[name]))) for result in results.values()) for name, _, _ in _PEAKS}
    for column, scenario in enumerate(SCENARIOS):
        for row, (name, scale, label) in enumerate(_PEAKS[:3]):
            axis = axes[row, column]
            for configuration in SHOWN:
                result = results[(scenario.name, configuration)]
                values = np.where(np.abs(result[name]) <= ROUNDING * largest[name], 0.0, result[name])
                axis.plot(result["time"], values * scale, label=configuration.removeprefix("full-car-"))
            axis.set_ylabel(label)
            axis.grid(True, alpha=0.3)
        axes[0, column].set_title(scenario.title, fontsize="medium")
        axes[-1, column].set_xlabel("time [s]")
    axes[0, 0].legend(fontsize="small")
    return figure


def plot_tires(results: dict, static: np.ndarray) -> Figure:
    figure = Figure(figsize=(10, 8), layout="constrained")
    axes = figure.subplots(len(CORNERS), len(SCENARIOS), sharex=True, squeeze=False)
    for column, scenario in enumerate(SCENARIOS):
        for row, (corner, load) in enumerate(zip(CORNERS, static)):
            axis = axes[row, column]
            for configuration in SHOWN:
                result = results[(scenario.name, configuration)]
                axis.plot(result["time"], 100.0 * result[f"plant.{corner}.tire.force"] / load,
                          label=configuration.removeprefix("full-car-"))
            axis.set_ylabel(f"{corner} tire load [%]")
            axis.grid(True, alpha=0.3)
        axes[0, column].set_title(scenario.title, fontsize="medium")
        axes[-1, column].set_xlabel("time [s]")
    axes[0, 0].legend(fontsize="small")
    return figure
