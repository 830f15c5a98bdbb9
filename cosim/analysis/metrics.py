"""Ride metrics of a co-simulated run: the one place where they are computed.

Integrals are trapezoidal over the run's communication points (``time``), in SI units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import cumulative_trapezoid
from scipy.signal import cont2discrete, lfilter

from cosim.analysis.defaults import SEAT_POSITION
from cosim.errors import ConfigurationError
from cosim.runtime.results import Result
from cosim.runtime.full_car_instances import PLANT, corner_instances
from fmu_runtime.declarations import from_fmi_values
from fmu_runtime.vehicle import body_point_rows
from plant.full_car import CORNERS, FullCarParameters
from plant.quarter_car import STANDARD_GRAVITY


@dataclass(frozen=True)
class StepMetrics:
    """Peak and integral measures of one response, SI units."""

    peak_body_acceleration: float  # m/s2, max |x2''|
    integral_square_body_acceleration: float  # m2/s3, J = integral of x2''^2 dt
    peak_suspension_deflection: float  # m, max |x2 - x1|
    airborne_time: float  # s, time with the tire off the road


def integral_square(result: Result, name: str = "plant.body.a") -> float:
    """The integral of ``name`` squared over the run: J for body acceleration [m2/s3]."""
    return float(np.trapezoid(result[name] ** 2, result["time"]))


def running_integral_square(result: Result, name: str = "plant.body.a") -> np.ndarray:
    """The integral of ``name`` squared from the start to each point, J(t) for body acceleration."""
    return cumulative_trapezoid(result[name] ** 2, result["time"], initial=0.0)


def root_mean_square(result: Result, name: str) -> float:
    """The RMS of ``name`` over the run: sqrt(integral of its square / duration)."""
    return window_rms(result[name], result["time"])


def peak(result: Result, name: str) -> float:
    """max |``name``| over the run."""
    return float(np.max(np.abs(result[name])))


def airborne_time(result: Result) -> float:
    """Time with ``plant.tire.contact`` at 0 [s] (trapezoidal: within a step of the located events)."""
    return float(np.trapezoid(1.0 - result["plant.tire.contact"], result["time"]))


def step_metrics(result: Result) -> StepMetrics:
    """The metrics of ``result`` over the whole run."""
    return StepMetrics(
        peak_body_acceleration=peak(result, "plant.body.a"),
        integral_square_body_acceleration=integral_square(result),
        peak_suspension_deflection=peak(result, "plant.suspension.deflection"),
        airborne_time=airborne_time(result),
    )


# -- ride comfort, road holding and travel (ISO 2631-1, ISO 8608 roads) ------------------------
#
# ISO 2631-1:1997 Annex A: a frequency weighting as the product of a band limit (high pass at f1,
# low pass at f2, both second-order Butterworth), an acceleration-velocity transition (f3, f4, Q4)
# and an upward step (f5, Q5, f6, Q6; none where f5 = f6 = inf). Wk is the principal weighting of
# vertical acceleration on a seat, We that of rotational (pitch and roll) acceleration; their
# parameters are Annex A's, as ISO 8041 lists them too. Table 3 of the standard gives Wk at the
# nominal one-third-octave frequencies; tests/test_beyond.py holds the filter to it, and
# tests/test_vehicle_control.py holds We to Annex A's definition.
WEIGHTINGS = {
    "Wk": {"f1": 0.4, "f2": 100.0, "f3": 12.5, "f4": 12.5, "Q4": 0.63, "f5": 2.37, "Q5": 0.91, "f6": 3.35, "Q6": 0.91},
    "We": {"f1": 0.4, "f2": 100.0, "f3": 1.0, "f4": 1.0, "Q4": 0.63, "f5": math.inf, "Q5": 1.0, "f6": math.inf,
           "Q6": 1.0},
}
# ISO 2631-1 8.2.3 (comfort, seated person): the multiplying factors of the seat surface's axes; the
# vertical z, and the rotational ones about x (roll, rx) and y (pitch, ry), in m/rad
SEAT_FACTORS = {"vertical": 1.0, "roll": 0.63, "pitch": 0.40}


def weighting_sections(weighting: str = "Wk") -> list[tuple[np.ndarray, np.ndarray]]:
    """``weighting`` (a key of WEIGHTINGS) as second-order sections (numerator, denominator) in s,
    each of polynomial coefficients: the band limit's two, the a-v transition, the upward step
    where it has one."""
    c = WEIGHTINGS[weighting]
    w = {key: 2.0 * math.pi * value for key, value in c.items() if key.startswith("f")}
    w1, w2, w3, w4, w5, w6 = (w[f"f{k}"] for k in range(1, 7))
    sections = [
        (np.array([1.0, 0.0, 0.0]), np.array([1.0, math.sqrt(2.0) * w1, w1 ** 2])),  # high pass
        (np.array([w2 ** 2]), np.array([1.0, math.sqrt(2.0) * w2, w2 ** 2])),  # low pass
        (np.array([w4 ** 2 / w3, w4 ** 2]), np.array([1.0, w4 / c["Q4"], w4 ** 2])),  # a-v transition
    ]
    if math.isfinite(w5):
        # (1 + s/(Q5 w5) + (s/w5)^2) / (1 + s/(Q6 w6) + (s/w6)^2) (w5/w6)^2, in monic form
        sections.append((np.array([1.0, w5 / c["Q5"], w5 ** 2]), np.array([1.0, w6 / c["Q6"], w6 ** 2])))
    return sections


def weighting_response(frequency: np.ndarray, weighting: str = "Wk") -> np.ndarray:
    """The complex ``weighting`` (Wk or We) at ``frequency`` [Hz]."""
    s = 2j * math.pi * np.asarray(frequency, dtype=float)
    response = np.ones_like(s)
    for numerator, denominator in weighting_sections(weighting):
        response = response * np.polyval(numerator, s) / np.polyval(denominator, s)
    return response


def weighted(signal: np.ndarray, time: np.ndarray, weighting: str = "Wk") -> np.ndarray:
    """``signal`` filtered by ``weighting`` (Wk or We), from rest at ``time[0]``: each section
    discretised exactly for a signal linear between samples (first-order hold,
    scipy.signal.cont2discrete) and run by lfilter.

    Raises:
        ConfigurationError: for samples not evenly spaced in time (a run's results always are).
    """
    relative = np.asarray(time, dtype=float) - time[0]
    steps = np.diff(relative)
    if steps.size == 0 or not np.all(steps > 0) or np.ptp(steps) > 1e-6 * steps[0]:
        raise ConfigurationError(f"the {weighting} filter needs samples evenly spaced in time (at least two)")
    result = np.asarray(signal, dtype=float)
    for numerator, denominator in weighting_sections(weighting):
        b, a, _ = cont2discrete((numerator, denominator), float(steps.mean()), method="foh")
        result = lfilter(np.ravel(b), a, result)
    return result


@dataclass(frozen=True)
class RideMetrics:
    """What a suspension engineer compares designs on, over one evaluation window, SI units.

    Dynamic tire load is ``plant.tire.force`` (the tire force from static equilibrium) over the
    static wheel load (M1 + M2) g; travel is ``plant.suspension.deflection``; actuator power is the
    mechanical power F Y' it delivers to the suspension (positive: the actuator drives it), and for
    the HydraulicActuator also the hydraulic power Ps q_supply it draws from the supply.
    """

    weighted_rms_body_acceleration: float  # m/s2, a_w: ISO 2631-1 Wk-weighted RMS
    vdv: float  # m/s1.75, vibration dose value (integral of a_w^4 dt)^(1/4)
    rms_body_acceleration: float  # m/s2, unweighted
    rms_tire_load: float  # 1, RMS dynamic tire load / static load
    peak_tire_load: float  # 1, max |dynamic tire load| / static load
    rms_travel: float  # m
    peak_travel: float  # m
    peak_force: float  # N, max |F|
    peak_power: float  # W, max F Y'
    mean_power: float  # W, mean F Y' (negative: the actuator dissipates on balance)
    peak_hydraulic_power: float  # W, max Ps q_supply (NaN for another actuator)
    mean_hydraulic_power: float  # W, mean Ps q_supply (NaN for another actuator)
    airborne_time: float  # s

    UNITS = {"weighted_rms_body_acceleration": "m/s2", "vdv": "m/s1.75", "rms_body_acceleration": "m/s2",
             "rms_tire_load": "1", "peak_tire_load": "1", "rms_travel": "m", "peak_travel": "m",
             "peak_force": "N", "peak_power": "W", "mean_power": "W", "peak_hydraulic_power": "W",
             "mean_hydraulic_power": "W", "airborne_time": "s"}

    def as_dict(self) -> dict[str, float]:
        return {name: getattr(self, name) for name in self.UNITS}


def static_wheel_load(parameters: dict) -> float:
    """(M1 + M2) g [N] from a run's ``instance.variable`` parameter values."""
    try:
        masses = float(parameters["plant.body.mass"]) + float(parameters["plant.wheel.mass"])
    except KeyError as missing:
        raise ConfigurationError(f"the ride metrics need {missing.args[0]} (the run's parameters do not say)") from None
    return masses * float(parameters.get("plant.gravity", STANDARD_GRAVITY))


def metrics_window(time: np.ndarray, start: float) -> np.ndarray:
    """The communication points from ``start`` on (up to rounding), where the ride metrics are taken.

    Raises:
        ConfigurationError: a window of fewer than two points.
    """
    window = time >= start - 1e-9 * max(1.0, abs(start))
    if np.count_nonzero(window) < 2:
        raise ConfigurationError(f"metrics from t = {start!r} s: the run ends at {time[-1]:.6g} s; "
                                 "expected a start at least two points before its end")
    return window


def window_rms(values: np.ndarray, t: np.ndarray) -> float:
    """The RMS of ``values`` sampled at ``t``: sqrt(integral of their square / duration), trapezoidal."""
    return math.sqrt(float(np.trapezoid(values ** 2, t)) / (t[-1] - t[0]))


def vibration_dose(values: np.ndarray, t: np.ndarray) -> float:
    """The vibration dose value (integral of values^4 dt)^(1/4) of weighted ``values`` sampled at ``t``."""
    return float(np.trapezoid(values ** 4, t)) ** 0.25


def seat_point(seat: tuple[float, float]) -> tuple[float, float, float]:
    """The seat at (x, y) from the centre of gravity as gains on [z, theta, phi] of its vertical
    motion, z - x theta + y phi (fmu_runtime.vehicle.body_point_rows)."""
    return body_point_rows((float(seat[0]),), (float(seat[1]),))[0]


def vibration_total_value(vertical: float, roll: float, pitch: float) -> float:
    """ISO 2631-1's point vibration total value of a seat surface's weighted RMS accelerations
    (vertical, roll, pitch) with the seated person's multiplying factors (SEAT_FACTORS)."""
    return math.sqrt((SEAT_FACTORS["vertical"] * vertical) ** 2 + (SEAT_FACTORS["roll"] * roll) ** 2
                     + (SEAT_FACTORS["pitch"] * pitch) ** 2)


class FullCarMetrics(dict):
    """The whole car's ride metrics (:func:`full_car_metrics`), with ``as_dict`` as RideMetrics has it."""

    def as_dict(self) -> dict[str, float]:
        return dict(self)


def ride_metrics(result: Result, start: float = 0.0,
                 seat: tuple[float, float] = SEAT_POSITION) -> "RideMetrics | FullCarMetrics":
    """The ride metrics of ``result`` over ``start`` to its end (a random road's warm-up left out);
    for a whole car's run, :func:`full_car_metrics` (with the comfort of the seat at ``seat``).

    The Wk filter runs from the start of the run, so that its own transient is over by ``start``.

    Raises:
        ConfigurationError: a window of fewer than two points, or a run without the plant's masses.
    """
    if f"{PLANT}.heave.a" in result.columns:
        return FullCarMetrics(full_car_metrics(result, start, seat))
    time = result["time"]
    window = metrics_window(time, start)
    t = time[window]
    duration = t[-1] - t[0]
    load = static_wheel_load(result.parameters)

    def rms(values: np.ndarray) -> float:
        return window_rms(values, t)

    comfort = weighted(result["plant.body.a"], time)[window]
    tire, travel = result["plant.tire.force"][window], result["plant.suspension.deflection"][window]
    force = result["actuator.force"][window]
    power = force * result["plant.suspension.velocity"][window]
    if "actuator.supply.flow" in result.columns and "actuator.pressure.supply" in result.parameters:
        hydraulic = float(result.parameters["actuator.pressure.supply"]) * result["actuator.supply.flow"][window]
        hydraulic_peak, hydraulic_mean = float(np.max(hydraulic)), float(np.trapezoid(hydraulic, t)) / duration
    else:
        hydraulic_peak = hydraulic_mean = math.nan
    return RideMetrics(
        weighted_rms_body_acceleration=rms(comfort),
        vdv=vibration_dose(comfort, t),
        rms_body_acceleration=rms(result["plant.body.a"][window]),
        rms_tire_load=rms(tire) / load,
        peak_tire_load=float(np.max(np.abs(tire))) / load,
        rms_travel=rms(travel),
        peak_travel=float(np.max(np.abs(travel))),
        peak_force=float(np.max(np.abs(force))),
        peak_power=float(np.max(power)),
        mean_power=float(np.trapezoid(power, t)) / duration,
        peak_hydraulic_power=hydraulic_peak,
        mean_hydraulic_power=hydraulic_mean,
        airborne_time=float(np.trapezoid(1.0 - result["plant.tire.contact"][window], t)),
    )


# -- the whole car ------------------------------------------------------------------------------
#
# Each corner of the FullCar is a wheel station with the quarter car's signals under its prefix, its
# actuator and controller the instances actuator_<corner> and controller_<corner>
# (cosim.export.full_car): the ride metrics of a corner are the quarter car's, computed on a view of
# the run that names the corner's signals as the quarter car's, with the corner's static load.

def corner_view(result: Result, corner: str) -> Result:
    """``result`` of a full-car run as a wheel station's: ``plant.<corner>.x`` as ``plant.x``,
    ``actuator_<corner>.y`` as ``actuator.y``; its parameters the corner's (body mass its share of
    the body at rest, wheel mass its axle's)."""
    actuator, controller = corner_instances(corner)
    names = {f"{PLANT}.{corner}.": "plant.", f"{actuator}.": "actuator.", f"{controller}.": "controller."}

    def renamed(name: str) -> str | None:
        for prefix, local in names.items():
            if name.startswith(prefix):
                return local + name[len(prefix):]
        return None

    keep = [(i, local) for i, name in enumerate(result.columns) if (local := renamed(name))]
    columns = ["time"] + [name for _, name in keep]
    data = result.data[:, [result.columns.index("time")] + [i for i, _ in keep]]
    car = from_fmi_values(FullCarParameters, {k[len("plant."):]: v for k, v in result.parameters.items()
                                              if k.startswith("plant.")}, "plant")
    index = CORNERS.index(corner)
    front = corner.startswith("f")
    parameters = {local: v for k, v in result.parameters.items() if (local := renamed(k))}
    parameters.update({"plant.body.mass": float(car.body_shares()[index]), "plant.gravity": car.gravity,
                       "plant.wheel.mass": car.front_wheel_mass if front else car.rear_wheel_mass})
    return Result(columns, data, result.configuration, result.step_size, parameters)


def full_car_metrics(result: Result, start: float = 0.0, seat: tuple[float, float] = SEAT_POSITION) -> dict[str, float]:
    """The whole car's ride metrics from ``start`` on: each corner's (:func:`ride_metrics` of its
    :func:`corner_view`, keys ``fl.weighted_rms_body_acceleration`` ...: per wheel the RMS and peak
    dynamic tire load over its static load, per corner the RMS and peak travel); the body's RMS
    heave, pitch and roll accelerations at the centre of gravity; the worst corner's RMS tire load
    and peak travel, the four actuators' mean power together; and the whole-body comfort (ISO
    2631-1) of a seated person at ``seat`` = (x, y) [m] from the centre of gravity (x forward, y
    to the left): the seat's vertical acceleration z'' - x theta'' + y phi'' Wk-weighted, the pitch
    and roll accelerations We-weighted, each one's RMS and VDV, and the point vibration total value
    sqrt(a_wz^2 + (0.63 a_w,roll)^2 + (0.40 a_w,pitch)^2) of the seat surface's axes that the car moves
    (SEAT_FACTORS, the standard's multiplying factors for comfort)."""
    corners = {corner: ride_metrics(corner_view(result, corner), start) for corner in CORNERS}
    time = result["time"]
    window = metrics_window(time, start)
    t = time[window]

    def rms(values: np.ndarray) -> float:
        return window_rms(values, t)

    def vdv(values: np.ndarray) -> float:
        return vibration_dose(values, t)

    heave, pitch, roll = (result[f"{PLANT}.{name}"] for name in ("heave.a", "pitch.acceleration", "roll.acceleration"))
    point = seat_point(seat)
    vertical = weighted(point[0] * heave + point[1] * pitch + point[2] * roll, time, "Wk")[window]
    pitch_w, roll_w = weighted(pitch, time, "We")[window], weighted(roll, time, "We")[window]
    metrics = {"vibration_total_value": vibration_total_value(rms(vertical), rms(roll_w), rms(pitch_w)),
               "seat_weighted_rms_acceleration": rms(vertical), "seat_vdv": vdv(vertical),
               "weighted_rms_pitch_acceleration": rms(pitch_w), "pitch_vdv": vdv(pitch_w),
               "weighted_rms_roll_acceleration": rms(roll_w), "roll_vdv": vdv(roll_w),
               "rms_heave_acceleration": rms(heave[window]), "rms_pitch_acceleration": rms(pitch[window]),
               "rms_roll_acceleration": rms(roll[window]),
               "worst_rms_tire_load": max(m.rms_tire_load for m in corners.values()),
               "worst_peak_tire_load": max(m.peak_tire_load for m in corners.values()),
               "worst_rms_travel": max(m.rms_travel for m in corners.values()),
               "worst_peak_travel": max(m.peak_travel for m in corners.values()),
               "total_mean_power": sum(m.mean_power for m in corners.values())}
    for corner, m in corners.items():
        metrics.update({f"{corner}.{name}": value for name, value in m.as_dict().items()})
    return metrics


FULL_CAR_UNITS = {"vibration_total_value": "m/s2", "seat_weighted_rms_acceleration": "m/s2", "seat_vdv": "m/s1.75",
                  "weighted_rms_pitch_acceleration": "rad/s2", "pitch_vdv": "rad/s1.75",
                  "weighted_rms_roll_acceleration": "rad/s2", "roll_vdv": "rad/s1.75",
                  "rms_heave_acceleration": "m/s2", "rms_pitch_acceleration": "rad/s2",
                  "rms_roll_acceleration": "rad/s2", "worst_rms_tire_load": "1", "worst_peak_tire_load": "1",
                  "worst_rms_travel": "m", "worst_peak_travel": "m", "total_mean_power": "W"}


def full_car_metric_names() -> list[str]:
    """The keys of :func:`full_car_metrics`, in its order."""
    return [*FULL_CAR_UNITS, *(f"{corner}.{name}" for corner in CORNERS for name in RideMetrics.UNITS)]


def metric_unit(name: str) -> str:
    """The unit of a ride metric of :class:`RideMetrics` or :func:`full_car_metrics` (``fl.vdv`` too)."""
    base = name.split(".", 1)[-1]
    return FULL_CAR_UNITS.get(name) or RideMetrics.UNITS[base]
