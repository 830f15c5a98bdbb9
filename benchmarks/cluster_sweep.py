"""One sweep in this process, on a local cluster and on a cluster of separately started processes.

Starts ``dask scheduler`` and ``dask worker`` processes on 127.0.0.1 (``--workers`` of them, one
thread each), runs the same sweep (``--cases`` body masses times a +4 in road step of 3 s) in this
process, on the engine's own local cluster and on that cluster, and prints each wall time and
the bytes the study sent to the cluster's workers; then ends the processes it started. The
tables must be equal, or it says so. Figures are printed, not asserted: compare the ratios of
one run (the machines are shared and noisy).

    .venv/bin/python benchmarks/cluster_sweep.py [--cases 40] [--workers 2]
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPOSITORY = Path(__file__).resolve().parent.parent
SSP = REPOSITORY / "fmus" / "ActiveSuspension.ssp"
DASK = Path(sys.executable).parent / "dask"


def start_cluster(folder: Path, workers: int) -> tuple[str, list[subprocess.Popen]]:
    """A scheduler and ``workers`` single-threaded workers, as processes of their own."""
    scheduler_file = folder / "scheduler.json"
    processes = [subprocess.Popen([str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                   "--scheduler-file", str(scheduler_file)], stdout=subprocess.DEVNULL,
                                  stderr=subprocess.DEVNULL, start_new_session=True)]
    while not (scheduler_file.is_file() and scheduler_file.stat().st_size):
        time.sleep(0.1)
    address = json.loads(scheduler_file.read_text())["address"]
    processes.append(subprocess.Popen([str(DASK), "worker", address, "--nworkers", str(workers), "--nthreads", "1",
                                       "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                      start_new_session=True, cwd=folder))
    from distributed import Client

    with Client(address) as client:
        client.wait_for_workers(workers, timeout=120)
    return address, processes


def end(processes: list[subprocess.Popen]) -> None:
    for process in processes:
        os.killpg(process.pid, signal.SIGTERM)
        process.wait(timeout=30)


def timed_sweep(cases, workers: int | None, scheduler: str | None) -> tuple[float, list[dict], int]:
    from cosim.analysis.parallel import Engine
    from cosim.analysis.sweep import run_case
    from functools import partial

    one_case = partial(run_case, configuration="thesis-ch4-optimised", stop_time=3.0, step_size=1e-3)
    start = time.perf_counter()
    with Engine(workers, scheduler) as engine:
        rows = engine.map(one_case, SSP, cases, unit="case", description="sweep", progress=False)
    return time.perf_counter() - start, rows, engine.sent_bytes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=40, help="body masses swept (default: %(default)s)")
    parser.add_argument("--workers", type=int, default=2, help="worker processes (default: %(default)s)")
    arguments = parser.parse_args()
    from cosim.analysis.sweep import Road, cases, grid_design

    design = grid_design({"plant.body.mass": [250.0 + 80.0 * k / max(1, arguments.cases - 1)
                                              for k in range(arguments.cases)]})
    all_cases = cases(design, [Road("step", 0.1016)])
    with tempfile.TemporaryDirectory(prefix="cluster_sweep_") as folder:
        address, processes = start_cluster(Path(folder), arguments.workers)
        try:
            runs = {"this process": timed_sweep(all_cases, 1, None),
                    f"local cluster ({arguments.workers} workers)": timed_sweep(all_cases, arguments.workers, None),
                    f"started cluster ({arguments.workers} workers)": timed_sweep(all_cases, None, address)}
        finally:
            end(processes)
    reference = runs["this process"][1]
    print(f"{len(all_cases)} cases of 3 s at 1 ms")
    print(f"{'engine':34s} {'wall [s]':>9s} {'sent [MB]':>10s}  table")
    for label, (seconds, rows, sent) in runs.items():
        print(f"{label:34s} {seconds:9.2f} {sent / 1e6:10.3f}  {'equal' if repr(rows) == repr(reference) else 'DIFFERS'}")


if __name__ == "__main__":
    main()
