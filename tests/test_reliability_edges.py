"""Reliability, edge cases for every strategy (docs/reliability.md): no tracks, no detections,
every detection gated out, a single scan, P_D = 1, no clutter, duplicate detections, scans out
of time order, dt = 0. A step that raises leaves the tracker unchanged."""

from __future__ import annotations

import numpy as np
import pytest

from tracker.association.strategy import AssociationParams
from tracker.core import CONFIRMED_HIT, Tracker
from tracker.errors import DetectionError, InputError
from tracker.types import Detection

STRATEGIES = ["gnn-maha", "gnn-assoll", "mht", "jpda"]
PARAMS = AssociationParams(p_d=0.9, beta_fd=1e-8, beta_nt=1e-5)


def D(x: float, y: float) -> Detection:
    return Detection(np.array([x, y]), np.eye(2))


def two_tracks(strategy: str, params: AssociationParams = PARAMS) -> Tracker:
    t = Tracker(strategy=strategy, params=params)
    for k in range(3):
        t.step(float(k), [D(0.0, 0.0), D(100.0, 0.0)])
    assert len(t.tracks) == 2
    return t


def used_once(t: Tracker) -> None:
    """Each detection updates at most one track and each track takes at most one detection."""
    det = np.array([tr.detection for tr in t.tracks])
    det = det[det >= 0]
    assert len(det) == len(set(det.tolist()))


def snapshot(t: Tracker):
    return (
        t.time,
        [(tr.id, tr.state.tobytes(), tr.covariance.tobytes(), tr.hits) for tr in t.tracks],
    )


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_no_tracks_and_no_detections(strategy):
    t = Tracker(strategy=strategy, params=PARAMS)
    assert t.step(0.0, []) == [] and t.step(1.0, []) == []


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_tracks_and_no_detections_count_a_miss(strategy):
    t = two_tracks(strategy)
    tracks = t.step(3.0, [])
    assert len(tracks) == 2 and all(tr.consecutive_misses == 1 for tr in tracks)


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_every_detection_gated_out(strategy):
    t = two_tracks(strategy)
    tracks = t.step(3.0, [D(5000.0, 5000.0)])
    old = [tr for tr in tracks if tr.birth_time == 0.0]
    assert len(old) == 2 and all(tr.detection == -1 for tr in old)


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_single_scan(strategy):
    tracks = Tracker(strategy=strategy, params=PARAMS).step(0.0, [D(0, 0), D(50, 50)])
    assert sorted(tr.id for tr in tracks) == [0, 1]  # beta_NT > beta_FD: both start tracks


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_p_d_one_with_a_detection_for_every_track(strategy):
    t = two_tracks(strategy, AssociationParams(p_d=1.0, beta_fd=1e-8, beta_nt=1e-5))
    tracks = t.step(3.0, [D(0.5, 0.0), D(100.5, 0.0)])
    assert sorted(tr.detection for tr in tracks) == [0, 1]


def test_p_d_one_gnn_maha_misses_the_track():
    """gnn-maha does not use P_D in its costs: the track without a detection is missed."""
    t = two_tracks("gnn-maha", AssociationParams(p_d=1.0))
    tracks = t.step(3.0, [D(0.5, 0.0)])
    assert sorted(tr.detection for tr in tracks) == [-1, 0]


@pytest.mark.parametrize("strategy", ["gnn-assoll", "mht", "jpda"])
def test_p_d_one_without_a_hypothesis_raises_and_changes_nothing(strategy):
    """P_D = 1 makes a missed track impossible: a scan that cannot detect every track has no
    hypothesis of positive probability. The step raises NoHypothesisError naming p_d and
    leaves the tracker as it was; the caller can repeat the scan with P_D < 1 (or skip it)."""
    pd1 = AssociationParams(p_d=1.0, beta_fd=1e-8, beta_nt=1e-5)
    t = two_tracks(strategy, pd1)
    before = snapshot(t)
    with pytest.raises(InputError, match=r"^p_d: p_d = 1 makes a missed track impossible"):
        t.step(3.0, [D(0.5, 0.0)])
    assert snapshot(t) == before
    tracks = t.step(3.0, [D(0.5, 0.0)], AssociationParams(p_d=0.99, beta_fd=1e-8, beta_nt=1e-5))
    assert sorted(tr.detection for tr in tracks) == [-1, 0]
    assert t.time == 3.0


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_no_clutter_beta_fd_zero(strategy):
    t = two_tracks(strategy, AssociationParams(p_d=0.9, beta_fd=0.0, beta_nt=1e-5))
    tracks = t.step(3.0, [D(0.5, 0.0), D(3000.0, 0.0)])
    assert len(tracks) == 3  # the far detection is a new track (false is impossible)
    used_once(t)


@pytest.mark.parametrize("strategy", ["gnn-assoll", "mht", "jpda"])
def test_no_false_and_no_new_tracks_raises_when_a_detection_is_in_no_gate(strategy):
    t = two_tracks(strategy)
    before = snapshot(t)
    zero = AssociationParams(p_d=0.9, beta_fd=0.0, beta_nt=0.0)
    with pytest.raises(InputError, match=r"^beta_fd: "):
        t.step(3.0, [D(0.5, 0.0), D(3000.0, 0.0)], zero)
    assert snapshot(t) == before


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_duplicate_detections_update_one_track_each(strategy):
    t = two_tracks(strategy)
    t.step(3.0, [D(0.0, 0.0), D(0.0, 0.0), D(100.0, 0.0), D(100.0, 0.0)])
    used_once(t)
    d = t.last_decision
    assert d is not None
    hit = d.det_track_id[d.det_kind == CONFIRMED_HIT]
    assert len(hit) == len(set(hit.tolist())) == 2


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_scan_out_of_time_order_is_rejected_and_changes_nothing(strategy):
    t = two_tracks(strategy)
    before = snapshot(t)
    with pytest.raises(DetectionError, match=r"^scan: scan time 1.5 is before the previous"):
        t.step(1.5, [D(0.0, 0.0)])
    assert snapshot(t) == before


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_dt_zero_second_scan_at_the_same_time(strategy):
    t = two_tracks(strategy)
    x_before = {tr.id: tr.state.copy() for tr in t.tracks}
    tracks = t.step(2.0, [])  # dt = 0, no detection: F = I, Q = 0, the states do not move
    for tr in tracks:
        np.testing.assert_array_equal(tr.state, x_before[tr.id])
    t.step(2.0, [D(0.2, 0.0), D(100.2, 0.0)])
    used_once(t)
