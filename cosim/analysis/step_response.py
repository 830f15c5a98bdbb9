"""Road-step responses of configurations side by side (``suspension step-response``, and the first
table of the report)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cosim.analysis.metrics import step_metrics
from cosim.files import write_csv
from cosim.runtime.master import simulate
from cosim.runtime.results import Result
from cosim.runtime.system import load_system
from fmu_runtime.declarations import INCH


def step_responses(ssp: Path, configurations: list[str], height: float, step_time: float, stop_time: float,
                   step_size: float) -> dict[str, Result]:
    """Co-simulate each configuration over a road step of ``height`` [m] at ``step_time`` [s]."""
    road = {"road.profile": "step", "road.height": height, "road.time": step_time}
    with load_system(ssp) as system:
        return {name: simulate(system, name, road, stop_time, step_size) for name in configurations}


def title(height: float, step_time: float, step_size: float) -> str:
    """The plot title of a road step."""
    return f"road step {height * 1000:.1f} mm ({height / INCH:.2f} in) at {step_time} s, step {step_size * 1000:g} ms"


def write_comparison_csv(results: dict[str, Result], path: Path) -> Path:
    """One CSV: ``time``, then ``<configuration>/<instance.variable>`` for every output."""
    first = next(iter(results.values()))
    columns, blocks = ["time"], [first["time"][:, None]]
    for name, result in results.items():
        columns += [f"{name}/{c}" for c in result.columns[1:]]
        blocks.append(result.data[:, 1:])
    return write_csv(path, columns, np.hstack(blocks))


def format_table(results: dict[str, Result]) -> str:
    """The comparison table: peak and integral-square body acceleration, peak deflection."""
    header = (f"{'configuration':24s} {'peak body acc.':>16s} {'ISE body acc. J':>17s} {'peak deflection':>17s}\n"
              f"{'':24s} {'[m/s2]':>16s} {'[m2/s3]':>17s} {'[mm]':>17s}")
    rows = []
    for name, result in results.items():
        m = step_metrics(result)
        rows.append(f"{name:24s} {m.peak_body_acceleration:16.4g} {m.integral_square_body_acceleration:17.4g} "
                    f"{m.peak_suspension_deflection * 1000:17.4g}")
    return "\n".join([header, *rows])
