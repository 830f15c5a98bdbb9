"""The whole car's trade-off study (cosim.analysis.full_car_tradeoff) and its report section
(cosim.report.full_car_study):

- the analytic cross-check: for the first case of every family, co-simulated on the study's road
  (two-track ISO 8608 class C at 72 km/h, 3 s warm-up and one 500 m repeat length), the seat's
  a_v and weighted RMS accelerations, every wheel's RMS tire load and every corner's RMS travel
  against those from the road's two-track PSD matrix and the closed-loop transfer matrix, within
  3 % (the report states the worst over every case of the study);
- the PSD matrix itself against the road it describes: its diagonal the one-track PSD, its
  left-right terms the isotropic coherence, its front-rear terms the wheelbase's delay;
- a case of an unstable linear loop is not run, and says so with its pole;
- the report's sentences are computed from the rows: on rows made up here, each sentence names
  the design its numbers say.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.special

from cosim.analysis.defaults import FULL_CAR_FAMILIES
from cosim.analysis.full_car_tradeoff import (ANALYTIC, COMFORT, POWER, ROAD_HOLDING, TRAVEL, family_cases,
                                              road_spectrum, run_case)
from cosim.analysis.random_road import RandomRoad
from cosim.report.beyond import ANALYTIC_AGREEMENT
from cosim.report.full_car_study import comparison_sentences, front_sentences, not_run_sentence
from plant.two_track_road import isotropic_coherence

ROAD = RandomRoad()


@pytest.fixture(scope="module")
def cases(system):
    return family_cases(system)


@pytest.mark.parametrize("family", FULL_CAR_FAMILIES)
def test_the_first_case_of_every_family_is_its_psd_value(system, cases, family):
    case = next(c for c in cases if c.family == family)
    row = run_case(system, case, ROAD)
    assert row["status"] == "ok", row["error"]
    for name in ANALYTIC:
        expected = row[f"analytic_{name}"]
        assert expected > 0 and math.isfinite(expected), name
        assert abs(row[name] / expected - 1.0) <= ANALYTIC_AGREEMENT, (name, row[name], expected)


def test_a_case_of_an_unstable_loop_is_not_run_but_said(system, cases):
    """The quarter car's LQR with ten times its tire-load weight, designed on each corner's station
    (where its loop is stable), at the corners of the whole car: a pole in the right half plane."""
    case = next(c for c in cases if c.family == "corner-lqr" and c.swept["tire_weight"] == 10.0)
    row = run_case(system, case, ROAD)
    assert row["status"] == "unstable" and "pole at +" in row["error"]
    assert math.isnan(row[COMFORT])


def test_the_road_spectrum_is_the_two_track_roads():
    frequency = np.geomspace(0.3, 50.0, 7)
    wheelbase, track = 2.814, 1.522
    spectrum = road_spectrum(ROAD, frequency, wheelbase, (track, track))
    psd = ROAD.temporal_psd(frequency)
    gamma = isotropic_coherence(frequency / ROAD.speed, track)
    late = np.exp(-2j * np.pi * frequency * wheelbase / ROAD.speed)
    assert np.allclose(spectrum[:, [0, 1, 2, 3], [0, 1, 2, 3]].real, psd[:, None], rtol=1e-12)
    assert np.allclose(spectrum[:, 0, 1], gamma * psd, rtol=1e-12)  # fl, fr: the tracks' coherence
    assert np.allclose(spectrum[:, 2, 0], late * psd, rtol=1e-12)  # rl = fl delayed: E[X_rl X_fl*]
    assert np.allclose(spectrum[:, 3, 0], gamma * late * psd, rtol=1e-12)
    assert np.allclose(spectrum, np.conj(np.swapaxes(spectrum, 1, 2)), rtol=1e-12)  # Hermitian
    assert np.min(np.linalg.eigvalsh(spectrum)) >= -1e-12 * np.max(psd)  # a spectrum: positive semi-definite
    rear = 1.0  # a rear track of its own: each pair at its lateral distance, SciPy's K1 here
    spectrum = road_spectrum(ROAD, frequency, wheelbase, (track, rear))
    n = frequency / ROAD.speed
    for (k, l), distance, delayed in (((2, 0), (track - rear) / 2, True), ((2, 3), rear, False),
                                      ((3, 0), (track + rear) / 2, True), ((1, 0), track, False)):
        x = 2 * np.pi * n * distance
        expected = x * scipy.special.k1(x) * psd * (late if delayed else 1.0)
        assert np.allclose(spectrum[:, k, l], expected, rtol=1e-6), (k, l)  # the road's K1: 2e-7
    assert np.min(np.linalg.eigvalsh(spectrum)) >= -1e-12 * np.max(psd)

def _row(family, label, comfort, tire, travel, power=100.0, status="ok"):
    return {"family": family, "label": label, "status": status, "error": "" if status == "ok" else "boom",
            COMFORT: comfort, ROAD_HOLDING: tire, TRAVEL: travel, POWER: power}


def test_the_sentences_name_the_designs_their_numbers_say():
    rows = [_row("passive", "passive car", 0.8, 0.25, 0.010, 0.0),
            _row("corner-skyhook", "a", 0.6, 0.24, 0.012, 100.0),
            _row("corner-lqr", "b", 0.5, 0.30, 0.009, 200.0),  # beyond the passive car's road holding
            _row("central-lqr", "c", 0.4, 0.25, 0.011, 300.0),
            _row("central-modal", "d", 0.3, 0.35, 0.0095, 150.0),
            _row("corner-lqr", "e", math.nan, math.nan, math.nan, math.nan, status="unstable")]
    holding, travel = comparison_sentences(rows)
    # at <= 25 % tire load: central c (0.4) against corner a (0.6): c is 33.3 % more comfortable at 3 x the power
    assert "central-lqr (c)" in holding and "corner-skyhook (a)" in holding
    assert "the central one is 33.3 % more comfortable" in holding and "3.00 times" in holding
    # at <= 10 mm travel: central d (0.3) against corner b (0.5)
    assert "central-modal (d)" in travel and "corner-lqr (b)" in travel and "40.0 %" in travel
    road_front, travel_front = front_sentences(rows)
    assert "3 of the 5 cases are on the Pareto front" in road_front  # a (0.24), c (0.25), d (0.35)
    assert road_front.endswith("corner-skyhook at 24 %; central-lqr at 25 %; central-modal at 35 %.")
    assert "2 of the 5 cases" in travel_front and travel_front.endswith("corner-lqr at 9 mm; central-modal at 9.5 mm.")  # b, d
    assert "corner-lqr (e): unstable" in not_run_sentence(rows)[0]
