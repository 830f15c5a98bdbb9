"""The co-simulated system (built FMUs, SSP, master) against independent references."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim import simulate
from reference import closed_loop_matrices, monolithic_step, passive_body_response

STEP = {"road.profile": "step", "road.height": 0.1016, "road.time": 0.1}


def _relative_error(result, reference, name):
    return np.max(np.abs(result[f"plant.{name}"] - reference[name])) / np.max(np.abs(reference[name]))


def test_passive_step_matches_the_monolithic_reference(system, configuration_parameters):
    """Held inputs are exact for the passive car: within 0.1 % of the peak at 1 ms."""
    result = simulate(system, "passive", STEP, stop_time=3.0, step_size=1e-3)
    reference = monolithic_step(configuration_parameters["passive"], 0.1016, 0.1, result["time"])
    for name in ("body.z", "body.a"):
        assert _relative_error(result, reference, name) < 1e-3, name


def _sine_amplitude_ratio(system, configuration, omega, height=0.01, periods=4, settle=6.0, step_size=1e-3):
    """|X2/X0| from a co-simulated sine road: least-squares fit over whole periods after settling."""
    period = 2 * math.pi / omega
    stop = step_size * math.ceil((settle + periods * period) / step_size)
    result = simulate(system, configuration, {"road.profile": "sine", "road.height": height, "road.time": 0.0,
                                              "road.frequency": omega}, stop_time=stop, step_size=step_size)
    time, body = result["time"], result["plant.body.z"]
    window = time >= stop - periods * period
    basis = np.column_stack([np.sin(omega * time[window]), np.cos(omega * time[window]), np.ones(window.sum())])
    (a, b, _), *_ = np.linalg.lstsq(basis, body[window], rcond=None)
    return math.hypot(a, b) / height


@pytest.mark.parametrize("configuration", ["passive", "thesis-ch4-initial"])
def test_invariant_point(system, configuration_parameters, configuration):
    """At w = sqrt(K1/M1), |X2/X0| = M1/M2 (-20 dB) whatever acts between the masses (eq. 4.44)."""
    p = configuration_parameters[configuration]
    omega = math.sqrt(p["plant.tire.stiffness"] / p["plant.wheel.mass"])
    ratio = _sine_amplitude_ratio(system, configuration, omega)
    expected = p["plant.wheel.mass"] / p["plant.body.mass"]
    print(f"\n{configuration}: w = {omega:.3f} rad/s, |X2/X0| = {20 * math.log10(ratio):.4f} dB "
          f"(M1/M2 = {20 * math.log10(expected):.4f} dB)")
    assert 20 * math.log10(ratio / expected) == pytest.approx(0.0, abs=0.2)


@pytest.mark.parametrize("omega", [1.0, 8.0, 30.0])
def test_passive_sine_matches_eq_2_4(system, configuration_parameters, omega):
    p = configuration_parameters["passive"]
    ratio = _sine_amplitude_ratio(system, "passive", omega, periods=2 if omega < 2 else 4)
    analytic = float(passive_body_response(p, [omega])[0])
    print(f"\npassive w = {omega} rad/s: co-simulated {20 * math.log10(ratio):.4f} dB, "
          f"eq. 2.4 {20 * math.log10(analytic):.4f} dB")
    assert 20 * math.log10(ratio / analytic) == pytest.approx(0.0, abs=0.1)


def test_closed_loop_poles_match_eq_4_21(configuration_parameters):
    """The SI parameter set of thesis-ch4-initial, wired by SPEC's sign conventions, has the
    poles and zeros of eq. 4.21 with the thesis's numbers (thesis units)."""
    tau, c1, c2, c3, c4, c5, c6 = 0.005, 50.0, -0.5, -185.0, 0.0, -80.0, 970.0
    denominator = [40 * tau, 40 + 2992 * tau + 20 * c2 - 2 * c4, 2992 + 22 * c1 + 243740 * tau + 20 * c3 - 2 * c5,
                   243740 + 1452480 * tau - 22 * c6 - 10680 * c4, 1452480 + 10680 * c1 + 14631600 * tau - 10680 * c5,
                   14631600 - 10680 * c6]
    numerator = [136 * tau + c2, 136 + 1370 * tau + c1 + c3, 1370 - c6]
    a, b = closed_loop_matrices(configuration_parameters["thesis-ch4-initial"])
    poles = np.sort_complex(np.linalg.eigvals(a))
    assert np.allclose(poles, np.sort_complex(np.roots(denominator)), rtol=1e-6)
    body = np.array([0, 0, 1.0, 0, 0])
    for omega in (0.5, 8.0, 73.0, 300.0):
        s = 1j * omega
        co_simulated = body @ np.linalg.solve(s * np.eye(5) - a, b[:, 0])
        thesis = 10680 * np.polyval(numerator, s) / np.polyval(denominator, s)
        assert co_simulated == pytest.approx(thesis, rel=1e-6), omega
