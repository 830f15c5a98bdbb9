"""How long ``suspension --help`` takes, against the interpreter's own start and fmpy's import.

Each command is started REPEAT times in a fresh process; the median wall time is printed,
so that the figures of one run can be compared with each other (the machines are shared
and noisy). The target is ``suspension --help`` under 0.4 s.

    .venv/bin/python benchmarks/cli_startup.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

SUSPENSION = Path(sys.executable).parent / "suspension"
COMMANDS = {
    "python -c pass": [sys.executable, "-c", "pass"],
    "python -c 'import fmpy'": [sys.executable, "-c", "import fmpy"],
    "python -c 'import cosim'": [sys.executable, "-c", "import cosim"],
    "suspension --help": [str(SUSPENSION), "--help"],
    "suspension simulate --help": [str(SUSPENSION), "simulate", "--help"],
}


def median_seconds(command: list[str], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run(command, stdout=subprocess.DEVNULL, check=True)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="runs per command (default: %(default)s)")
    arguments = parser.parse_args()
    print(f"{'command':32s} {'median of ' + str(arguments.repeat) + ' [s]':>16s}")
    for label, command in COMMANDS.items():
        print(f"{label:32s} {median_seconds(command, arguments.repeat):16.3f}")


if __name__ == "__main__":
    main()
