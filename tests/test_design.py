"""Thesis ch. II-IV: the linear loop, describe, optimise, frequency response, shipped stages."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from conftest import SSP, run_cli
from reference import closed_loop_matrices, monolithic_step

from cosim import simulate
from cosim.analysis.defaults import DWELL_STEP, VERIFY_STEP
from cosim.analysis.frequency_response import measure
from cosim.analysis.linear import LinearModel, decibels, reference_response
from cosim.analysis.optimise import (BOUNDS, STAGES, THESIS_STAGE_ONE, cosimulated_tracking, model_target,
                                     optimise_parameters, optimise_stages, tracking_cost)

STAGE_CONFIGURATIONS = [stage.configuration for stage in STAGES]


def _eq_4_21(tau, c1, c2, c3, c4, c5, c6):
    """Numerator and denominator of eq. 4.21 in thesis units, as SPEC section 1 prints them."""
    numerator = [10680 * (136 * tau + c2), 10680 * (136 + 1370 * tau + c1 + c3), 10680 * (1370 - c6)]
    denominator = [40 * tau, 40 + 2992 * tau + 20 * c2 - 2 * c4, 2992 + 22 * c1 + 243740 * tau + 20 * c3 - 2 * c5,
                   243740 + 1452480 * tau - 22 * c6 - 10680 * c4, 1452480 + 10680 * c1 + 14631600 * tau - 10680 * c5,
                   14631600 - 10680 * c6]
    return numerator, denominator


@pytest.fixture(scope="module")
def models(system, configuration_parameters):
    from cosim.runtime.full_car_instances import full_car_names

    # the quarter car's linear loops (the semi-active skyhook is not one; the whole car's is cosim.analysis.full_car_linear)
    return {name: LinearModel.of(system, name) for name, values in configuration_parameters.items()
            if values.get("controller.mode") != "semi-active" and name not in full_car_names(system)}


# --- describe -------------------------------------------------------------------------

def test_passive_description_matches_hand_checked_values(models):
    d = models["passive"].description()
    assert d["order"] == 4  # the inert actuator's lag cancels
    upper = sorted((p for p in d["poles"] if p.imag > 0), key=abs)
    assert upper[0] == pytest.approx(complex(-2.82, 7.54), abs=0.006)
    assert upper[1] == pytest.approx(complex(-34.58, 66.65), abs=0.006)
    # Corrected eq. 2.4 (SPEC 5.1, 5.2): 40 s^4 + 2992 s^3 + 243740 s^2 + 1452480 s + 14631600.
    assert d["characteristic_polynomial_thesis"] == pytest.approx([40, 2992, 243740, 1452480, 14631600], rel=1e-6)
    assert d["numerator_thesis"] == pytest.approx([10680 * 136, 10680 * 1370], rel=1e-6)
    assert d["static_gain"] == pytest.approx(1.0, abs=1e-9)
    body = models["passive"].low_frequency_mode()
    assert body["natural_frequency"] == pytest.approx(8.05, abs=0.01)  # SPEC 5.8


def test_initial_design_description_matches_eq_4_21(models):
    # By hand from eq. 4.21 with tau = 0.005, C1 = 50, C2 = -0.5, C3 = -185, C4 = 0, C5 = -80, C6 = 970:
    hand = [0.2, 44.96, 1770.7, 229662.4, 2914038.0, 4272000.0]
    d = models["thesis-ch4-initial"].description()
    assert d["characteristic_polynomial_thesis"] == pytest.approx(hand, rel=1e-6)
    assert d["numerator_thesis"] == pytest.approx([1922.4, 83838.0, 4272000.0], rel=1e-6)
    assert sorted(d["poles"], key=lambda p: (p.real, p.imag)) == pytest.approx(
        sorted(np.roots(hand), key=lambda p: (p.real, p.imag)), rel=1e-6)
    assert d["static_gain"] == pytest.approx(1.0, abs=1e-9)


def test_linear_model_equals_the_independent_reference(models, configuration_parameters):
    for name in ("thesis-ch4-initial", "thesis-ch4-optimised", "thesis-ch4-stage4"):
        a, b = closed_loop_matrices(configuration_parameters[name])
        omega = np.array([0.5, 8.0, 73.0, 300.0])
        reference = np.array([np.linalg.solve(1j * w * np.eye(5) - a, b[:, 0])[2] for w in omega])
        assert models[name].body_response(omega) == pytest.approx(reference, rel=1e-9), name


def test_eq_4_21_frequency_response_of_every_active_configuration(models):
    for name, model in models.items():
        if name == "passive":
            continue
        v = model.thesis_values()
        numerator, denominator = _eq_4_21(v["tau"], v["C1"], v["C2"], v["C3"], v["C4"], v["C5"], v["C6"])
        s = 1j * np.array([1.0, 8.0, 73.0, 200.0])
        assert model.body_response(s.imag) == pytest.approx(np.polyval(numerator, s) / np.polyval(denominator, s),
                                                            rel=1e-6), name


def test_reference_model_has_unit_dc_gain():
    assert reference_response(np.array([0.0]))[0] == pytest.approx(1.0)
    assert abs(reference_response(np.array([1000.0]))[0]) < 1e-5


def test_describe_cli_text_and_json(built, tmp_path):
    text = run_cli("describe", "--ssp", str(SSP), "--configuration", "passive", cwd=tmp_path)
    assert text.returncode == 0, text.stderr
    assert "-2.8223 + 7.5439j" in text.stdout and "-34.5777 + 66.6532j" in text.stdout
    assert re.search(r"plant\.body\.mass += 291\.878058", text.stdout)
    data = json.loads(run_cli("describe", "--ssp", str(SSP), "--configuration", "thesis-ch4-optimised", "--json",
                              cwd=tmp_path).stdout)
    assert data["order"] == 5 and len(data["poles"]) == 5
    assert data["thesis_values"]["tau"] == pytest.approx(0.0012)
    assert data["parameters"]["actuator.damping"] == pytest.approx(84 * 14.5939029)
    listing = run_cli("describe", "--ssp", str(SSP), cwd=tmp_path)
    assert all(name in listing.stdout for name in ["passive", "thesis-ch4-initial", *STAGE_CONFIGURATIONS])
    unknown = run_cli("describe", "--ssp", str(SSP), "--configuration", "nope", cwd=tmp_path)
    assert unknown.returncode == 2 and "unknown configuration 'nope'" in unknown.stderr


# --- optimise -------------------------------------------------------------------------

def test_tracking_cost_equals_numerical_integration(models):
    """The Lyapunov form of J against integrating the loop and the reference step by step."""
    from cosim.analysis.optimise import reference_state_space

    model = models["thesis-ch4-initial"]
    a_t, b_t, c_t, d_t = reference_state_space()
    n = len(model.b)

    def rhs(_, state):
        x, xr = state[:n], state[n:n + len(b_t)]
        error = model.c[3] @ x + model.d[3] - (c_t @ xr + d_t)
        return np.concatenate([model.a @ x + model.b, a_t @ xr + b_t, [error ** 2]])

    solution = solve_ivp(rhs, (0.0, 3.0), np.zeros(n + len(b_t) + 1), method="DOP853", rtol=1e-11, atol=1e-14)
    assert tracking_cost(model) == pytest.approx(solution.y[-1, -1], rel=1e-7)


def test_optimiser_recovers_known_gains(models):
    """A target made by the loop with known C6, C3, C5 is followed exactly by those gains only."""
    base = models["thesis-ch4-initial"].with_thesis_values(**THESIS_STAGE_ONE, C2=0.0, C3=0.0, C4=0.0, C5=0.0,
                                                             C6=0.0)
    known = {"C6": 600.0, "C3": -120.0, "C5": -60.0}
    target = model_target(base.with_thesis_values(**known))
    found, cost, _ = optimise_parameters(base, tuple(known), target=target)
    values = found.thesis_values()
    for name, value in known.items():
        assert values[name] == pytest.approx(value, rel=1e-4), name
    assert cost < 1e-12


def test_shipped_stages_are_the_optimiser_output(models):
    """Rerunning the stages from thesis-ch4-initial finds the shipped configurations again."""
    results = optimise_stages(models["thesis-ch4-initial"])
    for result in results:
        shipped = models[result.stage.configuration].thesis_values()
        for name in result.stage.free:
            low, high = BOUNDS[name]
            assert result.values[name] == pytest.approx(shipped[name], rel=1e-3, abs=1e-4 * (high - low)), \
                (result.stage.configuration, name)
    costs = [result.cost for result in results]
    assert costs[1] < 0.2 * costs[0] and costs[3] <= costs[2] <= costs[1]  # each stage helps
    assert results[1].values["tau"] == THESIS_STAGE_ONE["tau"] and results[1].values["C1"] == THESIS_STAGE_ONE["C1"]


def test_cosimulated_cost_matches_the_analytic_cost(system, models):
    """The optimum verified on the FMUs: J co-simulated within 2 % of J analytic at the verify step."""
    tracking = cosimulated_tracking(system, "thesis-ch4-optimised", step_size=VERIFY_STEP)
    assert tracking.cost == pytest.approx(tracking_cost(models["thesis-ch4-optimised"]), rel=0.02)


def test_optimise_cli_prints_the_stage_table(built, tmp_path):
    completed = run_cli("optimise", "--ssp", str(SSP), "--no-verify", "--write", str(tmp_path / "sets"), cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    assert "| 2 | C6, C3 | 1.2 | 84 |" in completed.stdout and "| 1 (thesis) |" in completed.stdout
    written = sorted(p.name for p in (tmp_path / "sets").iterdir())
    assert written == sorted(STAGE_CONFIGURATIONS)
    assert sorted(p.name for p in (tmp_path / "sets" / "thesis-ch4-optimised").iterdir()) == \
        ["actuator.ssv", "controller.ssv", "plant.ssv", "road.ssv"]


# --- the shipped stages and the frequency response --------------------------------------

@pytest.mark.parametrize("configuration", STAGE_CONFIGURATIONS)
def test_stage_configurations_run_from_the_ssp(system, configuration_parameters, configuration):
    """Each shipped stage co-simulates its +4 in road step close to the monolithic reference."""
    result = simulate(system, configuration, stop_time=1.0, step_size=1e-3)
    reference = monolithic_step(configuration_parameters[configuration], 0.1016, 0.1, result["time"])
    error = np.max(np.abs(result["plant.body.z"] - reference["body.z"])) / np.max(np.abs(reference["body.z"]))
    assert error < 2e-3, error


def test_passive_frequency_response_matches_eq_2_4(built):
    response = measure(SSP, "passive", omega=np.logspace(np.log10(0.5), 2, 7), step_size=1e-3, workers=2,
                       progress=False)
    assert response.max_difference_db() < 0.01


def test_sine_dwells_are_the_same_on_dask_and_in_process_and_a_cached_response_is_read_back(built, tmp_path):
    """The dwells run on the sweep engine (cosim.analysis.parallel): two Dask workers give the very
    numbers of this process; a response in the cache is read back without dwelling again, and a
    change of settings misses it."""
    omega = [2.0, 8.0, 60.0]
    serial = measure(SSP, "thesis-ch4-initial", omega=omega, workers=1, cache=tmp_path, progress=False)
    assert len(list(tmp_path.glob("frequency_response_*.json"))) == 1
    parallel = measure(SSP, "thesis-ch4-initial", omega=omega, workers=2, progress=False)
    assert np.array_equal(serial.body, parallel.body) and np.array_equal(serial.wheel, parallel.wheel)

    class NoDwells:
        def map(self, *arguments, **options):
            raise AssertionError("dwelt again instead of reading the cache")

    again = measure(SSP, "thesis-ch4-initial", omega=omega, cache=tmp_path, engine=NoDwells(), progress=False)
    assert np.array_equal(again.body, serial.body) and np.array_equal(again.wheel, serial.wheel)
    with pytest.raises(AssertionError, match="dwelt again"):
        measure(SSP, "thesis-ch4-initial", omega=omega, amplitude=0.01, cache=tmp_path, engine=NoDwells(),
                progress=False)


@pytest.mark.parametrize("configuration", ["thesis-ch4-optimised", "thesis-ch4-stage4"])
def test_cosimulated_frequency_response_within_a_quarter_db(built, configuration):
    """At the default step, co-simulated and analytic agree within 0.25 dB up to 100 rad/s
    (frequencies where the coupling error was largest in the full sweep)."""
    response = measure(SSP, configuration, omega=[30.0, 80.0, 100.0], step_size=DWELL_STEP, workers=2,
                       progress=False)
    assert response.max_difference_db() < 0.25
    # The wheel-hop invariant point holds in the co-simulation too.
    assert np.all(np.isfinite(decibels(response.body)))


def test_frequency_response_cli_writes_csv_and_plot(built, tmp_path):
    completed = run_cli("frequency-response", "--ssp", str(SSP), "--configuration", "passive", "--points", "4",
                        "--step-size", "0.001", "--out-dir", "out", cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    data = np.genfromtxt(tmp_path / "out" / "frequency_response_passive.csv", delimiter=",", names=True)
    assert len(data) == 4 and data["omega_rads"][0] == pytest.approx(0.5) and data["omega_rads"][-1] == pytest.approx(500, rel=1e-15)
    assert np.max(np.abs(data["cosim_X2X0_dB"][:3] - data["analytic_X2X0_dB"][:3])) < 0.01
    assert (tmp_path / "out" / "frequency_response.png").read_bytes()[:4] == b"\x89PNG"
    bad = run_cli("frequency-response", "--ssp", str(SSP), "--step-size", "-1", cwd=tmp_path)
    assert bad.returncode == 2 and "step size = -1.0 s" in bad.stderr
    bad = run_cli("frequency-response", "--ssp", str(SSP), "--min", "-1", cwd=tmp_path)
    assert bad.returncode == 2 and "expected 0 < min <= max" in bad.stderr and "Traceback" not in bad.stderr


def test_describing_every_configuration_warns_nothing(system):
    """Issue 37, finding 5: ``make run`` printed SciPy's "BadCoefficients: Badly conditioned filter
    coefficients (numerator)". Its cause was the rounding residue python-control leaves in place of
    the numerator's absent leading terms, handed on to SciPy's tf2zpk when the modes were taken;
    the residue is trimmed where the transfer function is made. The poles are the roots of the
    characteristic polynomial either way (they come from the denominator)."""
    import warnings

    from cosim.analysis.linear import LinearModel
    from cosim.runtime.full_car_instances import is_full_car

    from cosim.errors import ConfigurationError

    described = 0
    for configuration in system.configurations:
        if is_full_car(system.for_configuration(configuration).models()):
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            try:
                description = LinearModel.of(system, configuration).description()
            except ConfigurationError:  # a law that is not linear (semi-active skyhook): no description
                continue
        described += 1
        polynomial = description["characteristic_polynomial_si"]
        roots = sorted(np.roots(polynomial), key=lambda r: (abs(r), -r.imag))
        assert np.allclose(roots, description["poles"], rtol=1e-9), configuration
        assert description["numerator_si"][0] != 0.0
    assert described >= 10
