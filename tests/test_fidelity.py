"""The thesis-fidelity pass: both readings of eq. 4.43 and the one that ships, the fast
asymmetric-actuator map against the FMUs, the characteristics drawn through fmpy, and the
report's sentences of conclusion following their numbers."""

from __future__ import annotations

import numpy as np
import pytest

from cosim.analysis.asymmetric_map import Loop, map_cells, road_step_j
from cosim.analysis.chapter5 import asymmetric_overrides, simulate_step
from cosim.analysis.defaults import ASYMMETRIC, CANCELLATION, CANCELLATION_DIP, CH5_BASE, READINGS, SHIPPED_READING
from cosim.analysis.linear import REFERENCE_MODELS, LinearModel
from cosim.analysis.optimise import STAGES, optimise_stages, settles, stage_configuration
from cosim.report.asymmetric_map import conclusions
from cosim.report.chapter5 import judge
from actuator.hydraulic_actuator import HydraulicActuatorParameters
from cosim.analysis.actuator_sizing import HYDRAULIC_CONFIGURATION
from cosim.report.characteristics import CURRENT, RAMP, actuator_characteristic, centre_gradients, valve_curves
from cosim.report.document import agrees_with_thesis, step_overshoot, wheel_hop_rise
from cosim.report.hydraulic import agreement_lines
from cosim.runtime.parameters import resolve_parameters
from cosim.runtime.results import Result
from fmu_runtime.declarations import INCH, LBF_PER_MA, from_fmi_values

SCALED = stage_configuration(STAGES[1], "scaled")


@pytest.fixture(scope="module")
def models(system):
    return {name: LinearModel.of(system, name)
            for name in ("thesis-ch4-initial", "thesis-ch4-optimised", SCALED)}


def test_the_readings_have_unit_dc_gain_and_the_stated_zeros():
    """SPEC 5.7: both readings have DC gain 1; 'scaled' has zeros -2.66 and -1202 and a 15.7 %
    step overshoot, 'constant' complex zeros beyond 1000 rad/s and none."""
    assert tuple(REFERENCE_MODELS) == READINGS
    for reference in REFERENCE_MODELS.values():
        assert abs(reference.response([0.0])[0]) == pytest.approx(1.0, rel=1e-12)
    scaled = sorted(z.real for z in REFERENCE_MODELS["scaled"].zeros())
    assert scaled == pytest.approx([-1202.34, -2.6615], rel=1e-4)
    assert all(abs(z) > 1000 for z in REFERENCE_MODELS["constant"].zeros())
    assert step_overshoot("scaled") == pytest.approx(0.157, abs=0.002)
    assert step_overshoot("constant") < 1e-3


def test_the_scaled_configuration_is_the_optimiser_output(models):
    """thesis-ch4-optimised-scaled is stage 2 of the staged search against the scaled reading."""
    results = optimise_stages(models["thesis-ch4-initial"], stages=STAGES[:2], reading="scaled")
    shipped = models[SCALED].thesis_values()
    for name in STAGES[1].free:
        assert results[1].values[name] == pytest.approx(shipped[name], rel=1e-3), name


def test_the_shipped_reading_is_the_one_that_agrees_with_the_thesis(models):
    """Only the shipped reading's stage-2 design has C6 > 0 and a high wheel-hop peak; both
    designs settle within the horizon."""
    verdicts = {reading: agrees_with_thesis(models[stage_configuration(STAGES[1], reading)]) for reading in READINGS}
    assert verdicts == {reading: reading == SHIPPED_READING for reading in READINGS}
    assert all(settles(models[name]) for name in ("thesis-ch4-optimised", SCALED))
    rise = wheel_hop_rise(models["thesis-ch4-optimised"])
    assert rise[2] > 15.0 and 65 < rise[1] < 80


def test_a_verdict_follows_the_design(models):
    """Flip C6's sign, or damp the wheel hop away, and the design no longer agrees."""
    shipped = models["thesis-ch4-optimised"]
    assert agrees_with_thesis(shipped)
    assert not agrees_with_thesis(shipped.with_thesis_values(C6=-shipped.thesis_values()["C6"]))
    assert not agrees_with_thesis(shipped.with_thesis_values(C3=-100.0))


@pytest.mark.parametrize("gains", [(360.0, 360.0), (350.0, 372.0)])
@pytest.mark.parametrize("inches", [4, -4])
def test_the_fast_map_path_matches_the_fmus(system, configuration_parameters, gains, inches):
    """J of the vectorised hybrid ODE within 0.3 % of the co-simulated FMUs (lift-off on)."""
    values = configuration_parameters[CH5_BASE]
    g_neg, g_pos = (g * LBF_PER_MA for g in gains)
    fast = road_step_j(Loop.from_values(values), values["controller.gain.wheel_velocity"],
                           values["controller.gain.deflection"], g_neg, g_pos, inches * INCH)
    fmus = simulate_step(system, CH5_BASE, inches * INCH, overrides=asymmetric_overrides(g_neg, g_pos))
    assert float(fast) == pytest.approx(fmus.metrics.integral_square_body_acceleration, rel=0.003)


def test_a_map_cell_finds_no_worse_than_the_symmetric_actuator(configuration_parameters):
    """The search includes the symmetric actuator, so its best sum is at most that one's;
    the single-gain best is no better than the two-gain best."""
    values = configuration_parameters[CH5_BASE]
    (cell,) = map_cells(values, [(-150.0, 400.0)], refine=1)
    assert cell.stable and sum(cell.best_j) <= sum(cell.symmetric) * (1 + 1e-12)
    assert sum(cell.best_j) <= sum(cell.one_gain_j) * (1 + 1e-12)
    assert cell.bump_j <= cell.best_j[0] * (1 + 1e-12)


def test_analog_limits_bound_the_force_and_its_rate(configuration_parameters):
    """With the analog limits a +4 in step's J differs from the free one (the rate limit binds)."""
    values = configuration_parameters[CH5_BASE]
    loop = Loop.from_values(values)
    args = (values["controller.gain.wheel_velocity"], values["controller.gain.deflection"], loop.gain, loop.gain,
            4 * INCH)
    free = float(road_step_j(loop, *args))
    bounded = float(road_step_j(loop, *args, limits={"force": 1e9, "rate": 1e4}))
    assert np.isfinite(free) and np.isfinite(bounded) and abs(bounded / free - 1) > 0.01


def test_actuator_characteristic_through_fmpy(built, system):
    """The LinearActuator.fmu's static characteristic: slope G_pos above zero current, G_neg
    below (thesis-ch5-asymmetric), and the force held at the limits (cancellation). The force
    follows the ramp one time constant late, so it is compared with the characteristic there."""
    for name in (ASYMMETRIC, CANCELLATION, CANCELLATION_DIP):
        v = resolve_parameters(system, name)["actuator"]
        current, force = actuator_characteristic(built / "LinearActuator.fmu", v)
        keep = np.abs(current) > 1e-4
        current, force = current[keep][200:], force[keep][200:]
        g_pos, g_neg = v.get("gain_positive") or v["gain"], v.get("gain_negative") or v["gain"]
        late = current - 2 * CURRENT / RAMP * v["time_constant"]
        expected = np.clip(np.where(late > 0, g_pos, g_neg) * late, v.get("force_min", -1e12),
                           v.get("force_max", 1e12))
        np.testing.assert_allclose(force, expected, rtol=2e-3, atol=5e-3 * np.max(np.abs(expected)))


def test_valve_curves_through_fmpy_give_the_linearised_gradients(built, system):
    """Fig. 5 from the HydraulicActuator.fmu: Cx and Cp read off its pressure-flow curves at the
    centre (eqs. 3.3-3.4) within 1 % of the orifice law's linearisation; each curve falls with
    load pressure, and the centre curve passes through zero flow at zero pressure."""
    p = resolve_parameters(system, HYDRAULIC_CONFIGURATION)["actuator"]
    curves = valve_curves(built / "HydraulicActuator.fmu", p)
    cx, cp = centre_gradients(curves, p)
    linear = from_fmi_values(HydraulicActuatorParameters, p).linearised()
    assert cx == pytest.approx(linear["flow_gain"], rel=0.01)
    assert cp == pytest.approx(linear["pressure_coefficient"], rel=0.01)
    for pressure, flow in curves.values():
        order = np.argsort(pressure)
        assert np.all(np.diff(flow[order]) <= 1e-9)
    pressure, flow = curves[0.0]
    assert abs(np.interp(0.0, np.sort(pressure), flow[np.argsort(pressure)])) < 1e-3 * np.max(np.abs(flow))


def test_conclusions_follow_the_numbers():
    """A sentence of conclusion changes when the number it describes crosses its threshold."""
    summary = {"best_plus": -0.40, "best_minus": -0.2, "best_c3": -100.0, "best_c6": 400.0, "bump_plus": -0.45,
               "ratio_low": 0.9, "ratio_high": 1.1, "asymmetry": -0.01, "stable": 30, "cells": 49}
    text = " ".join(conclusions({"none": summary, "analog": summary}))
    assert "cuts J(+4 in) by 40% " in text and ", which reaches the thesis's" in text
    assert "not from treating the two current signs differently" in text and "never the thesis's 1.71" in text
    changed = {**summary, "best_plus": -0.20, "asymmetry": -0.25, "ratio_high": 1.8}
    text = " ".join(conclusions({"none": changed, "analog": changed}))
    assert "does not reach" in text and "matters in part of the map" in text and "reaching the thesis's 1.71" in text
    assert judge(52.0, 54.0).startswith("little different") and judge(269.0, 180.0).startswith("worse")
    assert judge(40.0, 54.0).startswith("better")


def test_hydraulic_agreement_follows_the_runs():
    """'The two actuators agree' only when J and the peak agree within 2 %."""
    time = np.linspace(0.0, 1.0, 101)

    def result(scale: float, force: float = 1000.0) -> Result:
        a = scale * np.sin(10 * time)
        columns = {"time": time, "plant.body.a": a, "plant.suspension.deflection": 0 * time,
                   "plant.tire.contact": 1 + 0 * time, "actuator.force": force * np.sin(10 * time)}
        return Result(list(columns), np.column_stack(list(columns.values())))

    def lines(scale: float, force: float = 1000.0) -> str:
        runs = {"thesis-ch4-optimised": result(1.0, force), "thesis-ch4-optimised-hydraulic": result(scale)}
        return agreement_lines({0.01: runs}, force_limit=2000.0)[0]

    assert "the two actuators agree" in lines(1.001)
    assert "lets more acceleration through within its force limit" in lines(1.2)
    assert "beyond the ram's limit" in lines(1.2, force=3000.0)
