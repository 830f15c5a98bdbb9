"""Thesis ch. V on the built FMUs: the step study's accuracy, and the shipped ch. V
configurations checked as optima of their criteria (the searches themselves take minutes:
``suspension optimise-ch5``)."""

from __future__ import annotations

import numpy as np
import pytest

from fmu_runtime.declarations import INCH
from cosim.analysis.chapter5 import asymmetric_overrides, cancellation_gains, limits, simulate_step
from cosim.analysis.defaults import ASYMMETRIC, CANCELLATION, CANCELLATION_DIP, CH5_BASE, CH5_STEP
from reference import hybrid_step


@pytest.mark.parametrize("configuration", [CH5_BASE, ASYMMETRIC, CANCELLATION])
@pytest.mark.parametrize("inches", [4, -4])
def test_step_study_j_matches_the_hybrid_reference(system, configuration_parameters, configuration, inches):
    """J at the study's step against the located hybrid monolithic solution (lift-off,
    asymmetric gains, force limits): at most 0.084 % measured at 1 ms with the default
    coupling; the limit is 0.2 %."""
    run = simulate_step(system, configuration, inches * INCH)
    time = np.linspace(0.0, 3.0, 300001)
    parameters = {**configuration_parameters[configuration], "plant.tire.liftoff": True}
    reference = hybrid_step(parameters, inches * INCH, 0.1, time)
    expected = np.trapezoid(reference["body.a"] ** 2, time)
    assert run.metrics.integral_square_body_acceleration == pytest.approx(expected, rel=0.002)
    airborne = np.trapezoid(1.0 - reference["tire.contact"], time)
    assert run.metrics.airborne_time == pytest.approx(airborne, abs=2 * CH5_STEP + 0.02 * airborne)


def _sum_j(system, gains) -> float:
    return sum(simulate_step(system, CH5_BASE, s * 4 * INCH, overrides=asymmetric_overrides(*gains))
               .metrics.integral_square_body_acceleration for s in (1, -1))


def test_shipped_asymmetric_gains_are_a_local_optimum(system, configuration_parameters):
    """J(+4 in) + J(-4 in) of thesis-ch5-asymmetric: lower than the symmetric actuator's by
    more than 3 %, and not lowered by moving either gain 2 % (a search stopped early, or
    gains copied wrongly into the SSP, would fail)."""
    p = configuration_parameters[ASYMMETRIC]
    assert p["plant.tire.liftoff"] is True
    gains = (p["actuator.gain_negative"], p["actuator.gain_positive"])
    optimum = _sum_j(system, gains)
    symmetric = _sum_j(system, (p["actuator.gain"], p["actuator.gain"]))
    assert optimum < 0.97 * symmetric
    for index in (0, 1):
        for factor in (0.98, 1.02):
            moved = list(gains)
            moved[index] *= factor
            assert _sum_j(system, moved) > optimum * (1 - 1e-4), (index, factor)


def test_cancellation_configurations_cancel_spring_and_damper(configuration_parameters):
    p = configuration_parameters[CANCELLATION]
    for name, value in cancellation_gains(configuration_parameters[CH5_BASE]).items():
        assert p[name] == pytest.approx(value, rel=1e-12)
    assert p["actuator.force_max"] > 0 > p["actuator.force_min"]


def test_dip_limit_is_a_local_optimum_and_holds_the_spring(system, configuration_parameters):
    """The dip's F_max minimises the body-displacement ISE of a -3 in step (2 % either way is
    worse), and once the car has settled the actuator carries the static spring force,
    K2 (x1 - x2) + F = 0 within 5 % of F (at 3 s the body still creeps: cancellation leaves it
    no stiffness of its own, so any position is an equilibrium)."""
    p = configuration_parameters[CANCELLATION_DIP]
    gains = cancellation_gains(p)

    def run(force_max):
        return simulate_step(system, CH5_BASE, -3 * INCH, overrides={**gains, **limits(force_max, 0.0)})

    best = run(p["actuator.force_max"])
    for factor in (0.98, 1.02):
        assert run(p["actuator.force_max"] * factor).body_displacement_ise > best.body_displacement_ise
    result = best.result
    spring = p["plant.spring.stiffness"] * (result["plant.wheel.z"][-1] - result["plant.body.z"][-1])
    force = result["actuator.force"][-1]
    assert 0.0 < force <= p["actuator.force_max"]
    assert spring + force == pytest.approx(0.0, abs=0.05 * force)
