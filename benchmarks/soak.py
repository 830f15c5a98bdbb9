"""Soak: an hour of road in one run, then many short runs, all in one process.

Prints the resident memory as the long run goes (sampled every ten simulated minutes) and
across the short runs, the FMU instances still alive (the open system keeps one per FMU for
its next run) and the temporary folders left at the end (targets: flat memory, none leaked
after close, none left), and the drift: the steady sine
response of the last minute against that of the second minute (a deterministic exact
integration repeats itself), and the last short run against the first (bit for bit).
Linux (reads /proc/self/statm). Run:

    .venv/bin/python benchmarks/soak.py [--hours 1] [--short-runs 300] [--coupling taylor2]
"""

from __future__ import annotations

import argparse
import gc
import math
import os
import tempfile
import time
from pathlib import Path

import numpy as np

REPOSITORY = Path(__file__).resolve().parent.parent
SSP = REPOSITORY / "fmus" / "ActiveSuspension.ssp"
CONFIGURATION = "thesis-ch4-optimised"
OMEGA = 8.0  # rad/s, near the body mode
ROAD = {"road.profile": "sine", "road.height": 0.02, "road.frequency": OMEGA, "road.time": 0.0}


def resident_mb() -> float:
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def live_instances() -> int:
    from cosim.runtime.instance import FmuInstance

    gc.collect()
    return sum(1 for o in gc.get_objects() if isinstance(o, FmuInstance) and o._alive)


def temporary_folders() -> set[str]:
    return {p.name for p in Path(tempfile.gettempdir()).glob("suspension_ssp_*")}


def sine_fit(result, begin: float, end: float) -> complex:
    """Complex amplitude of body.z at OMEGA over [begin, end] s."""
    t = result["time"]
    keep = (t >= begin) & (t <= end)
    basis = np.column_stack([np.sin(OMEGA * t[keep]), np.cos(OMEGA * t[keep]), np.ones(keep.sum())])
    (a, b, _), *_ = np.linalg.lstsq(basis, result["plant.body.z"][keep], rcond=None)
    return complex(a, b)


def main() -> None:
    from cosim import load_system, simulate

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hours", type=float, default=1.0, help="simulated road of the long run")
    parser.add_argument("--short-runs", type=int, default=300, help="runs of 0.5 s after it")
    parser.add_argument("--coupling", default="taylor2")
    arguments = parser.parse_args()
    stop = 3600.0 * arguments.hours
    folders_before = temporary_folders()

    with load_system(SSP) as system:
        simulate(system, CONFIGURATION, ROAD, stop_time=0.5, coupling=arguments.coupling)  # warm-up: imports
        baseline = resident_mb()
        samples = [(0.0, baseline)]
        every = round(min(600.0, stop / 6) / 1e-3)

        def sample(done: int, total: int) -> None:
            if done % every == 0:
                samples.append((done * 1e-3, resident_mb()))
                print(f"  t = {done * 1e-3 / 60:5.0f} min  resident {samples[-1][1]:7.1f} MB", flush=True)

        print(f"long run: {stop:g} s of road at 1 ms ({arguments.coupling}), every 0.1 s recorded", flush=True)
        start = time.perf_counter()
        long = simulate(system, CONFIGURATION, ROAD, stop_time=stop, coupling=arguments.coupling,
                        output_interval=0.1, progress=sample)
        wall = time.perf_counter() - start
        window = min(60.0, stop / 4)  # the second minute, after the start-up transient has gone
        early, late = sine_fit(long, window, 2 * window), sine_fit(long, stop - window, stop)
        del long
        after_long = resident_mb()

        print(f"\n{arguments.short_runs} short runs of 0.5 s", flush=True)
        first = simulate(system, CONFIGURATION, ROAD, stop_time=0.5, coupling=arguments.coupling)
        before_short = resident_mb()
        for n in range(arguments.short_runs):
            last = simulate(system, CONFIGURATION, ROAD, stop_time=0.5, coupling=arguments.coupling)
            if (n + 1) % 100 == 0:
                print(f"  {n + 1:4d} runs  resident {resident_mb():7.1f} MB", flush=True)
        after_short = resident_mb()
        kept = live_instances()  # the system keeps one instance per FMU for the next run
    alive_after_close = live_instances()
    leftover = temporary_folders() - folders_before

    drift = abs(late - early) / abs(early)
    identical = np.array_equal(first.data, last.data)
    print(f"\nlong run: {stop / 3600:g} h of road in {wall:.0f} s ({wall / stop * 1e6 / 1000:.1f} us per step, "
          f"{stop / wall:.1f} x real time)")
    print(f"  resident memory: {baseline:.1f} MB before, {max(m for _, m in samples):.1f} MB at most during, "
          f"{after_long:.1f} MB after; growth over the run {samples[-1][1] - samples[min(1, len(samples) - 1)][1]:+.2f} MB "
          f"(from the first sample after the start, when the result array is allocated)")
    print(f"  drift of the steady response, last minute against the second: {drift:.2e} "
          f"(|X2| {abs(early) * 1000:.6f} -> {abs(late) * 1000:.6f} mm, phase "
          f"{math.degrees(np.angle(late / early)):+.2e} deg)")
    print(f"short runs: resident {before_short:.1f} -> {after_short:.1f} MB "
          f"({(after_short - before_short) * 1024 / arguments.short_runs:+.2f} kB per run); "
          f"last run {'identical to' if identical else 'DIFFERS from'} the first")
    print(f"FMU instances alive: {kept} kept by the open system for its next run, {alive_after_close} after it "
          f"closed; temporary folders left: {len(leftover)}")


if __name__ == "__main__":
    main()
