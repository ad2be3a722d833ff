"""Tracks and detections as pandas data frames: the tracks' table holds exactly what tracks.csv
holds (read back with the csv module), with standard deviations from P's diagonal; detections
read from a data frame drive a tracker exactly as the same arrays given directly."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np
import pytest

pd = pytest.importorskip("pandas")

from tracker import AssociationParams, Detection, Tracker  # noqa: E402
from tracker.errors import InputError  # noqa: E402
from tracker.runner import run_scenario  # noqa: E402
from tracker.runner.tables import detection_scans, tracks_frame  # noqa: E402
from tracker.scan import ArrayScan  # noqa: E402
from tracker.simulation.scenario import load_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def test_the_tracks_table_is_tracks_csv_with_standard_deviations():
    result = run_scenario(load_scenario(ROOT / "scenarios" / "crossing.yaml"))
    df = result.to_frame()
    rows = list(csv.DictReader(io.StringIO(result.tracks_csv())))
    assert len(df) == len(rows) > 100
    for col in ("frame", "track_id", "hits", "misses", "detection"):
        np.testing.assert_array_equal(df[col].to_numpy(), [int(r[col]) for r in rows])
    for col in ("time", "x", "y", "vx", "vy", "var_x", "cov_xy", "var_y"):
        np.testing.assert_array_equal(df[col].to_numpy(), [float(r[col]) for r in rows])
    assert list(df["status"]) == [r["status"] for r in rows]
    np.testing.assert_allclose(df["std_x"] ** 2, df["var_x"], rtol=1e-12)
    k = 7  # the standard deviation of a velocity: from that track's own P
    frame, tid = int(df["frame"].iloc[k]), int(df["track_id"].iloc[k])
    (track,) = [t for t in result.tracks[frame] if t.id == tid]
    assert df["std_vy"].iloc[k] == np.sqrt(track.covariance[3, 3])
    assert (df["evidence"] == 0.0).all() and "mu_0" not in df.columns


def test_imm_tracks_have_their_mode_probabilities():
    s = load_scenario(ROOT / "scenarios" / "maneuvering_imm.yaml")
    result = run_scenario(s)
    df = result.to_frame()
    mu = df[["mu_0", "mu_1"]].to_numpy()
    np.testing.assert_allclose(mu.sum(axis=1), 1.0, rtol=1e-12)
    last = result.tracks[-1]
    got = df[df["frame"] == len(result.tracks) - 1].sort_values("track_id")
    want = np.array([t.mode_probabilities for t in sorted(last, key=lambda t: t.id)])
    np.testing.assert_array_equal(got[["mu_0", "mu_1"]].to_numpy(), want)


def test_detections_from_a_data_frame_drive_the_tracker_as_the_arrays_do():
    rng = np.random.default_rng(5)
    rows = []
    for k in range(12):
        for j, (x0, y0) in enumerate(((0.0, 0.0), (200.0, 50.0))):
            rows.append(
                {
                    "t": float(k),
                    "east": x0 + 10 * k + rng.normal(),
                    "north": y0 + rng.normal(),
                    "conf": 0.9,
                    "label": f"obj{j}",
                }
            )
    df = pd.DataFrame(rows).sample(frac=1.0, random_state=3)  # any row order
    R = 4.0 * np.eye(2)
    params = AssociationParams(p_d=0.9, beta_fd=1e-6, beta_nt=1e-6)
    a, b = (
        Tracker(strategy="gnn-assoll", params=params),
        Tracker(strategy="gnn-assoll", params=params),
    )
    scans = list(
        detection_scans(df, z=("east", "north"), R=R, time="t", score="conf", attributes=("label",))
    )
    assert [t for t, _ in scans] == [float(k) for k in range(12)]
    for t, scan in scans:
        assert isinstance(scan, ArrayScan)
        ta = a.step(t, scan)
        sel = df[df["t"] == t]
        tb = b.step(
            t,
            [  # the same detections as objects, in the same order
                Detection.make(z, R, score=0.9, attributes={"label": lab})
                for z, lab in zip(sel[["east", "north"]].to_numpy(), sel["label"], strict=True)
            ],
        )
        np.testing.assert_array_equal(ta.states, tb.states)
    assert {tr.attributes["label"] for tr in ta} == {"obj0", "obj1"}


def test_bad_detection_frames_name_the_column():
    df = pd.DataFrame({"time": [0.0, 0.0], "x": [1.0, "a"], "y": [2.0, 3.0]})
    with pytest.raises(InputError) as err:
        list(detection_scans(df, z=("x", "y"), R=np.eye(2)))
    assert err.value.where == "x" and "row 1" in str(err.value)
    with pytest.raises(InputError) as err:
        list(detection_scans(df, z=("x", "q"), R=np.eye(2)))
    assert "no column 'q'" in str(err.value)
    with pytest.raises(InputError) as err:
        list(detection_scans(df, z=("x", "y")))
    assert err.value.where == "R"
    from tracker.filters.state import CV_3D

    tracks = Tracker().step(0.0, [Detection.make([1.0, 2.0], np.eye(2))])
    with pytest.raises(InputError) as err:  # 4 state entries where the layout has 6
        tracks_frame([(0, 0.0, tracks)], layout=CV_3D)
    assert err.value.where == "layout"
