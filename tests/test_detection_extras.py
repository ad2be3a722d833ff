"""A detection's score and attributes: checked where given, carried by the track that takes the
detection (born or updated), kept through misses, written to tracks.csv and read back."""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass

import numpy as np
import pytest

from tracker import Detection, Tracker
from tracker.errors import DetectionError, InputError
from tracker.filters.measurement import H1
from tracker.runner.result import EXTRA_COLUMNS, track_columns, track_rows


def _scan(k: int, n: int = 3) -> list[Detection]:
    return [
        Detection.make(
            [100.0 * j + 2.0 * k, 0.0], np.eye(2), score=0.5 + j / 10, attributes={"j": j, "k": k}
        )
        for j in range(n)
    ]


def test_bad_score_and_attributes_name_the_field():
    with pytest.raises(InputError, match="score must be a number") as e:
        Detection.make([0.0, 0.0], np.eye(2), score="high")  # type: ignore[arg-type]
    assert e.value.where == "detection.score"
    with pytest.raises(InputError, match="must be a mapping") as e:
        Detection.make([0.0, 0.0], np.eye(2), attributes=[1, 2])  # type: ignore[arg-type]
    assert e.value.where == "detection.attributes"


def test_tracks_report_the_attributes_of_the_detection_they_took():
    t = Tracker()
    for k in range(4):
        tracks = t.step(float(k), _scan(k))
        # every detection is one track's (last_decision maps it), with that detection's extras
        by_id = {tr.id: tr for tr in tracks}
        for j, tid in enumerate(t.last_decision.det_track_id.tolist()):
            assert by_id[tid].attributes == {"j": j, "k": k}
            assert by_id[tid].detection_score == pytest.approx(0.5 + j / 10)
    assert [a["k"] for a in tracks.attributes] == [3, 3, 3]
    np.testing.assert_allclose(tracks.detection_scores, [0.5, 0.6, 0.7])
    # a missed scan keeps the last detection's attributes; a track born without any has None
    tracks = t.step(4.0, [Detection.make([-500.0, 0.0], np.eye(2))])
    kept = [tr for tr in tracks if tr.id in (0, 1, 2)]
    assert [tr.attributes["k"] for tr in kept] == [3, 3, 3]
    new = [tr for tr in tracks if tr.id == 3]
    assert new[0].attributes is None and np.isnan(new[0].detection_score)


@dataclass(frozen=True)
class _Arrays:
    model: object
    z: np.ndarray
    R: np.ndarray
    score: np.ndarray | None = None
    attributes: tuple | None = None


def test_an_array_scan_carries_scores_and_attributes():
    z = np.array([[0.0, 0.0], [50.0, 0.0]])
    R = np.broadcast_to(np.eye(2), (2, 2, 2))
    t = Tracker()
    tracks = t.step(0.0, _Arrays(H1, z, R, np.array([0.9, 0.2]), ({"a": 1}, None)))
    assert [tr.attributes for tr in tracks] == [{"a": 1}, None]
    np.testing.assert_allclose(tracks.detection_scores, [0.9, 0.2])
    with pytest.raises(DetectionError, match="score has 1 entries for 2 detections"):
        Tracker().step(0.0, _Arrays(H1, z, R, np.array([0.9])))
    with pytest.raises(DetectionError, match="attributes has 3 entries"):
        Tracker().step(0.0, _Arrays(H1, z, R, None, ({}, {}, {})))


def test_without_scores_or_attributes_nothing_changes():
    """The same scans with and without extras give the same tracks (the extras are carried,
    never read)."""
    a, b = Tracker(), Tracker()
    for k in range(5):
        plain = [Detection.make(d.z, d.R) for d in _scan(k)]
        ta, tb = a.step(float(k), _scan(k)), b.step(float(k), plain)
        np.testing.assert_array_equal(ta.states, tb.states)
        np.testing.assert_array_equal(ta.covariances, tb.covariances)
        np.testing.assert_array_equal(ta.ids, tb.ids)


def test_tracks_csv_round_trips_the_extras():
    t = Tracker()
    for k in range(3):
        tracks = t.step(float(k), _scan(k))
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(track_columns(t.layout, extras=True))
    w.writerows(track_rows(2, 2.0, tracks, t.layout, extras=True))
    rows = list(csv.DictReader(io.StringIO(buf.getvalue())))
    assert tuple(rows[0])[-2:] == EXTRA_COLUMNS
    assert [json.loads(r["attributes"]) for r in rows] == list(tracks.attributes)
    assert [float(r["detection_score"]) for r in rows] == tracks.detection_scores.tolist()
    assert track_columns(t.layout) == track_columns(t.layout, extras=False)
    assert "attributes" not in track_columns(t.layout)


def test_a_prior_mean_velocity_starts_tracks_with_it():
    """One-point initiation with velocity_mean: the track's velocity is the prior mean (a
    position measurement does not move it); its position is the detection's (the prior is
    centred on it), with variance 1 / (1 / sigma_p^2 + 1 / r)."""
    from tracker.lifecycle.initiation import OnePointInitiation

    init = OnePointInitiation(position_std=100.0, velocity_std=3.0, velocity_mean=(0.0, -8.0))
    t = Tracker(initiation=init)
    (track,) = t.step(0.0, [Detection.make([10.0, 20.0], 4.0 * np.eye(2))])
    np.testing.assert_allclose(track.state, [10.0, 20.0, 0.0, -8.0], rtol=1e-12)
    var_p = 1.0 / (1.0 / 100.0**2 + 1.0 / 4.0)
    np.testing.assert_allclose(np.diag(track.covariance), [var_p, var_p, 9.0, 9.0], rtol=1e-12)
    with pytest.raises(InputError, match="has 3 values; the state") as e:
        Tracker(initiation=OnePointInitiation(velocity_mean=(1.0, 2.0, 3.0)))
    assert e.value.where == "initiation.velocity_mean"
