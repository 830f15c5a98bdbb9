"""``suspension sweep``: a design of experiments over parameters and roads, on Dask.

A sweep is a design (a grid, or seeded random samples, over any ``instance.variable``
parameters) times a list of road inputs; every case is one co-simulation of the SSP and
one row of the result table: the case number, its parameters and road, its status
(``ok`` or ``failed`` with the error) and its metrics. Cases run on a dask.distributed
cluster: by default a local one with a worker process per core, or an existing one
given by its scheduler address. A failing case is recorded and the sweep goes on; the
same design and seed give the same table, whatever runs it.
"""

from __future__ import annotations

import itertools
import math
import os
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

import numpy as np

from cosim.analysis.defaults import ROAD_FORMS
from cosim.analysis.metrics import (RideMetrics, full_car_metric_names, full_car_metrics, integral_square, peak,
                                   ride_metrics, root_mean_square)
from cosim.analysis.parallel import CASE_FAILURES, Engine
from cosim.analysis.shipment import local_file
from cosim.errors import ConfigurationError
from cosim.runtime import communication_steps, load_system, resolve_parameters, simulate
from plant import road_profile
from plant.full_car import CORNERS
from plant.road_profile import ISO8608_CLASSES, ROADS_FOLDER

STEP_METRICS = ("ise_body_acceleration", "peak_suspension_deflection", "peak_tire_force", "rms_tire_force")
METRICS = (*STEP_METRICS, *RideMetrics.UNITS)
UNITS = {"ise_body_acceleration": "m2/s3", "peak_suspension_deflection": "m", "peak_tire_force": "N",
         "rms_tire_force": "N", **RideMetrics.UNITS}


@dataclass(frozen=True)
class Road:
    """A road input of the sweep: a RoadProfile or TwoTrackRoad setting (SI units; see
    plant.road_profile, plant.two_track_road)."""

    profile: str  # step, sine, iso8608, bump, pothole, hump or csv
    height: float = 0.0  # m: step height, sine amplitude, bump height or pothole depth
    frequency: float = 0.0  # rad/s, sine only
    time: float = 0.1  # s: when the profile starts
    speed: float = 20.0  # m/s: iso8608, bump, pothole, csv by distance
    road_class: str = "C"  # iso8608
    seed: int = 1  # iso8608
    length: float = 1.0  # m: bump or pothole
    file: str = ""  # csv

    @classmethod
    def parse(cls, text: str) -> "Road":
        """One of ROAD_FORMS, SI units (m, s, rad/s, m/s); a random road starts at 0 s."""
        parts = text.split(":")
        kind, count = parts[0], len(parts)
        try:
            if kind == "step" and count in (2, 3):
                return cls("step", float(parts[1]), time=float(parts[2]) if count == 3 else 0.1)
            if kind == "sine" and count == 3:
                return cls("sine", float(parts[1]), float(parts[2]), 0.0)
            if kind == "iso8608" and count in (3, 4) and parts[1] in ISO8608_CLASSES:
                return cls("iso8608", time=0.0, road_class=parts[1], speed=float(parts[2]),
                           seed=int(parts[3]) if count == 4 else 1)
            if kind in ("bump", "pothole", "hump") and count == 4:
                return cls(kind, float(parts[1]), length=float(parts[2]), speed=float(parts[3]))
            if kind == "csv" and count in (2, 3) and parts[1]:
                return cls("csv", file=parts[1], speed=float(parts[2]) if count == 3 else 20.0, time=0.0)
        except ValueError:
            pass
        raise ConfigurationError(f"road {text!r}: expected one of {', '.join(ROAD_FORMS)} (m, s, rad/s, m/s; "
                                 f"CLASS one of {', '.join(ISO8608_CLASSES)}), e.g. step:0.1016 or iso8608:C:20")

    def overrides(self, two_track: bool = False) -> dict[str, Any]:
        """The road instance's parameters: of a RoadProfile, or with ``two_track`` of a TwoTrackRoad."""
        values = {"road.profile": self.profile, "road.time": self.time}
        if self.profile in ("step", "sine", "bump", "pothole", "hump"):
            values["road.height"] = self.height
        if self.profile == "sine":
            values["road.frequency"] = self.frequency
        if self.profile in ("iso8608", "bump", "pothole", "hump", "csv"):
            values["road.speed"] = self.speed
        if self.profile == "iso8608":
            values.update({"road.iso8608.class": self.road_class, "road.iso8608.seed": int(self.seed)})
        if self.profile in ("bump", "pothole", "hump"):
            values["road.length"] = self.length
        if self.profile == "csv":
            values.update({"road.file.left": self.file, "road.file.right": self.file} if two_track else
                          {"road.file": self.file})
        return values

    def label(self) -> str:
        if self.profile == "step":
            return f"step {self.height:g} m"
        if self.profile == "sine":
            return f"sine {self.height:g} m {self.frequency:g} rad/s"
        if self.profile == "iso8608":
            return f"ISO 8608 class {self.road_class} at {self.speed:g} m/s, seed {self.seed}"
        if self.profile == "csv":
            return f"csv {self.file}"
        return f"{self.profile} {self.height:g} m over {self.length:g} m at {self.speed:g} m/s"


@dataclass(frozen=True)
class Case:
    index: int
    parameters: Mapping[str, float]
    road: Road


def grid_design(axes: Mapping[str, Iterable[float]]) -> list[dict[str, float]]:
    """Every combination of the values of each parameter (the first name varies slowest)."""
    names = list(axes)
    return [dict(zip(names, values)) for values in itertools.product(*(list(axes[n]) for n in names))]


def random_design(ranges: Mapping[str, tuple[float, float]], samples: int, seed: int) -> list[dict[str, float]]:
    """``samples`` points drawn uniformly within each (low, high), reproducible by ``seed``."""
    if samples < 1:
        raise ConfigurationError(f"samples = {samples!r}: expected at least 1")
    generator = np.random.default_rng(seed)
    names = list(ranges)
    draws = generator.uniform([ranges[n][0] for n in names], [ranges[n][1] for n in names], (samples, len(names)))
    return [dict(zip(names, (float(x) for x in row))) for row in draws]


def cases(design: list[dict[str, float]], roads: list[Road]) -> list[Case]:
    """The design times the roads, numbered."""
    return [Case(i, point, road) for i, (point, road) in enumerate(itertools.product(design, roads))]


# -- one case, in whichever process runs it -------------------------------------------------

def run_case(system, case: Case, configuration: str | None, stop_time: float, step_size: float,
             metrics_from: float = 0.0) -> dict[str, Any]:
    """Co-simulate one case; its row: metrics, or status ``failed`` and the error. Never raises
    for a failure of the case itself."""
    row: dict[str, Any] = {"case": case.index, **case.parameters, "road": case.road.label(),
                           "road.profile": case.road.profile, "road.height": case.road.height,
                           "road.frequency": case.road.frequency}
    road = replace(case.road, file=local_file(case.road.file)) if case.road.profile == "csv" else case.road
    two_track = system.for_configuration(configuration).models().get("road") == "TwoTrackRoad"
    try:
        result = simulate(system, configuration, {**road.overrides(two_track), **case.parameters},
                          stop_time=stop_time, step_size=step_size)
        row.update(status="ok", error="", **case_metrics(result, metrics_from))
    except CASE_FAILURES as error:
        names = (*STEP_METRICS, *full_car_metric_names()) if two_track else METRICS
        row.update(status="failed", error=str(error).splitlines()[0], **{m: math.nan for m in names})
    return row


def case_metrics(result, metrics_from: float = 0.0) -> dict[str, float]:
    """Integral-square body acceleration, peak deflection, peak and RMS dynamic tire force (from
    static equilibrium) over the whole run; the ride metrics (cosim.analysis.metrics.ride_metrics)
    from ``metrics_from`` on. For the whole car the first four are the heave acceleration's and the
    worst corner's, the ride metrics cosim.analysis.metrics.full_car_metrics."""
    if "plant.heave.a" in result.columns:
        corners = [f"plant.{corner}" for corner in CORNERS]
        return {"ise_body_acceleration": integral_square(result, "plant.heave.a"),
                "peak_suspension_deflection": max(peak(result, f"{c}.suspension.deflection") for c in corners),
                "peak_tire_force": max(peak(result, f"{c}.tire.force") for c in corners),
                "rms_tire_force": max(root_mean_square(result, f"{c}.tire.force") for c in corners),
                **full_car_metrics(result, metrics_from)}
    return {"ise_body_acceleration": integral_square(result),
            "peak_suspension_deflection": peak(result, "plant.suspension.deflection"),
            "peak_tire_force": peak(result, "plant.tire.force"),
            "rms_tire_force": root_mean_square(result, "plant.tire.force"),
            **ride_metrics(result, metrics_from).as_dict()}


# -- the sweep ------------------------------------------------------------------------------

def run_sweep(ssp: Path, configuration: str | None, all_cases: list[Case], stop_time: float, step_size: float,
              workers: int | None = None, scheduler: str | None = None, progress: bool = True,
              metrics_from: float = 0.0, report: Callable[[str], None] | None = None) -> list[dict]:
    """Every case's row, in case order. ``workers=1`` without a scheduler runs in this process;
    otherwise on ``scheduler`` or on a local cluster of ``workers`` processes (default: one per
    core), see cosim.analysis.parallel.

    Raises:
        ConfigurationError: unknown parameter names or options, found before anything runs.
    """
    _check(ssp, configuration, all_cases, stop_time, step_size)
    one_case = partial(run_case, configuration=configuration, stop_time=stop_time, step_size=step_size,
                       metrics_from=metrics_from)
    with Engine(workers, scheduler, report) as engine:
        rows = engine.map(one_case, ssp, all_cases, unit="case", description="sweep", progress=progress,
                          files=client_files(all_cases))
    return sorted(rows, key=lambda row: row["case"])


def client_files(all_cases: list[Case]) -> list[str]:
    """The CSV roads the cases name by a path of this machine: sent with the study to a cluster's
    workers. A name the RoadProfile FMU carries in its resources (``speed-hump.csv``) is found
    there first wherever it runs, and is not sent."""
    carried = {path.name for path in (Path(road_profile.__file__).parent / ROADS_FOLDER).glob("*.csv")}
    return sorted({case.road.file for case in all_cases if case.road.profile == "csv" and (
        os.path.isabs(case.road.file) or case.road.file not in carried) and os.path.isfile(case.road.file)})


def _check(ssp: Path, configuration: str | None, all_cases: list[Case], stop_time: float, step_size: float) -> None:
    if not all_cases:
        raise ConfigurationError("the sweep has no cases: give --grid or --random values and at least one --road")
    communication_steps(0.0, stop_time, step_size)
    with load_system(ssp) as system:
        names = {name for case in all_cases for name in case.parameters}
        resolve_parameters(system, configuration, {name: 0.0 for name in names})


def format_summary(rows: list[dict]) -> str:
    """Counts, and the best case by integral-square body acceleration."""
    ok = [row for row in rows if row["status"] == "ok"]
    lines = [f"{len(rows)} cases: {len(ok)} ok, {len(rows) - len(ok)} failed"]
    for row in rows:
        if row["status"] != "ok":
            lines.append(f"  case {row['case']} failed: {row['error']}")
    if ok:
        best = min(ok, key=lambda row: row["ise_body_acceleration"])
        shown = {k: v for k, v in best.items() if k not in ("status", "error")}
        lines.append("lowest ISE body acceleration: " + ", ".join(
            f"{k} = {v:.6g}" if isinstance(v, float) else f"{k} = {v}" for k, v in shown.items()))
    return "\n".join(lines)


def parse_grid(items: list[str]) -> dict[str, list[float]]:
    """``NAME=V1,V2,...`` or ``NAME=LOW:HIGH:COUNT`` (evenly spaced) per item."""
    axes = {}
    for item in items:
        name, _, values = item.partition("=")
        try:
            if values.count(":") == 2:
                low, high, count = values.split(":")
                axes[name.strip()] = [float(x) for x in np.linspace(float(low), float(high), int(count))]
            else:
                axes[name.strip()] = [float(x) for x in values.split(",")]
        except ValueError:
            axes[name.strip()] = []
        if not name.strip() or not axes[name.strip()]:
            raise ConfigurationError(f"--grid {item!r}: expected NAME=V1,V2,... or NAME=LOW:HIGH:COUNT")
    return axes


def parse_ranges(items: list[str]) -> dict[str, tuple[float, float]]:
    """``NAME=LOW:HIGH`` per item."""
    ranges = {}
    for item in items:
        name, _, values = item.partition("=")
        try:
            low, high = (float(x) for x in values.split(":"))
        except ValueError:
            raise ConfigurationError(f"--random {item!r}: expected NAME=LOW:HIGH") from None
        ranges[name.strip()] = (low, high)
    return ranges
