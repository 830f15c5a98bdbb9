"""The whole car's central control (VehicleController, cosim.analysis.full_car_design) against
independent references:

- the built FMU's two laws through fmpy against hand calculations of their equations, written
  here from the body's geometry (not from the controller's matrices);
- the modal distribution: a pure heave demand gives four equal forces (on a car whose centre of
  gravity is midway; the shipped car's front and rear carry b : a of it), a pure pitch demand no
  net vertical force and no roll moment, a pure roll demand no net force and no pitch moment;
- the state the law estimates from the sensors is the FullCar's own (its outputs of travel, tire
  force, heave, pitch and roll rates);
- the design model: the road's elevations enter it through the road's warp only;
- the closed loops: every shipped central design's co-simulated response to a road step equals the
  linear model's (cosim.analysis.full_car_linear), within 1e-3 of each signal's peak at 1 ms;
- We against ISO 2631-1 Annex A's definition at every one-third octave, within 0.1 dB.

(Every shipped full-car design is stable: tests/test_full_car_linear.py, which takes the central ones.)
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from controller.sensors import SENSORS
from controller.vehicle_controller import STATE_NAMES, VehicleControllerParameters, body_geometry, state_from_sensors
from cosim.analysis.full_car_design import FullCarDesignModel
from cosim.analysis.full_car_linear import FullCarLinearModel
from cosim.analysis.metrics import WEIGHTINGS, weighting_response
from cosim.runtime import parameter_values, simulate
from plant.full_car import CORNERS, FullCar, FullCarParameters
from test_fmus import Driven

CORNER_SENSORS = [f"{c}.{s}" for c in CORNERS for s in SENSORS]


def geometry(a: float, b: float, front_track: float, rear_track: float) -> tuple[np.ndarray, np.ndarray]:
    """x_c, y_c of the corners, written out: fl, fr at a ahead, rl, rr at b behind, left +t/2."""
    return np.array([a, a, -b, -b]), np.array([front_track, -front_track, rear_track, -rear_track]) / 2


def sensors_of(x, y, body: np.ndarray, wheels: np.ndarray) -> np.ndarray:
    """The 24 sensors of a body motion ``body`` = [[z, theta, phi], rates, accelerations] and wheel
    motions ``wheels`` (3 x 4: positions, velocities, accelerations): p_c = z - x_c theta + y_c phi."""
    points = body[:, 0:1] - x[None, :] * body[:, 1:2] + y[None, :] * body[:, 2:3]  # (3, 4)
    return np.array([[wheels[0, i], wheels[1, i], wheels[2, i], points[0, i], points[1, i], points[2, i]]
                     for i in range(4)]).ravel()


# -- the laws through the built FMU ----------------------------------------------------------------

def drive(tmp_path, parameters: dict, law: str, sensors: np.ndarray, rates: np.ndarray):
    fmu = Driven("VehicleController", tmp_path, law, parameters, strings={"law": law})
    try:
        fmu.set(**{n.replace(".", "__"): v for n, v in zip(CORNER_SENSORS, sensors)})
        fmu.set_derivatives({(n, 1): r for n, r in zip(CORNER_SENSORS, rates)})
        currents = fmu.get(*(f"{c}.current" for c in CORNERS))
        derivatives = fmu.get_derivatives(*((f"{c}.current", 1) for c in CORNERS))
    finally:
        fmu.close()
    return np.array(currents), np.array(derivatives)


def test_the_modal_skyhook_fmu_is_the_hand_calculation(built, tmp_path):
    """A car with its centre of gravity midway (a = b) and equal tracks, where T'T is diagonal:
    F_c = alpha (F_z / 4 - x_c M_theta / (4 a^2) + y_c M_phi / t^2) + (1 - alpha) c_g w_c', with
    [F_z, M_theta, M_phi] = -(c_h z', c_p theta', c_r phi'); i = (F + C_c (p' - w')) / G."""
    a, t, c_h, c_p, c_r, c_g, alpha, g, c_c = 1.3, 1.5, 11000.0, 23000.0, 6000.0, 2500.0, 0.7, 1.2e6, 1800.0
    parameters = {"model.cg.front": a, "model.cg.rear": a, "model.track.front": t, "model.track.rear": t,
                  "damping.heave": c_h, "damping.pitch": c_p, "damping.roll": c_r, "damping.ground": c_g,
                  "blend": alpha, "actuator_gain": g, "damping.cancelled": c_c}
    x, y = geometry(a, a, t, t)
    rng = np.random.default_rng(7)
    body, wheels = rng.normal(0.0, 0.2, (3, 3)), rng.normal(0.0, 0.2, (3, 4))
    sensors = sensors_of(x, y, body, wheels)
    rates = rng.normal(0.0, 1.0, 24)
    currents, derivatives = drive(tmp_path, parameters, "modal-skyhook", sensors, rates)

    def law(values: np.ndarray) -> np.ndarray:
        by = values.reshape(4, 6)
        wheel_v, point_v = by[:, 1], by[:, 4]
        # the body's rates from two points each: left-right for roll, front-rear for pitch
        heave = point_v.mean()
        pitch = -((point_v[0] + point_v[1]) - (point_v[2] + point_v[3])) / (4 * a)
        roll = ((point_v[0] - point_v[1]) + (point_v[2] - point_v[3])) / (2 * t)
        force_z, moment_theta, moment_phi = -c_h * heave, -c_p * pitch, -c_r * roll
        sky = force_z / 4 - x * moment_theta / (4 * a ** 2) + y * moment_phi / t ** 2
        force = alpha * sky + (1 - alpha) * c_g * wheel_v
        return (force + c_c * (point_v - wheel_v)) / g

    assert currents == pytest.approx(law(sensors), rel=1e-12, abs=1e-15)
    assert derivatives == pytest.approx(law(rates), rel=1e-12, abs=1e-15)


def test_the_state_feedback_fmu_is_the_hand_calculation(built, tmp_path):
    """Four gains, one per corner, on four kinds of state: F = -K x with x from the sensors:
    the fl travel p - w, the tire forces' total m z'' + sum m1 w'', the pitch rate, the rr wheel's
    velocity; i = (F + C_c Y') / G."""
    car = FullCarParameters()
    m, m1, g, c_c = car.body_mass, car.front_wheel_mass, 1.6e6, 2700.0
    gains = {"state_gain.fl.fl.travel": 9000.0, "state_gain.fr.tire.force": 0.3,
             "state_gain.rl.pitch.rate": 400.0, "state_gain.rr.rr.wheel.v": -650.0}
    parameters = {**gains, "actuator_gain": g, "damping.cancelled": c_c}
    x, y = geometry(car.front_distance, car.rear_distance, car.front_track, car.rear_track)
    rng = np.random.default_rng(11)
    body, wheels = rng.normal(0.0, 0.2, (3, 3)), rng.normal(0.0, 0.2, (3, 4))
    sensors = sensors_of(x, y, body, wheels)
    currents, _ = drive(tmp_path, parameters, "state-feedback", sensors, np.zeros(24))
    by = sensors.reshape(4, 6)
    force = -np.array([gains["state_gain.fl.fl.travel"] * (by[0, 3] - by[0, 0]),
                       gains["state_gain.fr.tire.force"] * (m * body[2, 0] + m1 * wheels[2].sum()),
                       gains["state_gain.rl.pitch.rate"] * body[1, 1],
                       gains["state_gain.rr.rr.wheel.v"] * wheels[1, 3]])
    assert currents == pytest.approx((force + c_c * (by[:, 4] - by[:, 1])) / g, rel=1e-10, abs=1e-15)


# -- the modal distribution --------------------------------------------------------------------------

@pytest.mark.parametrize("midway", [True, False])
def test_the_modal_demands_are_distributed_as_the_body_needs(midway):
    car = FullCarParameters(rear_distance=FullCarParameters().front_distance) if midway else FullCarParameters()
    p = VehicleControllerParameters(front_distance=car.front_distance, rear_distance=car.rear_distance,
                                    front_track=car.front_track, rear_track=car.rear_track)
    x, y = geometry(car.front_distance, car.rear_distance, car.front_track, car.rear_track)
    _, pinv = body_geometry(p)

    def forces(demand):
        return pinv.T @ np.asarray(demand, dtype=float)

    def generalised(f):  # heave force, pitch moment (nose down), roll moment (left up)
        return np.array([f.sum(), -(x * f).sum(), (y * f).sum()])

    heave, pitch, roll = forces([1000.0, 0, 0]), forces([0, 800.0, 0]), forces([0, 0, 600.0])
    scale = 1e-12 * 1000.0
    assert generalised(heave) == pytest.approx([1000.0, 0, 0], abs=scale)
    if midway:
        assert heave == pytest.approx(np.full(4, 250.0), abs=scale)
    else:  # no pitch moment: front and rear carry the demand as b : a, as they carry the body
        b, a = car.rear_distance, car.front_distance
        assert heave[:2] == pytest.approx(np.full(2, 1000.0 * b / (a + b) / 2), abs=scale)
    assert generalised(pitch) == pytest.approx([0, 800.0, 0], abs=scale)  # no net force, no roll moment
    assert generalised(roll) == pytest.approx([0, 0, 600.0], abs=scale)  # no net force, no pitch moment


# -- the estimate and the design model ---------------------------------------------------------------

def test_the_estimated_state_is_the_cars():
    """The FullCar core at a random state, roads and forces: its outputs as the 24 sensors, the
    estimate against its own travel, tire-force, heave-velocity, pitch- and roll-rate outputs."""
    car = FullCarParameters()
    core = FullCar(car)
    rng = np.random.default_rng(5)
    core.x = rng.normal(0.0, 0.02, core.x.size)
    out = core.outputs(rng.normal(0.0, 0.02, 4), rng.normal(0.0, 800.0, 4))
    sensors = np.array([out[f"{n}"] for n in CORNER_SENSORS])
    estimate = state_from_sensors(VehicleControllerParameters()) @ sensors
    x, y = geometry(car.front_distance, car.rear_distance, car.front_track, car.rear_track)
    tire = np.array([out[f"{c}.tire.force"] for c in CORNERS])
    expected = [*(out[f"{c}.suspension.deflection"] for c in CORNERS), tire.sum(), -(x * tire).sum(),
                (y * tire).sum(), out["heave.v"], out["pitch.rate"], out["roll.rate"],
                *(out[f"{c}.wheel.v"] for c in CORNERS)]
    assert len(expected) == len(STATE_NAMES)
    for name, got, want in zip(STATE_NAMES, estimate, expected):
        assert got == pytest.approx(want, rel=1e-9, abs=1e-9 * max(1.0, abs(want))), name


def test_the_roads_elevations_enter_the_design_model_through_its_warp_only():
    """A road raised, pitched or rolled as a plane (T delta) moves a car at rest with it: no state changes."""
    car = FullCarParameters()
    model = FullCarDesignModel.of(car)
    x, y = geometry(car.front_distance, car.rear_distance, car.front_track, car.rear_track)
    planes = np.column_stack([np.ones(4), -x, y])
    assert np.max(np.abs(model.road @ planes)) <= 1e-12 * np.max(np.abs(model.road))
    warp = np.array([1.0, -1.0, -1.0, 1.0])  # the one road shape no plane is
    assert np.max(np.abs(model.road @ warp)) > 1e-3 * np.max(np.abs(model.road))


# -- the closed loops --------------------------------------------------------------------------------

STEP_HEIGHT, STEP_AT, SPEED = 0.03, 0.1, 2.814  # m, s, m/s: the rear wheels meet the step 1 s after the front ones
STEP_STOP = 2.0  # s
STEP_TOLERANCE = 1e-3  # of each signal's peak


def linear_step(model: FullCarLinearModel, times: np.ndarray, delay: float) -> np.ndarray:
    """The linear loop's states at ``times`` for the road step: the front wheels' elevation
    STEP_HEIGHT from STEP_AT, the rear ones' from STEP_AT + delay; exact (the input is constant
    between the two jumps, which fall on the grid)."""
    n = model.a.shape[0]
    states, x = np.zeros((times.size, n)), np.zeros(n)
    step = times[1] - times[0]
    transition = expm(model.a * step)
    for k in range(1, times.size):
        t = times[k - 1]
        road = STEP_HEIGHT * np.array([t >= STEP_AT - 1e-9] * 2 + [t >= STEP_AT + delay - 1e-9] * 2, dtype=float)
        held = np.linalg.solve(model.a, -model.b @ road)  # the equilibrium of this road
        x = held + transition @ (x - held)
        states[k] = x
    return states


# every shipped full-car design but full-car-hydraulic, whose HydraulicActuator the linear loop takes
# by its centre linearisation (a road step drives its valve far from the centre)
LINEAR_DESIGNS = ["full-car-passive", "full-car-thesis-ch4-optimised", "full-car-skyhook-comfort",
                  "full-car-lqr-balanced", "full-car-lqr", "full-car-modal-skyhook"]


@pytest.mark.parametrize("configuration", LINEAR_DESIGNS)
def test_a_full_car_designs_step_response_is_the_linear_models(system, configuration):
    """Heave, pitch, roll, the four wheels and the four actuator forces, co-simulated at 1 ms on a
    two-track road step, against the linear loop, within 1e-3 of each one's peak (the passive
    car's actuators carry no force: their forces are not compared)."""
    overrides = {"road.profile": "step", "road.height": STEP_HEIGHT, "road.time": STEP_AT, "road.speed": SPEED}
    result = simulate(system, configuration, overrides, stop_time=STEP_STOP, step_size=1e-3)
    model = FullCarLinearModel.of(system, configuration)
    wheelbase = float(parameter_values(system, configuration)["road.wheelbase"])
    expected = linear_step(model, result["time"], wheelbase / SPEED)
    signals = {"plant.heave.z": 0, "plant.pitch.angle": 1, **{f"plant.{c}.wheel.z": 3 + i for i, c in enumerate(CORNERS)},
               **{f"actuator_{c}.force": 14 + i for i, c in enumerate(CORNERS)}}
    for name, column in signals.items():
        peak = np.max(np.abs(expected[:, column]))
        if configuration == "full-car-passive" and name.startswith("actuator_"):
            assert np.max(np.abs(result[name])) == 0.0, name
            continue
        assert peak > 0, name
        difference = np.max(np.abs(result[name] - expected[:, column])) / peak
        assert difference <= STEP_TOLERANCE, (name, difference)
    assert np.max(np.abs(result["plant.roll.angle"])) <= 1e-9 * np.max(np.abs(result["plant.pitch.angle"]))


# -- We --------------------------------------------------------------------------------------------

THIRD_OCTAVES = 10.0 ** (np.arange(-10, 27) / 10)  # 0.1 to 400 Hz, the standard's band centres (exact)
WE_TOLERANCE_DB = 0.1


def annex_a(f: np.ndarray, f1, f2, f3, f4, q4) -> np.ndarray:
    """ISO 2631-1 Annex A's band limit and a-v transition, as the standard writes them in p = 2 pi j f:
    |H_h H_l H_t|, H_h = 1 / (1 + sqrt(2) w1 / p + (w1 / p)^2), H_l = 1 / (1 + sqrt(2) p / w2 + (p / w2)^2),
    H_t = (1 + p / w3) / (1 + p / (Q4 w4) + (p / w4)^2); We has no upward step."""
    p = 2j * math.pi * f
    w1, w2, w3, w4 = (2 * math.pi * v for v in (f1, f2, f3, f4))
    high = 1.0 / (1.0 + math.sqrt(2) * w1 / p + (w1 / p) ** 2)
    low = 1.0 / (1.0 + math.sqrt(2) * p / w2 + (p / w2) ** 2)
    transition = (1.0 + p / w3) / (1.0 + p / (q4 * w4) + (p / w4) ** 2)
    return np.abs(high * low * transition)


def test_we_is_annex_as_weighting_at_every_third_octave():
    """We's parameters as ISO 8041 lists them (f1 0.4 Hz, f2 100 Hz, f3 = f4 = 1 Hz, Q4 0.63, no
    upward step; the Larson Davis HVM200 manual's Table 3.1 quotes it) and the filter's magnitude
    against Annex A's expressions, written out here, within 0.1 dB from 0.1 to 400 Hz."""
    assert {k: WEIGHTINGS["We"][k] for k in ("f1", "f2", "f3", "f4", "Q4")} == {
        "f1": 0.4, "f2": 100.0, "f3": 1.0, "f4": 1.0, "Q4": 0.63}
    assert math.isinf(WEIGHTINGS["We"]["f5"]) and math.isinf(WEIGHTINGS["We"]["f6"])
    got = 20 * np.log10(np.abs(weighting_response(THIRD_OCTAVES, "We")))
    expected = 20 * np.log10(annex_a(THIRD_OCTAVES, 0.4, 100.0, 1.0, 1.0, 0.63))
    assert np.max(np.abs(got - expected)) <= WE_TOLERANCE_DB
    # its shape: the largest at the 0.8 Hz band, half a decibel below 0 dB, falling as 1/f above a few hertz
    assert THIRD_OCTAVES[np.argmax(got)] == pytest.approx(0.794, rel=0.01)
    assert -1.0 < np.max(got) < 0.0
    assert got[THIRD_OCTAVES.searchsorted(9.9)] == pytest.approx(-20.0, abs=0.5)


def test_the_shipped_central_designs_are_the_designs_defaults(system):
    """full-car-lqr's gains are 'suspension design full-lqr's with its default weights on the shipped
    car, full-car-lqr-balanced's 'design corner-lqr's, and full-car-modal-skyhook's dampers the modal
    ones of 4000 N s/m at each corner."""
    from cosim.analysis import full_car_design as design
    from cosim.analysis.design import Weights
    from cosim.analysis.defaults import FULL_CAR_DESIGN_BASE, MODAL_SKYHOOK_DESIGN

    car, actuator = design.design_inputs(system, FULL_CAR_DESIGN_BASE)
    _, damping, gain = actuator
    gains = design.full_lqr_gains(design.FullCarDesignModel.of(car), design.FullCarWeights())
    expected = design.vehicle_controller_values(car, gain, damping, "state-feedback", gains)
    shipped = parameter_values(system, "full-car-lqr")
    for name, (value, _) in expected.items():
        got = shipped[f"controller.{name}"]
        assert got == value if isinstance(value, str) else got == pytest.approx(value, rel=1e-9, abs=1e-9), name
    stations = design.corner_lqr_values(car, actuator, Weights())
    balanced = parameter_values(system, "full-car-lqr-balanced")
    for corner, values in stations.items():
        for name, (value, _) in values.items():
            assert balanced[f"controller_{corner}.{name}"] == pytest.approx(value, rel=1e-9, abs=1e-12), (corner, name)
    modal = parameter_values(system, "full-car-modal-skyhook")
    for name, value in design.modal_dampings(car, MODAL_SKYHOOK_DESIGN["sky"]).items():
        fmi = {"heave_damping": "damping.heave", "pitch_damping": "damping.pitch", "roll_damping": "damping.roll"}[name]
        assert modal[f"controller.{fmi}"] == pytest.approx(value, rel=1e-12), name
