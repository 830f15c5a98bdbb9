"""The report's map of what an asymmetric actuator can reach over (C3, C6), with and without
the thesis's analog limits (cosim.analysis.asymmetric_map)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from cosim.analysis.asymmetric_map import (ANALOG_LIMITS, HEIGHT, Cell, Loop, check_against_fmus, compute_map,
                                           map_cells, road_step_j)
from cosim.analysis.chapter5 import THESIS_GAINS, THESIS_REDUCTIONS
from cosim.analysis.defaults import ASYMMETRIC, CH5_BASE
from cosim.analysis.parallel import Engine, loaded_system
from cosim.files import write_csv
from cosim.report.plots import save_figure
from cosim.runtime.parameters import parameter_values
from fmu_runtime.declarations import INCH, LBF, LBF_PER_FT

# The designs marked on the map: (C3, C6) of these configurations.
MAP_DESIGNS = ("thesis-ch4-optimised", "thesis-ch4-optimised-scaled", "thesis-ch4-initial")
NEAR_SYMMETRIC = 0.10  # a gain ratio within 10 % of 1 counts as nearly symmetric
THESIS_RATIO = THESIS_GAINS["positive"] / THESIS_GAINS["negative"]
SETTINGS = {"none": None, "analog": ANALOG_LIMITS}


def map_section(ssp: Path, out_dir: Path, engine: Engine, cache: Path | None) -> list[str]:
    """Markdown lines of the map section; writes ``asymmetric_map.png`` and ``asymmetric_map.csv``."""
    maps = {}
    for name, limits in SETTINGS.items():
        print(f"report: asymmetric-actuator map over (C3, C6), limits: {name}")
        maps[name] = compute_map(ssp, CH5_BASE, limits=limits, engine=engine, cache=cache)
    system = loaded_system(ssp)  # the SSP compute_map has loaded in this process
    base = parameter_values(system, CH5_BASE)
    marked = {name: _design(parameter_values(system, name)) for name in MAP_DESIGNS}
    designs = {setting: map_cells(base, list(marked.values()), limits) for setting, limits in SETTINGS.items()}
    shipped = designs["none"][0]
    accuracy = check_against_fmus(system, CH5_BASE, shipped)
    searched = parameter_values(system, ASYMMETRIC)
    loop = Loop.from_values(base)
    nelder_mead = sum(float(road_step_j(loop, base["controller.gain.wheel_velocity"],
                                            base["controller.gain.deflection"], searched["actuator.gain_negative"],
                                            searched["actuator.gain_positive"], sign * HEIGHT)) for sign in (1, -1))
    save_figure(plot_map(maps, marked), out_dir / "asymmetric_map.png")
    write_map_csv(maps, out_dir / "asymmetric_map.csv")
    lines = map_lines(maps, designs, marked, accuracy)
    grid = sum(shipped.best_j)
    return lines + [
        f"How close the grid comes: in {CH5_BASE}'s own cell it reaches J(+4 in) + J(-4 in) = {grid:.4g} m²/s³; "
        f"the Nelder-Mead search of `suspension optimise-ch5` ({ASYMMETRIC}) reaches {nelder_mead:.4g}. "
        + ("Near the stability margin J changes sharply with the gains, so a cell's value is what its grid "
           "reaches, an upper bound on the cell's best." if nelder_mead < grid else
           "The grid finds at least what the local search finds."), ""]


def _design(values: dict) -> tuple[float, float]:
    return (values["controller.gain.wheel_velocity"] / LBF_PER_FT, values["controller.gain.deflection"] / LBF_PER_FT)


def summary(cells: list[Cell]) -> dict[str, float]:
    """What the map's stable cells reach: best changes, gain ratios and what asymmetry adds."""
    stable = [c for c in cells if c.stable]
    best = min(stable, key=lambda c: c.change(0))
    bump = min(stable, key=lambda c: c.bump_change)
    ratios = [c.ratio for c in stable]
    return {"best_plus": best.change(0), "best_minus": best.change(1), "best_ratio": best.ratio,
            "best_c3": best.c3, "best_c6": best.c6, "best_gains": best.best,
            "bump_plus": bump.bump_change, "bump_c3": bump.c3, "bump_c6": bump.c6,
            "ratio_low": min(ratios), "ratio_high": max(ratios),
            "asymmetry": min(c.asymmetry_gain for c in stable), "stable": len(stable), "cells": len(cells)}


def conclusions(summaries: dict[str, dict[str, float]]) -> list[str]:
    """Sentences of conclusion, each computed from the map's numbers against a stated threshold."""
    thesis_plus = THESIS_REDUCTIONS[4 * INCH]
    free, analog = summaries["none"], summaries["analog"]
    lines = []
    for label, s in (("Without limits", free), ("With the analog limits", analog)):
        reaches = s["best_plus"] <= thesis_plus
        lines.append(
            f"- {label}, the best two-gain actuator of the map's stable cells cuts J(+4 in) by {-s['best_plus']:.0%} "
            f"(at C3 = {s['best_c3']:.0f}, C6 = {s['best_c6']:.0f}; -4 in: {s['best_minus']:+.0%}), which "
            + ("reaches" if reaches else "does not reach") + f" the thesis's {thesis_plus:.0%}; optimised for "
            f"+4 in alone, {s['bump_plus']:+.0%}.")
    symmetric = all(abs(s["ratio_low"] - 1) <= 3 * NEAR_SYMMETRIC and abs(s["ratio_high"] - 1) <= 3 * NEAR_SYMMETRIC
                    for s in summaries.values())
    low = min(s["ratio_low"] for s in summaries.values())
    high = max(s["ratio_high"] for s in summaries.values())
    lines.append(
        f"- The best two-gain actuators have G_pos / G_neg from {low:.2f} to {high:.2f}"
        + (", never the thesis's " if high < THESIS_RATIO else ", reaching the thesis's ") + f"{THESIS_RATIO:.2f}"
        + (": they are nearly symmetric." if symmetric else "."))
    for label, s in (("without limits", free), ("with the analog limits", analog)):
        small = -s["asymmetry"] <= NEAR_SYMMETRIC
        lines.append(
            f"- Asymmetry itself, {label}: the best two-gain actuator lowers J(+4 in) + J(-4 in) at most "
            f"{-s['asymmetry']:.1%} below the best single gain of the same cell, so "
            + ("the reductions come from the total gain, not from treating the two current signs differently."
               if small else "treating the two current signs differently matters in part of the map."))
    lines.append(
        f"- The analog limits' effect: they change the best reachable cut of J(+4 in) from {-free['best_plus']:.0%} "
        f"to {-analog['best_plus']:.0%}, and what asymmetry adds at best from {-free['asymmetry']:.1%} to "
        f"{-analog['asymmetry']:.1%}; of the map's {free['cells']} cells, {analog['stable']} are stable at G either "
        "way: near rest the limits are inactive, so they cannot stabilise a loop that is unstable at G; they only bound "
        "its oscillation.")
    return lines


def grids(cells: list[Cell]) -> tuple[list[float], list[float]]:
    """The map's C3 and C6 values, ascending."""
    return sorted({c.c3 for c in cells}), sorted({c.c6 for c in cells})


def map_table(cells: list[Cell]) -> list[str]:
    """Markdown table: per C3 (rows) and C6 (columns) the best changes and the gain ratio."""
    c3_grid, c6_grid = grids(cells)
    lines = ["| C3 \\ C6 [lb/ft] | " + " | ".join(f"{c6:.0f}" for c6 in c6_grid) + " |",
             "|---|" + "---|" * len(c6_grid)]
    for c3 in c3_grid:
        row = sorted((c for c in cells if c.c3 == c3), key=lambda c: c.c6)
        lines.append(f"| {c3:.0f} lb s/ft | " + " | ".join(_cell_text(c) for c in row) + " |")
    return lines


def map_lines(maps: dict[str, list[Cell]], designs: dict[str, list[Cell]], marked: dict, accuracy: float) -> list[str]:
    summaries = {name: summary(cells) for name, cells in maps.items()}
    c3_grid, c6_grid = grids(maps["none"])
    lines = [
        "", "### What an asymmetric actuator can reach over (C3, C6)", "",
        f"The thesis's -33 % (+4 in) depends on the loop it started from, whose C3 and C6 it did not print. For "
        f"each (C3, C6) of a {len(c3_grid)} x {len(c6_grid)} grid (the rest of {CH5_BASE}), `cosim.analysis."
        "asymmetric_map` searches (G_neg, G_pos) as the thesis's potentiometers did (a 9 x 9 grid of 0.5-2 times "
        "G, then two finer grids) for the least J(+4 in) + J(-4 in), with tire lift-off. 'Change' is against the "
        "symmetric actuator at G = 360 lb/mA of the same cell; a cell whose loop is unstable at G has none. "
        f"The runs are one vectorised hybrid ODE (RK4 at 0.5 ms), not the FMUs: at {CH5_BASE}'s own best actuator "
        f"its J is within {accuracy:.2%} of the co-simulated FMUs'. The thesis's analog computer bounded the "
        f"force to ±{ANALOG_LIMITS['force'] / LBF:.0f} lb and its rate to ±{ANALOG_LIMITS['rate'] / LBF:,.0f} "
        "lb/s (appendix); the second map adds those limits. Every cell is in `asymmetric_map.csv`.", "",
        "![asymmetric map](asymmetric_map.png)", "",
    ]
    for name, title in (("none", "no limits"), ("analog", "the thesis's analog limits")):
        lines += [f"J change for +4 in / -4 in (G_pos / G_neg) of the best two-gain actuator, {title}:", "",
                  *map_table(maps[name]), ""]
    lines += [f"The (C3, C6) of the ch. IV designs (the rest of {CH5_BASE}), searched the same way:", "",
              "| design | C3 | C6 | gain margin | limits | G_neg, G_pos [lb/mA] | change +4 in | change -4 in "
              "| asymmetry adds |", "|---|---|---|---|---|---|---|---|---|"]
    for setting, cells in designs.items():
        for name, cell in zip(marked, cells):
            lines.append(f"| {name} | {cell.c3:.1f} | {cell.c6:.1f} | {cell.gain_margin:.3f} | {setting} | "
                         f"{cell.best[0]:.0f}, {cell.best[1]:.0f} | {_percent(cell.change(0))} | "
                         f"{_percent(cell.change(1))} | {-cell.asymmetry_gain:.1%} |")
    lines += [f"| thesis (Fig. 16-17) | | | | | {THESIS_GAINS['negative']:.0f}, {THESIS_GAINS['positive']:.0f} | "
              f"{THESIS_REDUCTIONS[4 * INCH]:+.0%} | {THESIS_REDUCTIONS[-4 * INCH]:+.0%} | |", "",
              "What the numbers say:", "", *conclusions(summaries), ""]
    return lines


def _percent(value: float) -> str:
    return "unstable at G" if math.isnan(value) else f"{value:+.0%}"


def _cell_text(cell: Cell) -> str:
    if not cell.stable:
        return "unstable at G"
    return f"{cell.change(0):+.0%} / {cell.change(1):+.0%} ({cell.ratio:.2f})"


LIMIT_TITLES = {"none": "no limits", "analog": "analog limits"}


def plot_map(maps: dict[str, list[Cell]], marked: dict) -> Figure:
    """Best J change for +4 in and -4 in over an evenly spaced (C3, C6) grid, one row per limits setting."""
    figure = Figure(figsize=(11, 4.5 * len(maps)), constrained_layout=True)
    axes = np.atleast_2d(figure.subplots(len(maps), 2, sharex=True, sharey=True, squeeze=False))
    c3_grid, c6_grid = grids(next(iter(maps.values())))
    half = ((c6_grid[-1] - c6_grid[0]) / max(len(c6_grid) - 1, 1) / 2 or 50.0,
            (c3_grid[-1] - c3_grid[0]) / max(len(c3_grid) - 1, 1) / 2 or 25.0)
    extent = (c6_grid[0] - half[0], c6_grid[-1] + half[0], c3_grid[0] - half[1], c3_grid[-1] + half[1])
    image = None
    for row, name in enumerate(maps):
        title = LIMIT_TITLES[name]
        grid = {(c.c3, c.c6): c for c in maps[name]}
        for column, (index, step) in enumerate(((0, "+4 in"), (1, "-4 in"))):
            axis = axes[row, column]
            axis.set_facecolor("0.85")  # cells unstable at G have no change
            values = np.array([[grid[(c3, c6)].change(index) * 100 for c6 in c6_grid] for c3 in c3_grid])
            image = axis.imshow(values, origin="lower", extent=extent, aspect="auto", cmap="viridis_r", vmin=-100,
                                vmax=20)
            for c3 in c3_grid:
                for c6 in c6_grid:
                    cell = grid[(c3, c6)]
                    text = "unstable\nat G" if not cell.stable else f"{cell.change(index):+.0%}\n{cell.ratio:.2f}"
                    axis.text(c6, c3, text, ha="center", va="center", fontsize=6.5,
                              color="w" if cell.stable else "0.3")
            for label, (c3, c6) in marked.items():
                axis.plot([c6], [c3], "r*", markersize=10)
                axis.annotate(label.replace("thesis-ch4-", ""), (c6, c3), textcoords="offset points",
                              xytext=(4, 4), fontsize=7, color="r")
            axis.set_title(f"best J change, {step}, {title} (number below: G_pos / G_neg)", fontsize=9)
            axis.set_xlabel("C6 [lb/ft]")
            axis.set_ylabel("C3 [lb s/ft]")
    figure.colorbar(image, ax=axes, label="J change against G = 360 lb/mA [%]", shrink=0.6)
    figure.suptitle("Asymmetric actuator, best (G_neg, G_pos) for J(+4 in) + J(-4 in), tire lift-off on")
    return figure


def write_map_csv(maps: dict[str, list[Cell]], path: Path) -> Path:
    """One row per limits setting and cell (thesis units for gains, SI for J)."""
    columns = ["limits", "C3_lb_s_per_ft", "C6_lb_per_ft", "gain_margin", "J_plus_symmetric_m2_s3",
               "J_minus_symmetric_m2_s3", "G_neg_lb_per_mA", "G_pos_lb_per_mA", "J_plus_m2_s3", "J_minus_m2_s3",
               "change_plus", "change_minus", "G_neg_bump_lb_per_mA", "G_pos_bump_lb_per_mA", "change_plus_bump",
               "one_gain_lb_per_mA", "asymmetry_gain"]
    rows = [[name, c.c3, c.c6, c.gain_margin, *c.symmetric, *c.best, *c.best_j, c.change(0), c.change(1), *c.bump,
             c.bump_change, c.one_gain, c.asymmetry_gain] for name, cells in maps.items() for c in cells]
    return write_csv(path, columns, rows, quote_names=False)
