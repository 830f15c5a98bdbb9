"""Work against precision of every way to couple the FMUs, for the quarter car and the whole car.

Runs cosim.analysis.work_precision for both vehicles (held inputs at 1, 0.1 and 0.01 ms; libcosim's
ECCO at its tolerances; this master and the system FMU at 1 and 0.5 ms; against this master at
0.01 ms), prints each vehicle's table and what ECCO's points say, and draws the figure (error
against cost per simulated second, log-log, one panel per vehicle) into --out.

Run:  .venv/bin/python benchmarks/work_precision.py [--stop-time 0.5] [--out out/work_precision.png]
      [--vehicle quarter-car --vehicle full-car]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPOSITORY = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPOSITORY))

from cosim.analysis.work_precision import VEHICLES, ecco_sentence, points_table, work_precision  # noqa: E402
from cosim.report.plots import save_figure  # noqa: E402
from cosim.report.work_precision import plot_work_precision  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop-time", type=float, default=0.5, help="simulated seconds of each run [s]")
    parser.add_argument("--out", type=Path, default=REPOSITORY / "out" / "work_precision.png", help="the figure")
    parser.add_argument("--vehicle", action="append", choices=list(VEHICLES), help="a vehicle (default: both)")
    arguments = parser.parse_args()
    studies = []
    for vehicle in arguments.vehicle or list(VEHICLES):
        study = work_precision(REPOSITORY / "fmus" / "ActiveSuspension.ssp", vehicle, arguments.stop_time,
                               report=lambda line: print(line, file=sys.stderr, flush=True))
        studies.append(study)
        print(f"\n{VEHICLES[vehicle].label}, {study.configuration}, {arguments.stop_time:g} s:\n")
        print("\n".join(points_table(study.points)))
        print(f"\n{ecco_sentence(study.points)}", flush=True)
    arguments.out.parent.mkdir(parents=True, exist_ok=True)
    save_figure(plot_work_precision(studies), arguments.out)
    print(f"\nwrote {arguments.out}")


if __name__ == "__main__":
    main()
