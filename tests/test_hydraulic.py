"""The hydraulic actuator (thesis ch. III): linearisation, saturation, orifice law, the swap."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from conftest import FMUS, SSP, run_cli

from actuator.hydraulic_actuator import HydraulicActuator, HydraulicActuatorParameters
from actuator.hydraulic_sizing import THESIS_CH4, size
from cosim import simulate
from cosim.errors import ParameterError

SIZED = size(**THESIS_CH4)


def _harmonic(parameters, kind: str, frequency: float, amplitude: float, step: float = 2e-5) -> complex:
    """Force per unit input at ``frequency`` [Hz] under a sine current or stroke velocity (core)."""
    actuator, omega = HydraulicActuator(parameters), 2 * math.pi * frequency
    tau = parameters.linearised()["time_constant"]
    settle, window = 10 * tau + 2 / frequency, 3 / frequency
    count = int(round((settle + window) / step))
    time, force = (np.arange(count) + 1) * step, np.empty(count)
    for k in range(count):
        value = amplitude * math.sin(omega * (k + 0.5) * step)  # the input held over each step
        actuator.step(value if kind == "current" else 0.0, value if kind == "stroke" else 0.0, step)
        force[k] = actuator.outputs()["force"]
    keep = time >= settle
    basis = np.column_stack([np.sin(omega * time[keep]), np.cos(omega * time[keep]), np.ones(keep.sum())])
    (a, b, _), *_ = np.linalg.lstsq(basis, force[keep], rcond=None)
    return complex(a, b) / amplitude


def test_sizing_reproduces_the_linear_actuator_and_the_shipped_defaults():
    linear = SIZED.parameters.linearised()
    for name, target in THESIS_CH4.items():
        assert linear[name] == pytest.approx(target, rel=1e-12), name
    defaults = HydraulicActuatorParameters()
    for field in ("chamber_volume", "port_width", "underlap", "ram_area", "supply_pressure", "solenoid_gain"):
        assert getattr(SIZED.parameters, field) == pytest.approx(getattr(defaults, field), rel=1e-12), field


@pytest.mark.parametrize("frequency", [1.0, 10.0, 30.0, 100.0])
def test_small_signal_response_follows_the_linear_model(frequency):
    """At 10 % of rated current (and of rated flow as stroke velocity), force within 5 % of
    G / (tau s + 1) and -C1 / (tau s + 1) up to 100 Hz."""
    p = SIZED.parameters
    linear = p.linearised()
    lag = 1 + 1j * 2 * math.pi * frequency * linear["time_constant"]
    current = _harmonic(p, "current", frequency, 0.1 * SIZED.rated_current)
    assert abs(current / (linear["gain"] / lag) - 1) < 0.05
    stroke_speed = 0.1 * linear["flow_gain"] * p.spool_travel / p.ram_area
    stroke = _harmonic(p, "stroke", frequency, stroke_speed)
    assert abs(stroke / (-linear["damping"] / lag) - 1) < 0.05


def test_force_saturates_at_ram_area_times_supply_pressure():
    p = SIZED.parameters
    limit = p.ram_area * (p.supply_pressure - p.return_pressure)
    for sign in (1.0, -1.0):
        actuator = HydraulicActuator(p)
        forces = []
        for _ in range(400):
            actuator.step(sign * SIZED.rated_current, 0.0, 1e-3)
            forces.append(actuator.outputs()["force"])
        assert sign * forces[-1] == pytest.approx(limit, rel=1e-3)
        assert max(abs(f) for f in forces) <= limit * (1 + 1e-3)  # ROS2 may overshoot a hair


def test_gain_under_a_load_pressure_bias_follows_the_orifice_law():
    """Beyond the underlap only the two opening edges pass flow: q = Cd w (U + |x|) sqrt((dPs -+ PL) / rho).
    The thesis's 710/415 lb/mA asymmetry is the gain ratio at a load-pressure bias near half the supply."""
    p = SIZED.parameters
    actuator = HydraulicActuator(p)
    drop, centre = p.supply_pressure - p.return_pressure, 0.5 * (p.supply_pressure + p.return_pressure)
    ratio = 710.0 / 415.0
    bias = -drop * (ratio ** 2 - 1) / (ratio ** 2 + 1)  # from ratio = sqrt((dPs - PL) / (dPs + PL))
    assert bias / drop == pytest.approx(-0.49, abs=0.01)  # "about half the supply pressure"
    pressure_a, pressure_b = centre + bias / 2, centre - bias / 2

    def load_flow(spool):
        (q1, q2, _, _), _ = actuator.valve_flows(spool, pressure_a, pressure_b)
        return q1 - q2

    x = p.spool_travel
    assert load_flow(x) / -load_flow(-x) == pytest.approx(ratio, rel=1e-3)
    assert load_flow(x) == pytest.approx(p.discharge_coefficient * p.port_width * (p.underlap + x)
                                         * math.sqrt((drop - bias) / p.density), rel=1e-6)


def test_pressures_never_fall_below_zero_absolute():
    """A fast extension with the valve centred drains chamber A: it cavitates at zero, not below."""
    actuator = HydraulicActuator(SIZED.parameters)
    lowest = math.inf
    for _ in range(200):
        actuator.step(0.0, 40.0, 1e-3)
        lowest = min(lowest, *actuator.pressures)
    assert lowest == 0.0


def test_invalid_pressures_are_named():
    with pytest.raises(ParameterError, match="pressure.return = 20000000.0: expected a pressure below pressure.supply"):
        replace(HydraulicActuatorParameters(), return_pressure=2e7)


def test_hydraulic_fmu_small_signal_through_fmpy(built):
    """The built FMU alone under fmpy: a 10 Hz current at 10 % of rated current gives G / (tau s + 1)."""
    from fmpy import simulate_fmu

    p, frequency = SIZED.parameters, 10.0
    omega, amplitude = 2 * math.pi * frequency, 0.1 * SIZED.rated_current
    time = np.arange(0, 0.4 + 1e-9, 1e-4)
    signal = np.array(list(zip(time, amplitude * np.sin(omega * time), np.zeros_like(time))),
                      dtype=[("time", float), ("current", float), ("stroke.velocity", float)])
    result = simulate_fmu(str(FMUS / "HydraulicActuator.fmu"), fmi_type="CoSimulation", stop_time=0.4,
                          step_size=1e-4, output_interval=1e-4, input=signal, output=["force"])
    keep = result["time"] >= 0.2
    t = result["time"][keep]
    basis = np.column_stack([np.sin(omega * t), np.cos(omega * t), np.ones_like(t)])
    (a, b, _), *_ = np.linalg.lstsq(basis, result["force"][keep], rcond=None)
    linear = p.linearised()
    expected = linear["gain"] / (1 + 1j * omega * linear["time_constant"])
    assert abs(complex(a, b) / amplitude / expected - 1) < 0.05


def test_system_with_the_hydraulic_actuator_follows_the_linear_one_for_small_steps(system):
    """A 5 mm road step: thesis-ch4-optimised-hydraulic within 2 % of thesis-ch4-optimised."""
    road = {"road.height": 0.005}
    hydraulic = simulate(system, "thesis-ch4-optimised-hydraulic", road, stop_time=1.0, step_size=1e-3)
    linear = simulate(system, "thesis-ch4-optimised", road, stop_time=1.0, step_size=1e-3)
    assert "actuator.pressure" in hydraulic.columns and "actuator.pressure" not in linear.columns
    for name in ("plant.body.z", "plant.body.a", "plant.suspension.deflection", "actuator.force"):
        difference = np.max(np.abs(hydraulic[name] - linear[name])) / np.max(np.abs(linear[name]))
        assert difference < 0.02, (name, difference)


def test_size_actuator_cli(built, tmp_path):
    completed = run_cli("size-actuator", "--write", str(tmp_path), cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    assert "tau = 1.2 ms, C1 = 1225.89 N s/m, G = 1.60136e+06 N/A" in completed.stdout
    assert "quiescent hydraulic power" in completed.stdout
    written = tmp_path / "thesis-ch4-optimised-hydraulic"
    assert sorted(p.name for p in written.iterdir()) == ["actuator.ssv", "controller.ssv", "plant.ssv", "road.ssv"]
    shipped = SSP.parent.parent / "ssp" / "parameters" / "thesis-ch4-optimised-hydraulic" / "actuator.ssv"
    assert (written / "actuator.ssv").read_text() == shipped.read_text()
    bad = run_cli("size-actuator", "--solenoid-gain", "0.1", cwd=tmp_path)
    assert bad.returncode == 2 and "solenoid_gain = 0.1: expected 0.00508 to 0.02032 m/A" in bad.stderr


def test_a_broken_variant_ssd_is_reported_by_name(built, tmp_path):
    from conftest import edited_ssp

    from cosim import load_system
    from cosim.errors import ConfigurationError

    broken = edited_ssp(tmp_path / "broken.ssp", {"thesis-ch4-optimised-hydraulic.ssd":
                                                  lambda text: text.replace("HydraulicActuator.fmu", "Missing.fmu")})
    with pytest.raises(ConfigurationError, match="thesis-ch4-optimised-hydraulic.ssd: component 'actuator': "
                                                 "its FMU 'resources/Missing.fmu' is not in the archive"):
        load_system(broken)
