"""Work against precision: every way a user can couple the FMUs, its error against its cost.

For each vehicle (:data:`VEHICLES`: the quarter car on its road step, the whole car over its bump),
each way of coupling the same FMUs is run over ``stop_time`` and set beside the master's default
coupling at :data:`REFERENCE_STEP` (0.01 ms):

- held inputs (the master's ``--coupling jacobi``, what libcosim's and ecos's fixed-step masters
  and most FMI tools do) at 1, 0.1 and 0.01 ms;
- libcosim's error-controlled master, ECCO (cosim.runtime.libcosim.run_ecco, a power bond at
  each actuator), at the tolerances and smallest steps of :data:`ECCO_SETTINGS`;
- this master's default coupling (taylor2) at 1 and 0.5 ms;
- the system FMU (``fmus/ActiveSuspensionSystem.fmu``, ``fmus/ActiveSuspensionFullCar.fmu``) in
  fmpy, at 1 ms communication steps of 1 and 0.5 ms inner steps.

A point's error is the largest difference of the watched acceleration from the reference at the
way's own output points (the reference interpolated linearly at ECCO's times), as a share of the
reference's peak; its cost is the wall time per simulated second of the run less a short one
(loading and instantiating the FMUs not counted; ECCO's, its ``simulate_until`` alone), from one
run on a shared machine; its steps are those per simulated second. ``benchmarks/work_precision.py``
prints the points and draws them.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cosim.analysis.importers import master_run, run_cost, run_fmu, system_defaults
from cosim.paths import FULL_CAR_SYSTEM_MODEL, SYSTEM_MODEL
from cosim.runtime.archive import safe_extract
from cosim.runtime.libcosim import run_ecco
from cosim.runtime.master import simulate
from cosim.runtime.schedule import DEFAULT_COUPLING
from cosim.runtime.system import load_system


@dataclass(frozen=True)
class Vehicle:
    """One vehicle of the figure: the acceleration watched and its system FMU, whose default
    configuration (as its model description states it) is the one run."""

    label: str
    watched: str
    system_fmu: str  # the model (file stem) of its system FMU


VEHICLES = {"quarter-car": Vehicle("the quarter car", "plant.body.a", SYSTEM_MODEL),
            "full-car": Vehicle("the whole car", "plant.heave.a", FULL_CAR_SYSTEM_MODEL)}
REFERENCE_STEP = 1e-5  # s
HELD_STEPS = (1e-3, 1e-4, 1e-5)  # s
MASTER_STEPS = (1e-3, 5e-4)  # s: this master's default coupling, and the system FMU's inner steps
FMU_STEP = 1e-3  # s: the system FMU's communication step
ECCO_SETTINGS = ((1e-2, 1e-5), (1e-4, 1e-5), (1e-3, 1e-4))  # (tolerance, smallest step [s])
SHORT = 0.05  # s: the short run whose time is taken off a run's


@dataclass(frozen=True)
class Point:
    """One way's run: its family, its setting, and what it cost for what error."""

    way: str  # held inputs, ECCO, this master, the system FMU
    setting: str  # its step or tolerance, as text
    steps: float  # steps per simulated second (the system FMU: its inner steps)
    cost: float  # s of wall time per simulated second
    error: float  # of the watched acceleration's peak
    detail: str = ""  # ECCO: the steps it took (smallest, median, largest)


@dataclass(frozen=True)
class Study:
    """One vehicle's points."""

    vehicle: str
    configuration: str
    stop_time: float  # s
    points: list[Point]


def work_precision(ssp: Path, vehicle: str, stop_time: float = 0.5, report=print) -> Study:
    """Every way's point for ``vehicle`` (a key of :data:`VEHICLES`) over ``stop_time`` [s]."""
    chosen = VEHICLES[vehicle]
    ssp = Path(ssp)
    system_fmu = ssp.with_name(f"{chosen.system_fmu}.fmu")
    if not system_fmu.is_file():
        raise FileNotFoundError(f"{system_fmu}: not built (make, or suspension build)")
    configuration, _ = system_defaults(system_fmu)
    points = []
    with load_system(ssp) as system, tempfile.TemporaryDirectory(prefix="work-precision-") as scratch:
        report(f"work-precision, {vehicle}: the reference, this master at {REFERENCE_STEP * 1e3:g} ms")
        fine = simulate(system, configuration, stop_time=stop_time, step_size=REFERENCE_STEP)
        reference, times = np.asarray(fine[chosen.watched]), np.asarray(fine["time"])
        peak = float(np.max(np.abs(reference)))

        def error(at: np.ndarray, values: np.ndarray) -> float:
            return float(np.max(np.abs(values - np.interp(at, times, reference)))) / peak

        for way, coupling, steps in (("held inputs", "jacobi", HELD_STEPS),
                                     ("this master", DEFAULT_COUPLING, MASTER_STEPS)):
            for step in steps:
                report(f"work-precision, {vehicle}: {way} at {step * 1e3:g} ms")
                values, cost = run_cost(lambda stop: master_run(system, configuration, stop, step, coupling,
                                                                chosen.watched), stop_time, 1, SHORT)
                points.append(Point(way, f"{step * 1e3:g} ms", 1.0 / step, cost,
                                    error(np.arange(values.size) * step, values)))
        folder = Path(scratch) / chosen.system_fmu
        safe_extract(system_fmu, folder)
        for inner in MASTER_STEPS:
            report(f"work-precision, {vehicle}: {chosen.system_fmu}.fmu in fmpy, {inner * 1e3:g} ms inner steps")
            start = {"configuration": configuration, "innerStepSize": inner}
            values, cost = run_cost(lambda stop: run_fmu(folder, stop, FMU_STEP, chosen.watched, start), stop_time, 1,
                                    SHORT)
            at = np.arange(values.size) * FMU_STEP
            points.append(Point("the system FMU", f"{inner * 1e3:g} ms inner", 1.0 / inner, cost, error(at, values)))
        for tolerance, smallest in ECCO_SETTINGS:
            report(f"work-precision, {vehicle}: libcosim's ECCO, tolerance {tolerance:g}, steps from "
                   f"{smallest * 1e3:g} ms")
            run = run_ecco(system, configuration, stop_time, tolerance, [chosen.watched], min_step=smallest)
            steps = np.diff(run.times)  # the first sample is the start
            points.append(Point("ECCO", f"tolerance {tolerance:g}, steps from {smallest * 1e3:g} ms",
                                run.steps / stop_time, run.seconds / stop_time,
                                error(run.times, run.values[chosen.watched]),
                                f"steps {steps.min() * 1e3:.3g} / {np.median(steps) * 1e3:.3g} / "
                                f"{steps.max() * 1e3:.3g} ms (smallest / median / largest)"))
    return Study(vehicle, configuration, stop_time, points)


def points_table(points: list[Point]) -> list[str]:
    """The points as a Markdown table."""
    return ["| way | setting | steps per simulated second | cost [s per simulated second] | "
            "error [% of peak] | |",
            "|---|---|---|---|---|---|",
            *(f"| {p.way} | {p.setting} | {p.steps:,.0f} | {p.cost:.3g} | {100 * p.error:.3g} | {p.detail} |"
              for p in points)]


def ecco_sentence(points: list[Point]) -> str:
    """What ECCO's points say, computed from them: whether its tolerance changed its steps, and how
    it compares with held inputs at its smallest step."""
    ecco = [p for p in points if p.way == "ECCO"]
    by_smallest: dict[str, list[Point]] = {}
    for p in ecco:
        by_smallest.setdefault(p.setting.split("steps from ")[1], []).append(p)
    parts = []
    for smallest, group in by_smallest.items():
        if len(group) > 1:
            same = len({round(p.steps) for p in group}) == 1
            tolerances = " and ".join(p.setting.split(",")[0].removeprefix("tolerance ") for p in group)
            parts.append(f"at tolerances {tolerances} with steps from {smallest}, ECCO took "
                         + (f"the same {group[0].steps:,.0f} steps per second: its tolerance did not change its steps"
                            if same else "different numbers of steps: " +
                            ", ".join(f"{p.steps:,.0f}" for p in group)))
    held = {p.setting: p for p in points if p.way == "held inputs"}
    for p in ecco:
        twin = held.get(p.setting.split("steps from ")[1])
        if twin:
            parts.append(f"with steps from {twin.setting} ({p.setting.split(',')[0]}) its error is "
                         f"{100 * p.error:.3g} % against held inputs' {100 * twin.error:.3g} % at that step, at "
                         f"{p.cost / twin.cost:.2g} times their cost")
            break
    return "; ".join(parts) + "." if parts else ""
