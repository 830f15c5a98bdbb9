"""The cores' polynomial inputs and derivative outputs, against scipy's ODE solvers.

Over a step an input with input derivatives set is u + r s + q s^2 / 2. Each core's step
must be the exact solution for such inputs, and its der() outputs the exact time
derivatives, since the taylor couplings rest on both.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from actuator.hydraulic_actuator import HydraulicActuator, HydraulicActuatorParameters
from actuator.linear_actuator import LinearActuator, LinearActuatorParameters
from plant.quarter_car import QuarterCar, QuarterCarParameters

STATE = [0.01, 0.2, -0.01, 0.1]


def _quadratic(value, rates):
    return lambda t: value + t * (rates[0] + 0.5 * t * rates[1])


def _plant_rhs(p: QuarterCarParameters, road, force, liftoff: bool):
    """SPEC section 1, written out: x = [x1, x1', x2, x2']."""
    weight = (p.wheel_mass + p.body_mass) * p.gravity

    def rhs(t, x):
        x1, v1, x2, v2 = x
        suspension = p.spring_stiffness * (x1 - x2) + p.damper_damping * (v1 - v2)
        tire = p.tire_stiffness * (road(t) - x1)
        if liftoff:
            tire = max(tire, -weight)
        return [v1, (tire - suspension - force(t)) / p.wheel_mass, v2, (suspension + force(t)) / p.body_mass]
    return rhs


@pytest.mark.parametrize("liftoff", [False, True])
def test_plant_step_is_exact_for_quadratic_inputs(liftoff):
    """With lift-off, the road falls away fast enough that the wheel leaves it inside the step."""
    p = QuarterCarParameters(tire_liftoff=liftoff)
    road_rates, force_rates = ((-30.0, -2e4), (2e4, -3e6)) if liftoff else ((0.3, -40.0), (2e4, -3e6))
    road, force = _quadratic(0.02, road_rates), _quadratic(100.0, force_rates)
    car = QuarterCar(p)
    car.state = STATE
    car.step(0.02, 100.0, 3e-3, road_rates, force_rates)
    expected = solve_ivp(_plant_rhs(p, road, force, liftoff), (0.0, 3e-3), STATE, method="DOP853", rtol=1e-12,
                         atol=1e-14, max_step=2e-5).y[:, -1]
    assert car.state == pytest.approx(expected, rel=1e-8, abs=1e-11)
    if liftoff:
        assert not car.contact


def test_plant_derivative_outputs_are_the_derivatives_of_its_accelerations():
    """der(body.a) etc. against central differences along the exact trajectory."""
    p = QuarterCarParameters()
    road_rates, force_rates = (0.3, -40.0), (2e4, -3e6)
    road, force = _quadratic(0.02, road_rates), _quadratic(100.0, force_rates)
    rhs = _plant_rhs(p, road, force, False)
    dense = solve_ivp(rhs, (-1e-3, 1e-3), STATE, method="DOP853", rtol=1e-13, atol=1e-15, dense_output=True).sol
    start = dense(0.0)

    def accelerations(t):
        derivative = rhs(t, dense(t))
        return np.array([derivative[1], derivative[3], derivative[3] - derivative[1]])

    car = QuarterCar(p)
    car.state = start
    out = car.outputs(0.02, 100.0, road_rates, force_rates)
    first = (accelerations(1e-5) - accelerations(-1e-5)) / 2e-5
    second = (accelerations(3e-5) - 2 * accelerations(0.0) + accelerations(-3e-5)) / 3e-5 ** 2
    assert [out["der(wheel.a)"], out["der(body.a)"], out["der(der(suspension.velocity))"]] == pytest.approx(
        first, rel=1e-6)
    assert [out["der(der(wheel.a))"], out["der(der(body.a))"]] == pytest.approx(second[:2], rel=1e-5)
    assert out["der(suspension.velocity)"] == pytest.approx(accelerations(0.0)[2], rel=1e-12)


@pytest.mark.parametrize("asymmetric", [False, True])
def test_linear_actuator_step_is_exact_for_quadratic_inputs(asymmetric):
    """Random quadratic inputs that cross the force limits and (asymmetric) the zero of the
    current, against the saturated lag integrated in small steps."""
    p = LinearActuatorParameters(time_constant=0.0012, damping=1225.0, gain=1.6e6,
                                 gain_positive=3e6 if asymmetric else 0.0, gain_negative=1.8e6 if asymmetric else 0.0,
                                 force_max=2000.0, force_min=-1500.0)

    def reference(force, current, velocity, h):
        def rhs(t, f):
            i = current(t)
            target = -p.damping * velocity(t) + p.gain_for(i) * i
            resting = (f[0] >= p.force_max and target > p.force_max) or (f[0] <= p.force_min and target < p.force_min)
            return [0.0 if resting else (target - f[0]) / p.time_constant]
        end = solve_ivp(rhs, (0.0, h), [force], method="RK45", rtol=1e-12, atol=1e-9, max_step=h / 3000).y[0, -1]
        return min(max(end, p.force_min), p.force_max)

    rng = np.random.default_rng(11)
    saturated = 0
    for _ in range(25):
        force = rng.uniform(p.force_min, p.force_max)
        i = (rng.normal(0, 1e-3), rng.normal(0, 1.0), rng.normal(0, 2e3))
        y = (rng.normal(0, 0.5), rng.normal(0, 50.0), rng.normal(0, 2e4))
        actuator = LinearActuator(p)
        actuator.force = force
        actuator.step(i[0], y[0], 1e-3, i[1:], y[1:])
        assert actuator.force == pytest.approx(reference(force, _quadratic(i[0], i[1:]), _quadratic(y[0], y[1:]),
                                                         1e-3), abs=1e-5)
        saturated += actuator.force in (p.force_max, p.force_min)
    assert saturated >= 3  # the limits were exercised


def test_linear_actuator_derivative_outputs():
    p = LinearActuatorParameters(time_constant=0.0012, damping=1225.0, force_max=2000.0)
    actuator = LinearActuator(p)
    actuator.force = 500.0
    out = actuator.outputs(1e-3, 0.2, (0.5, 0.0), (10.0, 0.0))
    target, target_rate = p.gain * 1e-3 - p.damping * 0.2, p.gain * 0.5 - p.damping * 10.0
    assert out["der(force)"] == pytest.approx((target - 500.0) / p.time_constant, rel=1e-14)
    assert out["der(der(force))"] == pytest.approx((target_rate - out["der(force)"]) / p.time_constant, rel=1e-14)
    actuator.force = 2000.0  # resting on the limit while the target pushes beyond it
    assert actuator.outputs(0.01, 0.0, (0.5, 0.0), (0.0, 0.0))["der(force)"] == 0.0


def test_hydraulic_force_derivatives_are_those_of_its_trajectory():
    """der(force), der(der(force)) against differences of the force along a finely stepped
    trajectory with the same quadratic inputs (Richardson-extrapolated)."""
    current, current_rates, velocity, velocity_rates = 2e-3, (0.5, -300.0), 0.3, (20.0, 1000.0)

    def force(t: float) -> float:
        actuator = HydraulicActuator(HydraulicActuatorParameters(max_step=1e-7))
        actuator.pressures = (9e6, 5e6)
        if t > 0:
            actuator.step(current, velocity, t, current_rates, velocity_rates)
        return actuator.outputs()["force"]

    actuator = HydraulicActuator(HydraulicActuatorParameters())
    actuator.pressures = (9e6, 5e6)
    out = actuator.outputs(current, velocity, current_rates, velocity_rates)
    forces = {k: force(k * 1e-6) for k in range(5)}

    def slope(h):  # one-sided, second order
        return (-3 * forces[0] + 4 * forces[h] - forces[2 * h]) / (2e-6 * h)

    def curvature(h):  # one-sided, first order
        return (forces[0] - 2 * forces[h] + forces[2 * h]) / (1e-6 * h) ** 2

    assert out["der(force)"] == pytest.approx((4 * slope(1) - slope(2)) / 3, rel=1e-4)
    assert out["der(der(force))"] == pytest.approx(2 * curvature(1) - curvature(2), rel=2e-2)
