"""Two-track road: the elevations under the four wheels of a car, front and rear on each track.

The road is two tracks, left and right, functions of the distance s along the road. The front
wheels are at s = ``speed`` (t - ``time``) and the rear wheels a wheelbase behind, at
s - ``wheelbase``: the rear wheels run over the tracks the front ones ran over (the profile
evaluated there, not a delay buffer), so that a step of any size gives the same road. Each wheel
runs on its own line, half its axle's track (``track.front``, ``track.rear``) left or right of
the middle; every profile but the random one is the same across a track, and a random road's
rear lines are the front ones where the two tracks are equal. For s < 0 the road is level (0):
the car starts at rest on it.

Profiles (``profile``):

* ``flat``: 0.
* ``bump`` and ``pothole``: a (1 - cos) bump ``height`` high (a pothole as deep) and ``length``
  long on one track (``side``: ``left`` or ``right``), the other level: the car rolls.
* ``hump``: the same shape across both tracks: the car pitches and heaves.
* ``step``: ``height`` on both tracks from s = 0 on.
* ``sine``: ``height`` sin(``frequency`` s / ``speed``) on the left track from s = 0 on (the front
  wheels meet it at ``frequency`` rad/s), the right track's shifted by ``sine.phase`` (0: in
  phase, the car heaves and pitches; pi: anti-phase, it rolls).
* ``iso8608``: two random tracks of ISO 8608 class ``iso8608.class``, each with the standard's
  PSD (as RoadProfile's, :func:`plant.road_profile.iso8608_lines`), coherent with each other as
  the tracks of an isotropic surface (below).
* ``csv``: a measured road per track, ``file.left`` and ``file.right`` (distance [m] or time [s],
  then elevation [m]; a time column is driven at ``speed``), read as RoadProfile reads its file.

Isotropic surface (Dodds and Robson, "The description of road surface roughness", Journal of
Sound and Vibration 31 (2), 1973, 175-183): the surface's statistics are the same in every
direction, so the cross-spectrum of two parallel tracks a distance B apart follows from the
one-track PSD. For the waviness w = 2 of ISO 8608, G_d(n) = c n^-2, the surface's 2-D spectrum
is proportional to |k|^-3 and the ratio of the cross-spectrum to the one-track PSD is

    gamma(n) = x K1(x),  x = 2 pi n B,

(K1 the modified Bessel function of the second kind; the integral of the 2-D spectrum along the
track's cross-direction with and without the phase 2 pi m B). It is 1 for long waves and falls
to 0.5 at n B = 0.19: tracks 1.5 m apart are half coherent at waves of 8 m. The coherence that
scipy.signal.coherence measures is gamma(n)^2. The right track's lines are the left track's,
with the same amplitudes (so that each track has the standard's PSD exactly at its harmonics)
and phases turned by arccos(gamma(n_k)), alternately forward and back, so that the
cross-spectrum averaged over neighbouring lines is gamma(n) times the PSD. A rear track that
differs from the front one puts the rear wheels on lines of their own, drawn as the same
surface's (:func:`track_lines`), each pair of the four lines gamma(n, |y_i - y_j|) coherent.

Outputs per wheel (``fl.z``, ``fl.v``, ``fl.a``; ``fr``, ``rl``, ``rr``): the elevation [m] and
its first two time derivatives, with the next two for the derivative interface, exact for every
profile but a step (whose derivatives are 0, so that an extrapolating master keeps the step a
jump) and a CSV road (its rate is the segment's slope).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fmu_runtime.declarations import FMI_INTEGER_MAX, OUTPUT, Variable, parameter, validate_fields
from fmu_runtime.errors import ParameterError
from fmu_runtime.vehicle import FRONT_DISTANCE, FRONT_TRACK, REAR_DISTANCE, REAR_TRACK
from plant.road_profile import ISO8608_CLASSES, iso8608_lines, read_csv_road

PROFILES = ("flat", "bump", "pothole", "hump", "step", "sine", "iso8608", "csv")
SIDES = ("left", "right")
WHEELS = (("fl", "left", True), ("fr", "right", True), ("rl", "left", False), ("rr", "right", False))
_ORDERS = 5  # the elevation and four derivatives
_LEVEL = (0.0,) * _ORDERS  # a track where it is level
# of the distances: a wheel this close to the road's start or an event's end (up to the rounding of
# speed (t - time) - wheelbase, which differs between hosts' clocks) is on the road or still on the event,
# so that every host sees a step or a bump's end at the same communication point
_TOLERANCE = 1e-9


def _outputs(wheel: str) -> tuple[Variable, ...]:
    return (
        Variable(f"{wheel}.z", OUTPUT, "m", f"Road elevation under the {wheel} wheel (x0), positive up",
                 derivatives=(f"{wheel}.v", f"{wheel}.a")),
        Variable(f"{wheel}.v", OUTPUT, "m/s", f"Rate of the {wheel} road elevation dz/dt",
                 derivatives=(f"{wheel}.a", f"der({wheel}.a)")),
        Variable(f"{wheel}.a", OUTPUT, "m/s2", f"Second derivative of the {wheel} road elevation"),
        Variable(f"der({wheel}.a)", OUTPUT, "m/s3", f"Third derivative of the {wheel} road elevation"),
        Variable(f"der(der({wheel}.a))", OUTPUT, "m/s4", f"Fourth derivative of the {wheel} road elevation"),
    )


OUTPUTS = tuple(v for wheel, _, _ in WHEELS for v in _outputs(wheel))
_WHEEL_INDEX = {wheel: i for i, (wheel, _, _) in enumerate(WHEELS)}  # line() runs at every evaluation
# the order TwoTrackRoad.outputs computes them in: per wheel z, v, a and the next two derivatives
_OUTPUT_NAMES = tuple(name for wheel, _, _ in WHEELS for name in (
    f"{wheel}.z", f"{wheel}.v", f"{wheel}.a", f"der({wheel}.a)", f"der(der({wheel}.a))"))


@dataclass(frozen=True)
class TwoTrackRoadParameters:
    """Two-track road parameters (SI); by default a 5 cm bump on the left track at 72 km/h."""

    profile: str = parameter("profile", "bump", "", "Road profile: " + ", ".join(PROFILES), choices=PROFILES)
    side: str = parameter("side", "left", "", "The track of a bump or pothole", choices=SIDES)
    height: float = parameter("height", 0.05, "m", "Bump, hump or step height, pothole depth",
                              minimum=-1.0, maximum=1.0, display="")
    length: float = parameter("length", 1.0, "m", "Length of a bump, pothole or hump along the road",
                              minimum=0.0, maximum=1000.0, exclusive=True, display="")
    time: float = parameter("time", 0.1, "s", "Time the front wheels reach the road's start (s = 0)", minimum=0.0)
    frequency: float = parameter("frequency", 10.0, "rad/s", "Angular frequency at which the wheels meet the "
                                 "sine", minimum=0.0, maximum=10000.0)
    sine_phase: float = parameter("sine.phase", 0.0, "rad", "The right track's sine ahead of the left one's "
                                  "(0: in phase; pi: anti-phase)", minimum=-10.0, maximum=10.0)
    speed: float = parameter("speed", 20.0, "m/s", "Vehicle speed", minimum=0.0, maximum=100.0, exclusive=True,
                          display="km/h")
    wheelbase: float = parameter("wheelbase", FRONT_DISTANCE + REAR_DISTANCE, "m", "Distance from the front wheels to the rear ones: "
                                 "the car's (FullCar's cg.front + cg.rear)", minimum=0.0, maximum=20.0,
                                 exclusive=True, display="")
    track_front: float = parameter("track.front", FRONT_TRACK, "m", "Distance between the front wheels' lines "
                                   "(the car's front track: FullCar's track.front)", minimum=0.0, maximum=5.0,
                                   exclusive=True, display="")
    track_rear: float = parameter("track.rear", REAR_TRACK, "m", "Distance between the rear wheels' lines (the "
                                  "car's rear track: FullCar's track.rear)", minimum=0.0, maximum=5.0,
                                  exclusive=True, display="")
    road_class: str = parameter("iso8608.class", "C", "", "ISO 8608 road class, A (best) to H",
                                choices=tuple(ISO8608_CLASSES))
    seed: int = parameter("iso8608.seed", 1, "1", "Seed of the random tracks' phases (an FMI Integer)",
                          minimum=0, maximum=FMI_INTEGER_MAX)
    period: float = parameter("iso8608.period", 500.0, "m", "Repeat length L of the random tracks",
                              minimum=100.0, maximum=100000.0, display="")
    left_file: str = parameter("file.left", "", "", "CSV road of the left track: (distance [m] or time [s], "
                               "elevation [m]); a relative name is looked up in the FMU's resources/roads, then "
                               "the working directory")
    right_file: str = parameter("file.right", "", "", "CSV road of the right track, as file.left")

    def __post_init__(self):
        validate_fields(self)
        if self.profile == "csv":
            missing = [(name, value, "a CSV file for the csv profile") for name, value in
                       (("file.left", self.left_file), ("file.right", self.right_file)) if not value]
            if missing:
                raise ParameterError(missing)


def bessel_k1(x: np.ndarray) -> np.ndarray:
    """The modified Bessel function K1(x) for x > 0, from the polynomial approximations of
    Abramowitz and Stegun 9.8.3, 9.8.7 and 9.8.8 (relative error 2e-7 at most): the road FMU
    needs no SciPy."""
    x = np.asarray(x, dtype=float)
    small = x <= 2.0
    result = np.empty_like(x)
    xs = x[small]
    t = (xs / 3.75) ** 2
    i1 = xs * (0.5 + t * (0.87890594 + t * (0.51498869 + t * (0.15084934 + t * (0.02658733 + t * (
        0.00301532 + t * 0.00032411))))))
    y = (xs / 2.0) ** 2
    result[small] = (xs * np.log(xs / 2.0) * i1 + 1.0 + y * (0.15443144 + y * (-0.67278579 + y * (
        -0.18156897 + y * (-0.01919402 + y * (-0.00110404 + y * -0.00004686)))))) / xs
    xl = x[~small]
    z = 2.0 / xl
    result[~small] = np.exp(-xl) / np.sqrt(xl) * (1.25331414 + z * (0.23498619 + z * (-0.03655620 + z * (
        0.01504268 + z * (-0.00780353 + z * (0.00325614 + z * -0.00068245))))))
    return result


def isotropic_coherence(n: np.ndarray, distance: float | np.ndarray) -> np.ndarray:
    """gamma(n) = x K1(x), x = 2 pi n B: the ratio of the cross-spectrum of two lines ``distance``
    (B) apart to the one-track PSD on an isotropic ISO 8608 surface (waviness 2); 1 at B = 0."""
    x = 2.0 * math.pi * np.asarray(n, dtype=float) * np.asarray(distance, dtype=float)
    result = np.ones(x.shape)
    apart = x > 0.0
    result[apart] = np.minimum(x[apart] * bessel_k1(x[apart]), 1.0)
    return result if result.ndim else float(result)


def lateral_positions(track_front: float, track_rear: float) -> np.ndarray:
    """y of each wheel's line [m] (WHEELS order), left positive: half its axle's track either side."""
    return np.array([(0.5 if side == "left" else -0.5) * (track_front if front else track_rear)
                     for _, side, front in WHEELS])


def track_lines(p: TwoTrackRoadParameters) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The random road's sinusoids under the four wheels (WHEELS order): spatial frequencies n
    [cycles/m], and each wheel's amplitudes [m] and phases [rad], (4, N).

    The front lines have the standard's amplitudes, the right one's phases turned from the left
    one's (the module's description). A rear axle with the front's track runs on the front lines.
    One with a track of its own runs on lines of the same surface elsewhere: per harmonic, the
    four lines' complex amplitudes Z are jointly those of the isotropic surface, E[Z_i Z_j*] =
    gamma(n, |y_i - y_j|) (one-track variance 1), so the rear ones are drawn given the front
    ones: their conditional mean G_rf G_ff^-1 Z_f plus a complex Gaussian residual of covariance
    G_rr - G_rf G_ff^-1 G_fr (seeded by ``iso8608.seed``). Their PSD is the standard's on average
    over neighbouring harmonics, as every cross-spectrum is gamma times it."""
    n, amplitude, phase = iso8608_lines(p.road_class, p.period, int(p.seed))
    turn = np.arccos(isotropic_coherence(n, p.track_front)) * np.where(np.arange(n.size) % 2 == 0, 1.0, -1.0)
    amplitudes = np.tile(amplitude, (len(WHEELS), 1))
    phases = np.array([phase, phase + turn, phase, phase + turn])
    if p.track_rear != p.track_front:
        y = lateral_positions(p.track_front, p.track_rear)
        coherence = isotropic_coherence(n[:, None, None], np.abs(y[:, None] - y[None, :])[None])  # (N, 4, 4)
        front, rear = slice(0, 2), slice(2, 4)
        gain = coherence[:, rear, front] @ np.linalg.pinv(coherence[:, front, front], rcond=1e-12, hermitian=True)
        residual = coherence[:, rear, rear] - gain @ coherence[:, front, rear]
        eigenvalues, vectors = np.linalg.eigh(residual)
        factor = vectors * np.sqrt(np.clip(eigenvalues, 0.0, None))[:, None, :]
        draws = np.random.default_rng((int(p.seed), 1)).standard_normal((n.size, 2, 2)) / math.sqrt(2.0)
        known = np.exp(1j * phases[front]).T[:, :, None]  # (N, 2, 1)
        lines = (gain @ known + factor @ (draws[..., 0] + 1j * draws[..., 1])[:, :, None])[:, :, 0].T
        amplitudes[rear] *= np.abs(lines)
        phases[rear] = np.angle(lines)
    return n, amplitudes, phases


class TwoTrackRoad:
    """Evaluates the four wheels' road elevations and their derivatives at any time.

    Raises:
        ParameterError: for a CSV road whose file is missing or malformed, naming it.
    """

    def __init__(self, parameters: TwoTrackRoadParameters, resources: str | None = None):
        self.parameters = p = parameters
        self._scale = np.tile(p.speed ** np.arange(_ORDERS), len(WHEELS))  # d^k/dt^k = speed^k d^k/ds^k
        self._powers = tuple(self._scale[:_ORDERS].tolist())
        self._tolerance = _TOLERANCE * max(1.0, p.wheelbase, p.length)
        if p.profile == "iso8608":
            n, amplitudes, phases = track_lines(p)
            self._wavenumber = 2.0 * math.pi * n  # rad/m
            self._lines = self._line_matrix(self._wavenumber, amplitudes, phases)
            self._offsets = np.sum(amplitudes * np.cos(phases), axis=1)  # each line's elevation at s = 0
        elif p.profile == "csv":
            self._csv = {}
            for side, name, label in (("left", p.left_file, "file.left"), ("right", p.right_file, "file.right")):
                try:
                    abscissa, elevation, by_distance = read_csv_road(name, resources)
                except ParameterError as error:
                    raise ParameterError([(label, name, getattr(problem, "expected", str(problem)))
                                          for problem in error.problems]) from None
                self._csv[side] = (abscissa * (1.0 if by_distance else p.speed), elevation)

    def line(self, wheel: str, s: float):
        """The elevation [m] of the road line under ``wheel`` (``fl``, ``fr``, ``rl``, ``rr``) at
        distance ``s`` [m] and its first four derivatives in s (a sequence of five; plain floats but
        for the random and CSV profiles, whose is an array not to be written to). Every profile but the
        random one is the same across a track: the lines of one side are one."""
        p, tolerance = self.parameters, self._tolerance
        index = _WHEEL_INDEX[wheel]
        side = WHEELS[index][1]
        if s < -tolerance or p.profile == "flat":
            return _LEVEL
        s = max(s, 0.0)
        if p.profile == "step":
            return (p.height, 0.0, 0.0, 0.0, 0.0)
        if p.profile == "sine":
            k = p.frequency / p.speed  # rad/m
            angle = k * s + (p.sine_phase if side == "right" else 0.0)
            c, si = math.cos(angle), math.sin(angle)
            return tuple(p.height * v for v in (si, k * c, -k ** 2 * si, -k ** 3 * c, k ** 4 * si))
        if p.profile in ("bump", "pothole", "hump"):
            if s > p.length + tolerance or (p.profile != "hump" and side != p.side):
                return _LEVEL
            s = min(s, p.length)
            half = 0.5 * p.height * (-1.0 if p.profile == "pothole" else 1.0)
            w = 2.0 * math.pi / p.length
            c, si = math.cos(w * s), math.sin(w * s)
            return (half * (1.0 - c), half * w * si, half * w ** 2 * c, -half * w ** 3 * si, -half * w ** 4 * c)
        if p.profile == "iso8608":
            axle = index // 2
            return self._random_axle(s, axle)[index % 2]
        abscissa, elevation = self._csv[side]
        derivatives = np.zeros(_ORDERS)
        if s <= abscissa[0] or s >= abscissa[-1]:
            derivatives[0] = elevation[0] if s <= abscissa[0] else elevation[-1]
            return derivatives
        segment = int(np.searchsorted(abscissa, s, side="right")) - 1
        slope = (elevation[segment + 1] - elevation[segment]) / (abscissa[segment + 1] - abscissa[segment])
        derivatives[0], derivatives[1] = elevation[segment] + slope * (s - abscissa[segment]), slope
        return derivatives

    @staticmethod
    def _line_matrix(k: np.ndarray, amplitudes: np.ndarray, phases: np.ndarray) -> np.ndarray:
        """(20, 2 N): each wheel's line's elevation and four derivatives in s (rows 5 i to 5 i + 4
        for wheel i) as weights on [cos(k s), sin(k s)] of the N lines: with theta = k s + phase,
        d^m/ds^m A cos(theta) = A k^m cos(theta + m pi / 2), and cos(k s + a) = cos(k s) cos(a) - sin(k s) sin(a)."""
        rows = []
        for amplitude, phase in zip(amplitudes, phases):
            for m in range(_ORDERS):
                turned = phase + m * math.pi / 2
                weight = amplitude * k ** m
                rows.append(np.concatenate([weight * np.cos(turned), -weight * np.sin(turned)]))
        return np.array(rows)

    def _random_axle(self, s: float, axle: int) -> np.ndarray:
        """(2, 5): the left and right random lines of the front (``axle`` 0) or rear (1) wheels,
        their elevation and derivatives in s at distance ``s``."""
        angle = self._wavenumber * s
        rows = slice(2 * _ORDERS * axle, 2 * _ORDERS * (axle + 1))
        values = (self._lines[rows] @ np.concatenate([np.cos(angle), np.sin(angle)])).reshape(2, _ORDERS)
        values[:, 0] -= self._offsets[2 * axle:2 * axle + 2]
        return values

    def outputs(self, time: float) -> dict[str, float]:
        """Each wheel's elevation ``z`` [m], ``v`` [m/s], ``a`` [m/s2] and the next two time derivatives."""
        p = self.parameters
        front = p.speed * (time - p.time)
        if p.profile == "iso8608":  # both lines of an axle at once, at its distance
            axles = [self._random_axle(max(s, 0.0), axle) if s >= -self._tolerance else None
                     for axle, s in enumerate((front, front - p.wheelbase))]
            values = np.concatenate([_LEVEL if axles[i // 2] is None else axles[i // 2][i % 2]
                                     for i in range(len(WHEELS))]) * self._scale
            return dict(zip(_OUTPUT_NAMES, values.tolist()))
        powers = self._powers  # in plain floats: NumPy costs more than it saves on 4 x 5 numbers
        return dict(zip(_OUTPUT_NAMES, [float(v) * w for wheel, _, is_front in WHEELS
                                        for v, w in zip(self.line(wheel, front if is_front else front - p.wheelbase),
                                                        powers)]))
