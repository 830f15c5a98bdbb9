"""How the co-simulated frequency response approaches the analytic one as the step shrinks.

Prints, per configuration and communication step, the largest |difference| in dB between
co-simulated (sine dwell on the built FMUs) and analytic |X2/X0| and |X1/X0| at the given
frequencies (default: 30, 50, 70 and 100 rad/s, where the coupling error is largest below
100 rad/s), and the wall time. The table of the frequency-response default step (docs/thesis.md)
comes from this script.

    .venv/bin/python benchmarks/frequency_response_step.py \
        --configuration thesis-ch4-optimised thesis-ch4-stage4 --steps 1e-3 5e-4 2.5e-4 1e-4 5e-5
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from cosim.analysis.frequency_response import measure

REPOSITORY = Path(__file__).resolve().parent.parent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ssp", default=str(REPOSITORY / "fmus" / "ActiveSuspension.ssp"))
    parser.add_argument("--configuration", nargs="+", default=["thesis-ch4-optimised", "thesis-ch4-stage4"])
    parser.add_argument("--steps", nargs="+", type=float, default=[1e-3, 5e-4, 2.5e-4, 1e-4, 5e-5])
    parser.add_argument("--omega", nargs="+", type=float, default=[30.0, 50.0, 70.0, 100.0])
    arguments = parser.parse_args()
    print(f"{'configuration':24s} {'step [ms]':>10s} {'max |diff| [dB]':>16s} {'wall [s]':>9s}")
    for configuration in arguments.configuration:
        for step in arguments.steps:
            start = time.perf_counter()
            response = measure(Path(arguments.ssp), configuration, omega=arguments.omega, step_size=step,
                               progress=False)
            print(f"{configuration:24s} {step * 1000:10.3g} {response.max_difference_db():16.3f} "
                  f"{time.perf_counter() - start:9.1f}", flush=True)


if __name__ == "__main__":
    main()
