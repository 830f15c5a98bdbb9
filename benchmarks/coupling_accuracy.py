"""Coupling accuracy against cost: every coupling scheme, configuration and step size.

For each case (every shipped configuration on its road step; the ch. V configurations at
+-3 in and +-4 in, with lift-off, asymmetric gains and force limits) and each scheme and
communication step, the largest error of body and wheel acceleration over the run as a
share of its peak, against the monolithic reference of tests/reference.py (the whole loop
as one ODE, DOP853 or Radau at tight tolerance, hybrid modes located as events). The cost
of each scheme is counted (FMI calls per step) and timed (wall time per step, the fastest
of ``--repeat`` runs of thesis-ch4-optimised over 3 s), all in this one run. Prints the
table, writes it as CSV and plots worst error against cost. Run:

    .venv/bin/python benchmarks/coupling_accuracy.py [--steps 0.002 0.001 0.0005 0.00025] [--out-dir out]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

REPOSITORY = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPOSITORY / "tests"))


def timing(system, couplings, steps, repeat: int) -> dict[tuple[str, float], float]:
    """Wall time per communication step [s], the fastest of ``repeat`` runs."""
    from cosim.runtime.master import simulate

    found = {}
    for step in steps:
        for coupling in couplings:
            runs = []
            for _ in range(repeat):
                start = time.perf_counter()
                simulate(system, "thesis-ch4-optimised", stop_time=3.0, step_size=step, coupling=coupling)
                runs.append(time.perf_counter() - start)
            found[(coupling, step)] = min(runs) / round(3.0 / step)
    return found


def main() -> None:
    from cosim import load_system
    from cosim.runtime.master import simulate
    from cosim.runtime.schedule import COUPLINGS, DEFAULT_COUPLING, fmi_calls_per_step
    from coupling_cases import QUANTITIES, STOP_TIME, cases, errors, reference

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ssp", default=str(REPOSITORY / "fmus" / "ActiveSuspension.ssp"))
    parser.add_argument("--steps", nargs="+", type=float, default=[2e-3, 1e-3, 5e-4, 2.5e-4],
                        help="communication steps in s, each a multiple of the last (default: %(default)s)")
    parser.add_argument("--couplings", nargs="+", choices=COUPLINGS, default=list(COUPLINGS))
    parser.add_argument("--repeat", type=int, default=3, help="timed runs of each, the fastest counts")
    parser.add_argument("--out-dir", default="out", help="folder for coupling_accuracy.csv/.png")
    arguments = parser.parse_args()
    steps = sorted(arguments.steps, reverse=True)
    finest = steps[-1]
    out = Path(arguments.out_dir)
    out.mkdir(parents=True, exist_ok=True)

    rows = []  # (case, coupling, step, body.a error, wheel.a error)
    with load_system(arguments.ssp) as system:
        all_cases = cases(system)
        for number, case in enumerate(all_cases, 1):
            fine = np.arange(round(STOP_TIME / finest) + 1) * finest
            expected = reference(system, case, fine)
            print(f"[{number}/{len(all_cases)}] {case.label}", file=sys.stderr, flush=True)
            for step in steps:
                stride = round(step / finest)
                on_grid = {q: v[::stride] for q, v in expected.items()}
                for coupling in arguments.couplings:
                    result = simulate(system, case.configuration, {"road.height": case.height}, stop_time=STOP_TIME,
                                      step_size=step, coupling=coupling)
                    found = errors(result, on_grid)
                    rows.append((case.label, coupling, step, *(found[q] for q in QUANTITIES)))
        calls = {c: fmi_calls_per_step(system, c) for c in arguments.couplings}
        wall = timing(system, arguments.couplings, steps, arguments.repeat)

    with open(out / "coupling_accuracy.csv", "w") as handle:
        handle.write("case,coupling,step_size,body_a_error,wheel_a_error\n")
        for label, coupling, step, body, wheel in rows:
            handle.write(f"{label},{coupling},{step!r},{body!r},{wheel!r}\n")

    print("\nLargest error over the run, share of the peak (%), per case; columns: step in ms, scheme\n")
    header = f"{'case':40s}" + "".join(f" {c[:12]:>13s}" for c in arguments.couplings)
    for step in steps:
        print(f"step {step * 1e3:g} ms: body.a / wheel.a")
        print(header)
        for label in dict.fromkeys(r[0] for r in rows):
            cells = {r[1]: r for r in rows if r[0] == label and r[2] == step}
            print(f"{label:40s}" + "".join(f" {100 * cells[c][3]:6.3f}/{100 * cells[c][4]:6.3f}"
                                           for c in arguments.couplings))
        print()

    print("Worst case over all cases, order of convergence from the next larger step, and cost")
    print(f"{'scheme':14s} {'step ms':>8s} {'body.a %':>9s} {'wheel.a %':>9s} {'order':>6s} {'calls':>6s} "
          f"{'us/step':>8s} {'x jacobi':>8s} {'x g-s':>7s}")
    worst = {}
    for coupling in arguments.couplings:
        previous, previous_step = None, None  # the worst errors at the next larger step
        for step in steps:
            values = [max(r[3] for r in rows if r[1] == coupling and r[2] == step),
                      max(r[4] for r in rows if r[1] == coupling and r[2] == step)]
            worst[(coupling, step)] = values
            order = (math.log(max(previous) / max(values)) / math.log(previous_step / step)
                     if previous else float("nan"))
            ratios = [wall[(coupling, step)] / wall[(base, step)] if (base, step) in wall else float("nan")
                      for base in ("jacobi", "gauss-seidel")]
            marker = "  <- default" if coupling == DEFAULT_COUPLING and math.isclose(step, 1e-3) else ""
            print(f"{coupling:14s} {step * 1e3:8.3g} {100 * values[0]:9.3f} {100 * values[1]:9.3f} {order:6.2f} "
                  f"{calls[coupling]:6d} {wall[(coupling, step)] * 1e6:8.1f} {ratios[0]:8.2f} {ratios[1]:7.2f}{marker}")
            previous, previous_step = values, step

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, (left, right) = plt.subplots(1, 2, figsize=(11, 4.5))
    for coupling in arguments.couplings:
        cost = [wall[(coupling, s)] / s for s in steps]  # wall seconds per simulated second
        error = [100 * max(worst[(coupling, s)]) for s in steps]
        left.loglog(cost, error, "o-", label=coupling)
        for s, x, y in zip(steps, cost, error):
            left.annotate(f"{s * 1e3:g} ms", (x, y), textcoords="offset points", xytext=(4, 4), fontsize=7)
        right.loglog([s * 1e3 for s in steps], error, "o-", label=coupling)
    for axis in (left, right):
        axis.axhline(0.5, color="grey", linestyle="--", linewidth=0.8)
        axis.set_ylabel("worst body/wheel acceleration error [% of peak]")
        axis.grid(True, which="both", alpha=0.3)
        axis.legend()
    left.set_xlabel("cost [wall s per simulated s]")
    left.set_title("Error against cost")
    right.set_xlabel("communication step [ms]")
    right.set_title("Convergence")
    figure.suptitle(f"Coupling accuracy over {len(all_cases)} cases (dashed: the 0.5 % goal)")
    figure.tight_layout()
    figure.savefig(out / "coupling_accuracy.png", dpi=120)
    print(f"\nwrote {out / 'coupling_accuracy.csv'} and {out / 'coupling_accuracy.png'}")


if __name__ == "__main__":
    main()
