"""The Tracker end to end, and its input validation."""

from pathlib import Path

import numpy as np
import pytest

from tracker import (
    AssociationParams,
    Detection,
    DetectionError,
    OnePointInitiation,
    Tracker,
    TrackStatus,
)
from tracker.filters.measurement import H11, RangeBearing
from tracker.filters.motion import ConstantVelocity
from tracker.runner import run_scenario
from tracker.simulation.scenario import load_scenario

CROSSING = Path(__file__).resolve().parents[1] / "scenarios" / "crossing.yaml"


def test_crossing_scenario_holds_every_target():
    s = load_scenario(CROSSING)
    summary = run_scenario(s).summary()
    assert summary["confirmed_tracks"] == summary["truth_objects"] == 4
    # sensor standard deviation is 5 m per axis
    assert summary["position_rmse"] < 5.0


def test_single_target_converges_to_truth_with_mixed_sensors():
    """2-D position, 1-D and range-bearing detections of one target, one sensor per scan."""
    rng = np.random.default_rng(3)
    tr = Tracker(motion=ConstantVelocity(q=0.01))
    x = np.array([100.0, 50.0, 3.0, -2.0])
    rb = RangeBearing(position=(0.0, 0.0))
    for k in range(40):
        t = float(k)
        truth = x + np.array([3.0, -2.0, 0, 0]) * t
        # three sensors, each its own scan at the same time (dt = 0 between them)
        tracks = tr.step(t, [Detection.make(truth[:2] + rng.normal(size=2) * 2, 4 * np.eye(2))])
        tracks = tr.step(t, [Detection.make(truth[:1] + rng.normal(size=1), [[1.0]], H11)])
        if k % 2:
            zr = rb.h(truth) + rng.normal(size=2) * [1.0, 0.002]
            tracks = tr.step(t, [Detection.make(zr, np.diag([1.0, 0.002**2]), rb)])
    confirmed = [t for t in tracks if t.status == TrackStatus.CONFIRMED]
    assert len(confirmed) == 1
    err = confirmed[0].state[:2] - truth[:2]
    assert np.linalg.norm(err) < 5.0


@pytest.mark.parametrize("strategy", [None, "jpda"])
def test_filterpy_backend_gives_the_same_tracks(strategy):
    """filterpy's per-track filters and the batched equations: the same tracks (under jpda the
    tentative tracks' updates take the other path of the engine's update)."""
    s = load_scenario(CROSSING)
    a = run_scenario(s, strategy, seed=3)
    b = run_scenario(s, strategy, seed=3, filter_backend="filterpy")
    assert sum(len(ta) for ta in a.tracks) > 0
    for ta, tb in zip(a.tracks, b.tracks, strict=True):
        assert [t.id for t in ta] == [t.id for t in tb]
        for u, v in zip(ta, tb, strict=True):
            np.testing.assert_allclose(u.state, v.state, atol=1e-8)
            np.testing.assert_allclose(u.covariance, v.covariance, atol=1e-8)


@pytest.mark.parametrize(
    ("z", "R", "message"),
    [
        ([1.0, np.nan], np.eye(2), "not finite"),
        ([1.0, 2.0], [[1.0, 2.0], [2.0, 1.0]], "not positive definite"),
        ([1.0, 2.0], [[1.0, 0.5], [0.0, 1.0]], "not symmetric"),
        ([1.0, 2.0], [[np.inf, 0], [0, 1.0]], "not finite"),
    ],
)
def test_bad_detection_is_rejected_with_its_index(z, R, message):
    tr = Tracker()
    good = Detection.make([0.0, 0.0], np.eye(2))
    with pytest.raises(DetectionError, match=rf"detection 1: .*{message}"):
        tr.step(0.0, [good, Detection.make(z, R)])


@pytest.mark.parametrize(
    ("make", "where", "message"),
    [
        (
            lambda: Detection.make([1.0, 2.0, 3.0], np.eye(3)),
            "detection.z",
            "2 entries of model H1",
        ),
        (lambda: Detection.make([1.0, 2.0], np.eye(3)), "detection.R", "2 x 2 for model H1"),
        (lambda: Detection.make([1.0, 2.0], [[1.0, 0.0], [0.0]]), "detection", "arrays of numbers"),
        (lambda: Detection.make([1.0, 2.0], np.eye(2), "H111"), "model", "did you mean 'H11'"),
        (lambda: Detection.make([1.0, 2.0], np.eye(2), 42), "detection.model", "measurement model"),
        (lambda: Tracker(motion="cv"), "motion", "a motion model"),
        (lambda: Tracker(strategy=None), "strategy", "a strategy name or an object with assign"),
        (lambda: Tracker(params={"p_d": 0.9}), "params", "AssociationParams"),
        (lambda: Tracker(lifecycle="history"), "lifecycle", "a track logic"),
        (lambda: Tracker(strategy_options=[("k", 1)]), "strategy_options", "a dict"),
        (lambda: ConstantVelocity(q=-1), "q", "finite and >= 0"),
        (lambda: ConstantVelocity(V=[[1.0, 0.0]]), "V", "2x2"),
        (lambda: AssociationParams(p_d="x"), "p_d", "must be a number"),
        (lambda: OnePointInitiation(velocity_std="a"), "velocity_std", "> 0"),
        (lambda: Tracker().step("1.0", []), "scan", "scan time must be a number"),
        (lambda: Tracker().step(None, []), "scan", "got NoneType None"),
        (lambda: Tracker().step(True, []), "scan", "got bool True"),
        (lambda: Tracker().step(1.0, None), "scan", "a sequence of Detections"),
        (lambda: Tracker().step(1.0, 3.0), "scan", "got float"),
    ],
)
def test_mistakes_are_caught_where_they_are_made(make, where, message):
    """The library checks its arguments when they are given, with InputError naming the
    argument, not scans later with an AttributeError or a numpy error."""
    from tracker.errors import InputError

    with pytest.raises(InputError, match=message) as exc:
        make()
    assert exc.value.where == where


def test_a_model_given_by_name_is_the_named_model():
    d = Detection.make([1.0], [[4.0]], "H11")
    assert d.model is H11


def test_scan_times_must_not_go_back_and_dt_zero_is_allowed():
    tr = Tracker()
    d = [Detection.make([0.0, 0.0], np.eye(2))]
    tr.step(1.0, d)
    tr.step(1.0, d)  # dt = 0: F = I, Q = 0
    with pytest.raises(DetectionError, match="before the previous scan"):
        tr.step(0.5, d)


def test_empty_scans_and_no_tracks():
    tr = Tracker()
    assert tr.step(0.0, []) == []
    tracks = tr.step(1.0, [Detection.make([5.0, 5.0], np.eye(2))])
    assert len(tracks) == 1 and tracks[0].status == TrackStatus.TENTATIVE
    # three empty scans: the tentative track cannot reach 2 of 3 and is deleted
    for t in (2.0, 3.0):
        tracks = tr.step(t, [])
    assert tracks == []
    assert tr.deleted_ids == [0]


def test_ids_are_never_reused():
    rng = np.random.default_rng(0)
    tr = Tracker()
    seen: set[int] = set()
    alive_before: set[int] = set()
    for k in range(50):
        dets = [Detection.make(rng.uniform(-1e4, 1e4, 2), np.eye(2)) for _ in range(3)]
        ids = {t.id for t in tr.step(float(k), dets)}
        new = ids - alive_before
        assert not (new & seen)
        seen |= ids
        alive_before = ids


def test_status_equals_its_printed_name_and_a_track_prints_its_uncertainty():
    """``status == "confirmed"`` holds as it prints; a track fed only x (H11) detections prints
    y with the std of its prior (sqrt of P_yy), so y shows as unknown."""
    import math

    assert TrackStatus.CONFIRMED == "confirmed" and TrackStatus.CONFIRMED != "tentative"
    assert TrackStatus.CONFIRMED == TrackStatus.CONFIRMED and TrackStatus.CONFIRMED == 1
    assert len({TrackStatus.CONFIRMED, TrackStatus(1)}) == 1
    mot = Tracker(motion=ConstantVelocity(q=0.05))
    for k in range(6):
        (track,) = mot.step(float(k), [Detection.make([8.0 * k], [[4.0]], H11)])
    assert track.status == "confirmed" and str(track.status) == "confirmed"
    sx, sy = math.sqrt(track.covariance[0, 0]), math.sqrt(track.covariance[1, 1])
    assert sy > 100 * sx  # y was never observed
    np.testing.assert_allclose(track.position_std, [sx, sy])
    text = str(track)
    assert text.startswith(f"track {track.id} (confirmed) at t = 5 s: ")
    assert f"x = {track.state[0]:.1f} ± {sx:.1f} m" in text
    assert f"y = {track.state[1]:.1f} ± {sy:.1f} m" in text


def test_step_returns_tracks_built_on_demand_over_arrays():
    """Tracker.step's TrackList: Track values equal to the arrays' rows (worked field by field),
    built only when asked for, list-like (len, index, negative index, slice, iteration, sorted,
    +), with read-only arrays of the whole set."""
    from tracker.trackset import TrackList

    mot = Tracker(motion=ConstantVelocity(q=0.05))
    scan = [Detection.make([10.0 * j, 0.0], np.eye(2)) for j in range(5)]
    for k in range(4):
        tracks = mot.step(float(k), scan)
    assert isinstance(tracks, TrackList) and len(tracks) == 5
    assert tracks._built == {}  # nothing built by the step itself
    np.testing.assert_array_equal(tracks.ids, [0, 1, 2, 3, 4])
    assert tracks.states.shape == (5, 4) and tracks.covariances.shape == (5, 4, 4)
    with pytest.raises(ValueError):
        tracks.states[0, 0] = 1.0  # read-only
    t = tracks[-1]
    assert t is tracks[4] and t.id == 4 and t.time == 3.0
    np.testing.assert_array_equal(t.state, tracks.states[4])
    np.testing.assert_array_equal(t.covariance, tracks.covariances[4])
    assert t.status == TrackStatus(int(tracks.statuses[4])) and t.hits == 4
    t.state[0] = -1.0  # a Track's arrays are its own copies
    assert tracks.states[4, 0] != -1.0
    assert [u.id for u in tracks[1:3]] == [1, 2]
    assert [u.id for u in sorted(tracks, key=lambda u: -u.id)] == [4, 3, 2, 1, 0]
    assert len(tracks + tracks) == 10 and tracks == list(tracks)
    assert tracks.confirmed_mask.tolist() == [u.confirmed for u in tracks]
    with pytest.raises(IndexError):
        tracks[5]
    assert mot.tracks is tracks


def test_reset_gives_a_tracker_as_new_and_get_params_rebuilds_it():
    """After reset() the same scans give the same tracks with the same ids as a new tracker
    (the two-point initiation's memory forgotten too); Tracker(**get_params()) is configured
    alike and tracks alike; the repr names the configuration."""
    from tracker import TwoPointInitiation

    R = np.diag([4.0, 4.0])
    scans = [[Detection.make([10.0 * k, 3.0 * j * k], R) for j in range(3)] for k in range(6)]
    scans[-1].append(Detection.make([5000.0, 5000.0], R))  # waits for a partner
    mot = Tracker(initiation=TwoPointInitiation(max_speed=100.0), strategy="gnn-assoll")
    first = [mot.step(float(k), s) for k, s in enumerate(scans)][-1]
    assert len(first) == 3 and mot.initiation.pending > 0
    assert mot.reset() is mot and mot.time is None and len(mot.tracks) == 0
    assert mot.initiation.pending == 0
    again = [mot.step(float(k), s) for k, s in enumerate(scans)][-1]
    np.testing.assert_array_equal(again.ids, first.ids)
    np.testing.assert_array_equal(again.states, first.states)
    clone = Tracker(**mot.get_params())
    assert clone.get_params() == mot.get_params()
    text = repr(mot)
    assert text.startswith("Tracker(motion=ConstantVelocity(q=1.0") and "filter='ekf'" in text
