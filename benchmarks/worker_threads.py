"""Whether threads of one process run cases faster: what a Dask worker with several threads does.

The same runs (thesis-ch4-optimised, 1 ms, --stop-time s each) one after another in one thread, then
in --threads threads of the same process at once, interleaved, the best of --repeat. Every FMU of a
run is Python in this process and holds its GIL, so threads are expected to give nothing: the
printed speed-up is (one after another) / (in threads), 1.0 for no gain. Studies stay correct on a
worker of any number of threads (tests/test_cluster.py); this says whether to start workers with
``--nthreads 1`` and one process per core instead (docs/sweeps.md).
Run:  .venv/bin/python benchmarks/worker_threads.py [--threads 2 4] [--stop-time 3] [--repeat 3]
"""

from __future__ import annotations

import argparse
import threading
import time
from pathlib import Path

from cosim import load_system, simulate

SSP = Path(__file__).resolve().parent.parent / "fmus" / "ActiveSuspension.ssp"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, nargs="+", default=[2, 4], help="thread counts to try")
    parser.add_argument("--stop-time", type=float, default=3.0, help="simulated seconds per run")
    parser.add_argument("--repeat", type=int, default=3, help="interleaved repetitions; the best is shown")
    options = parser.parse_args()
    with load_system(SSP) as system:
        def one() -> None:
            simulate(system, "thesis-ch4-optimised", stop_time=options.stop_time)

        for count in options.threads:
            for _ in range(count):  # each thread's FMUs made before the timing (the pool keeps them)
                one()
            warm = [threading.Thread(target=one) for _ in range(count)]
            [thread.start() for thread in warm]
            [thread.join() for thread in warm]
            serial = threaded = float("inf")
            for _ in range(options.repeat):
                start = time.perf_counter()
                for _ in range(count):
                    one()
                serial = min(serial, time.perf_counter() - start)
                threads = [threading.Thread(target=one) for _ in range(count)]
                start = time.perf_counter()
                [thread.start() for thread in threads]
                [thread.join() for thread in threads]
                threaded = min(threaded, time.perf_counter() - start)
            print(f"{count} runs of {options.stop_time:g} s: one after another {serial:.3f} s, in {count} threads "
                  f"{threaded:.3f} s: speed-up {serial / threaded:.2f}")


if __name__ == "__main__":
    main()
