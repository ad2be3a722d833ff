"""A step given a list of array scans (one per measurement model): the same scan as the same
detections given one by one, indexed across the list in errors, scores and attributes."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest

from tracker import XYZ, ConstantVelocity, Detection, Tracker
from tracker.errors import DetectionError
from tracker.filters.measurement import H1
from tracker.filters.state import CV_3D
from tracker.scan import make_scan


@dataclass
class Arrays:
    """A user's array scan: a model (or its name), z (m, n), R (m, n, n), optional extras."""

    model: Any
    z: np.ndarray
    R: np.ndarray
    score: np.ndarray | None = None
    attributes: tuple | None = None


def _scans(rng: np.random.Generator, k: int) -> tuple[Arrays, Arrays]:
    """Three aircraft at scan k: the first two report a height (XYZ), the third does not (H1)."""
    truth = np.array([[0.0, 0.0, 1000.0], [500.0, 0.0, 3000.0], [0.0, 800.0, 200.0]])
    truth = truth + k * np.array([[50.0, 0.0, 1.0], [0.0, 60.0, -2.0], [40.0, 40.0, 0.0]])
    z3 = truth[:2] + rng.normal(0.0, 10.0, (2, 3))
    z2 = truth[2:, :2] + rng.normal(0.0, 10.0, (1, 2))
    return (
        Arrays(XYZ, z3, np.broadcast_to(100.0 * np.eye(3), (2, 3, 3)).copy()),
        Arrays("H1", z2, np.broadcast_to(100.0 * np.eye(2), (1, 2, 2)).copy()),
    )


def _tracker() -> Tracker:
    return Tracker(motion=ConstantVelocity(q=1.0, axes="xyz"), strategy="gnn-assoll")


def test_a_list_of_array_scans_tracks_as_the_same_detections():
    """Ten scans of mixed 3-D and 2-D reports: the tracks (ids, states, covariances) of the
    list of array scans equal those of the same detections as Detection objects."""
    rng = np.random.default_rng(5)
    grouped, single = _tracker(), _tracker()
    for k in range(10):
        a3, a2 = _scans(rng, k)
        dets = [Detection.make(z, R, XYZ) for z, R in zip(a3.z, a3.R, strict=True)]
        dets += [Detection.make(z, R, H1) for z, R in zip(a2.z, a2.R, strict=True)]
        got = grouped.step(float(k), [a3, a2])
        want = single.step(float(k), dets)
        assert [t.id for t in got] == [t.id for t in want]
        for g, w in zip(got, want, strict=True):
            np.testing.assert_array_equal(g.state, w.state)
            np.testing.assert_array_equal(g.covariance, w.covariance)
        assert grouped.last_decision.det_track_id.tolist() == (
            single.last_decision.det_track_id.tolist()
        )
    assert len(grouped.confirmed_tracks) == 3


def test_the_scan_indexes_detections_across_the_list():
    rng = np.random.default_rng(1)
    a3, a2 = _scans(rng, 0)
    more = Arrays(XYZ, a3.z + 5.0, a3.R)  # a second scan of the first model: one group
    scan = make_scan(2.0, [a3, a2, more], CV_3D)
    assert scan.size == 5 and scan.time == 2.0
    by_dim = {g.model.dim: g for g in scan.groups}
    assert sorted(by_dim) == [2, 3] and len(scan.groups) == 2
    assert by_dim[3].index.tolist() == [0, 1, 3, 4]
    assert by_dim[2].index.tolist() == [2]
    np.testing.assert_array_equal(by_dim[3].z, np.concatenate([a3.z, more.z]))
    np.testing.assert_array_equal(scan.dims, [3, 3, 2, 3, 3])


def test_scores_and_attributes_are_per_detection_across_the_list():
    rng = np.random.default_rng(2)
    a3, a2 = _scans(rng, 0)
    a3.score = np.array([0.9, 0.4])
    a2.attributes = ({"icao24": "abc123"},)
    scan = make_scan(0.0, [a3, a2], CV_3D)
    assert scan.score is not None
    np.testing.assert_array_equal(scan.score[:2], [0.9, 0.4])
    assert np.isnan(scan.score[2])
    assert scan.attributes == (None, None, {"icao24": "abc123"})
    plain = make_scan(0.0, list(_scans(rng, 1)), CV_3D)
    assert plain.score is None and plain.attributes is None


def test_errors_name_the_item_or_the_detection_across_the_list():
    rng = np.random.default_rng(3)
    a3, a2 = _scans(rng, 0)
    with pytest.raises(DetectionError, match=r"scan\[1\].*every item must be one"):
        make_scan(0.0, [a3, "not a scan"], CV_3D)
    bad = Arrays(H1, a2.z, -a2.R)  # not positive definite: the third detection of the scan
    with pytest.raises(DetectionError, match=r"^detection 2: "):
        make_scan(0.0, [a3, bad], CV_3D)
    wrong = Arrays(H1, a3.z, a3.R)  # 3-D arrays for a 2-D model
    with pytest.raises(DetectionError, match=r"scan\[1\].*model 'H1' needs"):
        make_scan(0.0, [a3, wrong], CV_3D)
    tr = _tracker()
    with pytest.raises(DetectionError, match=r"detection 2"):
        tr.step(0.0, [a3, bad])
    assert tr.time is None and len(tr.tracks) == 0  # the failed step changed nothing
