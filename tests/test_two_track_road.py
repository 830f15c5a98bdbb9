"""The two-track road's core (plant.two_track_road) against ISO 8608, the isotropic surface model
and its own geometry.

- Each random track's PSD, per octave band over the standard's 0.011-2.83 cycles/m, within
  1 dB of ISO 8608's.
- The coherence of the two tracks that scipy.signal.coherence measures over a long road, per
  octave band, within 0.05 of the isotropic model's gamma(n)^2, gamma computed here from SciPy's
  K1 (and the road's own K1 against SciPy's to 2e-7); with a rear track of its own, the same for
  every pair of the four wheels' lines, gamma at their lateral distance.
- With equal tracks the rear wheels' elevation equals the front wheels' a wheelbase earlier, to
  1e-12, for every profile; the events are on the tracks they are meant for.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.signal
import scipy.special

from reference import ISO8608_RANGE as ISO8608_BAND, iso8608_displacement_psd as iso8608_psd  # the standard's table
from fmu_runtime.vehicle import FRONT_TRACK
from plant.two_track_road import PROFILES, TwoTrackRoad, TwoTrackRoadParameters, bessel_k1, track_lines

OCTAVES = [(ISO8608_BAND[0] * 2.0 ** k, min(ISO8608_BAND[0] * 2.0 ** (k + 1), ISO8608_BAND[1])) for k in range(8)]
SPACING = 0.1  # m: 10 samples a metre, whose Nyquist frequency (5 cycles/m) is above the standard's 2.83


def lines(parameters: TwoTrackRoadParameters, length: float, wheels=("fl", "fr")) -> list[np.ndarray]:
    """The lines under ``wheels`` sampled every SPACING over ``length`` metres from the start."""
    road = TwoTrackRoad(parameters)
    s = np.arange(0.0, length, SPACING)
    return [np.array([road.line(wheel, x)[0] for x in s]) for wheel in wheels]


def isotropic_model(n: np.ndarray, distance: float) -> np.ndarray:
    """gamma(n)^2 of two lines ``distance`` apart, from SciPy's K1 (1 at n = 0)."""
    x = 2 * np.pi * n * distance
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(x > 0, (x * scipy.special.k1(x)) ** 2, 1.0)


def test_the_roads_k1_is_scipys():
    x = np.logspace(-4, 1.5, 500)
    assert np.max(np.abs(bessel_k1(x) / scipy.special.k1(x) - 1.0)) < 2e-7


@pytest.mark.parametrize("road_class", ["A", "C", "E"])
def test_each_track_has_the_standards_psd_in_every_octave_band(road_class):
    p = TwoTrackRoadParameters(profile="iso8608", road_class=road_class, seed=11)
    for track in lines(p, p.period):  # one repeat length: its harmonics are the FFT's bins
        spectrum = np.fft.rfft(track - track.mean())
        n = np.fft.rfftfreq(track.size, SPACING)
        variance = 2.0 * np.abs(spectrum) ** 2 / track.size ** 2  # per line, one-sided
        for low, high in OCTAVES:
            inside = (n >= low) & (n < high)
            measured = variance[inside].sum()
            grid = np.linspace(low, high, 2001)
            expected = np.trapezoid(iso8608_psd(grid, road_class), grid)
            assert abs(10 * math.log10(measured / expected)) < 1.0, (road_class, low, measured, expected)


def test_the_tracks_coherence_is_the_isotropic_surfaces():
    p = TwoTrackRoadParameters(profile="iso8608", seed=5, track_front=1.5, track_rear=1.5)
    left, right = lines(p, 2 * p.period)
    segment = round(64.0 / SPACING)  # 64 m segments: several of the road's lines in each bin
    n, measured = scipy.signal.coherence(left, right, fs=1.0 / SPACING, nperseg=segment)
    model = isotropic_model(n, p.track_front)
    for low, high in OCTAVES:
        inside = (n >= low) & (n < high)
        assert inside.any(), (low, high)
        assert abs(measured[inside].mean() - model[inside].mean()) < 0.05, (low, measured[inside], model[inside])


def test_a_rear_track_of_its_own_puts_the_rear_wheels_on_lines_of_the_same_surface():
    """Issue 37: the rear axle ran on the front track's lines whatever its own track. A rear track of
    1.0 m behind a front one of 1.5 m (exaggerated, so that every pair differs), on a road of
    20 km repeat length (56,000 harmonics: the drawn lines' scatter per octave is about 0.01):

    - for each pair of the four lines, per octave band, the coherency of their harmonics
      sum A^2 Re(Z_i Z_j*) / (sum A^2 |Z_i|^2 sum A^2 |Z_j|^2)^0.5 is the PSD-weighted mean of
      gamma(n, |y_i - y_j|) (SciPy's K1) within 0.03; on the front track's lines (the old road)
      the rear pairs are off by 0.08 to 0.87;
    - each rear line has the standard's PSD per octave within 0.5 dB;
    - the road evaluates the rear lines as those sinusoids, to 1e-12 of the track's peak."""
    p = TwoTrackRoadParameters(profile="iso8608", seed=7, track_front=1.5, track_rear=1.0, period=20000.0)
    n, amplitudes, phases = track_lines(p)
    lines_z = amplitudes * np.exp(1j * phases)  # (4, N): each wheel's complex amplitude per harmonic [m]
    y = (0.75, -0.75, 0.5, -0.5)  # fl, fr, rl, rr
    psd = iso8608_psd(n, p.road_class)
    for low, high in OCTAVES:
        inside = (n >= low) & (n < high)
        for i, j in ((0, 2), (1, 3), (0, 3), (1, 2), (2, 3), (0, 1)):
            zi, zj = lines_z[i, inside], lines_z[j, inside]
            coherency = np.sum((zi * zj.conj()).real) / math.sqrt(np.sum(abs(zi) ** 2) * np.sum(abs(zj) ** 2))
            model = np.sum(psd[inside] * np.sqrt(isotropic_model(n[inside], abs(y[i] - y[j])))) / psd[inside].sum()
            assert abs(coherency - model) < 0.03, (i, j, low, coherency, model)
        grid = np.linspace(low, high, 2001)
        expected = np.trapezoid(iso8608_psd(grid, p.road_class), grid)
        for i in (2, 3):
            assert abs(10 * math.log10(np.sum(amplitudes[i, inside] ** 2 / 2) / expected)) < 0.5, (i, low)
    short = TwoTrackRoadParameters(profile="iso8608", seed=7, track_front=1.5, track_rear=1.0, period=200.0)
    road, (n, amplitudes, phases) = TwoTrackRoad(short), track_lines(short)
    for wheel, i in (("rl", 2), ("rr", 3)):
        for s in (0.0, 3.7, 151.2):
            direct = np.sum(amplitudes[i] * (np.cos(2 * np.pi * n * s + phases[i]) - np.cos(phases[i])))
            assert abs(road.line(wheel, s)[0] - direct) <= 1e-12 * np.sum(amplitudes[i]), (wheel, s)


def test_equal_tracks_keep_the_rear_wheels_on_the_front_lines():
    p = TwoTrackRoadParameters(profile="iso8608", seed=3, track_front=1.51, track_rear=1.51)
    front_left, front_right, rear_left, rear_right = lines(p, 50.0, ("fl", "fr", "rl", "rr"))
    assert np.array_equal(front_left, rear_left) and np.array_equal(front_right, rear_right)


@pytest.mark.parametrize("profile", [p for p in PROFILES if p != "csv"])
def test_the_rear_wheels_run_over_the_front_wheels_road(profile):
    p = TwoTrackRoadParameters(profile=profile, speed=15.0, wheelbase=2.6, length=2.0, track_rear=FRONT_TRACK)
    road = TwoTrackRoad(p)
    delay = p.wheelbase / p.speed
    rows, peak = [], 0.0
    for t in np.arange(0.0, 3.0, 1e-3):
        now, earlier = road.outputs(t), road.outputs(t - delay)
        for side in "lr":
            rows.append([now[f"r{side}.{q}"] - earlier[f"f{side}.{q}"] for q in ("z", "v", "a")])
            peak = max(peak, abs(now[f"r{side}.z"]))
    if profile != "flat":
        assert peak > 0.0
    assert np.max(np.abs(rows)) <= 1e-12 * max(peak, 1.0) * p.speed ** 2


def test_a_bump_is_on_its_track_and_a_hump_across_both():
    bump = TwoTrackRoad(TwoTrackRoadParameters(profile="bump", side="right", height=0.04, length=1.0, speed=10.0))
    hump = TwoTrackRoad(TwoTrackRoadParameters(profile="hump", height=0.04, length=1.0, speed=10.0))
    middle = 0.1 + 0.5 / 10.0  # the front wheels at the middle of the event
    at = bump.outputs(middle)
    assert at["fr.z"] == pytest.approx(0.04, rel=1e-12) and at["fl.z"] == 0.0 and at["rr.z"] == 0.0
    at = hump.outputs(middle)
    assert at["fl.z"] == at["fr.z"] == pytest.approx(0.04, rel=1e-12)


def test_two_csv_tracks_are_read_by_distance(tmp_path):
    (tmp_path / "left.csv").write_text("distance [m],elevation [m]\n0,0\n1,0.02\n2,0\n")
    (tmp_path / "right.csv").write_text("time [s],elevation [m]\n0,0\n0.1,-0.01\n0.2,0\n")
    road = TwoTrackRoad(TwoTrackRoadParameters(profile="csv", left_file=str(tmp_path / "left.csv"),
                                               right_file=str(tmp_path / "right.csv"), speed=10.0, time=0.0))
    at = road.outputs(0.05)  # the front wheels 0.5 m along: half way up the left file, down the right one
    assert at["fl.z"] == pytest.approx(0.01) and at["fr.z"] == pytest.approx(-0.005)
    assert at["fl.v"] == pytest.approx(0.02 * 10.0)  # the segment's slope at the speed
