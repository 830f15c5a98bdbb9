"""Plots of co-simulation results. Each function returns a matplotlib Figure."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only: library code never opens a window

from matplotlib.figure import Figure  # noqa: E402

from cosim.results import Result, atomic_output  # noqa: E402

_OVERVIEW = (
    ("plant.body.z", 1000.0, "body displacement x2 [mm]"),
    ("plant.body.a", 1.0, "body acceleration x2'' [m/s²]"),
    ("plant.suspension.deflection", 1000.0, "suspension deflection Y [mm]"),
    ("actuator.force", 1.0, "actuator force F [N]"),
)


def plot_overview(result: Result) -> Figure:
    """Body displacement and acceleration, suspension deflection and actuator force."""
    figure = Figure(figsize=(9, 7), constrained_layout=True)
    axes = figure.subplots(2, 2, sharex=True).ravel()
    for axis, (name, scale, label) in zip(axes, _OVERVIEW):
        axis.plot(result["time"], result[name] * scale)
        axis.set_ylabel(label)
        axis.grid(True, alpha=0.3)
    for axis in axes[2:]:
        axis.set_xlabel("time [s]")
    figure.suptitle(result.configuration or "co-simulation")
    return figure


def plot_step_responses(results: dict[str, Result], title: str) -> Figure:
    """Body displacement and body acceleration of several configurations, overlaid."""
    figure = Figure(figsize=(9, 6.5), constrained_layout=True)
    top, bottom = figure.subplots(2, 1, sharex=True)
    for name, result in results.items():
        top.plot(result["time"], result["plant.body.z"] * 1000.0, label=name)
        bottom.plot(result["time"], result["plant.body.a"], label=name)
    top.plot(*_road(results), "k:", linewidth=1, label="road x0")
    top.set_ylabel("body displacement x2 [mm]")
    bottom.set_ylabel("body acceleration x2'' [m/s²]")
    bottom.set_xlabel("time [s]")
    for axis in (top, bottom):
        axis.grid(True, alpha=0.3)
        axis.legend()
    figure.suptitle(title)
    return figure


def _road(results: dict[str, Result]):
    first = next(iter(results.values()))
    return first["time"], first["road.z"] * 1000.0


def save_figure(figure: Figure, path: Path) -> Path:
    """Write ``figure`` as PNG, whole or not at all."""
    with atomic_output(path) as partial:
        figure.savefig(partial, format="png", dpi=110)
    return path
