"""The full car's core (plant.full_car) against independent references.

- Decoupling: with identical left and right tracks and the pitch inertia I_y = m a b (dynamic
  index 1), each corner is exactly a quarter car (plant.quarter_car) with body mass m b / (2 L)
  at the front and m a / (2 L) at the rear: a rigid body has three degrees of freedom, so four
  corners decouple only in this symmetric case. Held and polynomial inputs, with and without
  tire lift-off.
- Symmetry: identical tracks leave roll and every left-right difference at 0; anti-phase tracks
  on a left-right symmetric car leave heave and pitch at 0.
- The equations: the matrices of the core against those of the car's energies written out here
  (kinetic, potential, dissipated), differentiated numerically, and the step response of that
  model (python-control) against the core's exact steps.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from plant.full_car import CORNERS, FullCar, FullCarParameters, matrices
from plant.quarter_car import QuarterCar, QuarterCarParameters

STEP, STOP = 1e-3, 2.0  # s
DECOUPLED = 1e-9  # of each signal's peak


def decoupled_parameters(**changes) -> FullCarParameters:
    """A car of distinct front and rear stations and a = b made unequal, with I_y = m a b."""
    base = FullCarParameters(front_spring_stiffness=22000.0, rear_spring_stiffness=26000.0,
                             front_damper_damping=1800.0, rear_damper_damping=2100.0,
                             front_wheel_mass=32.0, rear_wheel_mass=36.0)
    p = dataclasses.replace(base, **changes)
    return dataclasses.replace(p, pitch_inertia=p.body_mass * p.front_distance * p.rear_distance)


def quarter_cars(p: FullCarParameters) -> list[QuarterCar]:
    """The quarter car of each corner of the decoupled car."""
    shares = p.body_shares()
    cars = []
    for i, corner in enumerate(CORNERS):
        front = corner.startswith("f")
        cars.append(QuarterCar(QuarterCarParameters(
            body_mass=float(shares[i]),
            wheel_mass=p.front_wheel_mass if front else p.rear_wheel_mass,
            spring_stiffness=p.front_spring_stiffness if front else p.rear_spring_stiffness,
            damper_damping=p.front_damper_damping if front else p.rear_damper_damping,
            tire_stiffness=p.front_tire_stiffness if front else p.rear_tire_stiffness,
            tire_liftoff=p.tire_liftoff, gravity=p.gravity)))
    return cars


def inputs(t: float, front_height: float, rear_height: float) -> tuple:
    """Road (front, rear) and force (front, rear) with their first two time derivatives: a
    smooth bump and a step on each axle, a sine force."""
    def bump(t0, height):
        s = t - t0
        inside = 0.0 <= s <= 0.2
        w = 2 * math.pi / 0.2
        return ((height / 2 * (1 - math.cos(w * s)), height / 2 * w * math.sin(w * s),
                 height / 2 * w * w * math.cos(w * s)) if inside else (0.0, 0.0, 0.0))

    front = bump(0.1, front_height)
    rear = bump(0.35, rear_height)
    force = (300 * math.sin(9 * t), 2700 * math.cos(9 * t), -24300 * math.sin(9 * t))
    rear_force = (-200 * math.sin(13 * t), -2600 * math.cos(13 * t), 33800 * math.sin(13 * t))
    return front, rear, force, rear_force


def corner_name(corner: str, name: str) -> str:
    """The full car's name of a quarter-car output at ``corner``: ``fl.body.a``, ``der(fl.body.a)``."""
    return f"der({corner}.{name[4:-1]})" if name.startswith("der(") else f"{corner}.{name}"


def per_corner(front, rear) -> np.ndarray:
    return np.array([front, front, rear, rear], dtype=float)


def run_decoupled(p: FullCarParameters, heights: tuple[float, float], polynomial: bool):
    car, cars = FullCar(p), quarter_cars(p)
    names = ("body.z", "body.a", "wheel.z", "wheel.a", "suspension.velocity", "tire.force", "der(body.a)")
    full, quarter = [], []
    for k in range(round(STOP / STEP)):
        front, rear, force, rear_force = inputs(k * STEP, *heights)
        road = [per_corner(front[j], rear[j]) for j in range(3)]
        forces = [per_corner(force[j], rear_force[j]) for j in range(3)]
        rates = (road[1], road[2]) if polynomial else (None, None)
        force_rates = (forces[1], forces[2]) if polynomial else (None, None)
        outputs = car.outputs(road[0], forces[0], rates, force_rates)
        full.append([outputs[corner_name(c, n)] for c in CORNERS for n in names])
        row = []
        for i, one in enumerate(cars):
            r = (float(road[1][i]), float(road[2][i])) if polynomial else (0.0, 0.0)
            f = (float(forces[1][i]), float(forces[2][i])) if polynomial else (0.0, 0.0)
            values = one.outputs(float(road[0][i]), float(forces[0][i]), r, f)
            row += [values[n] for n in names]
            one.step(float(road[0][i]), float(forces[0][i]), STEP, r, f)
        quarter.append(row)
        car.step(road[0], forces[0], STEP, rates, force_rates)
    return np.array(full), np.array(quarter)


def assert_close(got: np.ndarray, expected: np.ndarray, tolerance: float, label: str):
    peaks = np.maximum(np.max(np.abs(expected), axis=0), 1e-300)
    worst = np.max(np.abs(got - expected), axis=0) / peaks
    assert np.all(worst <= tolerance), f"{label}: worst {worst.max():.3g} of its peak (column {int(worst.argmax())})"


@pytest.mark.parametrize("polynomial", [False, True], ids=["held", "polynomial"])
def test_a_decoupled_full_car_is_four_quarter_cars(polynomial):
    full, quarter = run_decoupled(decoupled_parameters(), (0.05, 0.03), polynomial)
    assert_close(full, quarter, DECOUPLED, "decoupled corners")


def test_a_decoupled_full_car_with_lift_off_is_four_quarter_cars_with_lift_off():
    """A 0.25 m bump throws the wheels off the road: the contact changes of each corner, located
    inside the steps, are those of its quarter car."""
    p = decoupled_parameters(tire_liftoff=True)
    full, quarter = run_decoupled(p, (0.25, 0.2), polynomial=True)
    contact = full[:, [7 * i + 5 for i in range(4)]]
    airborne = np.isclose(contact, -p.static_loads(), rtol=1e-12)
    assert airborne.any(axis=0).all(), "every wheel leaves the road"
    assert_close(full, quarter, DECOUPLED, "decoupled corners with lift-off")


def test_identical_tracks_leave_roll_and_every_left_right_difference_at_zero():
    p = FullCarParameters(front_antiroll=8000.0, rear_antiroll=3000.0)
    car, rows = FullCar(p), []
    names = ("body.z", "wheel.z", "body.a", "tire.force")
    for k in range(round(STOP / STEP)):
        front, rear, force, rear_force = inputs(k * STEP, 0.05, 0.03)
        road, forces = per_corner(front[0], rear[0]), per_corner(force[0], rear_force[0])
        car.step(road, forces, STEP)
        out = car.outputs(road, forces)
        rows.append([out["roll.angle"] * p.front_track, out["pitch.angle"] * p.wheelbase,
                     *(out[f"{axle}{side}.{name}"] for axle in "fr" for name in names for side in "lr")])
    rows = np.array(rows)
    scale = np.max(np.abs(rows[:, 2:]))
    assert np.max(np.abs(rows[:, 0])) <= 1e-12 * np.max(np.abs(rows[:, 1])), "roll"
    left, right = rows[:, 2::2], rows[:, 3::2]
    assert_close(left, right, 1e-12, "left against right")
    assert np.max(np.abs(rows[:, 1])) > 1e-3 and scale > 0  # the bumps pitched the body


def test_anti_phase_tracks_leave_heave_and_pitch_at_zero():
    p = FullCarParameters(front_antiroll=8000.0)
    car, rows = FullCar(p), []
    for k in range(round(STOP / STEP)):
        front, rear, _, _ = inputs(k * STEP, 0.05, 0.03)
        road = np.array([front[0], -front[0], rear[0], -rear[0]])
        car.step(road, np.zeros(4), STEP)
        out = car.outputs(road, np.zeros(4))
        rows.append([out["heave.z"], out["pitch.angle"] * p.wheelbase, out["roll.angle"] * p.front_track])
    rows = np.array(rows)
    rolled = np.max(np.abs(rows[:, 2]))
    assert rolled > 1e-3
    assert np.max(np.abs(rows[:, :2])) <= 1e-12 * rolled, np.max(np.abs(rows[:, :2])) / rolled


# -- the equations, from the energies ----------------------------------------------------------

def energies(p: FullCarParameters):
    """Kinetic, potential and dissipation functions of q = [z, theta, phi, w (4)] and the road x0,
    written from the geometry: the body points, the springs, the bars, the tires."""
    a, b, tf, tr = p.front_distance, p.rear_distance, p.front_track, p.rear_track
    points = [(a, tf / 2), (a, -tf / 2), (-b, tr / 2), (-b, -tr / 2)]
    k2 = [p.front_spring_stiffness] * 2 + [p.rear_spring_stiffness] * 2
    c2 = [p.front_damper_damping] * 2 + [p.rear_damper_damping] * 2
    k1 = [p.front_tire_stiffness] * 2 + [p.rear_tire_stiffness] * 2
    m1 = [p.front_wheel_mass] * 2 + [p.rear_wheel_mass] * 2

    def point(q, i):
        x, y = points[i]
        return q[0] - x * q[1] + y * q[2]  # nose down and left side up positive

    def stroke(q, i):
        return point(q, i) - q[3 + i]

    def kinetic(v):
        return 0.5 * (p.body_mass * v[0] ** 2 + p.pitch_inertia * v[1] ** 2 + p.roll_inertia * v[2] ** 2
                      + sum(m1[i] * v[3 + i] ** 2 for i in range(4)))

    def potential(q, road):
        springs = sum(0.5 * k2[i] * stroke(q, i) ** 2 for i in range(4))
        bars = 0.5 * p.front_antiroll * (stroke(q, 0) - stroke(q, 1)) ** 2 \
            + 0.5 * p.rear_antiroll * (stroke(q, 2) - stroke(q, 3)) ** 2
        tires = sum(0.5 * k1[i] * (road[i] - q[3 + i]) ** 2 for i in range(4))
        return springs + bars + tires

    def dissipated(v):
        return sum(0.5 * c2[i] * stroke(v, i) ** 2 for i in range(4))

    return kinetic, potential, dissipated, stroke


def hessian(function, size: int) -> np.ndarray:
    """The matrix of a quadratic form, from its values at unit vectors and their sums."""
    unit = np.eye(size)
    return np.array([[function(unit[i] + unit[j]) - function(unit[i]) - function(unit[j]) + function(0 * unit[0])
                      for j in range(size)] for i in range(size)])


def reference_model(p: FullCarParameters):
    """(A, B) from the energies: M q'' + C q' + K q = G x0 + D^T F."""
    kinetic, potential, dissipated, stroke = energies(p)
    mass = hessian(kinetic, 7)
    both = hessian(lambda v: potential(v[:7], v[7:]), 11)  # q and x0 together
    stiffness, coupling = both[:7, :7], -both[:7, 7:]
    damping = hessian(dissipated, 7)
    forces = np.array([[stroke(np.eye(7)[j], i) for i in range(4)] for j in range(7)])  # F_i does work on Y_i
    inverse = np.linalg.inv(mass)
    a = np.block([[np.zeros((7, 7)), np.eye(7)], [-inverse @ stiffness, -inverse @ damping]])
    b = np.vstack([np.zeros((7, 8)), inverse @ np.hstack([coupling, forces])])
    return a, b


def test_the_cores_equations_are_those_of_the_cars_energies():
    p = FullCarParameters(front_antiroll=8000.0, rear_antiroll=3000.0, rear_track=1.55, roll_inertia=500.0)
    a, b = matrices(p)
    a_ref, b_ref = reference_model(p)
    assert np.allclose(a, a_ref, rtol=1e-9, atol=1e-9 * np.max(np.abs(a_ref)))
    assert np.allclose(b[:, :8], b_ref, rtol=1e-9, atol=1e-9 * np.max(np.abs(b_ref)))
    assert np.all(b[:, 8] == 0.0)  # the constant input acts on airborne wheels only


def test_the_cores_exact_steps_follow_the_energies_model_in_python_control():
    control = pytest.importorskip("control")
    p = FullCarParameters(front_antiroll=8000.0, rear_antiroll=3000.0)
    a_ref, b_ref = reference_model(p)
    outputs = np.zeros((3, 14))
    outputs[0, 0], outputs[1, 1], outputs[2, 2] = 1.0, 1.0, 1.0  # heave, pitch, roll
    model = control.ss(a_ref, b_ref, outputs, np.zeros((3, 8)))
    times = np.arange(0.0, 1.5 + STEP / 2, STEP)
    road = np.zeros((8, times.size))
    # the front left wheel alone over a bump: heave, pitch and roll; piecewise linear between the
    # samples, as forced_response takes an input, and so given to the core with its slopes
    road[0] = 0.05 * np.sin(np.clip(times - 0.1, 0.0, 0.5) * 2 * np.pi) ** 2
    reference = control.forced_response(model, times, road).outputs
    slopes = np.diff(road[:4], axis=1) / STEP
    car, got = FullCar(p), []
    for k, t in enumerate(times):
        out = car.outputs(road[:4, k], np.zeros(4))
        got.append([out["heave.z"], out["pitch.angle"], out["roll.angle"]])
        if k < slopes.shape[1]:
            car.step(road[:4, k], np.zeros(4), STEP, (slopes[:, k], None))
    assert_close(np.array(got), reference.T, 1e-9, "heave, pitch and roll after a bump under one wheel")


# -- the built FMUs -----------------------------------------------------------------------------

def test_the_built_full_car_fmu_decoupled_is_the_built_quarter_car_fmu(built):
    """fmus/FullCar.fmu and fmus/QuarterCar.fmu through fmpy, inputs held over each step as a
    plain importer holds them: each corner of the decoupled car (I_y = m a b, identical left and
    right tracks) is the quarter car of its corner's body share, within 1e-9 of the peak."""
    from fmpy import simulate_fmu

    p = decoupled_parameters()
    times = np.arange(0.0, STOP + STEP / 2, STEP)
    rows = [inputs(t, 0.05, 0.03) for t in times]
    front_road, rear_road = np.array([r[0][0] for r in rows]), np.array([r[1][0] for r in rows])
    front_force, rear_force = np.array([r[2][0] for r in rows]), np.array([r[3][0] for r in rows])
    signals = {"fl": (front_road, front_force), "fr": (front_road, front_force),
               "rl": (rear_road, rear_force), "rr": (rear_road, rear_force)}
    names = [(f"{c}.{n}", n) for c in CORNERS for n in ("road.z", "actuator.force")]
    table = np.zeros(times.size, dtype=[("time", float), *((name, float) for name, _ in names)])
    table["time"] = times
    for corner, (road, force) in signals.items():
        table[f"{corner}.road.z"], table[f"{corner}.actuator.force"] = road, force
    start = {"body.mass": p.body_mass, "body.pitch_inertia": p.pitch_inertia,
             "front.spring.stiffness": p.front_spring_stiffness, "rear.spring.stiffness": p.rear_spring_stiffness,
             "front.damper.damping": p.front_damper_damping, "rear.damper.damping": p.rear_damper_damping,
             "front.wheel.mass": p.front_wheel_mass, "rear.wheel.mass": p.rear_wheel_mass}
    watched = ("body.z", "body.a", "wheel.z", "wheel.a", "suspension.deflection", "tire.force")
    full = simulate_fmu(str(built / "FullCar.fmu"), stop_time=STOP, step_size=STEP, output_interval=STEP,
                        input=table, start_values=start, output=[f"{c}.{n}" for c in CORNERS for n in watched])
    for i, (corner, quarter) in enumerate(zip(CORNERS, quarter_cars(p))):
        road, force = signals[corner]
        single = np.zeros(times.size, dtype=[("time", float), ("road.z", float), ("actuator.force", float)])
        single["time"], single["road.z"], single["actuator.force"] = times, road, force
        q = quarter.parameters
        reference = simulate_fmu(str(built / "QuarterCar.fmu"), stop_time=STOP, step_size=STEP,
                                 output_interval=STEP, input=single, output=list(watched),
                                 start_values={"body.mass": q.body_mass, "wheel.mass": q.wheel_mass,
                                               "spring.stiffness": q.spring_stiffness,
                                               "damper.damping": q.damper_damping})
        got = np.column_stack([full[f"{corner}.{n}"] for n in watched])
        expected = np.column_stack([reference[n] for n in watched])
        assert_close(got, expected, DECOUPLED, f"the {corner} corner of the FMU")


# -- the co-simulated car against its linear model -----------------------------------------------

DWELL_FREQUENCIES = (5.0, 12.0, 50.0, 100.0)  # rad/s: under, at and above the body modes, and the 100 rad/s
SETTLE = 6.0  # s: the slowest body mode (damping about 0.2 at about 7 rad/s) decayed to 1e-4 of its start


def dwell(system, configuration: str, omega: float, phase: float) -> np.ndarray:
    """Complex amplitudes of heave, pitch and roll per metre of road sine, co-simulated at 1 ms."""
    from cosim import simulate

    period = 2 * math.pi / omega
    cycles = math.ceil(1.5 / period)  # whole periods over at least 1.5 s
    result = simulate(system, configuration, {"road.profile": "sine", "road.frequency": omega, "road.height": 0.01,
                                              "road.time": 0.0, "road.sine.phase": phase},
                      stop_time=round((SETTLE + cycles * period) / STEP) * STEP, step_size=STEP)
    t = result["time"]
    keep = t >= t[-1] - cycles * period - 1e-12
    basis = np.column_stack([np.sin(omega * t[keep]), np.cos(omega * t[keep]), np.ones(keep.sum())])
    amplitudes = []
    for name in ("plant.heave.z", "plant.pitch.angle", "plant.roll.angle"):
        (a, b, _), *_ = np.linalg.lstsq(basis, result[name][keep], rcond=None)
        amplitudes.append(complex(a, b) / 0.01)  # against the front left road, sin(omega t)
    return np.array(amplitudes)


def linear_response(p: FullCarParameters, omega: float, phase: float, delay: float) -> np.ndarray:
    """Heave, pitch and roll per metre of the sine at the front left wheel, from the car's energies:
    the right track's sine ``phase`` ahead, the rear wheels ``delay`` seconds behind the front ones."""
    a, b = reference_model(p)
    road = np.array([1.0, np.exp(1j * phase), np.exp(-1j * omega * delay), np.exp(1j * (phase - omega * delay))])
    state = np.linalg.solve(1j * omega * np.eye(14) - a, b[:, :4] @ road)
    return state[:3]  # the phasor of sin: z = Im(Z e^{i omega t}), as the fit's (a, b) = (Re, Im)


@pytest.mark.parametrize("phase", [0.0, math.pi], ids=["in phase", "anti-phase"])
def test_the_co_simulated_passive_car_has_the_frequency_response_of_its_energies(system, phase):
    """full-car-passive (the actuators' gains and C1 zero: the car alone) on sine tracks, in phase
    (heave and pitch) and in anti-phase (roll), heave, pitch and roll within 0.01 dB and 0.1 degree of
    the linear model of the car's energies, the rear wheels a wheelbase behind."""
    from cosim import parameter_values

    values = parameter_values(system, "full-car-passive")
    p = FullCarParameters()
    delay = values["road.wheelbase"] / values["road.speed"]
    for omega in DWELL_FREQUENCIES:
        got, expected = dwell(system, "full-car-passive", omega, phase), linear_response(p, omega, phase, delay)
        for name, g, e in zip(("heave", "pitch", "roll"), got, expected):
            if abs(e) < 1e-9 * np.max(np.abs(expected)):  # heave and pitch in anti-phase, roll in phase: 0
                assert abs(g) <= 1e-6 * np.max(np.abs(expected)), (name, omega, g)
                continue
            assert abs(20 * math.log10(abs(g) / abs(e))) < 0.01, (name, omega, abs(g), abs(e))
            assert abs(math.degrees(np.angle(g / e))) < 0.1, (name, omega, np.angle(g / e))


def closed_loop(p: FullCarParameters, values: dict) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the car with the thesis's law at each corner, written here from the equations of
    SPEC (eq. 4.4 and eq. 4.20 with C2 = C4 = 0, as thesis-ch4-optimised has them): the car's
    energies model and, per corner, tau F' + F = -C1 Y' + G i, G_nom i = C3 x1' + C5 x2' - C6 (x1 - x2),
    with x2 the corner's body point and x1 its wheel; state [q, q', F], input the four roads."""
    a_car, b_car = reference_model(p)
    x, y = p.positions()
    body = np.column_stack([np.ones(4), -x, y])
    a = np.zeros((18, 18))
    a[:14, :14], a[:14, 14:] = a_car, b_car[:, 4:]
    for i, corner in enumerate(CORNERS):
        tau, c1, g = (float(values[f"actuator_{corner}.{n}"]) for n in ("time_constant", "damping", "gain"))
        c2, c3, c4, c5, c6, g_nom = (float(values[f"controller_{corner}.{n}"]) for n in (
            "gain.wheel_acceleration", "gain.wheel_velocity", "gain.body_acceleration", "gain.body_velocity",
            "gain.deflection", "actuator_gain"))
        assert c2 == c4 == 0.0  # no acceleration feedback: no algebraic loop in this model
        point, point_rate, wheel, wheel_rate = (np.zeros(18) for _ in range(4))
        point[:3], point_rate[7:10] = body[i], body[i]
        wheel[3 + i], wheel_rate[10 + i] = 1.0, 1.0
        current = (c3 * wheel_rate + c5 * point_rate + c6 * (point - wheel)) / g_nom
        force = np.zeros(18)
        force[14 + i] = 1.0
        a[14 + i] = (-force - c1 * (point_rate - wheel_rate) + g * current) / tau
    b = np.zeros((18, 4))
    b[:14] = b_car[:, :4]
    return a, b


def test_the_co_simulated_car_with_the_thesis_law_at_each_corner_has_its_linear_models_response(system):
    """full-car-thesis-ch4-optimised (four LinearActuator and four FeedbackController instances) on
    in-phase and anti-phase sine tracks: heave, pitch and roll within 0.01 dB and 0.1 degree of the
    closed loop written out here, the rear wheels a wheelbase behind."""
    from cosim import parameter_values

    values = parameter_values(system, "full-car-thesis-ch4-optimised")
    a, b = closed_loop(FullCarParameters(), values)
    assert np.max(np.linalg.eigvals(a).real) < 0  # the loop is stable
    delay = values["road.wheelbase"] / values["road.speed"]
    for phase in (0.0, math.pi):
        for omega in DWELL_FREQUENCIES:
            road = np.array([1.0, np.exp(1j * phase), np.exp(-1j * omega * delay),
                             np.exp(1j * (phase - omega * delay))])
            expected = np.linalg.solve(1j * omega * np.eye(18) - a, b @ road)[:3]
            got = dwell(system, "full-car-thesis-ch4-optimised", omega, phase)
            for name, g, e in zip(("heave", "pitch", "roll"), got, expected):
                if abs(e) < 1e-9 * np.max(np.abs(expected)):
                    assert abs(g) <= 1e-6 * np.max(np.abs(expected)), (name, omega, g)
                    continue
                assert abs(20 * math.log10(abs(g) / abs(e))) < 0.01, (name, omega, phase, abs(g), abs(e))
                assert abs(math.degrees(np.angle(g / e))) < 0.1, (name, omega, phase, np.angle(g / e))


def test_the_whole_cars_road_follows_its_centre_of_gravity(system):
    """Issue 37, finding 4: with plant.cg.front = 1.4 m the car's wheelbase is 3.203 m, but the road's
    stayed 2.814 m (written into road.ssv by the build). The rear wheels now meet the left track's
    bump a wheelbase behind the front ones: (cg.front + cg.rear) / speed later, the car's own values;
    the road's tracks are the car's."""
    from cosim import parameter_values, simulate

    configuration, cg_front = "full-car-passive", 1.4
    values = parameter_values(system, configuration, {"plant.cg.front": cg_front})
    wheelbase = cg_front + values["plant.cg.rear"]
    assert values["road.wheelbase"] == pytest.approx(wheelbase)
    assert (values["road.track.front"], values["road.track.rear"]) == (values["plant.track.front"],
                                                                        values["plant.track.rear"])
    result = simulate(system, configuration, {"plant.cg.front": cg_front}, stop_time=0.5, step_size=1e-3)
    speed = values["road.speed"]
    for front, rear in (("fl", "rl"), ("fr", "rr")):
        started = {corner: result["time"][np.argmax(np.abs(result[f"road.{corner}.z"]) > 1e-9)]
                   for corner in (front, rear)}
        if not np.any(np.abs(result[f"road.{front}.z"]) > 1e-9):
            continue  # the level track
        assert started[rear] - started[front] == pytest.approx(wheelbase / speed, abs=1.5e-3), (front, started)
    assert values["road.wheelbase"] != parameter_values(system, configuration)["road.wheelbase"]
