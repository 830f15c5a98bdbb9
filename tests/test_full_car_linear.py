"""The whole car's linear loop (cosim.analysis.full_car_linear), which ``describe`` and the report's
modes table use, against independent references:

- its closed loop of the thesis's law at each corner against the one written out from the car's
  energies and SPEC's equations in tests/test_full_car.py (which the co-simulated frequency
  responses are checked against);
- with I_y = m a b and identical left and right corners, its poles contain every pole of the quarter
  car's loop (cosim.analysis.linear, written separately) of a front and of a rear corner: a
  left-right symmetric motion of the decoupled car is two quarter cars;
- every shipped full-car configuration is stable, and the passive car's three slowest oscillating
  modes are heave, pitch and roll.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from cosim.analysis.full_car_linear import FullCarLinearModel
from cosim.analysis.linear import LinearModel, LinearParameters, corner_loop
from cosim.export.full_car import full_car_configurations
from plant.full_car import FullCarParameters
from conftest import REPOSITORY
from test_full_car import closed_loop, decoupled_parameters

POLES = 1e-9  # relative


def test_the_loop_of_the_thesis_law_at_each_corner_is_the_one_written_from_the_energies(system):
    """The analysis's A and B against tests/test_full_car.closed_loop, within 1e-9 of their largest entry."""
    from cosim import parameter_values

    model = FullCarLinearModel.of(system, "full-car-thesis-ch4-optimised")
    a, b = closed_loop(FullCarParameters(), parameter_values(system, "full-car-thesis-ch4-optimised"))
    assert np.max(np.abs(model.a - a)) <= POLES * np.max(np.abs(a))
    assert np.max(np.abs(model.b - b)) <= POLES * np.max(np.abs(b))


@pytest.mark.parametrize("configuration", ["thesis-ch4-optimised", "skyhook-comfort"])
def test_a_decoupled_cars_poles_hold_those_of_its_front_and_rear_quarter_cars(system, configuration):
    """Each corner the quarter-car configuration's actuator and law, the car decoupled: every pole
    of the quarter car's loop with body mass m b / (2 L) and m a / (2 L) is a pole of the full car."""
    from cosim import parameter_values

    values = parameter_values(system, configuration)
    models = system.for_configuration(configuration).models()
    corner = corner_loop(values, models)
    car = decoupled_parameters()
    model = FullCarLinearModel.closed(car, [corner] * 4)
    poles = model.poles()
    scale = np.max(np.abs(poles))
    quarter = LinearModel.from_values(values, models).parameters
    for i, front in ((0, True), (2, False)):
        station = dataclasses.replace(
            quarter, body_mass=float(car.body_shares()[i]),
            wheel_mass=car.front_wheel_mass if front else car.rear_wheel_mass,
            spring=car.front_spring_stiffness if front else car.rear_spring_stiffness,
            damper=car.front_damper_damping if front else car.rear_damper_damping,
            tire=car.front_tire_stiffness if front else car.rear_tire_stiffness)
        for pole in np.linalg.eigvals(LinearModel.from_parameters(station).a):
            assert np.min(np.abs(poles - pole)) <= POLES * scale, (configuration, front, pole)


@pytest.mark.parametrize("configuration", list(full_car_configurations(REPOSITORY / "ssp")))
def test_every_shipped_full_car_loop_is_stable(system, configuration):
    model = FullCarLinearModel.of(system, configuration)
    assert np.max(model.poles().real) < 0
    assert sum(2 if m["oscillates"] else 1 for m in model.modes()) == 18


def test_the_passive_cars_slowest_swinging_modes_are_heave_pitch_and_roll(system):
    """In full-car-passive the three slowest complex modes are the body's, ordered heave, pitch and roll
    (with a = 1.011 m and b = 1.803 m and the same springs front and rear, heave and pitch share
    their energy; roll alone), then four wheel hops near sqrt((K1 + K2) / M1)."""
    model = FullCarLinearModel.of(system, "full-car-passive")
    modes = [m for m in model.modes() if m["oscillates"]]
    # the passive car's actuators (no law, no C1) keep their own poles at -1/tau
    lags = [m for m in model.modes() if not m["oscillates"]]
    assert [m["mode"] for m in lags] == ["actuator lag"] * 4
    assert all(abs(m["natural_frequency"] * tau - 1) < 1e-9 for m, tau in zip(lags, model.time_constants))
    assert [m["mode"] for m in modes[:3]] == ["heave", "pitch", "roll"]
    assert modes[2]["shares"]["roll"] > 0.99
    p = FullCarParameters()
    hop = np.sqrt((p.front_tire_stiffness + p.front_spring_stiffness) / p.front_wheel_mass)
    assert len(modes) == 7 and all("wheel hop" in m["mode"] for m in modes[3:])
    assert all(abs(m["natural_frequency"] / hop - 1) < 0.1 for m in modes[3:])


def test_describe_names_the_whole_cars_modes(built, capsys):
    from cosim.cli import main

    assert main(["describe", "--configuration", "full-car-hydraulic"]) == 0
    text = capsys.readouterr().out
    assert "18 states" in text and "roll" in text and "wheel hop" in text and "Ikenaga" in text


def test_frequency_response_of_a_full_car_configuration_follows_its_linear_loop(built, tmp_path, capsys):
    """``suspension frequency-response`` on full-car-passive: heave and pitch on tracks in phase, roll in
    anti-phase, within 0.01 dB of the whole car's linear loop (the issue's bound), written as CSV."""
    import csv

    from cosim.cli import main

    assert main(["frequency-response", "--configuration", "full-car-passive", "--points", "3", "--max", "50",
                 "--workers", "1", "--out-dir", str(tmp_path)]) == 0
    stated = float(capsys.readouterr().out.rsplit("within ", 1)[1].split(" dB")[0])
    assert stated < 0.01
    with open(tmp_path / "frequency_response_full-car-passive.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 3
    for row in rows:
        for motion in ("heave.z in-phase", "pitch.angle in-phase", "roll.angle anti-phase"):
            assert abs(float(row[f"cosim {motion} [dB]"]) - float(row[f"analytic {motion} [dB]"])) < 0.01
    assert (tmp_path / "frequency_response_full_car.png").is_file()
