"""The report's "In other tools" section: what a tool user gets, the four FMUs wired with held
inputs, a container of them and the system FMU, against the master at 0.1 ms (cosim.analysis.importers)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from cosim.analysis.importers import FINE_STEP, STEP, ToolComparison, tool_runs, tool_table
from cosim.report.plots import save_figure

FIGURE = "importers.png"
SHOWN = 0.6  # s of the step response in the figure: the step at 0.1 s and its first swings


def importers_section(ssp: Path, out_dir: Path) -> list[str]:
    """Markdown lines of the section; writes ``importers.png``."""
    print("report: the system in other tools")
    comparison = tool_runs(ssp)
    save_figure(plot_importers(comparison), out_dir / FIGURE)
    held, container, system, system_coarse, master, ecco = comparison.rows
    agreement, inside = (_agreement(a.body_acceleration, b.body_acceleration)
                         for a, b in ((held, container), (system, master)))
    return [
        "## In other tools: four FMUs, a container, or the system FMU",
        "",
        f"{comparison.configuration} (the system FMU's default) on its road step, run the ways an FMI importer runs it; each "
        f"row's error is the largest difference of the body acceleration from this master's at "
        f"{FINE_STEP * 1e3:g} ms, at the row's communication points, as a share of its peak. Costs are wall "
        "time per simulated millisecond of the steps (a whole run less a short one: loading the FMUs is not "
        "counted), from one run on a shared machine, fmpy's own loop included where fmpy is the host.",
        "",
        *tool_table(comparison.rows),
        "",
        f"With inputs held over each {STEP * 1e3:g} ms step, the four FMUs are {100 * held.error:.0f} % of the peak "
        f"off; fmucontainer's container of them agrees with that {agreement}, so a tool that imports the FMUs "
        f"and holds their inputs gets that error. `fmus/ActiveSuspensionSystem.fmu` carries this master's "
        f"coupling: {100 * system.error:.2g} % at {system.communication_step * 1e3:g} ms, "
        f"{held.error / system.error:.0f} times less than held inputs at the same step; its body acceleration "
        f"equals this master's own {inside}. At {system_coarse.communication_step * 1e3:g} ms "
        f"communication steps (the same inner steps, seen at fewer points) it is {100 * system_coarse.error:.2g} %.",
        "",
        f"libcosim's error-controlled master, ECCO (a power bond at the actuator, force and stroke velocity), "
        f"took steps of {ecco.communication_step * 1e3:.3g} ms (the median) and is {100 * ecco.error:.2g} % off, "
        f"{ecco.error / system.error:.3g} times the system FMU's error at {ecco.cost / system.cost:.3g} times its "
        "cost (`benchmarks/work_precision.py` runs it at other tolerances and steps).",
        "",
        f"![Body acceleration in other tools]({FIGURE})",
        "",
    ]


def _agreement(a: np.ndarray, b: np.ndarray) -> str:
    difference = float(np.max(np.abs(a - b)))
    return "bit for bit" if difference == 0.0 else f"within {difference:.2g} m/s²"


def plot_importers(comparison: ToolComparison) -> Figure:
    rows, reference = comparison.rows, comparison.reference
    figure = Figure(figsize=(8, 4.5), layout="constrained")
    axes = figure.add_subplot()
    time = np.arange(reference.size) * STEP
    shown = time <= SHOWN
    axes.plot(time[shown], reference[shown], color="black", linewidth=2.5, label=f"this master, {FINE_STEP * 1e3:g} ms")
    for row, style in zip(rows[:3], ("-", ":", "--")):
        t = np.arange(row.body_acceleration.size) * row.communication_step
        keep = t <= SHOWN
        axes.plot(t[keep], row.body_acceleration[keep], style, label=f"{row.way}, {row.communication_step * 1e3:g} ms")
    axes.set_xlabel("time [s]")
    axes.set_ylabel("body acceleration [m/s²]")
    axes.set_title(f"{comparison.configuration}, road step: held inputs against the system FMU")
    axes.grid(True, alpha=0.3)
    axes.legend(fontsize="small")
    return figure
