"""Load an SSP and co-simulate it, with a progress bar on long runs."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

from tqdm import tqdm

from cosim.runtime.master import communication_steps, simulate
from cosim.runtime.results import Result
from cosim.runtime.schedule import DEFAULT_COUPLING
from cosim.runtime.system import load_system

_PROGRESS_FROM_STEPS = 20_000  # shorter runs finish before a bar would help


def load_and_simulate(ssp: Path, configuration: str | None, overrides: Mapping[str, Any],
                      stop_time: float, step_size: float, start_time: float = 0.0,
                      coupling: str = DEFAULT_COUPLING, output_interval: float | None = None) -> Result:
    """Co-simulate one configuration of the SSP at ``ssp`` and return its result."""
    with load_system(ssp) as system:
        steps = communication_steps(start_time, stop_time, step_size)
        if steps < _PROGRESS_FROM_STEPS:
            return simulate(system, configuration, overrides, stop_time, step_size, start_time, coupling=coupling,
                            output_interval=output_interval)

        with tqdm(total=steps, unit="step", desc=configuration or "simulate", leave=False) as bar:
            def progress(done: int, total: int) -> None:
                if done % 1000 == 0 or done == total:
                    bar.update(done - bar.n)

            return simulate(system, configuration, overrides, stop_time, step_size, start_time, progress, coupling,
                            output_interval)
