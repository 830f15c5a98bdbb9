"""Beyond the thesis: the new controllers, roads and metrics, on the built FMUs.

Each is held to an independent reference: the controllers' laws written out again here on the
recorded sensor signals, their closed loops against the linear model's response, the invariant
point of every shipped design, the roads against ISO 8608's PSD, Wk against ISO 2631-1's Table 3,
the metrics against signals whose values are known in closed form, and the co-simulated RMS on a
random road against the one from the PSD and the closed-loop transfer functions.
"""

from __future__ import annotations

import math
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu
from scipy.integrate import quad
from scipy.signal import lsim

from cosim.analysis import design
from cosim.analysis.defaults import BEYOND
from cosim.analysis.frequency_response import dwell
from cosim.analysis.linear import LinearModel, decibels
from cosim.analysis.metrics import ride_metrics, weighted, weighting_response
from cosim.analysis.random_road import WARMUP, RandomRoad, analytic_rms
from cosim.analysis.tradeoff import pareto
from cosim.cli import main
from cosim.errors import ConfigurationError, ParameterError
from cosim.runtime import Result, parameter_values, simulate
from reference import ISO8608_RANGE as ISO8608_BAND, iso8608_displacement_psd as iso8608_psd  # the standard's table
from plant.road_profile import RoadProfile, RoadProfileParameters
from tests.conftest import FMUS, SSP

# ISO 2631-1:1997 Table 3: Wk at the nominal one-third-octave frequencies 0.1-400 Hz (factor x 1000)
WK_TABLE = {0.1: 31.2, 0.125: 48.6, 0.16: 79.0, 0.2: 121, 0.25: 182, 0.315: 263, 0.4: 352, 0.5: 418, 0.63: 459,
            0.8: 477, 1.0: 482, 1.25: 484, 1.6: 494, 2.0: 531, 2.5: 631, 3.15: 804, 4.0: 967, 5.0: 1039, 6.3: 1054,
            8.0: 1036, 10.0: 988, 12.5: 902, 16.0: 768, 20.0: 636, 25.0: 513, 31.5: 405, 40.0: 314, 50.0: 246,
            63.0: 186, 80.0: 132, 100.0: 88.7, 125.0: 54.0, 160.0: 28.5, 200.0: 15.2, 250.0: 7.90, 315.0: 3.98,
            400.0: 1.95}
WK_TOLERANCE_DB = 0.5
PSD_TOLERANCE = 0.10  # per octave band
RMS_TOLERANCE = 0.03  # co-simulated against the PSD's


@pytest.fixture(scope="module")
def values(system):
    return {name: parameter_values(system, name) for name in ("passive", *BEYOND)}


# -- roads ----------------------------------------------------------------------------------------

def octave_band_ratios(time: np.ndarray, z: np.ndarray, speed: float, road_class: str) -> list[float]:
    """Power in each octave band from 0.011 cycles/m of one period of ``z``, over the standard's."""
    spectrum = np.fft.rfft(z - z.mean()) / z.size
    power = 2.0 * np.abs(spectrum) ** 2
    spatial = np.fft.rfftfreq(z.size, time[1] - time[0]) / speed
    ratios, low = [], ISO8608_BAND[0]
    while 2 * low <= ISO8608_BAND[1] * 1.0001:
        band = (spatial >= low) & (spatial < 2 * low)
        expected = quad(lambda n: iso8608_psd(n, road_class), low, 2 * low)[0]
        ratios.append(power[band].sum() / expected)
        low *= 2
    return ratios


def test_the_random_road_of_the_fmu_has_the_standard_psd_in_every_octave_band(tmp_path):
    speed, period, step = 20.0, 500.0, 2e-3
    result = simulate_fmu(str(FMUS / "RoadProfile.fmu"), start_values={
        "profile": "iso8608", "iso8608.class": "C", "speed": speed, "iso8608.period": period, "time": 0.0,
        "iso8608.seed": 5.0}, stop_time=period / speed - step, step_size=step, output_interval=step,
        output=["z"])
    ratios = octave_band_ratios(result["time"], result["z"], speed, "C")
    assert len(ratios) == 8  # 0.011 to 2.8 cycles/m
    assert max(abs(r - 1.0) for r in ratios) <= PSD_TOLERANCE, ratios


@pytest.mark.parametrize("road_class, speed, seed", [("A", 30.0, 1), ("E", 10.0, 2), ("H", 5.0, 3)])
def test_every_class_and_speed_keeps_the_psd(road_class, speed, seed):
    core = RoadProfile(RoadProfileParameters(profile="iso8608", road_class=road_class, speed=speed, seed=seed,
                                             time=0.0))
    step = 0.2 / speed  # 0.2 m, 7 samples per shortest wavelength
    time = np.arange(0.0, core.parameters.period / speed, step)
    z = np.array([core.outputs(t)["z"] for t in time])
    ratios = octave_band_ratios(time, z, speed, road_class)
    assert max(abs(r - 1.0) for r in ratios) <= PSD_TOLERANCE, ratios
    assert abs(z[0]) <= 1e-12 * np.std(z)  # it starts level with the car


def test_the_random_roads_derivatives_are_those_of_its_elevation():
    core = RoadProfile(RoadProfileParameters(profile="iso8608", road_class="D", speed=25.0, time=0.5))
    for t in (0.73, 4.2, 11.9):
        h = 1e-6
        before, at, after = core.outputs(t - h), core.outputs(t), core.outputs(t + h)
        for value, rate in (("z", "v"), ("v", "a"), ("a", "der(a)"), ("der(a)", "der(der(a))")):
            difference = (after[value] - before[value]) / (2 * h)
            assert difference == pytest.approx(at[rate], rel=1e-5, abs=1e-9 * abs(at[rate]) + 1e-12)
    assert core.outputs(0.4) == {"z": 0.0, "v": 0.0, "a": 0.0, "der(a)": 0.0, "der(der(a))": 0.0}


def test_the_seed_picks_the_road_and_the_same_seed_the_same_road():
    def road(seed):
        core = RoadProfile(RoadProfileParameters(profile="iso8608", seed=seed, time=0.0))
        return [core.outputs(t)["z"] for t in (1.0, 2.0, 3.0)]
    assert road(7) == road(7)
    assert road(7) != road(8)
    with pytest.raises(ParameterError, match=r"iso8608.seed = 1.5: expected a whole number"):
        RoadProfileParameters(profile="iso8608", seed=1.5)


@pytest.mark.parametrize("profile, sign", [("bump", 1.0), ("pothole", -1.0)])
def test_a_bump_and_a_pothole_are_one_cosine_of_their_length(profile, sign):
    height, length, speed, start = 0.05, 2.0, 10.0, 0.3
    core = RoadProfile(RoadProfileParameters(profile=profile, height=height, length=length, speed=speed, time=start))
    duration = length / speed
    assert core.outputs(start + duration / 2)["z"] == pytest.approx(sign * height)
    assert core.outputs(start + duration / 4)["z"] == pytest.approx(sign * height / 2)
    for t in (start - 0.01, start + duration + 0.01):
        assert core.outputs(t)["z"] == 0.0
    h, t = 1e-6, start + 0.31 * duration
    assert (core.outputs(t + h)["z"] - core.outputs(t - h)["z"]) / (2 * h) == pytest.approx(core.outputs(t)["v"],
                                                                                          rel=1e-6)


def test_the_shipped_csv_road_is_read_from_the_fmus_resources():
    speed = 5.0
    result = simulate_fmu(str(FMUS / "RoadProfile.fmu"), start_values={"profile": "csv", "file": "speed-hump.csv",
                                                                       "speed": speed, "time": 0.0},
                          stop_time=1.4, step_size=1e-3, output=["z", "v"])
    with zipfile.ZipFile(FMUS / "RoadProfile.fmu") as fmu:
        rows = [line.split(",") for line in fmu.read("resources/roads/speed-hump.csv").decode().splitlines()
                if line and not line.startswith(("#", "distance"))]
    distance, elevation = np.array(rows, dtype=float).T
    expected = np.interp(result["time"] * speed, distance, elevation)
    assert np.max(np.abs(result["z"] - expected)) < 1e-12
    assert result["z"].max() == pytest.approx(0.075, abs=2e-4)  # the hump's height


def test_a_csv_road_given_as_a_path_by_time(tmp_path):
    road = tmp_path / "measured.csv"
    road.write_text("time [s],elevation [m]\n0,0\n0.5,0.02\n1.0,-0.01\n")
    core = RoadProfile(RoadProfileParameters(profile="csv", file=str(road), time=0.2))
    assert core.outputs(0.45)["z"] == pytest.approx(0.01)
    assert core.outputs(0.45)["v"] == pytest.approx(0.04)
    assert core.outputs(2.0)["z"] == pytest.approx(-0.01)


@pytest.mark.parametrize("text, expected", [
    ("time,height\n0,0\n1,1\n", "header"), ("distance,elevation\n0,0\n0,1\n", "increase strictly"),
    ("distance,elevation\n0,0\n1,nan\n", "finite"), ("distance,elevation\n0,0\n", "at least two rows")])
def test_a_bad_csv_road_is_refused_naming_the_file(tmp_path, text, expected):
    road = tmp_path / "bad.csv"
    road.write_text(text)
    with pytest.raises(ParameterError, match=rf"file = '{road}': expected .*{expected}"):
        RoadProfile(RoadProfileParameters(profile="csv", file=str(road)))


def test_the_fmu_refuses_a_missing_csv_road_with_the_instance_named(system):
    with pytest.raises(ParameterError, match=r"road\.file = 'no-such-road.csv': expected a CSV file .*not found"):
        simulate(system, "passive", {"road.profile": "csv", "road.file": "no-such-road.csv"}, stop_time=0.01)


# -- ISO 2631-1 Wk and the metrics -----------------------------------------------------------------

def test_the_wk_filter_matches_the_standards_table():
    frequency = np.array(list(WK_TABLE))
    table = np.array(list(WK_TABLE.values())) / 1000.0
    difference = decibels(weighting_response(frequency)) - decibels(table)
    assert np.max(np.abs(difference)) <= WK_TOLERANCE_DB, dict(zip(frequency, np.round(difference, 3)))


@pytest.mark.parametrize("frequency", [0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 31.5, 63.0])
def test_the_time_domain_filter_weights_a_sine_as_the_table(frequency):
    time = np.arange(0.0, 30.0, 1e-3)
    filtered = weighted(np.sin(2 * np.pi * frequency * time), time)
    settled = time >= 15.0
    gain = math.sqrt(2.0) * float(np.sqrt(np.mean(filtered[settled] ** 2)))
    assert 20 * math.log10(gain / (WK_TABLE[frequency] / 1000.0)) == pytest.approx(0.0, abs=WK_TOLERANCE_DB)


def synthetic_result(time, **columns) -> Result:
    names = ["plant.body.a", "plant.tire.force", "plant.suspension.deflection", "plant.suspension.velocity",
             "actuator.force", "plant.tire.contact"]
    data = np.column_stack([time] + [columns.get(n, np.zeros_like(time)) for n in names])
    return Result(["time", *names], data, parameters={"plant.body.mass": 300.0, "plant.wheel.mass": 30.0,
                                                      "plant.gravity": 10.0})


def test_the_metrics_of_signals_known_in_closed_form():
    time = np.arange(0.0, 40.0, 1e-3)
    f, amplitude, damping = 4.0, 2.0, 1500.0
    w = 2 * np.pi * f
    stroke = 0.01 * np.sin(w * time)
    result = synthetic_result(time, **{"plant.body.a": amplitude * np.sin(w * time),
                                       "plant.tire.force": 660.0 * np.cos(w * time),
                                       "plant.suspension.deflection": stroke,
                                       "plant.suspension.velocity": 0.01 * w * np.cos(w * time),
                                       "actuator.force": -damping * 0.01 * w * np.cos(w * time),
                                       "plant.tire.contact": np.ones_like(time)})
    metrics = ride_metrics(result, start=20.0)
    gain = abs(weighting_response(f))
    assert metrics.weighted_rms_body_acceleration == pytest.approx(amplitude * gain / math.sqrt(2), rel=2e-3)
    # VDV of a sine: (integral of (A |W| sin)^4 dt)^(1/4) = A |W| (3 T / 8)^(1/4)
    assert metrics.vdv == pytest.approx(amplitude * gain * (3 * 20.0 / 8) ** 0.25, rel=2e-3)
    assert metrics.rms_body_acceleration == pytest.approx(amplitude / math.sqrt(2), rel=1e-4)
    assert metrics.rms_tire_load == pytest.approx(660.0 / math.sqrt(2) / 3300.0, rel=1e-4)  # static (300+30) 10
    assert metrics.peak_tire_load == pytest.approx(0.2, rel=1e-6)
    assert metrics.rms_travel == pytest.approx(0.01 / math.sqrt(2), rel=1e-4)
    assert metrics.peak_force == pytest.approx(damping * 0.01 * w, rel=1e-6)
    # a damper takes power, c Y'^2 on average
    assert metrics.mean_power == pytest.approx(-damping * (0.01 * w) ** 2 / 2, rel=1e-4)
    assert metrics.peak_power <= 1e-9
    assert math.isnan(metrics.peak_hydraulic_power)
    assert metrics.airborne_time == 0.0


def test_the_metrics_refuse_a_window_beyond_the_run():
    result = synthetic_result(np.arange(0.0, 1.0, 1e-3))
    with pytest.raises(ConfigurationError, match="the run ends at"):
        ride_metrics(result, start=5.0)


# -- the controllers: their laws by hand, their closed loops, the invariant point -----------------

def skyhook_by_hand(p: dict, x1, v1, a1, x2, v2, a2) -> np.ndarray:
    demand = -p["blend"] * p["damping.sky"] * v2 + (1 - p["blend"]) * p["damping.ground"] * v1
    stroke = v2 - v1
    on = np.ones_like(v1, dtype=bool) if p["mode"] == "active" else demand * stroke <= 0
    force = np.where(on, demand, 0.0)
    return (force + p["damping.cancelled"] * stroke) / p["actuator_gain"]


def state_feedback_by_hand(p: dict, x1, v1, a1, x2, v2, a2) -> np.ndarray:
    tire_deflection = -(p["model.wheel.mass"] * a1 + p["model.body.mass"] * a2) / p["model.tire.stiffness"]
    force = p["model.body.mass"] * a2 - p["model.spring.stiffness"] * (x1 - x2) - p["model.damper.damping"] * (v1 - v2)
    return -(p["state_gain.tire_deflection"] * tire_deflection + p["state_gain.wheel_velocity"] * v1
             + p["state_gain.travel"] * (x2 - x1) + p["state_gain.body_velocity"] * v2 + p["state_gain.force"] * force)


@pytest.mark.parametrize("configuration, law", [("skyhook-hybrid", skyhook_by_hand),
                                                ("skyhook-semi-active", skyhook_by_hand),
                                                ("lqr-balanced", state_feedback_by_hand),
                                                ("hinf-balanced", state_feedback_by_hand)])
def test_each_controller_computes_its_law_on_the_recorded_sensors(system, values, configuration, law):
    result = simulate(system, configuration, RandomRoad(period=100.0).overrides(), stop_time=2.0)
    controller = {k[len("controller."):]: v for k, v in values[configuration].items() if k.startswith("controller.")}
    sensors = [result[f"plant.{name}"] for name in ("wheel.z", "wheel.v", "wheel.a", "body.z", "body.v", "body.a")]
    expected = law(controller, *sensors)
    current = result["controller.current"]
    assert np.max(np.abs(current - expected)) <= 1e-9 * np.max(np.abs(expected))
    if configuration == "skyhook-semi-active":  # the switch did act: the force was off part of the time
        demand = -controller["damping.sky"] * sensors[4]
        off = demand * (sensors[4] - sensors[1]) > 0
        assert 0.2 < off.mean() < 0.8


@pytest.mark.parametrize("configuration", ["skyhook-comfort", "lqr-comfort", "lqr-handling", "hinf-balanced"])
def test_each_closed_loop_follows_the_linear_model(system, values, configuration):
    """A 1 cm road step through the FMUs against the linear loop's step response (lsim)."""
    height = 0.01
    result = simulate(system, configuration, {"road.profile": "step", "road.height": height, "road.time": 0.0},
                      stop_time=2.0, step_size=5e-4)
    model = LinearModel.of(system, configuration)
    time = result["time"]
    _, outputs, _ = lsim((model.a, model.b[:, None], model.c, model.d[:, None]), np.full(time.size, height), time)
    for name in ("body.z", "body.a", "suspension.deflection"):
        expected = outputs[:, ["wheel.z", "wheel.v", "wheel.a", "body.z", "body.v", "body.a",
                               "suspension.deflection", "actuator.force"].index(name)]
        error = np.max(np.abs(result[f"plant.{name}"][1:] - expected[1:])) / np.max(np.abs(expected))
        assert error < 0.01, (name, error)


@pytest.mark.parametrize("configuration", BEYOND)
def test_every_shipped_design_keeps_the_invariant_point(system, values, configuration):
    p = values[configuration]
    omega = math.sqrt(p["plant.tire.stiffness"] / p["plant.wheel.mass"])
    try:
        decay = LinearModel.of(system, configuration).slowest_decay_rate()
    except ConfigurationError:  # the semi-active skyhook is not linear: damped at least as the passive car
        decay = LinearModel.of(system, "passive").slowest_decay_rate()
    body, _ = dwell(system, configuration, {}, omega, 0.0254, 1e-3, decay)
    assert float(decibels(np.array([body]))[0]) == pytest.approx(20 * math.log10(p["plant.wheel.mass"]
                                                                                 / p["plant.body.mass"]), abs=0.1)


# -- the designs -------------------------------------------------------------------------------

def test_the_lqr_gain_is_optimal_and_the_written_law_closes_the_same_loop(system, values):
    model = design.design_model(values["lqr-balanced"])
    weights = design.Weights()
    gains = design.lqr_gains(model, weights)
    a, _ = model.closed_loop(gains)

    def cost(k):  # the LQR cost of the initial state x0 = e1 (a tire deflection): x0' P x0 by Lyapunov
        from scipy.linalg import solve_continuous_lyapunov
        closed, c = model.closed_loop(k)
        weighted = c.T @ np.diag(weights.vector()) @ c
        return float(solve_continuous_lyapunov(closed.T, -weighted)[0, 0])
    best = cost(gains)
    generator = np.random.default_rng(0)
    for _ in range(20):  # any nearby stabilising gain costs more
        other = gains * (1 + 0.05 * generator.standard_normal(4))
        if np.max(np.linalg.eigvals(model.closed_loop(other)[0]).real) < 0:
            assert cost(other) >= best * (1 - 1e-9)
    written = LinearModel.of(system, "lqr-balanced")
    # the FMU's law through the actuator: the design's four poles, plus the actuator's own, far above
    designed = np.sort_complex(np.linalg.eigvals(a))
    loop = np.sort_complex(np.linalg.eigvals(written.a))
    slow = loop[np.abs(loop) < 200]
    assert np.allclose(np.sort_complex(slow), designed[np.abs(designed) < 200], rtol=0.03)


def test_the_hinf_design_meets_its_bound_and_the_bound_is_nearly_the_least(values):
    model = design.design_model(values["hinf-balanced"])
    found = design.hinf_gains(model, design.Weights(), margin=1.2)
    assert found.norm < found.gamma
    assert found.gamma == pytest.approx(1.2 * found.gamma_min)
    lower = design.hinf_gains(model, design.Weights(), margin=1.01)
    assert lower.norm < lower.gamma < found.gamma
    # no state feedback does better than the least gamma: it bounds the norm of every stabilising K
    generator = np.random.default_rng(1)
    for _ in range(10):
        other = found.gains * (1 + 0.2 * generator.standard_normal(4))
        if np.max(np.linalg.eigvals(model.closed_loop(other)[0]).real) < 0:
            assert design.hinf_norm(model, design.Weights(), other) >= found.gamma_min * (1 - 1e-3)


def test_design_lqr_writes_a_configuration_that_runs_the_state_feedback(tmp_path, capsys):
    folder = tmp_path / "parameters"
    status = main(["design", "lqr", "--ssp", str(SSP), "--tire-load", "1e-6", "--name", "lqr-mine",
                   "--write", str(folder)])
    out = capsys.readouterr().out
    assert status == 0, out
    assert "at the invariant point sqrt(K1/M1) = 73.08 rad/s: -20.00 dB" in out
    assert sorted(p.name for p in (folder / "lqr-mine").iterdir()) == ["actuator.ssv", "controller.ssv", "plant.ssv",
                                                                       "road.ssv"]
    assert 'controller = "StateFeedbackController"' in (tmp_path / "components.toml").read_text()
    assert "state_gain.tire_deflection" in (folder / "lqr-mine" / "controller.ssv").read_text()


def test_design_refuses_a_zero_force_weight(capsys):
    assert main(["design", "lqr", "--ssp", str(SSP), "--force", "0"]) == 2
    assert "weight force = 0.0: expected a finite number in (0, inf)" in capsys.readouterr().err


def test_the_linear_analysis_refuses_the_semi_active_law(system):
    with pytest.raises(ConfigurationError, match="SkyhookController with these parameters is not linear"):
        LinearModel.of(system, "skyhook-semi-active")


def test_the_linear_analysis_reads_the_law_from_the_fmu_not_from_the_parameter_names(system, values):
    """The StateFeedbackController's parameters given as a FeedbackController's are refused by
    name, not taken for another law: the law is the FMU's model name."""
    with pytest.raises(ConfigurationError, match="missing: .*controller.gain.wheel_acceleration"):
        LinearModel.from_values(values["lqr-balanced"])  # the thesis's FeedbackController by default
    assert LinearModel.of(system, "lqr-balanced").parameters.c6 != 0.0


# -- the random road through the loop: co-simulated RMS against the PSD's --------------------------

@pytest.mark.parametrize("configuration", ["passive", "skyhook-comfort", "lqr-balanced"])
def test_cosimulated_rms_on_a_random_road_is_the_psds(system, values, configuration):
    road = RandomRoad()
    result = simulate(system, configuration, road.overrides(), stop_time=road.stop_time)
    metrics = ride_metrics(result, WARMUP)
    analytic = analytic_rms(LinearModel.of(system, configuration), road)
    for name in ("weighted_rms_body_acceleration", "rms_body_acceleration", "rms_tire_load", "rms_travel"):
        assert getattr(metrics, name) == pytest.approx(analytic[name], rel=RMS_TOLERANCE), name


# -- the trade-off study -----------------------------------------------------------------------------

def test_pareto_keeps_the_points_nothing_beats():
    points = np.array([[1.0, 5.0], [2.0, 2.0], [3.0, 3.0], [5.0, 1.0], [2.0, 2.0 + 1e-9], [np.nan, 0.0]])
    assert list(pareto(points)) == [0, 1, 3]


def test_tradeoff_writes_its_table_and_plot_and_marks_the_designs(tmp_path, capsys):
    status = main(["tradeoff", "--ssp", str(SSP), "--families", "passive", "--workers", "1", "--period", "100",
                   "--out-dir", str(tmp_path)])
    out = capsys.readouterr().out
    assert status == 0, out
    import pyarrow.parquet
    table = pyarrow.parquet.read_table(tmp_path / "tradeoff.parquet").to_pylist()
    families = {row["family"] for row in table}
    assert families == {"passive", "thesis", "shipped"}
    assert {row["label"] for row in table if row["family"] == "shipped"} == set(BEYOND)
    assert all(row["status"] == "ok" for row in table)
    assert (tmp_path / "tradeoff.png").stat().st_size > 10_000
    assert "| `lqr-balanced` | StateFeedbackController |" in out
    assert len(list((tmp_path / "cache").glob("tradeoff_*.json"))) == 1  # what a rerun reads back


def test_the_sweep_takes_the_new_roads_and_reports_the_ride_metrics():
    from cosim.analysis.sweep import Road, cases, run_sweep

    assert Road.parse("iso8608:B:15:3").overrides() == {
        "road.profile": "iso8608", "road.time": 0.0, "road.speed": 15.0, "road.iso8608.class": "B",
        "road.iso8608.seed": 3.0}
    assert Road.parse("pothole:0.04:0.8:10").overrides() == {
        "road.profile": "pothole", "road.time": 0.1, "road.height": 0.04, "road.speed": 10.0, "road.length": 0.8}
    assert Road.parse("csv:speed-hump.csv:5").overrides()["road.file"] == "speed-hump.csv"
    for bad in ("iso8608:Z:20", "bump:0.05:2", "csv:"):
        with pytest.raises(ConfigurationError, match="expected one of step:HEIGHT"):
            Road.parse(bad)
    roads = [Road.parse("bump:0.05:2:10"), Road.parse("csv:speed-hump.csv:5")]
    rows = run_sweep(SSP, "lqr-balanced", cases([{}], roads), 2.0, 1e-3, workers=1, progress=False,
                     metrics_from=0.5)
    assert [row["status"] for row in rows] == ["ok", "ok"]
    for row in rows:
        assert row["weighted_rms_body_acceleration"] > 0 and row["peak_travel"] > 0 and row["vdv"] > 0


def test_the_lift_off_sentence_follows_the_peak_tire_load():
    from cosim.report.beyond import lift_off_sentence

    row = {"family": "shipped", "label": "x", "status": "ok", "peak_tire_load": 0.9}
    assert lift_off_sentence([row])[0].startswith("No compared design")
    assert "`x` (120 %)" in lift_off_sentence([{**row, "peak_tire_load": 1.2}])[0]
