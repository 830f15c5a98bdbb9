"""Frequency response by sine dwell: co-simulate the FMUs under a sine road, fit, compare.

For each frequency the system is co-simulated from rest under x0 = A sin(w t). After
the transient has decayed (SETTLE_E_FOLDS time constants of the loop's slowest pole,
from the linear model of the same parameters), body and wheel displacement are fitted
by least squares to a sin(w t) + b cos(w t) over a window of whole periods (at most
MAX_WINDOW seconds); X/X0 = (a + j b) / A. Frequencies run in parallel worker
processes, each with its own copy of the system.

The analytic response of the same parameters (cosim.analysis.linear, eq. 4.21) and the
reference model eq. 4.43 (unit DC gain) are computed beside it. Results are cached
by the SSP's content and the run's settings, so an unchanged rerun costs nothing.
"""

from __future__ import annotations

import contextlib
import math
import os
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from cosim.analysis.defaults import DWELL_AMPLITUDE, DWELL_STEP, FREQUENCY_RANGE
from cosim.analysis.full_car_linear import FullCarLinearModel
from cosim.analysis.linear import LinearModel, decibels, reference_response
from cosim.analysis.optimise import reading_of
from cosim.analysis.parallel import CASE_FAILURES, Engine
from cosim.analysis.study_cache import cached, file_digest
from cosim.errors import ConfigurationError, SimulationError
from cosim.files import write_csv
from cosim.runtime.master import simulate
from cosim.runtime.parameters import instance_values, parameter_values
from cosim.runtime.schedule import DEFAULT_COUPLING
from cosim.runtime.system import load_system

SETTLE_E_FOLDS = 10.0  # the slowest transient has fallen to exp(-10) = 5e-5 of its start
MAX_WINDOW = 1.0  # s: fit window, whole periods when shorter than this
_CACHE_VERSION = 3  # 2: the coupling scheme is part of the key; 3: one key scheme for the cached studies


@dataclass
class FrequencyResponse:
    """Co-simulated and analytic X2/X0 and X1/X0 of one configuration (complex)."""

    configuration: str
    omega: np.ndarray  # rad/s
    body: np.ndarray  # co-simulated X2/X0
    wheel: np.ndarray  # co-simulated X1/X0
    analytic_body: np.ndarray
    analytic_wheel: np.ndarray
    step_size: float
    model: LinearModel  # the analytic loop of the same parameters

    @property
    def reference(self) -> np.ndarray:
        """The reference model eq. 4.43 in the reading the configuration follows."""
        return reference_response(self.omega, reading_of(self.configuration))

    def max_difference_db(self, up_to: float = 100.0) -> float:
        """Largest |co-simulated - analytic| in dB of X2/X0 and X1/X0 for omega <= up_to."""
        keep = self.omega <= up_to * (1 + 1e-12)
        return float(max(np.max(np.abs(decibels(self.body[keep]) - decibels(self.analytic_body[keep]))),
                         np.max(np.abs(decibels(self.wheel[keep]) - decibels(self.analytic_wheel[keep])))))

    def to_csv(self, path: Path) -> Path:
        """omega, then magnitude [dB] and phase [deg] of each response, written whole or not at all."""
        columns = {"omega [rad/s]": self.omega}
        for label, value in (("cosim X2/X0", self.body), ("analytic X2/X0", self.analytic_body),
                             ("cosim X1/X0", self.wheel), ("analytic X1/X0", self.analytic_wheel),
                             ("reference X2/X0", self.reference)):
            columns[f"{label} [dB]"] = decibels(value)
            columns[f"{label} phase [deg]"] = np.degrees(np.angle(value))
        return write_csv(path, list(columns), np.column_stack(list(columns.values())))


def frequencies(minimum: float = FREQUENCY_RANGE[0], maximum: float = FREQUENCY_RANGE[1],
                points: int = FREQUENCY_RANGE[2]) -> np.ndarray:
    """Log-spaced angular frequencies [rad/s], both ends included.

    Raises:
        ConfigurationError: unless 0 < minimum <= maximum (finite) and points >= 1.
    """
    if not (math.isfinite(minimum) and math.isfinite(maximum) and 0 < minimum <= maximum):
        raise ConfigurationError(f"frequencies {minimum!r} to {maximum!r} rad/s: expected 0 < min <= max")
    if points < 1 or (points == 1 and minimum != maximum):
        raise ConfigurationError(f"points = {points!r}: expected at least 2 (or 1 with min = max)")
    return np.logspace(math.log10(minimum), math.log10(maximum), points)


def dwell_times(omega: float, step_size: float, decay_rate: float) -> tuple[float, float]:
    """(start of the fit window, stop time) for one dwell, both whole numbers of steps."""
    period = 2.0 * math.pi / omega
    window = period * math.floor(MAX_WINDOW / period) if period <= MAX_WINDOW else MAX_WINDOW
    steps_settle = math.ceil(SETTLE_E_FOLDS / decay_rate / step_size)
    steps_window = max(math.ceil(window / step_size), 2)
    return steps_settle * step_size, (steps_settle + steps_window) * step_size


def fit_sine(time: np.ndarray, signal: np.ndarray, omega: float) -> complex:
    """The complex amplitude a + j b of a sin(w t) + b cos(w t) fitted to ``signal``."""
    basis = np.column_stack([np.sin(omega * time), np.cos(omega * time)])
    (a, b), *_ = np.linalg.lstsq(basis, signal, rcond=None)
    return complex(a, b)


def dwell(system, configuration: str | None, overrides: Mapping[str, Any], omega: float, amplitude: float,
          step_size: float, decay_rate: float) -> tuple[complex, complex]:
    """Co-simulate one sine dwell and return the fitted (X2/X0, X1/X0)."""
    fit_start, stop = dwell_times(omega, step_size, decay_rate)
    road = {"road.profile": "sine", "road.height": amplitude, "road.frequency": omega, "road.time": 0.0}
    result = simulate(system, configuration, {**overrides, **road}, stop_time=stop, step_size=step_size)
    time = result["time"]
    window = time >= fit_start - 0.5 * step_size
    return (fit_sine(time[window], result["plant.body.z"][window], omega) / amplitude,
            fit_sine(time[window], result["plant.wheel.z"][window], omega) / amplitude)


def _dwell_outcome(dwell_function, system, arguments: tuple) -> tuple:
    """(omega, the fitted responses of ``dwell_function``), or (omega, message) when the dwell failed
    (parallel.CASE_FAILURES), so that the failure is reported with its frequency."""
    omega = arguments[2]
    try:
        return (omega, *dwell_function(system, *arguments))
    except CASE_FAILURES as error:
        return (omega, str(error))


def _run_dwell_tasks(dwell_function, ssp, tasks: list[tuple], workers, engine, name: str, progress: bool) -> list:
    """Each task's (omega, responses...) from ``dwell_function`` on ``engine``, or on one of
    ``workers`` processes made for the call (default: one per core).

    Raises:
        SimulationError: a dwell failed, naming the lowest failed frequency and the reason.
    """
    own = Engine(min(workers or os.cpu_count() or 1, len(tasks))) if engine is None else contextlib.nullcontext(engine)
    with own as running:
        outcomes = running.map(partial(_dwell_outcome, dwell_function), ssp, tasks, "freq", f"sine dwell {name}",
                               progress)
    failures = [outcome[:2] for outcome in outcomes if isinstance(outcome[1], str)]
    if failures:
        w, reason = min(failures)
        raise SimulationError(f"sine dwell at {w:.4g} rad/s failed: {reason}")
    return outcomes


def _dwell_settings(ssp: Path, configuration: str | None, overrides: Mapping[str, Any], omega: np.ndarray,
                    step_size: float, amplitude: float) -> dict[str, Any]:
    """What a cached dwell study's result depends on: the SSP's content and the run's settings."""
    return {"version": _CACHE_VERSION, "ssp": file_digest(ssp), "coupling": DEFAULT_COUPLING,
            "configuration": configuration, "overrides": sorted(overrides.items()),
            "omega": [float(w) for w in omega], "step": step_size, "amplitude": amplitude,
            "settle": SETTLE_E_FOLDS, "window": MAX_WINDOW}


def _require_stable(configuration: str | None, decay: float) -> None:
    if not decay > 0:
        raise SimulationError(f"configuration {configuration}: the linear loop is not stable (slowest pole "
                              f"{-decay:.4g} 1/s), so a sine dwell has no steady state to measure")


def measure(ssp: Path, configuration: str | None, overrides: Mapping[str, Any] | None = None,
            omega: np.ndarray | None = None, step_size: float = DWELL_STEP, amplitude: float = DWELL_AMPLITUDE,
            workers: int | None = None, cache: Path | None = None, progress: bool = True,
            engine: Engine | None = None) -> FrequencyResponse:
    """The sine-dwell frequency response of ``configuration``, with the analytic one beside it.

    The dwells run on ``engine`` (see cosim.analysis.parallel), or on one of ``workers``
    processes made for this call (default: one per core). With ``cache`` (a folder), a
    response measured before for the same SSP file, settings and frequencies is read back.

    Raises:
        ConfigurationError: unknown configuration or parameter names, or a loop the
            linear model cannot describe (then nothing is co-simulated).
        SimulationError: a dwell failed; names the frequency and the reason.
    """
    overrides = dict(overrides or {})
    omega = frequencies() if omega is None else np.asarray(omega, dtype=float)
    _check_dwell_settings(omega, step_size, amplitude)
    with load_system(ssp) as system:
        model = LinearModel.of(system, configuration, overrides)
    decay = model.slowest_decay_rate()
    _require_stable(configuration, decay)
    name = configuration or "(SSD bindings)"
    settings = _dwell_settings(ssp, configuration, overrides, omega, step_size, amplitude)
    body, wheel = cached(cache, "frequency_response", settings,
                         lambda: _run_dwells(ssp, configuration, overrides, omega, amplitude, step_size, decay,
                                             workers, progress, name, engine), _encode, _decode)
    return FrequencyResponse(name, omega, body, wheel, model.body_response(omega), model.wheel_response(omega),
                             step_size, model)


def _run_dwells(ssp, configuration, overrides, omega, amplitude, step_size, decay, workers, progress, name, engine):
    tasks = [(configuration, overrides, float(w), amplitude, step_size, decay) for w in omega]
    outcomes = _run_dwell_tasks(dwell, ssp, tasks, workers, engine, name, progress)
    return np.array([outcome[1] for outcome in outcomes]), np.array([outcome[2] for outcome in outcomes])


def _encode(responses: tuple[np.ndarray, np.ndarray]) -> dict[str, list]:
    """X2/X0 and X1/X0 as JSON: [real, imag] per frequency (floats round-trip exactly)."""
    return {name: [[float(z.real), float(z.imag)] for z in values] for name, values in zip(("body", "wheel"),
                                                                                            responses)}


def _decode(data: dict[str, list]) -> tuple[np.ndarray, np.ndarray]:
    return tuple(np.array([complex(re, im) for re, im in data[name]]) for name in ("body", "wheel"))


def format_comparison(responses: list[FrequencyResponse]) -> str:
    """Per configuration: peak |X2/X0| co-simulated and analytic, largest difference up to 100 rad/s."""
    lines = [f"{'configuration':24s} {'peak |X2/X0| [dB]':>18s} {'at [rad/s]':>11s} {'analytic [dB]':>14s} "
             f"{'max |diff| <= 100 rad/s [dB]':>29s}"]
    for r in responses:
        peak = int(np.argmax(np.abs(r.body)))
        lines.append(f"{r.configuration:24s} {decibels(r.body[peak]):18.3f} {r.omega[peak]:11.4g} "
                     f"{decibels(r.analytic_body[peak]):14.3f} {r.max_difference_db():29.3f}")
    return "\n".join(lines)


# -- the whole car ------------------------------------------------------------------------------
#
# A full-car configuration is dwelt on sine tracks in phase (heave and pitch) and in anti-phase (roll):
# TwoTrackRoad's sine, the right track's sine.phase ahead of the left one's, the rear wheels a
# wheelbase behind. Heave, pitch and roll are fitted as the quarter car's body and wheel are, per
# metre of the front left road; the analytic response is the whole car's linear loop
# (cosim.analysis.full_car_linear) under the same four road phasors.

TRACK_PHASES = {"in-phase": 0.0, "anti-phase": math.pi}
BODY_MOTIONS = ("plant.heave.z", "plant.pitch.angle", "plant.roll.angle")  # m, rad, rad per m of road


@dataclass
class FullCarFrequencyResponse:
    """Co-simulated and analytic heave, pitch and roll per metre of road (complex), per track phase."""

    configuration: str
    omega: np.ndarray  # rad/s
    responses: dict  # (phase name, output) -> co-simulated complex array
    analytic: dict  # (phase name, output) -> analytic complex array
    step_size: float

    def max_difference_db(self, up_to: float = 100.0) -> float:
        """Largest |co-simulated - analytic| in dB for omega <= up_to over the responses the track
        phase excites (heave and pitch in phase, roll in anti-phase; the others are 0)."""
        keep = self.omega <= up_to * (1 + 1e-12)
        worst = 0.0
        for key, analytic in self.analytic.items():
            if np.max(np.abs(analytic)) > 0:
                worst = max(worst, float(np.max(np.abs(decibels(self.responses[key][keep]) -
                                                       decibels(analytic[keep])))))
        return worst

    def to_csv(self, path: Path) -> Path:
        """omega, then magnitude [dB] and phase [deg] of each excited response, co-simulated and analytic."""
        columns = {"omega [rad/s]": self.omega}
        for (phase, output), analytic in self.analytic.items():
            if np.max(np.abs(analytic)) == 0:
                continue
            for label, value in (("cosim", self.responses[(phase, output)]), ("analytic", analytic)):
                name = f"{label} {output.removeprefix('plant.')} {phase}"
                columns[f"{name} [dB]"] = decibels(value)
                columns[f"{name} phase [deg]"] = np.degrees(np.angle(value))
        return write_csv(path, list(columns), np.column_stack(list(columns.values())))


def track_phasors(omega: float, phase: float, delay: float) -> np.ndarray:
    """The four wheels' road phasors (fl, fr, rl, rr) against the front left: the right track
    ``phase`` ahead, the rear wheels ``delay`` behind."""
    return np.array([1.0, np.exp(1j * phase), np.exp(-1j * omega * delay), np.exp(1j * (phase - omega * delay))])


def full_car_dwell(system, configuration: str | None, overrides: Mapping[str, Any], omega: float, phase: float,
                   amplitude: float, step_size: float, decay_rate: float) -> list[complex]:
    """Co-simulate one dwell of the whole car; heave, pitch and roll per metre of the front left road."""
    fit_start, stop = dwell_times(omega, step_size, decay_rate)
    road = {"road.profile": "sine", "road.height": amplitude, "road.frequency": omega, "road.time": 0.0,
            "road.sine.phase": phase}
    result = simulate(system, configuration, {**overrides, **road}, stop_time=stop, step_size=step_size)
    time = result["time"]
    window = time >= fit_start - 0.5 * step_size
    return [fit_sine(time[window], result[name][window], omega) / amplitude for name in BODY_MOTIONS]


def measure_full_car(ssp: Path, configuration: str, overrides: Mapping[str, Any] | None = None,
                     omega: np.ndarray | None = None, step_size: float = DWELL_STEP,
                     amplitude: float = DWELL_AMPLITUDE, cache: Path | None = None, progress: bool = True,
                     engine: Engine | None = None) -> FullCarFrequencyResponse:
    """The sine-dwell responses of heave, pitch and roll of a full-car ``configuration``, in phase and
    in anti-phase, with the analytic ones beside them; arguments and errors as :func:`measure`."""
    overrides = dict(overrides or {})
    omega = frequencies() if omega is None else np.asarray(omega, dtype=float)
    _check_dwell_settings(omega, step_size, amplitude)
    with load_system(ssp) as system:
        model = FullCarLinearModel.of(system, configuration, overrides)
        road = instance_values(system, parameter_values(system, configuration, overrides), "road")
    delay = float(road["wheelbase"]) / float(road["speed"])
    decay = float(-np.max(model.poles().real))
    _require_stable(configuration, decay)
    analytic = {}
    for phase_name, phase in TRACK_PHASES.items():
        states = np.array([np.linalg.solve(1j * w * np.eye(model.a.shape[0]) - model.a,
                                           model.b @ track_phasors(w, phase, delay))[:3] for w in omega])
        for i, name in enumerate(BODY_MOTIONS):
            # a response the track phase cannot excite (roll in phase, heave and pitch in anti-phase) is 0
            excited = np.max(np.abs(states[:, i])) > 1e-9 * np.max(np.abs(states))
            analytic[(phase_name, name)] = states[:, i] if excited else np.zeros(omega.size, dtype=complex)
    settings = {**_dwell_settings(ssp, configuration, overrides, omega, step_size, amplitude),
                "phases": list(TRACK_PHASES)}

    def run() -> dict:
        tasks = [(configuration, overrides, float(w), phase, amplitude, step_size, decay)
                 for phase in TRACK_PHASES.values() for w in omega]
        outcomes = _run_dwell_tasks(full_car_dwell, ssp, tasks, None, engine, configuration, progress)
        values = np.array([outcome[1:] for outcome in outcomes]).reshape(len(TRACK_PHASES), omega.size, 3)
        return {(p, name): values[i, :, j] for i, p in enumerate(TRACK_PHASES) for j, name in enumerate(BODY_MOTIONS)}

    responses = cached(cache, "full_car_frequency_response", settings, run,
                       lambda r: {f"{p}|{n}": [[float(z.real), float(z.imag)] for z in v] for (p, n), v in r.items()},
                       lambda data: {tuple(k.split("|")): np.array([complex(a, b) for a, b in v])
                                     for k, v in data.items()})
    return FullCarFrequencyResponse(configuration, omega, responses, analytic, step_size)


def _check_dwell_settings(omega: np.ndarray, step_size: float, amplitude: float) -> None:
    if not (math.isfinite(step_size) and 0 < step_size <= 0.01):
        raise ConfigurationError(f"step size = {step_size!r} s: expected a number in (0, 0.01] s")
    if not (math.isfinite(amplitude) and 0 < abs(amplitude) <= 1.0):
        raise ConfigurationError(f"amplitude = {amplitude!r} m: expected a number in (0, 1] m")
    if omega.size == 0 or not np.all(np.isfinite(omega) & (omega > 0)):
        raise ConfigurationError(f"frequencies {omega!r}: expected positive numbers of rad/s")
