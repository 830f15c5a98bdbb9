"""Ride metrics of a road-step response (thesis ch. V's design criteria)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cosim.results import Result


@dataclass(frozen=True)
class StepMetrics:
    """Peak and integral measures of one response, SI units."""

    peak_body_acceleration: float  # m/s2, max |x2''|
    integral_square_body_acceleration: float  # m2/s3, J = integral of x2''^2 dt
    peak_suspension_deflection: float  # m, max |x2 - x1|
    airborne_time: float  # s, time with the tire off the road


def step_metrics(result: Result) -> StepMetrics:
    """The metrics of ``result`` (trapezoidal integrals over the whole run)."""
    time, acceleration = result["time"], result["plant.body.a"]
    return StepMetrics(
        peak_body_acceleration=float(np.max(np.abs(acceleration))),
        integral_square_body_acceleration=float(np.trapezoid(acceleration ** 2, time)),
        peak_suspension_deflection=float(np.max(np.abs(result["plant.suspension.deflection"]))),
        airborne_time=airborne_time(result),
    )


def airborne_time(result: Result) -> float:
    """Time with ``plant.tire.contact`` at 0 [s] (trapezoidal: within a step of the located events)."""
    return float(np.trapezoid(1.0 - result["plant.tire.contact"], result["time"]))


def integral_square(result: Result, name: str = "plant.body.a") -> np.ndarray:
    """The running integral of ``name`` squared from the start, J(t) for body acceleration."""
    from scipy.integrate import cumulative_trapezoid

    return cumulative_trapezoid(result[name] ** 2, result["time"], initial=0.0)
