"""The report's "Beyond the thesis" section: the trade-off study's plots, its comparison table and
the analytic cross-check, every sentence computed from the rows it describes."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from cosim.analysis.defaults import ROAD_CLASS, ROAD_SPEED
from cosim.analysis.parallel import Engine
from cosim.analysis.random_road import RandomRoad
from cosim.analysis.tables import write_table
from cosim.analysis.tradeoff import FAMILIES, MARKED_FAMILIES, pareto, run_tradeoff
from cosim.report.plots import save_figure

COLOURS = {"passive": "tab:gray", "skyhook": "tab:blue", "lqr": "tab:green", "hinf": "tab:purple"}
MARKERS = {"passive": "s", "thesis-ch4-initial": "^", "thesis-ch4-optimised": "v", "thesis-ch4-stage4": "D"}
AXES = (("rms_tire_load", 100.0, "RMS dynamic tire load [% of static]"),
        ("rms_travel", 1000.0, "RMS suspension travel [mm]"))
COMFORT = ("weighted_rms_body_acceleration", 1.0, "ISO 2631-1 weighted RMS body acceleration a_w [m/s²]")
ANALYTIC_AGREEMENT = 0.03  # the cross-check's tolerance: co-simulated within 3 % of the PSD's value
# Columns of the comparison table: (row key, header, factor, format)
TABLE = (("weighted_rms_body_acceleration", "a_w [m/s²]", 1.0, "{:.3f}"), ("vdv", "VDV [m/s^1.75]", 1.0, "{:.3f}"),
         ("rms_tire_load", "RMS tire load [%]", 100.0, "{:.1f}"),
         ("peak_tire_load", "peak tire load [%]", 100.0, "{:.0f}"),
         ("rms_travel", "RMS travel [mm]", 1000.0, "{:.1f}"), ("peak_travel", "peak travel [mm]", 1000.0, "{:.1f}"),
         ("peak_force", "peak force [N]", 1.0, "{:.0f}"), ("peak_power", "peak power [W]", 1.0, "{:.0f}"),
         ("mean_power", "mean power [W]", 1.0, "{:.1f}"))


def ok_rows(rows: list[dict], family: str | None = None) -> list[dict]:
    return [r for r in rows if r["status"] == "ok" and (family is None or r["family"] == family)]


def plot_tradeoff(rows: list[dict], road_label: str) -> Figure:
    """Comfort against road holding and against travel: each family's cases and, in each panel, its
    Pareto front in that panel's two measures (joined in order of comfort), the passive car and the
    thesis's and the shipped designs marked."""
    figure = Figure(figsize=(12, 5.5), constrained_layout=True)
    panels = figure.subplots(1, 2)
    for axis, (key, scale, label) in zip(panels, AXES):
        for family in FAMILIES:
            cases = ok_rows(rows, family)
            if not cases:
                continue
            points = np.array([[r[COMFORT[0]], r["rms_tire_load"], r["rms_travel"]] for r in cases])
            x = np.array([r[key] * scale for r in cases])
            axis.scatter(x, points[:, 0], s=14, color=COLOURS[family], alpha=0.35)
            front = pareto(points[:, [0, 1 if key == "rms_tire_load" else 2]])
            axis.plot(x[front], points[front, 0], "-o", color=COLOURS[family], markersize=4,
                      label=f"{family} (Pareto front)")
        for row in ok_rows(rows, "thesis"):
            axis.scatter(row[key] * scale, row[COMFORT[0]], marker=MARKERS.get(row["label"], "o"), s=70,
                         facecolors="none", edgecolors="k", linewidths=1.5, label=row["label"], zorder=5)
        for row in ok_rows(rows, "shipped"):
            axis.scatter(row[key] * scale, row[COMFORT[0]], marker="*", s=110, color="tab:red", zorder=6)
            axis.annotate(row["label"], (row[key] * scale, row[COMFORT[0]]), fontsize=7, xytext=(4, 3),
                          textcoords="offset points")
        axis.set_xlabel(label)
        axis.set_ylabel(COMFORT[2])
        axis.set_yscale("log")
        axis.grid(True, which="both", alpha=0.3)
    panels[0].legend(fontsize=7, loc="upper right")
    figure.suptitle(f"Trade-off on {road_label}: comfort, road holding and travel (red stars: shipped designs)")
    return figure


def comparison_rows(rows: list[dict]) -> list[dict]:
    """The passive car, the thesis's designs and the shipped designs beyond it, in that order."""
    marked = ok_rows(rows, "thesis") + ok_rows(rows, "shipped")
    failed = [r for r in rows if r["family"] in MARKED_FAMILIES and r["status"] != "ok"]
    return marked + failed


def comparison_table(rows: list[dict]) -> list[str]:
    """Markdown table of comparison_rows, with each design's change of a_w from the passive car."""
    passive = next((r for r in rows if r["label"] == "passive" and r["status"] == "ok"), None)
    header = "| design | controller | " + " | ".join(h for _, h, _, _ in TABLE) + " | a_w vs passive |"
    lines = [header, "|" + "---|" * (len(TABLE) + 3)]
    for row in comparison_rows(rows):
        if row["status"] != "ok":
            lines.append(f"| `{row['label']}` | failed: {row['error']} |" + " |" * (len(TABLE) + 1))
            continue
        cells = [_cell(fmt, row[key] * factor) for key, _, factor, fmt in TABLE]
        change = ("" if passive is None else
                  f"{round(100 * (row[COMFORT[0]] / passive[COMFORT[0]] - 1)):+d} %")
        lines.append(f"| `{row['label']}` | {row['controller']} | " + " | ".join(cells) + f" | {change} |")
    return lines


def _cell(fmt: str, value: float) -> str:
    """``value`` in ``fmt``, without the sign of a value that rounds to zero ("-0")."""
    text = fmt.format(value)
    return text[1:] if text.startswith("-") and not text.strip("-0.") else text


def front_summary(rows: list[dict]) -> list[str]:
    """Per family: the best comfort it reaches and at what road holding, the best road holding and
    at what comfort, and whether its front beats the passive car's at equal road holding."""
    lines = []
    passive = ok_rows(rows, "passive")
    for family in FAMILIES:
        cases = ok_rows(rows, family)
        if not cases:
            continue
        comfort = min(cases, key=lambda r: r[COMFORT[0]])
        holding = min(cases, key=lambda r: r["rms_tire_load"])
        line = (f"- **{family}** ({len(cases)} cases): best comfort a_w = {comfort[COMFORT[0]]:.3f} m/s² "
                f"({comfort['label']}) at {100 * comfort['rms_tire_load']:.1f} % RMS tire load; best road holding "
                f"{100 * holding['rms_tire_load']:.1f} % ({holding['label']}) at "
                f"a_w = {holding[COMFORT[0]]:.3f} m/s².")
        if family != "passive" and passive:
            better = dominated_by(passive, cases)
            line += (f" It beats {better} of the {len(passive)} passive settings in both comfort and road holding."
                     if better else " It beats no passive setting in both comfort and road holding.")
        lines.append(line)
    return lines


def dominated_by(reference: list[dict], challengers: list[dict]) -> int:
    """How many rows of ``reference`` some challenger beats in both a_w and RMS tire load."""
    return sum(any(c[COMFORT[0]] < r[COMFORT[0]] and c["rms_tire_load"] < r["rms_tire_load"] for c in challengers)
               for r in reference)


def lift_off_sentence(rows: list[dict]) -> list[str]:
    """Which compared designs ask the tire to pull: a peak dynamic tire load above the static load."""
    pulling = [r for r in comparison_rows(rows) if r["status"] == "ok" and r["peak_tire_load"] > 1.0]
    if not pulling:
        return ["No compared design's dynamic tire load exceeds the static load: the wheel stays on the road."]
    names = ", ".join(f"`{r['label']}` ({100 * r['peak_tire_load']:.0f} %)" for r in pulling)
    return [f"The dynamic tire load of {names} exceeds the static load at its peak: with the tire that can "
            "lift off, the wheel would leave the road there (these runs use the linear tire, as the "
            "configurations do)."]


def analytic_check(rows: list[dict]) -> tuple[list[str], float]:
    """Lines comparing co-simulated RMS values with those from the PSD, and the worst difference."""
    checked = [r for r in ok_rows(rows) if math.isfinite(r.get("analytic_rms_tire_load", math.nan))]
    worst, where = 0.0, ""
    for row in checked:
        for name in ("weighted_rms_body_acceleration", "rms_tire_load", "rms_travel"):
            reference = row[f"analytic_{name}"]
            if reference > 0:
                difference = abs(row[name] / reference - 1.0)
                if difference > worst:
                    worst, where = difference, f"{name} of {row['label']} ({row['family']})"
    verdict = "within" if worst <= ANALYTIC_AGREEMENT else "outside"
    return ([f"Over the {len(checked)} linear cases, the co-simulated a_w, RMS tire load and RMS travel differ from "
             f"those computed from the road's PSD and the closed-loop transfer functions by at most "
             f"{100 * worst:.2f} % ({where}): {verdict} the {100 * ANALYTIC_AGREEMENT:g} % tolerance."], worst)


def beyond_section(rows: list[dict], road_label: str, figure: str, table_files: tuple[str, str]) -> list[str]:
    """The report section, in Markdown."""
    lines = ["## Beyond the thesis: skyhook, LQR and H-infinity on an ISO 8608 road", "",
             f"Every case below is a co-simulation of the FMUs on {road_label}: a 3 s warm-up, then one repeat "
             "length of the road, over which the metrics are taken (ISO 2631-1 Wk-weighted RMS a_w and VDV, dynamic "
             "tire load relative to the static wheel load, suspension travel, actuator force and mechanical power "
             "F Y'). The controllers are separate FMUs with the same connectors (SkyhookController, "
             "StateFeedbackController), swapped in by each configuration's SSD.", "",
             f"![trade-off]({figure})", "", *front_summary(rows), "",
             "The passive car, the thesis's designs and the shipped designs beyond it, on the same road:", "",
             *comparison_table(rows), "", *lift_off_sentence(rows), "", *analytic_check(rows)[0], "",
             f"The whole table, one row per case: `{table_files[0]}`, `{table_files[1]}`."]
    return lines


def write_beyond(ssp: Path, out_dir: Path, engine: Engine) -> list[str]:
    """Run on ``engine`` (or read back from ``out_dir/cache``) the trade-off study on the default road,
    write its table and plot into ``out_dir``, and return the report section."""
    road = RandomRoad(ROAD_CLASS, ROAD_SPEED)
    rows = run_tradeoff(ssp, road, engine=engine, cache=out_dir / "cache")
    tables = write_table(rows, out_dir, "tradeoff")
    figure = save_figure(plot_tradeoff(rows, road.label()), out_dir / "tradeoff.png")
    for path in (*tables, figure):
        print(f"wrote {path}")
    return ["", *beyond_section(rows, road.label(), figure.name, (tables[0].name, tables[1].name))]
