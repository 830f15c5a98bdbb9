"""Throughput of ``suspension tradeoff``: its cases serially, then on a local Dask cluster.

``--vehicle full-car``: the whole car's study (cosim.analysis.full_car_tradeoff), each case seven or
ten FMUs on the two-track road.

Each case is one co-simulation of the FMUs over the ISO 8608 road (3 s warm-up and one repeat
length, 28 s at the default 500 m and 20 m/s, at 1 ms) plus its ride metrics and, for a linear
loop, the RMS values from the PSD. Cases per second serially and on the workers, measured in one
run with the cluster started and its workers warmed up (each has loaded the SSP), so that the
figures are the study's own, not the cluster's start-up. Dask's workers run NumPy's BLAS on one
thread (its nanny's default environment); so does this process here, so that the serial figure is
one core's too (with two BLAS threads the serial run borrows the second core part of the time). Run:

    .venv/bin/python benchmarks/tradeoff_scaling.py [--vehicle full-car] [--cases 16] [--workers 2] [--period 500]
"""

from __future__ import annotations

import argparse
import os
import time
from functools import partial
from pathlib import Path

for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):  # before NumPy loads
    os.environ.setdefault(_name, "1")

REPOSITORY = Path(__file__).resolve().parent.parent
SSP = REPOSITORY / "fmus" / "ActiveSuspension.ssp"


def main() -> None:
    from cosim.analysis.parallel import Engine, loaded_system
    from cosim.analysis.random_road import RandomRoad
    from cosim.analysis import full_car_tradeoff, tradeoff

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=16, help="the study's first cases, every family in turn")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--period", type=float, default=500.0, help="the road's repeat length in m")
    parser.add_argument("--vehicle", choices=("quarter-car", "full-car"), default="quarter-car")
    arguments = parser.parse_args()
    road = RandomRoad(period=arguments.period)
    full = arguments.vehicle == "full-car"
    study = full_car_tradeoff if full else tradeoff
    every = study.family_cases(loaded_system(SSP)) if full else tradeoff.family_cases(loaded_system(SSP), road)
    # spread over the families: evenly spaced case numbers
    cases = [every[i] for i in sorted({round(k * (len(every) - 1) / max(arguments.cases - 1, 1))
                                       for k in range(min(arguments.cases, len(every)))})]
    one_case = partial(study.run_case, road=road)

    start = time.perf_counter()
    serial = Engine(1).map(one_case, SSP, cases, progress=False)
    serial_time = time.perf_counter() - start
    with Engine(arguments.workers) as engine:
        engine.map(one_case, SSP, cases[:arguments.workers], progress=False)  # start and warm the workers
        start = time.perf_counter()
        parallel = engine.map(one_case, SSP, cases, progress=False)
        parallel_time = time.perf_counter() - start
    same = all(a.keys() == b.keys() and all(a[k] == b[k] or (a[k] != a[k] and b[k] != b[k]) for k in a)
               for a, b in zip(serial, parallel))  # NaN where a case gave no metric
    families = sorted({case.family for case in cases})
    print(f"{len(cases)} {'whole-car ' if full else ''}trade-off cases ({', '.join(families)}), each {road.stop_time:g} s simulated at 1 ms "
          f"on {road.label()}")
    print(f"serial           {serial_time:7.2f} s   {len(cases) / serial_time:6.3f} cases/s   "
          f"({serial_time / len(cases):.2f} s per case, {road.stop_time * len(cases) / serial_time:.1f} x real time)")
    print(f"{arguments.workers} Dask workers   {parallel_time:7.2f} s   {len(cases) / parallel_time:6.3f} cases/s")
    print(f"speed-up         {serial_time / parallel_time:7.2f}   efficiency "
          f"{serial_time / (arguments.workers * parallel_time) * 100:.1f} %")
    print(f"same rows        {same}")


if __name__ == "__main__":
    main()
