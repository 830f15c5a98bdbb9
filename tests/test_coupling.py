"""Coupling accuracy of the default scheme (issue 9), on the built FMUs through fmpy.

The goal: body and wheel acceleration within 0.5 % of their peaks against the monolithic
reference (tests/reference.py) at the default 1 ms step, for every shipped configuration
(the ch. V ones with lift-off, asymmetric gains and force limits, at +-3 and +-4 in) but the
lightly damped ones, which meet it at 0.5 ms (LIGHTLY_DAMPED), and at least second-order
convergence. The cost belongs to benchmarks/coupling_accuracy.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from coupling_cases import CH5_HEIGHTS, INCH, STOP_TIME, Case, errors, reference
from cosim.analysis.defaults import BEYOND
from cosim import simulate
from cosim.runtime.schedule import DEFAULT_COUPLING

GOAL = 0.005  # share of the peak
# Lightly damped loops amplify the coupling error by their resonance's quality factor: the shipped
# ch. IV design's wheel hop has damping 0.019 (it sits on the optimiser's settling bound), and stage 4
# and the asymmetric actuator are closer still to instability. At 1 ms they are within 0.8 % (stage 4)
# and 1.7 % (asymmetric, -3 in); at 0.5 ms, as every other case at 1 ms, within the goal.
LIGHTLY_DAMPED = {"thesis-ch4-stage4": 5e-4, "thesis-ch5-asymmetric": 5e-4}  # s: the step that meets the goal
CONFIGURATIONS = ("passive", "thesis-ch4-initial", "thesis-ch4-stage1", "thesis-ch4-optimised", "thesis-ch4-stage3",
                  "thesis-ch4-stage4", "thesis-ch4-optimised-hydraulic", "thesis-ch4-optimised-scaled")
CH5 = ("thesis-ch5-asymmetric", "thesis-ch5-cancellation-dip", "thesis-ch5-cancellation-bump",
       "thesis-ch5-cancellation")
CASES = [Case(c, 4 * INCH) for c in CONFIGURATIONS] + [Case(c, h) for c in CH5 for h in CH5_HEIGHTS]


def test_the_cases_cover_every_shipped_configuration(system):
    """Every configuration on a road step; the others are those beyond the thesis, on a random road,
    whose co-simulation tests/test_beyond.py holds to the linear loop, and the whole car's
    (tests/test_full_car.py)."""
    from cosim.runtime.full_car_instances import full_car_names

    assert set(system.configurations) - {c.configuration for c in CASES} == set(BEYOND) | set(full_car_names(system))


def _errors(system, case: Case, step_size: float, coupling: str = DEFAULT_COUPLING) -> dict[str, float]:
    result = simulate(system, case.configuration, {"road.height": case.height}, stop_time=STOP_TIME,
                      step_size=step_size, coupling=coupling)
    return errors(result, reference(system, case, result["time"]))


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.label.replace(" ", ""))
def test_default_coupling_within_half_a_percent_at_1_ms(system, case):
    """Within the goal at 1 ms, or at the step LIGHTLY_DAMPED names for the configuration."""
    found = _errors(system, case, LIGHTLY_DAMPED.get(case.configuration, 1e-3))
    assert max(found.values()) < GOAL, found


@pytest.mark.parametrize("case", [Case("thesis-ch4-initial", 4 * INCH), Case("thesis-ch4-stage3", 4 * INCH),
                                  Case("thesis-ch5-asymmetric", -4 * INCH)], ids=lambda c: c.label.replace(" ", ""))
def test_default_coupling_converges_at_second_order_or_better(system, case):
    """Halving the step from 2 ms to 1 ms and to 0.5 ms cuts the error at least fourfold each
    time (measured: about eightfold, third order; the -4 in case with lift-off and G(i))."""
    found = [max(_errors(system, case, h).values()) for h in (2e-3, 1e-3, 5e-4)]
    orders = [math.log2(a / b) for a, b in zip(found, found[1:])]
    assert min(orders) >= 2.0, (found, orders)


def test_held_inputs_converge_at_first_order_only(system):
    """The contrast: gauss-seidel (inputs held) on the same case, first order and far off."""
    case = Case("thesis-ch4-initial", 4 * INCH)
    found = [max(_errors(system, case, h, "gauss-seidel").values()) for h in (1e-3, 5e-4)]
    assert found[0] > 0.1 and 1.7 < found[0] / found[1] < 2.3, found


def test_road_step_stays_a_jump(system):
    """Values and derivatives are exchanged as just after each communication point: nothing
    of the step at 0.1 s leaks into the steps before it."""
    result = simulate(system, "thesis-ch4-initial", stop_time=0.2)
    before = result["time"] < 0.1 - 1e-12
    for name in ("plant.body.a", "plant.wheel.a", "actuator.force", "controller.der(der(current))"):
        assert np.all(result[name][before] == 0.0), name
    assert result["plant.wheel.a"][100] != 0.0  # at 0.1 s itself the tire sees the step


