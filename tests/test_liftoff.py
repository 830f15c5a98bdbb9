"""Tire lift-off (thesis ch. V, SPEC section 1) and the actuator's nonlinearities, on the built FMUs.

References: the hybrid monolithic solution of tests/reference.py (scipy's event location
on the whole loop), and physical invariants of the airborne station.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fmu_runtime.declarations import INCH
from reference import hybrid_step
from test_fmus import Driven

LIFTOFF = {"plant.tire.liftoff": True}


def _road(height: float) -> dict:
    return {"road.profile": "step", "road.height": height, "road.time": 0.1, **LIFTOFF}


@pytest.mark.parametrize("step_size", [1e-3, 6.25e-4, 2.5e-4])
@pytest.mark.parametrize("inches", [-4, -3, 4])
def test_passive_liftoff_matches_the_located_hybrid_reference(system, configuration_parameters, inches, step_size):
    """The issue's limit is 1 % of the peaks at the default 1 ms; the plant is exact for held
    inputs with the contact changes located inside the step, so the passive car (no coupling)
    must agree to 1e-8 of the peaks at any step size: results do not depend on where the
    communication points fall."""
    from cosim import simulate

    road = _road(inches * INCH)
    result = simulate(system, "passive", road, 1.0, step_size)
    reference = hybrid_step({**configuration_parameters["passive"], **road}, inches * INCH, 0.1, result["time"])
    for name in ("body.a", "wheel.a", "body.z", "wheel.z"):
        error = np.max(np.abs(result[f"plant.{name}"] - reference[name])) / np.max(np.abs(reference[name]))
        assert error < 1e-8, (name, error)
    assert np.array_equal(result["plant.tire.contact"], reference["tire.contact"])
    if inches < 0:
        assert not result["plant.tire.contact"].all()


def test_the_airborne_station_falls_at_g(system, configuration_parameters):
    """While the wheel is airborne only gravity acts on the station: in coordinates from
    static equilibrium, M1 x1'' + M2 x2'' = -(M1 + M2) g, whatever the actuator does."""
    from cosim import simulate

    p = configuration_parameters["thesis-ch4-optimised"]
    result = simulate(system, "thesis-ch4-optimised", _road(-4 * INCH), 1.0, 1e-3)
    airborne = result["plant.tire.contact"] == 0.0
    assert airborne.sum() > 20
    m1, m2 = p["plant.wheel.mass"], p["plant.body.mass"]
    centre = (m1 * result["plant.wheel.a"] + m2 * result["plant.body.a"]) / (m1 + m2)
    assert np.allclose(centre[airborne], -p["plant.gravity"], rtol=1e-9)
    assert np.allclose(result["plant.tire.force"][airborne], -(m1 + m2) * p["plant.gravity"], rtol=1e-12)
    assert np.any(result["actuator.force"][airborne] != 0.0)


def test_contact_change_inside_one_long_step(built, tmp_path, configuration_parameters):
    """One 80 ms step of the plant FMU alone crosses lift-off: the located event gives the
    hybrid solution at the end of the step (no communication point near the event)."""
    p = configuration_parameters["passive"]
    plant = Driven("QuarterCar", tmp_path, "plant", booleans={"tire.liftoff": True})
    try:
        plant.set(road__z=-3 * INCH, actuator__force=0.0)
        assert plant.get("tire.contact") == [0.0]  # the road dropped away under the tire
        plant.fmu.doStep(0.0, 0.08)
        reference = hybrid_step({**p, **LIFTOFF}, -3 * INCH, 0.0, np.array([0.0, 0.08]))
        assert plant.get("wheel.z", "body.z") == pytest.approx([reference["wheel.z"][-1], reference["body.z"][-1]],
                                                               rel=1e-9)
        assert plant.get("tire.contact") == [reference["tire.contact"][-1]] == [1.0]  # landed inside the step
    finally:
        plant.close()


def test_without_liftoff_the_tire_pulls(system):
    """The default linear tire (ch. II-IV) never leaves the road."""
    from cosim import simulate

    result = simulate(system, "passive", {"road.profile": "step", "road.height": -4 * INCH, "road.time": 0.1}, 0.5)
    assert result["plant.tire.contact"].all()
    assert result["plant.tire.force"].min() < -1.5 * 321 * 9.81  # pulls harder than the car weighs


def test_actuator_fmu_gains_and_limits_by_hand(built, tmp_path):
    """Asymmetric gains and force limits of LinearActuator.fmu, step by step against
    F(t + h) = u + (F(t) - u) exp(-h / tau), u = G(i) i, clipped to [F_min, F_max]."""
    parameters = {"time_constant": 0.002, "damping": 0.0, "gain": 1e6, "gain_positive": 2e6, "gain_negative": 5e5,
                  "force_max": 1500.0, "force_min": -800.0}
    actuator = Driven("LinearActuator", tmp_path, "actuator", parameters)
    decay, force = math.exp(-1e-3 / 0.002), 0.0
    try:
        currents = [0.001] * 10 + [-0.001] * 3 + [-0.004] * 10 + [0.0005] * 2
        for k, current in enumerate(currents):
            actuator.set(current=current, stroke__velocity=0.0)
            actuator.fmu.doStep(k * 1e-3, 1e-3)
            target = (2e6 if current >= 0 else 5e5) * current
            force = min(max(target + (force - target) * decay, -800.0), 1500.0)
            assert actuator.get("force") == pytest.approx([force], rel=1e-12)
        assert force == pytest.approx(1000.0 + (-800.0 - 1000.0) * decay ** 2)  # left -800 at once: no wind-up
    finally:
        actuator.close()
