"""``suspension tradeoff``: comfort, road holding and travel of each controller family on a random road.

Each family's design parameters are swept (cosim.analysis.parallel's engine, on Dask), every
case co-simulated through the FMUs over an ISO 8608 road (class C at 20 m/s by default): the
warm-up, then one repeat length of the road, over which the ride metrics are taken
(cosim.analysis.metrics.ride_metrics). The families:

* ``passive``: the passive car with its shock absorber B scaled;
* ``skyhook``: the SkyhookController, c_sky (= c_ground) x blend alpha x the part of B replaced;
* ``lqr``: the StateFeedbackController with LQR gains (cosim.analysis.design), the tire-load weight
  x the travel weight swept, comfort and force weights fixed;
* ``hinf``: the same with H-infinity gains, the tire-load weight swept;
* ``thesis``: the thesis's ch. IV designs as they are (marked, not swept);
* ``shipped``: the configurations beyond the thesis that the project ships (marked).

A row holds the family, a label, the configuration and its controller FMU, the parameters that
were swept, the status and every ride metric, and for a linear loop the RMS values computed from the PSD (``analytic_*``), the
analytic cross-check.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from cosim.analysis import design
from cosim.analysis.defaults import BEYOND, DESIGN_BASE, THESIS_MARKED, TRADEOFF_FAMILIES as FAMILIES
from cosim.analysis.linear import LinearModel
from cosim.analysis.metrics import RideMetrics, ride_metrics
from cosim.analysis.parallel import CASE_FAILURES, Engine, loaded_system
from cosim.analysis.random_road import WARMUP, RandomRoad, analytic_rms
from cosim.analysis.study_cache import cached, file_digest
from cosim.errors import ConfigurationError
from cosim.runtime import parameter_values, simulate

MARKED_FAMILIES = ("thesis", "shipped")  # the families of designs marked, not swept
ANALYTIC = ("weighted_rms_body_acceleration", "rms_body_acceleration", "rms_tire_load", "rms_travel", "rms_force")
STEP = 1e-3  # s
_CACHE_VERSION = 3  # 2: rows name the controller FMU; 3: one key scheme for the cached studies

# The sweeps (SI): scale of B; c_sky, alpha, part of B replaced; LQR/H-infinity tire-load weight
# factors on the default 1 / (314.6 N)^2, travel weights. 49 cases with the marked designs, about
# two minutes on two workers (benchmarks/tradeoff_scaling.py).
PASSIVE_SCALES = (0.25, 0.5, 1.0, 2.0, 3.0)
SKYHOOK_DAMPING = (2000.0, 4000.0, 8000.0)
SKYHOOK_BLEND = (1.0, 0.75)
SKYHOOK_REPLACED = (0.25, 0.5, 0.75)
LQR_TIRE = (0.01, 0.1, 1.0, 10.0, 100.0)
LQR_TRAVEL = (1.0 / 0.05 ** 2, 1.0 / 0.02 ** 2)
HINF_TIRE = (0.01, 0.1, 1.0, 10.0, 100.0)


@dataclass(frozen=True)
class Case:
    """One co-simulation of the trade-off study."""

    index: int
    family: str
    label: str
    configuration: str
    overrides: Mapping[str, Any] = field(default_factory=dict)  # besides the road's
    swept: Mapping[str, float] = field(default_factory=dict)  # what the family varies, for the table


def family_cases(system, road: RandomRoad, families: Iterable[str] = FAMILIES,
                 marked: bool = True) -> list[Case]:
    """The cases of ``families`` (and of the marked designs), numbered."""
    families = list(families)
    unknown = [f for f in families if f not in FAMILIES]
    if unknown:
        raise ConfigurationError(f"families {', '.join(unknown)}: expected some of {', '.join(FAMILIES)}")
    base = parameter_values(system, DESIGN_BASE)
    model = design.design_model(base, system.for_configuration(DESIGN_BASE).models())
    b = model.parameters.damper
    cases: list[tuple] = []
    if "passive" in families:
        for scale in PASSIVE_SCALES:
            cases.append(("passive", f"B x {scale:g}", "passive", {"plant.damper.damping": scale * b},
                          {"damper_scale": scale}))
    if "skyhook" in families:
        for sky in SKYHOOK_DAMPING:
            for blend in SKYHOOK_BLEND:
                for replaced in SKYHOOK_REPLACED:
                    values = design.skyhook_values(sky, sky, blend, "active", model.parameters, replaced)
                    cases.append(("skyhook", f"c {sky:g}, alpha {blend:g}, B {replaced:g}", "skyhook-comfort",
                                  design.controller_overrides(values),
                                  {"c_sky": sky, "blend": blend, "replaced": replaced}))
    for family, tires, travels in (("lqr", LQR_TIRE, LQR_TRAVEL), ("hinf", HINF_TIRE, LQR_TRAVEL[:1])):
        if family not in families:
            continue
        for travel in travels:
            for tire in tires:
                weights = design.Weights(tire_load=tire * design.Weights().tire_load, travel=travel)
                gains = (design.lqr_gains(model, weights) if family == "lqr"
                         else design.hinf_gains(model, weights).gains)
                cases.append((family, f"tire x {tire:g}, travel {travel:g}", f"{family}-balanced",
                              design.controller_overrides(design.state_feedback_values(model, gains)),
                              {"tire_weight": tire, "travel_weight": travel}))
    if marked:
        cases += [("thesis", name, name, {}, {}) for name in THESIS_MARKED]
        cases += [("shipped", name, name, {}, {}) for name in BEYOND]
    return [Case(i, *case) for i, case in enumerate(cases)]


def run_case(system, case: Case, road: RandomRoad, step_size: float = STEP) -> dict[str, Any]:
    """Co-simulate one case; its row (status ``failed`` and the error when it fails, never raising)."""
    controller = system.for_configuration(case.configuration).components["controller"].model
    row: dict[str, Any] = {"case": case.index, "family": case.family, "label": case.label,
                           "configuration": case.configuration, "controller": controller, **case.swept}
    overrides = {**road.overrides(), **case.overrides}
    try:
        result = simulate(system, case.configuration, overrides, stop_time=road.stop_time, step_size=step_size)
        row.update(status="ok", error="", **ride_metrics(result, WARMUP).as_dict())
    except CASE_FAILURES as error:
        row.update(status="failed", error=str(error).splitlines()[0], **{m: math.nan for m in RideMetrics.UNITS})
    try:
        analytic = analytic_rms(LinearModel.of(system, case.configuration, overrides), road)
    except ConfigurationError:  # not a linear loop (semi-active skyhook)
        analytic = {name: math.nan for name in ANALYTIC}
    row.update({f"analytic_{name}": value for name, value in analytic.items()})
    return row


def run_tradeoff(ssp: Path, road: RandomRoad, families: Iterable[str] = FAMILIES, engine: Engine | None = None,
                 cache: Path | None = None, progress: bool = True, marked: bool = True) -> list[dict[str, Any]]:
    """Every case's row, in case order (``marked``: with the thesis's and the shipped designs);
    with ``cache`` (a folder), a study of the same SSP, road and cases is read back instead of run again."""
    system = loaded_system(ssp)
    cases = family_cases(system, road, families, marked)
    settings = {"version": _CACHE_VERSION, "ssp": file_digest(ssp), "road": road.overrides(), "step": STEP,
                "warmup": WARMUP, "cases": [(c.family, c.label, c.configuration, sorted(c.overrides.items()))
                                            for c in cases]}

    def run() -> list[dict[str, Any]]:
        one_case = partial(run_case, road=road)
        rows = (engine or Engine(1)).map(one_case, ssp, cases, unit="case", description="trade-off",
                                         progress=progress)
        return sorted(rows, key=lambda row: row["case"])
    return cached(cache, "tradeoff", settings, run)


def pareto(points: np.ndarray) -> np.ndarray:
    """Indices of the points no other point beats in every column (all to be minimised), in
    order of the first column."""
    points = np.asarray(points, dtype=float)
    keep = [i for i, p in enumerate(points) if np.all(np.isfinite(p)) and not any(
        np.all(q <= p) and np.any(q < p) for j, q in enumerate(points) if j != i and np.all(np.isfinite(q)))]
    return np.array(sorted(keep, key=lambda i: points[i, 0]), dtype=int)
