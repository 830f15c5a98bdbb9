"""Parallel efficiency of ``suspension sweep``: 200 cases serially, then on a local Dask cluster.

Efficiency = T_serial / (workers x T_parallel), both measured in one run with the cluster
already started and its workers warmed up (each has loaded the SSP), so the figure is the
sweep's own scaling, not the cluster's start-up. Run:

    .venv/bin/python benchmarks/sweep_scaling.py [--cases 200] [--workers 2]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

REPOSITORY = Path(__file__).resolve().parent.parent
SSP = REPOSITORY / "fmus" / "ActiveSuspension.ssp"


def main() -> None:
    from distributed import LocalCluster

    from cosim.analysis.sweep import Road, cases, random_design, run_sweep

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=200)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--stop-time", type=float, default=1.0, help="simulated seconds per case")
    arguments = parser.parse_args()
    design = random_design({"controller.gain.deflection": (-8000.0, 8000.0),
                            "controller.gain.wheel_velocity": (-4000.0, 0.0)}, arguments.cases // 2, seed=1)
    all_cases = cases(design, [Road("step", 0.1016), Road("step", -0.1016)])
    options = dict(configuration="thesis-ch4-optimised", stop_time=arguments.stop_time, step_size=1e-3,
                   progress=False)

    start = time.perf_counter()
    serial = run_sweep(SSP, all_cases=all_cases, workers=1, **options)
    serial_time = time.perf_counter() - start
    with LocalCluster(n_workers=arguments.workers, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        run_sweep(SSP, all_cases=all_cases[:2 * arguments.workers], scheduler=cluster.scheduler_address, **options)
        start = time.perf_counter()
        parallel = run_sweep(SSP, all_cases=all_cases, scheduler=cluster.scheduler_address, **options)
        parallel_time = time.perf_counter() - start
    same = repr(serial) == repr(parallel)  # by their text: the NaN cells (no hydraulic power) compare equal
    print(f"{len(all_cases)} cases of {arguments.stop_time:g} s at 1 ms")
    print(f"serial           {serial_time:7.2f} s  ({serial_time / len(all_cases) * 1000:.1f} ms per case)")
    print(f"{arguments.workers} Dask workers   {parallel_time:7.2f} s")
    print(f"speed-up         {serial_time / parallel_time:7.2f}")
    print(f"efficiency       {serial_time / (arguments.workers * parallel_time) * 100:7.1f} %   (target >= 85 %)")
    print(f"same table       {same}")


if __name__ == "__main__":
    main()
