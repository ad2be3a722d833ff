"""benchmarks/vs_stonesoup.py --load opensky: the radar conventions between our model and Stone
Soup's, the aircraft the confirmation check covers, and a short run of both trackers (skipped
without Stone Soup or without ../shared/realdata beside the repository)."""

from __future__ import annotations

import argparse
import importlib.util
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
REALDATA = ROOT.parent / "shared" / "realdata" / "stonesoup_demos"
HAVE_STONESOUP = importlib.util.find_spec("stonesoup") is not None

pytestmark = [
    pytest.mark.skipif(not HAVE_STONESOUP, reason="Stone Soup is not installed"),
    pytest.mark.skipif(not REALDATA.is_dir(), reason="no ../shared/realdata beside the repository"),
]


@pytest.fixture(scope="module")
def vs():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        import vs_stonesoup
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))
    return vs_stonesoup


@pytest.fixture(scope="module")
def opensky(vs):
    from tracker.simulation.scenario import load_scenario
    from tracker.simulation.simulate import simulate

    scenario = load_scenario(vs.OPENSKY_SCENARIO)
    frames = simulate(scenario, 0)[:12]
    m = vs.opensky_settings(scenario, frames, argparse.Namespace(cv_q=None))
    return scenario, frames, m


def test_settings_are_the_scenarios(vs, opensky) -> None:
    scenario, frames, m = opensky
    assert m.sensor == (0.0, 0.0, 15.0)
    np.testing.assert_array_equal(np.diag(m.R), [2500, 6.85e-6, 2.74e-5])
    # Stone Soup's order: elevation, bearing, range
    np.testing.assert_array_equal(np.diag(m.ss_R), [2.74e-5, 6.85e-6, 2500])
    assert (m.p_d, m.gate, m.delete_misses, m.velocity_std) == (0.9, 0.999, 4, 300.0)
    assert m.cv_q == vs.OPENSKY_CV_Q
    assert m.missed_distance == pytest.approx(np.sqrt(16.266), abs=1e-3)  # chi2.ppf(0.999, 3)


def test_our_radar_and_stone_soups_agree(vs, opensky) -> None:
    _, frames, m = opensky
    check = vs.check_conventions(frames, m)
    assert check["detections"] == 50
    assert check["h_relative"] < 1e-12 and check["inverse_m"] < 1e-6
    # a detection west of the radar: the azimuth near pi is Stone Soup's bearing, unchanged
    z = np.array([50e3, np.pi - 0.01, 0.02])
    ss = np.asarray(vs.ss_measurement(z), float).ravel()
    np.testing.assert_allclose(ss, [0.02, np.pi - 0.01, 50e3])


def test_a_wrong_order_is_refused(vs, opensky, monkeypatch) -> None:
    _, frames, m = opensky
    from stonesoup.types.angle import Bearing, Elevation
    from stonesoup.types.state import StateVector

    def swapped(z):  # azimuth and elevation exchanged
        r, az, el = (float(v) for v in z)
        return StateVector([Elevation(az / 4), Bearing(el), r])

    monkeypatch.setattr(vs, "ss_measurement", swapped)
    with pytest.raises(SystemExit, match="disagree"):
        vs.check_conventions(frames, m)


def test_eligible_aircraft_need_consecutive_scans(vs) -> None:
    alive = [[1, 2], [1, 2], [1], [1, 2], [1, 2, 3], [1, 3], [3], [3], [3]]
    frames = [SimpleNamespace(truth_ids=np.array(ids)) for ids in alive]
    # 1: 6 consecutive scans; 2: 2 + 2, never 5 in a row; 3: 5 consecutive scans
    assert vs.eligible_aircraft(frames, 5) == [1, 3]
    assert vs.eligible_aircraft(frames, 6) == [1]


def test_a_short_run_scores_both(vs, opensky) -> None:
    scenario, frames, m = opensky
    ours = vs.ours_maneuvering(scenario, "gnn-maha", 3)(frames)
    ss = vs.stone_soup_opensky("gnn", "cv-ekf", m)(frames)
    for run in (ours, ss):
        assert len(run.positions) == len(frames)
        assert all(p.shape[1] == 3 for p in run.positions)
        res = vs.score_opensky(frames, run, scenario.gospa_c, scenario.gospa_p)
        assert np.isfinite(res["gospa_per_aircraft"]) and res["gospa_per_aircraft"] > 0
        assert res["eligible"] > 0
        # scans 0-3 hold no confirmed track (3 of 4; Stone Soup releases at the third update)
        assert all(len(p) == 0 for p in run.positions[:2])
        # by the last scans, most aircraft are held
        assert len(run.positions[-1]) >= 0.7 * len(frames[-1].truth_ids)
