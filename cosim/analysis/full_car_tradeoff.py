"""``suspension tradeoff --vehicle full-car``: corner controllers against central ones on a two-track road.

Is a controller at each corner, seeing its own wheel station, enough, or does a central one that
sees the whole body do better in heave, pitch and roll, and at what cost in tire load, travel and
power? Each family's design parameters are swept (cosim.analysis.parallel's engine, on Dask), every
case co-simulated through the FMUs over a two-track ISO 8608 road (class C at 72 km/h by default,
the left and right tracks as coherent as an isotropic surface's, the rear wheels on the front ones'
tracks at their own track width): the warm-up, then one repeat length, over which the whole car's
metrics are taken (cosim.analysis.metrics.full_car_metrics, the seat's whole-body comfort among
them). The families:

* ``passive``: the passive car, for reference (marked);
* ``corner-thesis``: the thesis's optimised law at each corner (marked);
* ``corner-skyhook``: the quarter car's skyhook at each corner, c_sky (= c_ground) x the part of B replaced;
* ``corner-lqr``: the quarter car's LQR (cosim.analysis.design) at each corner, designed on that
  corner's wheel station (its share of the body; ``suspension design corner-lqr``), its tire-load
  weight swept;
* ``central-modal``: the VehicleController's modal skyhook, its per-corner c_sky (the modal dampers
  c T'T's diagonal, cosim.analysis.full_car_design.modal_dampings) x the blend with a groundhook of
  the same c, cancelling C1 and 0.75 of B as skyhook-comfort does;
* ``central-lqr``: the VehicleController's full-car LQR, its tire-load weight swept.

Every case is linear, so that each row also holds the RMS values from the road's two-track PSD
matrix and the closed-loop transfer matrix of the linear car (``analytic_*``, :func:`analytic_full_car`):
the analytic cross-check. A case whose linear loop is unstable is not run: its row has the status
``unstable`` and the pole.
"""

from __future__ import annotations

import math
from functools import partial
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from cosim.analysis import design, full_car_design
from cosim.analysis.defaults import DESIGN_BASE, FULL_CAR_DESIGN_BASE, FULL_CAR_FAMILIES, SEAT_POSITION
from cosim.analysis.full_car_linear import FullCarLinearModel
from cosim.analysis.metrics import (full_car_metric_names, full_car_metrics, seat_point, vibration_total_value,
                                    weighting_response)
from cosim.analysis.parallel import CASE_FAILURES, Engine, loaded_system
from cosim.analysis.random_road import POINTS, WARMUP, RandomRoad
from cosim.analysis.study_cache import cached, file_digest
from cosim.analysis.tradeoff import STEP, Case
from cosim.errors import ConfigurationError
from cosim.runtime import parameter_values, simulate
from cosim.runtime.full_car_instances import CENTRAL, corner_instances
from plant.full_car import CORNERS, FullCarParameters
from plant.two_track_road import WHEELS, isotropic_coherence, lateral_positions

MARKED_FAMILIES = ("passive", "corner-thesis")
CENTRAL_FAMILIES = ("central-modal", "central-lqr")
CORNER_FAMILIES = ("corner-thesis", "corner-skyhook", "corner-lqr")
# the metrics the study compares on, and those the analytic cross-check computes from the PSD
COMFORT, ROAD_HOLDING, TRAVEL, POWER = "vibration_total_value", "worst_rms_tire_load", "worst_rms_travel", "total_mean_power"
ANALYTIC = ("vibration_total_value", "seat_weighted_rms_acceleration", "weighted_rms_pitch_acceleration",
            "weighted_rms_roll_acceleration", *(f"{c}.rms_tire_load" for c in CORNERS),
            *(f"{c}.rms_travel" for c in CORNERS))
_CACHE_VERSION = 4  # 2: a case of an unstable linear loop is not run; 3: the corner LQR per station; 4: its text

# The sweeps (SI): the corner skyhook's c_sky and part of B replaced; the corner LQR's tire-load weight
# factors on the quarter car's default; the modal skyhook's per-corner c_sky and blend; the full-car LQR's
# tire-load weight factors on its default. 21 cases with the marked designs, about a minute and a half on two
# workers (benchmarks/tradeoff_scaling.py --vehicle full-car).
CORNER_SKYHOOK_DAMPING = (2000.0, 4000.0, 8000.0)
CORNER_SKYHOOK_REPLACED = (0.25, 0.75)
CORNER_LQR_TIRE = (0.1, 1.0, 10.0)
MODAL_SKY = (2000.0, 4000.0, 8000.0)
MODAL_BLEND = (1.0, 0.75)
FULL_LQR_TIRE = (0.1, 1.0, 3.0, 10.0)
CONFIGURATIONS = {"passive": "full-car-passive", "corner-thesis": "full-car-thesis-ch4-optimised",
                  "corner-skyhook": "full-car-skyhook-comfort", "corner-lqr": "full-car-lqr-balanced",
                  "central-modal": "full-car-modal-skyhook", "central-lqr": "full-car-lqr"}


def _at_every_corner(values: dict) -> dict[str, Any]:
    """A corner controller's parameter set as the overrides of the four ``controller_<c>`` instances."""
    return {f"{corner_instances(c)[1]}.{name}": value for c in CORNERS for name, (value, _) in values.items()}


def _central(values: dict) -> dict[str, Any]:
    return {f"{CENTRAL}.{name}": value for name, (value, _) in values.items()}


def family_cases(system, families: Iterable[str] = FULL_CAR_FAMILIES) -> list[Case]:
    """The cases of ``families`` (the marked ones always), numbered."""
    families = list(families)
    unknown = [f for f in families if f not in FULL_CAR_FAMILIES]
    if unknown:
        raise ConfigurationError(f"families {', '.join(unknown)}: expected some of {', '.join(FULL_CAR_FAMILIES)}")
    quarter = design.design_model(parameter_values(system, DESIGN_BASE), system.for_configuration(DESIGN_BASE).models())
    car, actuator = full_car_design.design_inputs(system, FULL_CAR_DESIGN_BASE)
    _, damping, gain = actuator
    cases: list[tuple] = [("passive", "passive car", CONFIGURATIONS["passive"], {}, {}),
                          ("corner-thesis", "thesis-ch4-optimised x 4", CONFIGURATIONS["corner-thesis"], {}, {})]
    if "corner-skyhook" in families:
        for sky in CORNER_SKYHOOK_DAMPING:
            for replaced in CORNER_SKYHOOK_REPLACED:
                values = design.skyhook_values(sky, sky, 1.0, "active", quarter.parameters, replaced)
                cases.append(("corner-skyhook", f"c {sky:g}, B {replaced:g}", CONFIGURATIONS["corner-skyhook"],
                              _at_every_corner(values), {"c_sky": sky, "replaced": replaced}))
    if "corner-lqr" in families:
        for tire in CORNER_LQR_TIRE:
            weights = design.Weights(tire_load=tire * design.Weights().tire_load)
            sets = full_car_design.corner_lqr_values(car, actuator, weights)
            overrides = {f"{corner_instances(c)[1]}.{name}": value for c, values in sets.items()
                         for name, (value, _) in values.items()}
            cases.append(("corner-lqr", f"tire x {tire:g}", CONFIGURATIONS["corner-lqr"], overrides,
                          {"tire_weight": tire}))
    if "central-modal" in families:
        for sky in MODAL_SKY:
            for blend in MODAL_BLEND:
                values = full_car_design.vehicle_controller_values(
                    car, gain, damping + 0.75 * car.front_damper_damping, "modal-skyhook", ground_damping=sky,
                    blend=blend, **full_car_design.modal_dampings(car, sky))
                cases.append(("central-modal", f"c {sky:g}, alpha {blend:g}", CONFIGURATIONS["central-modal"],
                              _central(values), {"c_sky": sky, "blend": blend}))
    if "central-lqr" in families:
        model = full_car_design.FullCarDesignModel.of(car)
        for tire in FULL_LQR_TIRE:
            weights = full_car_design.FullCarWeights(tire_load=tire * full_car_design.FullCarWeights().tire_load)
            values = full_car_design.vehicle_controller_values(car, gain, damping, "state-feedback",
                                                               full_car_design.full_lqr_gains(model, weights))
            cases.append(("central-lqr", f"tire x {tire:g}", CONFIGURATIONS["central-lqr"], _central(values),
                          {"tire_weight": tire}))
    return [Case(i, *case) for i, case in enumerate(cases)]


def run_case(system, case: Case, road: RandomRoad, seat: tuple[float, float] = SEAT_POSITION,
             step_size: float = STEP) -> dict[str, Any]:
    """Co-simulate one case; its row (status ``failed`` and the error when it fails, ``unstable`` and
    the pole, not run, when its linear loop is unstable; never raising)."""
    models = system.for_configuration(case.configuration).models()
    controller = models.get(CENTRAL) or models.get(corner_instances(CORNERS[0])[1])
    row: dict[str, Any] = {"case": case.index, "family": case.family, "label": case.label,
                           "configuration": case.configuration, "controller": controller, **case.swept}
    overrides = {**road.overrides(), **case.overrides}  # the TwoTrackRoad's parameters have the RoadProfile's names
    model = FullCarLinearModel.of(system, case.configuration, overrides)
    unstable = float(np.max(model.poles().real))
    if unstable >= 0.0:  # the run would only grow: not run, said so
        row.update(status="unstable", error=f"the linear loop has a pole at {unstable:+.4g} /s",
                   **{m: math.nan for m in full_car_metric_names()}, **{f"analytic_{n}": math.nan for n in ANALYTIC})
        return row
    try:
        result = simulate(system, case.configuration, overrides, stop_time=road.stop_time, step_size=step_size)
        row.update(status="ok", error="", **full_car_metrics(result, WARMUP, seat))
    except CASE_FAILURES as error:
        row.update(status="failed", error=str(error).splitlines()[0],
                   **{m: math.nan for m in full_car_metric_names()})
    values = parameter_values(system, case.configuration)
    tracks = (float(values["road.track.front"]), float(values["road.track.rear"]))
    row.update({f"analytic_{name}": value for name, value in analytic_full_car(model, road, tracks, seat).items()})
    return row


def run_full_car_tradeoff(ssp: Path, road: RandomRoad, families: Iterable[str] = FULL_CAR_FAMILIES,
                          engine: Engine | None = None, cache: Path | None = None, progress: bool = True,
                          seat: tuple[float, float] = SEAT_POSITION) -> list[dict[str, Any]]:
    """Every case's row, in case order; with ``cache`` (a folder), a study of the same SSP, road,
    seat and cases is read back instead of run again."""
    system = loaded_system(ssp)
    cases = family_cases(system, families)
    settings = {"version": _CACHE_VERSION, "ssp": file_digest(ssp), "road": road.overrides(), "step": STEP,
                "warmup": WARMUP, "seat": list(seat),
                "cases": [(c.family, c.label, c.configuration, sorted(c.overrides.items())) for c in cases]}

    def run() -> list[dict[str, Any]]:
        one_case = partial(run_case, road=road, seat=tuple(seat))
        rows = (engine or Engine(1)).map(one_case, ssp, cases, unit="case", description="whole-car trade-off",
                                         progress=progress)
        return sorted(rows, key=lambda row: row["case"])
    return cached(cache, "full_car_tradeoff", settings, run)


# -- the analytic cross-check ------------------------------------------------------------------------

def road_spectrum(road: RandomRoad, frequency: np.ndarray, wheelbase: float,
                  tracks: tuple[float, float]) -> np.ndarray:
    """(frequencies, 4, 4): the cross-spectral density matrix [m2/Hz] of the four wheels' road
    elevations [fl, fr, rl, rr] for the (front, rear) ``tracks``: each line the one-track PSD
    G_z(f), two lines at the same distance coherent by the isotropic surface's gamma(n) at their
    lateral distance (plant.two_track_road.isotropic_coherence, real; 1 for the front and rear
    lines of one side on equal tracks), the rear wheels a wheelbase / speed later:
    S_kl = G_z gamma(|y_k - y_l|) exp(-2 pi i f (tau_k - tau_l)), tau 0 in front, L / v behind."""
    psd = road.temporal_psd(frequency)
    y = lateral_positions(*tracks)
    gamma = isotropic_coherence((frequency / road.speed)[:, None, None], np.abs(y[:, None] - y[None, :])[None])
    tau = np.array([0.0 if front else wheelbase / road.speed for _, _, front in WHEELS])
    late = np.exp(-2j * math.pi * frequency[:, None, None] * (tau[:, None] - tau[None, :])[None])
    return psd[:, None, None] * gamma * late


def transfer_rows(model: FullCarLinearModel, seat: tuple[float, float]) -> tuple[list[str], np.ndarray, np.ndarray]:
    """The outputs the cross-check takes as y = c X + d x0 of the closed loop: the seat's vertical
    acceleration, the pitch and roll accelerations, the four tire loads K1 (x0 - w) and travels."""
    car: FullCarParameters = model.car
    a, b = model.a, model.b
    q = (a.shape[0] - 4) // 2  # [q, q', F]: the accelerations of [z, theta, phi] are rows q to q + 3 of x'
    accelerations, accelerations_d = a[q:q + 3], b[q:q + 3]
    seat_row = np.array(seat_point(seat))
    tires = car.per_corner(car.front_tire_stiffness, car.rear_tire_stiffness)
    names, c, d = [], [], []
    names += ["seat", "pitch", "roll"]
    c += [seat_row @ accelerations, accelerations[1], accelerations[2]]
    d += [seat_row @ accelerations_d, accelerations_d[1], accelerations_d[2]]
    points = car.body_points()
    for i, corner in enumerate(CORNERS):
        tire_c, tire_d = np.zeros(a.shape[0]), np.zeros(4)
        tire_c[3 + i], tire_d[i] = -tires[i], tires[i]
        travel = np.zeros(a.shape[0])
        travel[:3], travel[3 + i] = points[i], -1.0
        names += [f"{corner}.tire", f"{corner}.travel"]
        c += [tire_c, travel]
        d += [tire_d, np.zeros(4)]
    return names, np.array(c), np.array(d)


def analytic_full_car(model: FullCarLinearModel, road: RandomRoad, tracks: tuple[float, float],
                      seat: tuple[float, float] = SEAT_POSITION) -> dict[str, float]:
    """The RMS values of the linear loop on the two-track ``road`` from its PSD matrix (keys
    ANALYTIC, units of cosim.analysis.metrics.full_car_metrics): sigma_y^2 = integral of
    H_y S H_y^H df over the road's band, with Wk on the seat's vertical acceleration and We on the
    pitch and roll ones."""
    low, high = road.band()
    frequency = np.geomspace(low, high, POINTS)
    s = 2j * math.pi * frequency
    names, c, d = transfer_rows(model, seat)
    n = model.a.shape[0]
    solved = np.linalg.solve(s[:, None, None] * np.eye(n) - model.a, np.broadcast_to(model.b, (s.size, n, 4)))
    response = np.einsum("on,fni->foi", c, solved) + d[None]  # (frequencies, outputs, 4)
    weights = {"seat": weighting_response(frequency, "Wk"), "pitch": weighting_response(frequency, "We"),
               "roll": weighting_response(frequency, "We")}
    for k, name in enumerate(names):
        if name in weights:
            response[:, k] *= weights[name][:, None]
    spectrum = road_spectrum(road, frequency, model.car.wheelbase, tracks)
    density = np.einsum("foi,fij,foj->fo", response, spectrum, response.conj()).real
    rms = dict(zip(names, np.sqrt(np.trapezoid(density, frequency, axis=0))))
    loads = model.car.static_loads()
    result = {"seat_weighted_rms_acceleration": rms["seat"], "weighted_rms_pitch_acceleration": rms["pitch"],
              "weighted_rms_roll_acceleration": rms["roll"],
              **{f"{c}.rms_tire_load": rms[f"{c}.tire"] / loads[i] for i, c in enumerate(CORNERS)},
              **{f"{c}.rms_travel": rms[f"{c}.travel"] for c in CORNERS}}
    result["vibration_total_value"] = vibration_total_value(rms["seat"], rms["roll"], rms["pitch"])
    return {name: float(result[name]) for name in ANALYTIC}


def cross_check(rows: list[dict]) -> tuple[float, str]:
    """The worst relative difference of a co-simulated value from the analytic one over the rows
    that ran, and where it is (``case label: metric``)."""
    worst, where = 0.0, ""
    for row in rows:
        if row["status"] != "ok":
            continue
        for name in ANALYTIC:
            expected = row[f"analytic_{name}"]
            if math.isfinite(expected) and expected > 0:
                difference = abs(row[name] - expected) / expected
                if difference > worst:
                    worst, where = difference, f"{row['family']} {row['label']}: {name}"
    return worst, where
