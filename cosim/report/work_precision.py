"""The work-precision figure: each way's error against its cost per simulated second, log-log
(cosim.analysis.work_precision), a panel per vehicle."""

from __future__ import annotations

from matplotlib.figure import Figure

from cosim.analysis.work_precision import VEHICLES, Study

_STYLES = {"held inputs": ("o", "tab:red"), "ECCO": ("s", "tab:purple"), "this master": ("^", "tab:blue"),
           "the system FMU": ("D", "tab:green")}


def plot_work_precision(studies: list[Study]) -> Figure:
    figure = Figure(figsize=(5.5 * len(studies), 4.5), layout="constrained")
    for k, study in enumerate(studies):
        points, vehicle = study.points, study.vehicle
        axes = figure.add_subplot(1, len(studies), k + 1)
        for way, (marker, color) in _STYLES.items():
            chosen = [p for p in points if p.way == way]
            if not chosen:
                continue
            axes.loglog([p.cost for p in chosen], [100 * p.error for p in chosen], marker=marker, color=color,
                        linestyle="-" if way != "ECCO" else "none", label=way)
            for i, p in enumerate(chosen):  # ECCO's points of one step lie on one another: their labels apart
                label = p.setting.replace("tolerance ", "tol ").replace(", steps from ", ", from ")
                axes.annotate(label, (p.cost, 100 * p.error), fontsize=6, textcoords="offset points",
                              xytext=(3, 3 - 9 * (i % 2)) if way == "ECCO" else (3, 3))
        axes.set_xlabel("cost [s of wall time per simulated second]")
        axes.set_ylabel(f"error of {VEHICLES[vehicle].watched} [% of peak]")
        axes.set_title(f"{VEHICLES[vehicle].label}, {study.configuration}, {study.stop_time:g} s", fontsize=9)
        axes.grid(True, which="both", alpha=0.3)
        axes.legend(fontsize="small")
    return figure
