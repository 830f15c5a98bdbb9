"""Random roads (ISO 8608) through the linear loop: RMS values from the PSD, and the setting of a run.

A road of displacement PSD G_d(n) [m3] in spatial frequency n [cycles/m], driven at speed V,
has the temporal PSD G_z(f) = G_d(f / V) / V [m2/Hz]. An output y of the linear loop with
frequency response H_y(f) = Y/X0 then has the variance

    sigma_y^2 = integral of |H_y(j 2 pi f)|^2 G_z(f) df    over the road's band V n_min .. V n_max,

with Wk's |W_k(f)|^2 in the integrand for the weighted body acceleration. This is the analytic
cross-check of co-simulated RMS values on a random road: ``suspension tradeoff`` puts it beside
every linear case (the ``analytic_*`` columns), ``suspension design`` prints it for a design, and
tests/test_beyond.py holds the co-simulation to it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from cosim.analysis.defaults import ROAD_CLASS, ROAD_PERIOD, ROAD_SEED, ROAD_SPEED
from cosim.analysis.linear import LinearModel
from cosim.analysis.metrics import weighting_response
from fmu_runtime.declarations import parameter_set
from plant.quarter_car import STANDARD_GRAVITY
from plant.road_profile import ISO8608_BAND, RoadProfileParameters, iso8608_psd

# What a random road's run needs besides the road: the evaluation starts after WARMUP and lasts one
# repeat length of the road. The start's transient is small (the road starts level, only its rate
# jumps) and mostly gone by then: the slowest pole of the shipped designs, lqr-handling's -1.09 /s,
# has fallen to e^-3.3; the co-simulated RMS values agree with the PSD's within 0.71 % (README).
WARMUP = 3.0  # s
POINTS = 20000  # log-spaced frequencies of the variance integral: 0.03 % apart, far inside any resonance


@dataclass(frozen=True)
class RandomRoad:
    """An ISO 8608 road setting of the RoadProfile FMU."""

    road_class: str = ROAD_CLASS
    speed: float = ROAD_SPEED  # m/s
    seed: int = ROAD_SEED
    period: float = ROAD_PERIOD  # m: the road's repeat length L

    def __post_init__(self):
        self.parameters  # checks the values, naming the parameter

    @property
    def parameters(self) -> RoadProfileParameters:
        """The RoadProfile's parameters: this road from t = 0, the other profiles' defaults kept."""
        return RoadProfileParameters(profile="iso8608", time=0.0, road_class=self.road_class, speed=self.speed,
                                     seed=int(self.seed), period=self.period)

    @property
    def duration(self) -> float:
        """One repeat length of road [s]."""
        return self.period / self.speed

    @property
    def stop_time(self) -> float:
        """A run's stop time: the warm-up, then one repeat length."""
        return WARMUP + self.duration

    def overrides(self) -> dict[str, Any]:
        """The road's parameters, ``road.*`` in SI (the road starts at t = 0)."""
        return {"road.profile": "iso8608", "road.time": 0.0, "road.iso8608.class": self.road_class,
                "road.speed": self.speed, "road.iso8608.seed": int(self.seed), "road.iso8608.period": self.period}

    def parameter_set(self) -> dict[str, tuple[Any, str]]:
        """The road's complete SSP parameter set (name: (value, unit)), the other profiles' defaults kept."""
        return parameter_set(self.parameters)

    def label(self) -> str:
        return f"ISO 8608 class {self.road_class} at {self.speed:g} m/s ({self.speed * 3.6:g} km/h), seed {self.seed}"

    def temporal_psd(self, frequency: np.ndarray) -> np.ndarray:
        """G_z(f) [m2/Hz] at ``frequency`` [Hz]."""
        return iso8608_psd(np.asarray(frequency) / self.speed, self.road_class) / self.speed

    def band(self) -> tuple[float, float]:
        """The road's temporal band [Hz]."""
        return ISO8608_BAND[0] * self.speed, ISO8608_BAND[1] * self.speed


def analytic_rms(model: LinearModel, road: RandomRoad, gravity: float = STANDARD_GRAVITY) -> dict[str, float]:
    """RMS values of the linear loop on ``road`` from the PSD (see the module's docstring), in the
    units of cosim.analysis.metrics.RideMetrics."""
    low, high = road.band()
    frequency = np.geomspace(low, high, POINTS)
    omega = 2.0 * math.pi * frequency
    psd = road.temporal_psd(frequency)
    p = model.parameters

    def rms(response: np.ndarray) -> float:
        return math.sqrt(float(np.trapezoid(np.abs(response) ** 2 * psd, frequency)))

    body = model.response("body.a", omega)
    tire = p.tire * (1.0 - model.response("wheel.z", omega))  # K1 (x0 - x1) per unit x0
    load = (p.wheel_mass + p.body_mass) * gravity
    return {"weighted_rms_body_acceleration": rms(body * weighting_response(frequency)),
            "rms_body_acceleration": rms(body), "rms_tire_load": rms(tire) / load,
            "rms_travel": rms(model.response("suspension.deflection", omega)),
            "rms_force": rms(model.response("actuator.force", omega))}
