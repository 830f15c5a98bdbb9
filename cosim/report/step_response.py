"""The road-step comparison as files: step_response.csv and step_response.png."""

from __future__ import annotations

from pathlib import Path

from cosim.analysis.step_response import step_responses, title, write_comparison_csv
from cosim.report.plots import plot_step_responses, save_figure
from cosim.runtime.results import Result


def write_step_responses(ssp: Path, configurations: list[str], height: float, step_time: float, stop_time: float,
                         step_size: float, out_dir: Path) -> tuple[dict[str, Result], list[Path]]:
    """Co-simulate each configuration over the road step; write the CSV and the plot into
    ``out_dir``; the results by configuration and the written paths."""
    results = step_responses(ssp, configurations, height, step_time, stop_time, step_size)
    written = [write_comparison_csv(results, out_dir / "step_response.csv"),
               save_figure(plot_step_responses(results, title(height, step_time, step_size)),
                           out_dir / "step_response.png")]
    return results, written
