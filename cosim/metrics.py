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


def step_metrics(result: Result) -> StepMetrics:
    """The metrics of ``result`` (trapezoidal integral over the whole run)."""
    time, acceleration = result["time"], result["plant.body.a"]
    return StepMetrics(
        peak_body_acceleration=float(np.max(np.abs(acceleration))),
        integral_square_body_acceleration=float(np.trapezoid(acceleration ** 2, time)),
        peak_suspension_deflection=float(np.max(np.abs(result["plant.suspension.deflection"]))),
    )
