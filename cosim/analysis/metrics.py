"""Ride metrics of a co-simulated run: the one place where they are computed.

Integrals are trapezoidal over the run's communication points (``time``), in SI units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import cumulative_trapezoid

from cosim.runtime.results import Result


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
    time = result["time"]
    return math.sqrt(integral_square(result, name) / (time[-1] - time[0]))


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
