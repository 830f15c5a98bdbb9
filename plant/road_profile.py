"""Road profile: the road elevation under the tire as a function of time.

Profiles (``profile`` parameter):

* ``flat``: z = 0.
* ``step``: z = height for t >= time, else 0 (a road step or kerb).
* ``sine``: z = height sin(frequency (t - time)) for t >= time, else 0.
* ``iso8608``: a random road of ISO 8608 class ``iso8608.class`` (A-H) driven at ``speed``
  from ``time`` on (below).
* ``bump``: a single (1 - cos) bump of ``height`` and ``length`` along the road, driven at
  ``speed`` from ``time`` on; ``pothole``: the same shape ``height`` deep.
* ``csv``: a measured road read from the CSV file ``file`` (below).

ISO 8608 (2016, sec. 5 and Annex C): the displacement PSD of class k is
G_d(n) = G_d(n0) (n / n0)^-w with n0 = 0.1 cycles/m, waviness w = 2 and G_d(n0) the class's
geometric mean, 16e-6 m3 for A and four times more per class up to H. The road here is a sum of
sinusoids (the spectral representation of Shinozuka and Jan, the method of ISO 8608 Annex C
read backwards): the harmonics n_k = k / L of the road's repeat length L (``iso8608.period``)
that lie in 0.011-2.83 cycles/m, each with the variance of the PSD integrated over its cell
n_k -+ 1/(2L) (cut at the band's edges; about G_d(n_k) / L) and a phase drawn uniformly from
``iso8608.seed``. Chosen over filtered white noise because it is a function of
distance alone: the elevation and its derivatives (``v``, ``a`` and the higher ones the FMU's
derivative interface reports) are exact at any time, whatever the communication step, the same
seed gives the same road on any host, and one repeat length of it holds exactly the standard's
PSD at its harmonics, so that RMS values over one period equal those computed from the PSD. The
sum less its value at distance 0 is reported, so the road starts level with the car.

CSV road: a file with a header line and two columns, ``time`` [s] or ``distance`` [m], then
``elevation`` [m], the first column strictly increasing. A relative name is looked up in the
FMU's ``resources/roads`` folder (shipped: ``speed-hump.csv``), then in the working directory.
Time columns are played from ``time`` on; distance columns at ``speed``. Elevation is linear
between samples (its rate is the segment's slope), the first value before the start and the last
after the end.

The velocity v = dz/dt, the acceleration a = d2z/dt2 and the next two derivatives (the
internal ``der(a)``, ``der(der(a))``, for fmi2GetRealOutputDerivatives of ``v`` and ``a``)
are exact for the sine, the random road and the bump; a step has no finite velocity and reports
0 for all of them, so that a master extrapolating z from them keeps the step a jump at the
communication point where it occurs.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass

import numpy as np

from fmu_runtime.declarations import FMI_INTEGER_MAX, INCH, OUTPUT, Variable, parameter, validate_fields
from fmu_runtime.errors import ParameterError

PROFILES = ("flat", "step", "sine", "iso8608", "bump", "pothole", "csv")

# ISO 8608: geometric mean of G_d(n0) per class [m3], at n0 = 0.1 cycles/m, waviness 2.
ISO8608_CLASSES = {name: 16e-6 * 4.0 ** k for k, name in enumerate("ABCDEFGH")}
ISO8608_REFERENCE = 0.1  # cycles/m, n0
ISO8608_WAVINESS = 2.0
ISO8608_BAND = (0.011, 2.83)  # cycles/m: the standard's range of spatial frequencies

OUTPUTS = (
    Variable("z", OUTPUT, "m", "Road elevation (x0), positive up", derivatives=("v", "a")),
    Variable("v", OUTPUT, "m/s", "Road elevation rate dz/dt", derivatives=("a", "der(a)")),
    Variable("a", OUTPUT, "m/s2", "Second derivative of the road elevation d2z/dt2"),
    Variable("der(a)", OUTPUT, "m/s3", "Third derivative of the road elevation"),
    Variable("der(der(a))", OUTPUT, "m/s4", "Fourth derivative of the road elevation"),
)

# A switching time that a communication point reaches up to rounding counts as reached,
# so a step at 0.1 s is seen at the communication point t = 100 * 1 ms.
_TIME_TOLERANCE = 1e-9
_LEVEL = {"z": 0.0, "v": 0.0, "a": 0.0, "der(a)": 0.0, "der(der(a))": 0.0}
ROADS_FOLDER = "roads"  # in the FMU's resources: the shipped CSV roads
_RESYNC = 64  # steps of the random road's angle recurrence between direct evaluations


@dataclass(frozen=True)
class RoadProfileParameters:
    """Road profile parameters (SI); by default the thesis's test road, a +4 in step at 0.1 s."""

    profile: str = parameter("profile", "step", "", "Road profile: " + ", ".join(PROFILES), choices=PROFILES)
    height: float = parameter("height", 4 * INCH, "m", "Step height, sine amplitude, bump height or pothole depth",
                              minimum=-1.0, maximum=1.0)
    time: float = parameter("time", 0.1, "s", "Time the profile starts", minimum=0.0)
    frequency: float = parameter("frequency", 1.0, "rad/s", "Sine angular frequency", minimum=0.0)
    speed: float = parameter("speed", 20.0, "m/s", "Vehicle speed over the iso8608, bump, pothole and "
                             "distance-based csv roads", minimum=0.0, maximum=100.0, exclusive=True,
                             display="km/h")
    length: float = parameter("length", 1.0, "m", "Length of the bump or pothole along the road",
                              minimum=0.0, maximum=1000.0, exclusive=True, display="")
    road_class: str = parameter("iso8608.class", "C", "", "ISO 8608 road class, A (best) to H",
                                choices=tuple(ISO8608_CLASSES))
    seed: int = parameter("iso8608.seed", 1, "1", "Seed of the random road's phases (an FMI Integer)",
                          minimum=0, maximum=FMI_INTEGER_MAX)
    period: float = parameter("iso8608.period", 500.0, "m", "Repeat length L of the random road; its "
                              "spatial-frequency spacing is 1/L", minimum=100.0, maximum=100000.0,
                              display="")
    file: str = parameter("file", "speed-hump.csv", "", "CSV road: (time [s] or distance [m], elevation [m]); "
                          "a relative name is looked up in the FMU's resources/roads, then the working directory")

    def __post_init__(self):
        validate_fields(self)


def iso8608_psd(n: np.ndarray, road_class: str) -> np.ndarray:
    """The standard's displacement PSD G_d(n) [m3] of ``road_class`` at spatial frequencies ``n`` [cycles/m]."""
    return ISO8608_CLASSES[road_class] * (np.asarray(n, dtype=float) / ISO8608_REFERENCE) ** -ISO8608_WAVINESS


def iso8608_lines(road_class: str, period: float, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The random road's sinusoids: spatial frequencies n_k [cycles/m], amplitudes [m], phases [rad]."""
    low, high = ISO8608_BAND
    harmonics = np.arange(math.ceil(low * period), math.floor(high * period) + 1)
    n = harmonics / period
    # each line carries the PSD's integral over its cell of width 1/L, the end cells cut at the band's
    # edges, so that the lines hold the band's variance exactly (G_d integrates to G0 n0^2 (1/a - 1/b))
    edges = np.clip(np.concatenate([n - 0.5 / period, [n[-1] + 0.5 / period]]), low, high)
    variance = ISO8608_CLASSES[road_class] * ISO8608_REFERENCE ** 2 * (1.0 / edges[:-1] - 1.0 / edges[1:])
    amplitude = np.sqrt(2.0 * variance)
    phase = np.random.default_rng(int(seed)).uniform(0.0, 2.0 * math.pi, n.size)
    return n, amplitude, phase


class RoadProfile:
    """Evaluates the road elevation and its derivatives at any time.

    ``resources`` is the FMU's resources folder, where a relative CSV name is looked up first.

    Raises:
        ParameterError: for a CSV road whose file is missing or malformed, naming ``file``.
    """

    def __init__(self, parameters: RoadProfileParameters, resources: str | None = None):
        self.parameters = p = parameters
        if p.profile == "iso8608":
            n, amplitude, phase = iso8608_lines(p.road_class, p.period, int(p.seed))
            omega = 2.0 * math.pi * n * p.speed
            self._omega, self._phase = omega, phase
            # the coefficients of cos and sin in z and each derivative
            self._cos = np.stack([amplitude, -amplitude * omega ** 2, amplitude * omega ** 4])
            self._sin = np.stack([-amplitude * omega, amplitude * omega ** 3])
            self._offset = float(np.sum(amplitude * np.cos(phase)))
            self._last: tuple | None = None  # (elapsed, cosines, sines, steps since computed directly)
            self._rotation: tuple | None = None  # (step, cos(omega step), sin(omega step))
        elif p.profile == "csv":
            self._abscissa, self._elevation, self._by_distance = read_csv_road(p.file, resources)
            self._slope = np.diff(self._elevation) / np.diff(self._abscissa)

    def outputs(self, time: float) -> dict[str, float]:
        """Road elevation ``z`` [m], its rate ``v`` [m/s], its second derivative ``a``
        [m/s2] and the next two (``der(a)``, ``der(der(a))``) at ``time`` [s]."""
        p = self.parameters
        started = time >= p.time - _TIME_TOLERANCE * max(1.0, abs(p.time))
        if p.profile == "flat" or (not started and p.profile != "csv"):
            return dict(_LEVEL)
        if p.profile == "step":
            return {**_LEVEL, "z": p.height}
        elapsed = max(time - p.time, 0.0)
        if p.profile == "sine":
            phase, w = p.frequency * elapsed, p.frequency
            sine, cosine = p.height * math.sin(phase), p.height * math.cos(phase)
            return {"z": sine, "v": w * cosine, "a": -w ** 2 * sine, "der(a)": -w ** 3 * cosine,
                    "der(der(a))": w ** 4 * sine}
        if p.profile == "iso8608":
            cosines, sines = self._trigonometry(elapsed)
            cosine, sine = self._cos @ cosines, self._sin @ sines
            return {"z": float(cosine[0]) - self._offset, "v": float(sine[0]), "a": float(cosine[1]),
                    "der(a)": float(sine[1]), "der(der(a))": float(cosine[2])}
        if p.profile in ("bump", "pothole"):
            duration = p.length / p.speed
            if elapsed > duration:
                return dict(_LEVEL)
            half = 0.5 * p.height * (1.0 if p.profile == "bump" else -1.0)
            w = 2.0 * math.pi / duration
            sine, cosine = math.sin(w * elapsed), math.cos(w * elapsed)
            return {"z": half * (1.0 - cosine), "v": half * w * sine, "a": half * w ** 2 * cosine,
                    "der(a)": -half * w ** 3 * sine, "der(der(a))": -half * w ** 4 * cosine}
        return self._csv(elapsed if started else -1.0)

    def _trigonometry(self, elapsed: float) -> tuple[np.ndarray, np.ndarray]:
        """cos and sin of every line's angle at ``elapsed``. A master steps on: one step on from the
        last time, the angles turn by the same omega h, and the sums of angles give them from the
        last ones in a third of the time of cos and sin (recomputed directly every _RESYNC steps,
        so that the rounding stays below 1e-10 of each output's RMS)."""
        last, rotation = self._last, self._rotation
        if last is not None and elapsed == last[0]:
            return last[1], last[2]
        if last is not None and rotation is not None and last[3] < _RESYNC \
                and abs(elapsed - last[0] - rotation[0]) <= 1e-12 * max(1.0, elapsed):
            _, cosines, sines, count = last
            turn_cos, turn_sin = rotation[1], rotation[2]
            cosines, sines = cosines * turn_cos - sines * turn_sin, sines * turn_cos + cosines * turn_sin
            self._last = (elapsed, cosines, sines, count + 1)
            return cosines, sines
        angle = self._omega * elapsed + self._phase
        cosines, sines = np.cos(angle), np.sin(angle)
        if last is not None and elapsed > last[0] and (rotation is None or rotation[0] != elapsed - last[0]):
            step = elapsed - last[0]
            self._rotation = (step, np.cos(self._omega * step), np.sin(self._omega * step))
        self._last = (elapsed, cosines, sines, 0)
        return cosines, sines

    def _csv(self, elapsed: float) -> dict[str, float]:
        rate = self.parameters.speed if self._by_distance else 1.0
        position = elapsed * rate
        x = self._abscissa
        if position <= x[0] or position >= x[-1]:
            return {**_LEVEL, "z": float(self._elevation[0] if position <= x[0] else self._elevation[-1])}
        segment = int(np.searchsorted(x, position, side="right")) - 1
        slope = float(self._slope[segment])
        return {**_LEVEL, "z": float(self._elevation[segment] + slope * (position - x[segment])), "v": slope * rate}


def read_csv_road(name: str, resources: str | None = None) -> tuple[np.ndarray, np.ndarray, bool]:
    """(abscissa, elevation, by distance) of the CSV road ``name`` (see the module's docstring).

    Raises:
        ParameterError: naming ``file``, its value and what was expected.
    """
    candidates = [name] if os.path.isabs(name) else [
        *([os.path.join(resources, ROADS_FOLDER, name)] if resources else []), os.path.abspath(name)]
    path = next((c for c in candidates if os.path.isfile(c)), None)
    expected = "a CSV file of (time [s] or distance [m], elevation [m]) with a header line"
    if path is None:
        raise ParameterError([("file", name, f"{expected}; not found at {', '.join(candidates)}")])
    try:
        with open(path, newline="") as stream:
            rows = [row for row in csv.reader(stream) if row and not row[0].lstrip().startswith("#")]
        header = [cell.strip().split("[")[0].strip().lower() for cell in rows[0]]
        if len(header) != 2 or header[0] not in ("time", "distance") or header[1] != "elevation":
            raise ValueError(f"header {rows[0]!r}: expected time,elevation or distance,elevation")
        data = np.array([[float(cell) for cell in row] for row in rows[1:]], dtype=float)
        if data.ndim != 2 or data.shape[0] < 2 or data.shape[1] != 2:
            raise ValueError("expected at least two rows of two numbers")
        if not np.all(np.isfinite(data)):
            raise ValueError("a value is not a finite number")
        if not np.all(np.diff(data[:, 0]) > 0):
            raise ValueError(f"the {header[0]} column must increase strictly")
        if np.max(np.abs(data[:, 1])) > 1.0:
            raise ValueError("an elevation beyond 1 m: expected metres")
    except (OSError, ValueError, IndexError) as error:
        raise ParameterError([("file", name, f"{expected} ({path}: {error})")])
    return data[:, 0].copy(), data[:, 1].copy(), header[0] == "distance"
