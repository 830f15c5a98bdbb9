"""Property tests (issue 8, hypothesis): random valid parameter sets and road inputs never
crash an FMU, keep the energy of a passive system bounded, and keep the FMUs and their
model cores in agreement. Every example runs the built FMUs through fmpy."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from actuator.linear_actuator import LinearActuator, LinearActuatorParameters
from cosim import simulate
from plant.quarter_car import OUTPUT_NAMES, QuarterCar, QuarterCarParameters
from conftest import assert_within_peak
from test_fmus import Driven

SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def _positive(low: float, high: float):
    """Log-uniform over [low, high]: valid values across orders of magnitude."""
    return st.floats(np.log(low), np.log(high)).map(np.exp)


PLANT = st.fixed_dictionaries({
    "plant.body.mass": _positive(50.0, 2000.0), "plant.wheel.mass": _positive(5.0, 200.0),
    "plant.spring.stiffness": _positive(2e3, 2e5), "plant.damper.damping": _positive(50.0, 2e4),
    "plant.tire.stiffness": _positive(2e4, 2e6), "plant.tire.liftoff": st.booleans(),
})
ROAD = st.one_of(
    st.fixed_dictionaries({"road.profile": st.just("step"), "road.height": st.floats(-0.15, 0.15),
                           "road.time": st.floats(0.0, 0.2)}),
    st.fixed_dictionaries({"road.profile": st.just("sine"), "road.height": st.floats(-0.1, 0.1),
                           "road.frequency": st.floats(0.1, 300.0), "road.time": st.floats(0.0, 0.2)}))


def _energy(result, p: dict) -> np.ndarray:
    """Kinetic and spring energy of the passive station [J], the tire's as long as it touches."""
    x1, v1, x2, v2 = (result[f"plant.{n}"] for n in ("wheel.z", "wheel.v", "body.z", "body.v"))
    x0 = result["road.z"]
    return (0.5 * p["plant.wheel.mass"] * v1**2 + 0.5 * p["plant.body.mass"] * v2**2
            + 0.5 * p["plant.spring.stiffness"] * (x2 - x1) ** 2 + 0.5 * p["plant.tire.stiffness"] * (x0 - x1) ** 2)


@SETTINGS
@given(plant=PLANT, road=ROAD)
def test_random_valid_systems_run_to_the_end_with_finite_outputs(system, plant, road):
    result = simulate(system, "thesis-ch4-optimised", {**plant, **road}, stop_time=0.4)
    assert result["time"][-1] == np.float64(0.4) or abs(result["time"][-1] - 0.4) < 1e-12
    assert np.all(np.isfinite(result.data))


@SETTINGS
@given(plant=PLANT.map(lambda p: {**p, "plant.tire.liftoff": False}), height=st.floats(-0.15, 0.15),
       step_time=st.sampled_from([0.0, 0.05, 0.1]))
def test_a_passive_station_never_gains_energy_after_a_road_step(system, plant, height, step_time):
    """After the road has stepped it is still: the damper only takes energy out, so the
    energy of the spring-mass system never rises (to rounding) and ends below its start."""
    result = simulate(system, "passive", {**plant, "road.profile": "step", "road.height": height,
                                          "road.time": step_time}, stop_time=1.0)
    energy = _energy(result, plant)[round(step_time / 1e-3):]
    scale = max(energy[0], 1e-12)
    assert np.all(np.diff(energy) <= 1e-9 * scale), np.max(np.diff(energy)) / scale
    assert energy[-1] <= energy[0] * (1 + 1e-9)


@SETTINGS
@given(plant=PLANT, seed=st.integers(0, 2**31 - 1))
def test_the_plant_fmu_agrees_with_its_core(plant, seed):
    values = {k.partition(".")[2]: v for k, v in plant.items()}
    liftoff = values.pop("tire.liftoff")
    core = QuarterCar(QuarterCarParameters(body_mass=values["body.mass"], wheel_mass=values["wheel.mass"],
                                           spring_stiffness=values["spring.stiffness"],
                                           damper_damping=values["damper.damping"],
                                           tire_stiffness=values["tire.stiffness"], tire_liftoff=liftoff))
    rng = np.random.default_rng(seed)
    with tempfile.TemporaryDirectory() as folder:
        fmu = Driven("QuarterCar", Path(folder), "plant", values, booleans={"tire.liftoff": liftoff})
        visible = [n for n in OUTPUT_NAMES if not n.startswith("der(")]
        got, expected = [], []
        try:
            for k in range(60):
                road, force = rng.normal(0, 0.05), rng.normal(0, 2000.0)
                rates = (tuple(rng.normal(0, [1.0, 100.0])), tuple(rng.normal(0, [1e5, 1e7])))
                fmu.set(road__z=road, actuator__force=force)
                fmu.set_derivatives({("road.z", 1): rates[0][0], ("road.z", 2): rates[0][1],
                                     ("actuator.force", 1): rates[1][0], ("actuator.force", 2): rates[1][1]})
                outputs = core.outputs(road, force, *rates)
                got.append(fmu.get(*visible) + fmu.get_derivatives(("wheel.a", 1), ("body.a", 2)))
                expected.append([outputs[n] for n in (*visible, "der(wheel.a)", "der(der(body.a))")])
                fmu.fmu.doStep(k * 1e-3, 1e-3)
                core.step(road, force, 1e-3, *rates)
        finally:
            fmu.close()
    # to 1e-12 of each output's peak: in contact the FMU evaluates its outputs and steps as affine maps
    # in C (tests/test_output_map.py), whose sums round otherwise than the core's formulas; with a stiff
    # tire under a displaced wheel they cancel terms some thousand times the result
    assert_within_peak(np.array(got), np.array(expected), 1e-12, "QuarterCar",
                       [*visible, "der(wheel.a)", "der(der(body.a))"])


@SETTINGS
@given(tau=_positive(2e-4, 0.05), damping=_positive(1.0, 5e3), gains=st.tuples(_positive(1e5, 5e6), _positive(1e5, 5e6)),
       limit=_positive(100.0, 1e5), seed=st.integers(0, 2**31 - 1))
def test_the_actuator_fmu_agrees_with_its_core(tau, damping, gains, limit, seed):
    parameters = {"time_constant": tau, "damping": damping, "gain_positive": gains[0], "gain_negative": gains[1],
                  "force_max": limit, "force_min": -0.7 * limit}
    core = LinearActuator(LinearActuatorParameters(time_constant=tau, damping=damping, gain_positive=gains[0],
                                                   gain_negative=gains[1], force_max=limit, force_min=-0.7 * limit))
    rng = np.random.default_rng(seed)
    with tempfile.TemporaryDirectory() as folder:
        fmu = Driven("LinearActuator", Path(folder), "act", parameters)
        got, expected = [], []
        try:
            for k in range(60):
                current, velocity = rng.normal(0, 1e-3), rng.normal(0, 0.3)
                rates = (tuple(rng.normal(0, [1.0, 1e3])), tuple(rng.normal(0, [30.0, 3e4])))
                fmu.set(current=current, stroke__velocity=velocity)
                fmu.set_derivatives({("current", 1): rates[0][0], ("current", 2): rates[0][1],
                                     ("stroke.velocity", 1): rates[1][0], ("stroke.velocity", 2): rates[1][1]})
                fmu.fmu.doStep(k * 1e-3, 1e-3)
                core.step(current, velocity, 1e-3, *rates)
                got.append(fmu.get("force"))
                expected.append([core.force])
                assert -0.7 * limit <= core.force <= limit
        finally:
            fmu.close()
    # to 1e-12 of the force's peak: with one gain the FMU steps the lag inside its limits as an affine
    # map in C (tests/test_output_map.py), whose sums round otherwise than the core's closed form
    assert_within_peak(np.array(got), np.array(expected), 1e-12, "LinearActuator", ["force"])
