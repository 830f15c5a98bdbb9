"""The report's whole-car trade-off: corner controllers against central ones on a two-track road.

Its plot (comfort against road holding and against travel, each family's cases and the Pareto
front of all of them), its table and its conclusions, every sentence computed from the rows it
describes (cosim.analysis.full_car_tradeoff)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from cosim.analysis.defaults import FULL_CAR_FAMILIES, ROAD_CLASS, ROAD_SPEED
from cosim.analysis.full_car_tradeoff import (CENTRAL_FAMILIES, COMFORT, CORNER_FAMILIES, POWER, ROAD_HOLDING, TRAVEL,
                                              cross_check, run_full_car_tradeoff)
from cosim.analysis.parallel import Engine
from cosim.analysis.random_road import RandomRoad
from cosim.analysis.tables import write_table
from cosim.analysis.tradeoff import pareto
from cosim.report.beyond import ANALYTIC_AGREEMENT, ok_rows
from cosim.report.plots import save_figure

FIGURE = "full_car_tradeoff.png"
COLOURS = {"passive": "tab:gray", "corner-thesis": "tab:brown", "corner-skyhook": "tab:blue",
           "corner-lqr": "tab:green", "central-modal": "tab:orange", "central-lqr": "tab:red"}
AXES = ((ROAD_HOLDING, 100.0, "worst wheel's RMS dynamic tire load [% of its static load]"),
        (TRAVEL, 1000.0, "worst corner's RMS suspension travel [mm]"))
COMFORT_LABEL = "ISO 2631-1 point vibration total value a_v at the seat [m/s²]"
# Columns of the table: (row key, header, factor, format)
TABLE = ((COMFORT, "a_v [m/s²]", 1.0, "{:.3f}"), ("seat_weighted_rms_acceleration", "seat a_wz [m/s²]", 1.0, "{:.3f}"),
         ("weighted_rms_pitch_acceleration", "pitch a_w [rad/s²]", 1.0, "{:.3f}"),
         ("weighted_rms_roll_acceleration", "roll a_w [rad/s²]", 1.0, "{:.3f}"),
         ("seat_vdv", "seat VDV [m/s^1.75]", 1.0, "{:.3f}"),
         (ROAD_HOLDING, "worst RMS tire load [%]", 100.0, "{:.1f}"),
         ("worst_peak_tire_load", "worst peak tire load [%]", 100.0, "{:.0f}"),
         (TRAVEL, "worst RMS travel [mm]", 1000.0, "{:.1f}"), ("worst_peak_travel", "worst peak travel [mm]", 1000.0,
                                                                "{:.1f}"),
         (POWER, "mean power, 4 actuators [W]", 1.0, "{:.0f}"))


def plot_study(rows: list[dict], road_label: str) -> Figure:
    """Comfort against road holding and against travel: every family's cases, and in each panel
    the Pareto front of all the cases in that panel's two measures."""
    figure = Figure(figsize=(12, 5.5), constrained_layout=True)
    panels = figure.subplots(1, 2)
    every = ok_rows(rows)
    for axis, (key, scale, label) in zip(panels, AXES):
        for family in FULL_CAR_FAMILIES:
            cases = ok_rows(rows, family)
            if cases:
                marker = "s" if family == "passive" else "^" if family in CENTRAL_FAMILIES else "o"
                axis.scatter([r[key] * scale for r in cases], [r[COMFORT] for r in cases], s=30, marker=marker,
                             color=COLOURS[family], label=family, zorder=3)
        if every:
            front = pareto(np.array([[r[COMFORT], r[key]] for r in every]))
            axis.plot([every[i][key] * scale for i in front], [every[i][COMFORT] for i in front], "k--", linewidth=1,
                      label="Pareto front of all cases", zorder=2)
        axis.set_xlabel(label)
        axis.set_ylabel(COMFORT_LABEL)
        axis.grid(True, alpha=0.3)
    panels[0].legend(fontsize=8)
    figure.suptitle(f"The whole car: four corner controllers against one central controller, {road_label}")
    return figure


def _best(rows: list[dict], families, limit_key: str | None = None, limit: float = math.inf) -> dict | None:
    """The row of ``families`` with the best comfort among those with ``limit_key`` at most ``limit``."""
    cases = [r for r in rows if r["status"] == "ok" and r["family"] in families
             and (limit_key is None or r[limit_key] <= limit)]
    return min(cases, key=lambda r: r[COMFORT]) if cases else None


def front_sentences(rows: list[dict]) -> list[str]:
    """Which families hold the Pareto front of comfort against road holding and against travel, where."""
    every = ok_rows(rows)
    lines = []
    for key, scale, unit, what, start in ((ROAD_HOLDING, 100.0, "%", "road holding (worst RMS tire load)",
                                           "the best road holding"),
                                          (TRAVEL, 1000.0, "mm", "travel (worst RMS travel)", "the least travel")):
        front = [every[i] for i in pareto(np.array([[r[COMFORT], r[key]] for r in every]))]
        counts = {family: sum(r["family"] == family for r in front) for family in FULL_CAR_FAMILIES}
        held = ", ".join(f"{family} {n}" for family, n in counts.items() if n)
        # the front in order of the measure, as runs of one family: who wins where
        ordered = sorted(front, key=lambda r: r[key])
        runs: list[list[dict]] = []
        for row in ordered:
            if runs and runs[-1][0]["family"] == row["family"]:
                runs[-1].append(row)
            else:
                runs.append([row])
        spans = "; ".join(f"{run[0]['family']} from {run[0][key] * scale:.3g} to {run[-1][key] * scale:.3g} {unit}"
                          if len(run) > 1 else f"{run[0]['family']} at {run[0][key] * scale:.3g} {unit}" for run in runs)
        central = sum(counts[f] for f in CENTRAL_FAMILIES)
        lines.append(f"- Comfort against {what}: {len(front)} of the {len(every)} cases are on the Pareto front "
                     f"({held}), {central} of them central. Along it, from {start} to the best comfort: {spans}.")
    return lines


def comparison_sentences(rows: list[dict]) -> list[str]:
    """At the passive car's road holding and at its travel: the best central design against the best
    corner design, by how much, at what power."""
    passive = _best(rows, ("passive",))
    if passive is None:
        return ["The passive car's run failed: no comparison at its road holding."]
    lines = []
    for key, scale, unit, what in ((ROAD_HOLDING, 100.0, "%", "worst RMS tire load"),
                                   (TRAVEL, 1000.0, "mm", "worst RMS travel")):
        limit = passive[key]
        central, corner = _best(rows, CENTRAL_FAMILIES, key, limit), _best(rows, CORNER_FAMILIES, key, limit)
        head = f"- At no more than the passive car's {what} ({limit * scale:.3g} {unit}, a_v = {passive[COMFORT]:.3f} m/s²)"
        if central is None and corner is None:
            lines.append(f"{head}, no active design reaches it.")
            continue
        if central is None or corner is None:
            only = central or corner
            lines.append(f"{head}, only {'central' if central else 'corner'} designs reach it: the best is "
                         f"{only['family']} ({only['label']}), a_v = {only[COMFORT]:.3f} m/s² at "
                         f"{only[POWER]:.0f} W.")
            continue
        winner, loser = (central, corner) if central[COMFORT] < corner[COMFORT] else (corner, central)
        gain = 100.0 * (1.0 - winner[COMFORT] / loser[COMFORT])
        lines.append(f"{head}, the best central design is {central['family']} ({central['label']}), a_v = "
                     f"{central[COMFORT]:.3f} m/s² at {central[POWER]:.0f} W mean power, and the best corner design "
                     f"{corner['family']} ({corner['label']}), a_v = {corner[COMFORT]:.3f} m/s² at {corner[POWER]:.0f} W: "
                     f"the {'central' if winner is central else 'corner'} one is {gain:.1f} % more comfortable, "
                     f"at {winner[POWER] / loser[POWER] if loser[POWER] else math.inf:.2f} times the other's power.")
    return lines


def not_run_sentence(rows: list[dict]) -> list[str]:
    """The cases that did not give metrics, and why."""
    missing = [r for r in rows if r["status"] != "ok"]
    if not missing:
        return [f"All {len(rows)} cases ran."]
    listed = "; ".join(f"{r['family']} ({r['label']}): {r['status']}, {r['error']}" for r in missing)
    return [f"{len(missing)} of the {len(rows)} cases gave no metrics: {listed}."]


def table(rows: list[dict]) -> list[str]:
    header = "| family | case | " + " | ".join(h for _, h, _, _ in TABLE) + " |"
    lines = [header, "|" + "---|" * (len(TABLE) + 2)]
    for row in rows:
        if row["status"] != "ok":
            lines.append(f"| {row['family']} | {row['label']} | {row['status']}: {row['error']} |" + " |" * (len(TABLE) - 1))
            continue
        cells = [fmt.format(row[key] * factor) for key, _, factor, fmt in TABLE]
        lines.append(f"| {row['family']} | {row['label']} | " + " | ".join(cells) + " |")
    return lines


def analytic_sentence(rows: list[dict]) -> tuple[list[str], float]:
    worst, where = cross_check(rows)
    checked = len(ok_rows(rows))
    verdict = "within" if worst <= ANALYTIC_AGREEMENT else "outside"
    return ([f"Analytic cross-check: over the {checked} cases (all linear), the co-simulated a_v, the seat's, pitch "
             f"and roll weighted RMS accelerations and every wheel's RMS tire load and travel differ from those "
             f"computed from the road's two-track PSD matrix (coherence and wheelbase delay) and the closed-loop "
             f"transfer matrix of the linear car by at most {100 * worst:.2f} % ({where}): {verdict} the "
             f"{100 * ANALYTIC_AGREEMENT:g} % tolerance."], worst)


def study_section(rows: list[dict], road_label: str, figure: str, table_files: tuple[str, str]) -> list[str]:
    """The report section, in Markdown."""
    return ["### Corner controllers or a central one", "",
            f"Every case is a co-simulation of the whole car's FMUs on {road_label}, two tracks as coherent as an "
            "isotropic surface's, the rear wheels on the front ones' tracks: a 3 s warm-up, then one repeat length, "
            "over which the metrics are taken. Comfort is ISO 2631-1's point vibration total value a_v at the "
            "driver's seat (its vertical acceleration Wk-weighted, pitch and roll We-weighted, with the seated "
            "person's multiplying factors); road holding the worst wheel's RMS dynamic tire load over its static "
            "load; travel the worst corner's RMS travel. The corner families run one controller FMU per corner "
            "(the thesis's law, the skyhook, the quarter car's LQR); the central ones one VehicleController "
            "(modal skyhook, the whole car's LQR).", "",
            f"![whole-car trade-off]({figure})", "", *front_sentences(rows), "", *comparison_sentences(rows), "",
            *table(rows), "", *not_run_sentence(rows), "", *analytic_sentence(rows)[0], "",
            f"The whole table, every metric of every corner: `{table_files[0]}`, `{table_files[1]}`."]


def write_study(ssp: Path, out_dir: Path, engine: Engine) -> list[str]:
    """Run on ``engine`` (or read back from ``out_dir/cache``) the whole-car study on the default
    road, write its table and plot into ``out_dir``, and return the report section."""
    road = RandomRoad(ROAD_CLASS, ROAD_SPEED)
    rows = run_full_car_tradeoff(ssp, road, engine=engine, cache=out_dir / "cache")
    tables = write_table(rows, out_dir, "full_car_tradeoff")
    figure = save_figure(plot_study(rows, road.label()), out_dir / FIGURE)
    for path in (*tables, figure):
        print(f"wrote {path}")
    return ["", *study_section(rows, road.label(), figure.name, (tables[0].name, tables[1].name))]
