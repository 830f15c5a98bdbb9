"""The coupling-accuracy cases of issue 9, shared by tests/test_coupling.py and
benchmarks/coupling_accuracy.py: every shipped configuration on its road step, the ch. V
ones (lift-off, asymmetric gains, force limits) at +-3 in and +-4 in, against the
monolithic reference of tests/reference.py."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reference import hybrid_step, hydraulic_step

INCH = 0.0254
STOP_TIME = 1.5  # s: the step at 0.1 s and the transient after it
QUANTITIES = ("body.a", "wheel.a")
CH5_HEIGHTS = (4 * INCH, -4 * INCH, 3 * INCH, -3 * INCH)


@dataclass(frozen=True)
class Case:
    configuration: str
    height: float  # m, the road step

    @property
    def label(self) -> str:
        return f"{self.configuration} {self.height / INCH:+.0f} in"


def cases(system) -> list[Case]:
    """Every shipped configuration on a road step: its own step; ch. V configurations at +-3 and +-4 in.
    (The configurations beyond the thesis run a random road; tests/test_beyond.py checks their
    co-simulation against the linear loop.)"""
    from cosim.runtime.parameters import parameter_values

    found = []
    for configuration in system.configurations:
        if parameter_values(system, configuration)["road.profile"] != "step":
            continue
        heights = CH5_HEIGHTS if "ch5" in configuration else (parameter_values(system, configuration)["road.height"],)
        found += [Case(configuration, height) for height in heights]
    return found


def reference(system, case: Case, times: np.ndarray) -> dict[str, np.ndarray]:
    """The monolithic solution of ``case`` at ``times``."""
    from cosim.runtime.parameters import parameter_values

    p = {**parameter_values(system, case.configuration), "road.height": case.height}
    solve = hydraulic_step if "hydraulic" in case.configuration else hybrid_step
    return solve(p, case.height, p["road.time"], times)


def errors(result, expected: dict[str, np.ndarray]) -> dict[str, float]:
    """Largest deviation over the run as a share of the reference's peak, per quantity."""
    return {q: float(np.max(np.abs(result[f"plant.{q}"] - expected[q])) / np.max(np.abs(expected[q])))
            for q in QUANTITIES}
