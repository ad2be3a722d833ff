"""Every output of a run named by the state: tracks.csv columns of any state layout (the 2-D
``[x, y, vx, vy]`` ones as they always were), summary.json's record of the states, metrics on
positions of 2 or 3 dimensions (worked by hand), the picture's altitude panel, and recordings
that store the state layout (3-D truth round-trips, old 2-D files still read, a state of the
wrong length names file:line)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from tracker.errors import DetectionError
from tracker.experiments.compare.metrics import frame_columns
from tracker.experiments.compare.track import frame_record
from tracker.filters.measurement import (
    H1,
    XYZ,
    LinearMeasurement,
    RangeAzimuthElevation,
    RangeBearing,
)
from tracker.filters.state import CV_2D, StateLayout
from tracker.runner import RunResult, run_frames, run_recorded
from tracker.runner.loop import TrackedFrame
from tracker.runner.picture import picture_data, plot_run
from tracker.runner.result import metric_axes, track_columns
from tracker.simulation.frames import Frame, InitialTracks, SensorScan
from tracker.simulation.recorded import (
    _model,
    initial_track_lines,
    model_record,
    read_initial_tracks,
    read_recording,
    write_recording,
)
from tracker.simulation.scenario import load_scenario
from tracker.simulation.simulate import simulate
from tracker.trackset import CONFIRMED, TENTATIVE, TrackSet

ROOT = Path(__file__).resolve().parents[1]
CV_3D = StateLayout(("x", "y", "z", "vx", "vy", "vz"))
CT_2D = StateLayout(("x", "y", "vx", "vy", "omega"))

#: The header of tracks.csv as the code before named states wrote it (TRACK_COLUMNS of
#: tracker/runner/result.py at that commit), literally.
HEADER_2D = "frame,time,track_id,status,x,y,vx,vy,var_x,cov_xy,var_y,hits,misses,detection"


def tracks(layout, ids, states, statuses=None, time=0.0):
    """A TrackList of the given states (covariances: P[i, j] = 10 (i + 1) + j + 1, symmetric by
    construction of the upper triangle only being read), confirmed unless told."""
    x = np.array(states, float)
    n, d = x.shape
    P = np.array([[[10.0 * (i + 1) + (j + 1) for j in range(d)] for i in range(d)]] * n)
    ts = TrackSet.new(np.array(ids, np.int64), x, P, time, np.full(n, -1, np.intp))
    ts.status = np.array([CONFIRMED] * n if statuses is None else statuses, np.int8)
    return ts.snapshot(time, layout)


def frame(k, ids, states, layout=CV_3D, scans=()):
    return Frame(
        k,
        float(k),
        np.array(ids, np.int64),
        np.array(states, float).reshape(len(ids), layout.dim),
        scans,
        truth_state=layout,
    )


SCENARIO = SimpleNamespace(name="hand", gospa_c=20.0, gospa_p=2.0)


# -- tracks.csv -----------------------------------------------------------------------------
def test_the_2d_header_is_the_one_written_before():
    assert ",".join(track_columns(CV_2D)) == HEADER_2D
    run = RunResult(
        SCENARIO,  # type: ignore[arg-type]
        "none",
        [frame(0, [1], [[0.0, 0.0, 1.0, 1.0]], CV_2D)],
        [tracks(CV_2D, [4], [[1.5, -2.0, 0.25, 3.0]])],
        state=CV_2D,
    )
    text = run.tracks_csv()
    assert text.splitlines()[0] == HEADER_2D
    # P[0, 0] = 11, P[0, 1] = 12, P[1, 1] = 22
    assert text.splitlines()[1] == "0,0.0,4,confirmed,1.5,-2.0,0.25,3.0,11.0,12.0,22.0,1,0,-1"
    assert "state" not in run.summary()  # a 2-D run's summary.json is as it was


def test_the_3d_columns_are_named_by_the_state():
    run = RunResult(
        SCENARIO,  # type: ignore[arg-type]
        "none",
        [frame(0, [1], [[0, 0, 0, 0, 0, 0]])],
        [tracks(CV_3D, [7], [[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]])],
        state=CV_3D,
    )
    lines = run.tracks_csv().splitlines()
    assert lines[0] == (
        "frame,time,track_id,status,x,y,z,vx,vy,vz,"
        "var_x,cov_xy,cov_xz,var_y,cov_yz,var_z,hits,misses,detection"
    )
    # P[0,0] 11, P[0,1] 12, P[0,2] 13, P[1,1] 22, P[1,2] 23, P[2,2] 33
    assert lines[1] == (
        "0,0.0,7,confirmed,1.0,2.0,3.0,4.0,5.0,6.0,11.0,12.0,13.0,22.0,23.0,33.0,1,0,-1"
    )
    s = run.summary()
    assert s["state"] == ["x", "y", "z", "vx", "vy", "vz"]
    assert s["truth_state"] == s["state"]
    assert s["position_dim"] == 3 and s["metric_axes"] == ["x", "y", "z"]


def test_a_coordinated_turn_state_has_its_omega_column():
    run = RunResult(
        SCENARIO,  # type: ignore[arg-type]
        "none",
        [frame(0, [1], [[0.0, 0.0, 1.0, 1.0]], CV_2D)],
        [tracks(CT_2D, [2], [[1.0, 2.0, 3.0, 4.0, 0.05]])],
    )  # the layout taken from the tracks
    lines = run.tracks_csv().splitlines()
    assert lines[0] == (
        "frame,time,track_id,status,x,y,vx,vy,omega,var_x,cov_xy,var_y,hits,misses,detection"
    )
    assert lines[1] == "0,0.0,2,confirmed,1.0,2.0,3.0,4.0,0.05,11.0,12.0,22.0,1,0,-1"
    s = run.summary()
    assert s["state"] == ["x", "y", "vx", "vy", "omega"] and s["truth_state"] == list(CV_2D.names)
    assert s["position_dim"] == 2 and s["metric_axes"] == ["x", "y"]
    # the omega does not enter the position error: the track is at (1, 2), the truth at (0, 0)
    assert math.isclose(s["position_rmse"], math.sqrt(5.0))


def test_metric_axes():
    assert metric_axes(CV_2D, CV_2D) == ("x", "y")
    assert metric_axes(CV_3D, CV_3D) == ("x", "y", "z")
    assert metric_axes(CV_3D, CV_2D) == ("x", "y")  # a 2-D tracker of a 3-D truth
    assert metric_axes(CV_2D, CT_2D) == ("x", "y")


# -- metrics on 3-D positions, by hand ----------------------------------------------------------
def three_d_run():
    """Two frames, c = 20, p = 2. Truth 1 at the origin, truth 2 at (100, 0, 0).

    Frame 0: track 7 is 5 m above truth 1, track 5 at (3, 4, 12), 13 m from it, track 6 50 m above
    truth 2 (beyond c). GOSPA pairs truth 1 with track 7 (25); track 5 is a duplicate (13 < c
    from a held target), tracks 5 and 6 are false, truth 2 is missed.
    Frame 1: track 5 is 1 m above truth 1, track 7 15 m above it: truth 1 goes to track 5 (an
    ID switch, 7 -> 5) and track 7 is the duplicate; track 6 as before.
    """
    truth = [[0, 0, 0, 0, 0, 0], [100, 0, 0, 0, 0, 0]]
    frames = [frame(0, [1, 2], truth), frame(1, [1, 2], truth)]
    z = [0.0] * 3
    steps = [
        tracks(CV_3D, [5, 6, 7], [[3, 4, 12, *z], [100, 0, 50, *z], [0, 0, 5, *z]]),
        tracks(CV_3D, [5, 6, 7], [[0, 0, 1, *z], [100, 0, 50, *z], [0, 0, 15, *z]], time=1.0),
    ]
    return frames, steps


def test_the_summary_scores_3d_positions_by_hand():
    frames, steps = three_d_run()
    s = RunResult(SCENARIO, "none", frames, steps, state=CV_3D).summary()  # type: ignore[arg-type]
    assert math.isclose(s["position_rmse"], math.sqrt((25.0 + 1.0) / 2))
    assert s["matched_track_frames"] == 2
    assert s["false_tracks_per_frame"] == 2.0
    assert s["missed_targets_per_frame"] == 1.0
    assert s["duplicate_tracks_per_frame"] == 1.0
    assert s["id_switches"] == 1


def test_the_comparison_scores_3d_positions_by_hand():
    frames, steps = three_d_run()
    records = [frame_record(TrackedFrame(f, (), t)) for f, t in zip(frames, steps, strict=True)]
    assert records[0].axes == ("x", "y", "z") and records[0].track_positions.shape == (3, 3)
    cols = frame_columns(SCENARIO, frames, records)  # type: ignore[arg-type]
    # frame 0: 25 + c^2/2 (missed truth 2) + 2 c^2/2 (tracks 5 and 6) = 25 + 600
    assert cols["gospa_localisation"] == [25.0, 1.0]
    assert cols["gospa_missed"] == [200.0, 200.0] and cols["gospa_false"] == [400.0, 400.0]
    assert math.isclose(cols["gospa"][0], math.sqrt(625.0))
    assert math.isclose(cols["gospa"][1], math.sqrt(601.0))
    assert cols["false_tracks"] == [2, 2] and cols["missed_targets"] == [1, 1]
    assert cols["duplicate_tracks"] == [1, 1] and cols["id_switches"] == [0, 1]
    # OSPA p = 2, c = 20, 3 estimates: truth 1 - its holder, truth 2 - track 6 cut at c, one c
    assert math.isclose(cols["ospa"][0], math.sqrt((25.0 + 400.0 + 400.0) / 3))


@pytest.fixture(scope="module")
def air():
    s = load_scenario(ROOT / "scenarios" / "air_3d.yaml")
    return s, simulate(s)[:20]


def test_a_3d_run_scores_gospa_on_xyz(air):
    from tracker.metrics import gospa

    s, frames = air
    run = run_frames(s, frames)
    assert run.layout == CV_3D and run.truth_state == CV_3D
    for f, ts, g in zip(frames, run.tracks, run.gospa, strict=True):
        est = np.array([t.state[:3] for t in ts if t.confirmed]).reshape(-1, 3)
        assert g == gospa(f.truth_states[:, :3], est, s.gospa_c, s.gospa_p).total
    assert run.tracks_csv().splitlines()[0].startswith("frame,time,track_id,status,x,y,z,vx")


# -- the picture ----------------------------------------------------------------------------
def test_the_picture_of_a_3d_run_has_the_altitude():
    """xyz detections at their x and y, a range-azimuth-elevation one at its position (range
    100 at azimuth 90 deg, elevation 30 deg from (10, -5, 2): (10, -5 + 100 cos 30 deg)), the
    truth and tracks in the plane and their altitudes over time."""
    rae = RangeAzimuthElevation(position=(10.0, -5.0, 2.0))
    scans = (
        SensorScan(
            "a", 0.0, XYZ, np.array([[1.0, 2.0, 3.0]]), np.ones((1, 3, 3)), np.zeros(1, np.int64)
        ),
        SensorScan(
            "b",
            0.0,
            rae,
            np.array([[100.0, math.pi / 2, math.pi / 6]]),
            np.ones((1, 3, 3)),
            np.zeros(1, np.int64),
        ),
    )
    frames = [
        frame(0, [3], [[0, 1, 1000, 0, 0, 0]], scans=scans),
        frame(1, [3], [[1, 2, 1010, 0, 0, 0]]),
    ]
    steps = [
        tracks(CV_3D, [8, 9], [[0, 1, 990, 0, 0, 0], [5, 5, 50, 0, 0, 0]], [CONFIRMED, TENTATIVE]),
        tracks(CV_3D, [8], [[1, 2, 1005, 0, 0, 0]], time=1.0),
    ]
    run = RunResult(SCENARIO, "none", frames, steps, state=CV_3D)  # type: ignore[arg-type]
    pic = picture_data(run)
    np.testing.assert_allclose(
        pic.detections, [[1.0, 2.0], [10.0, -5.0 + 100 * math.cos(math.pi / 6)]], atol=1e-9
    )
    assert pic.skipped == 0 and pic.altitude
    np.testing.assert_array_equal(pic.truth[3], [[0, 1], [1, 2]])
    np.testing.assert_array_equal(pic.truth_altitude[3], [[0, 1000], [1, 1010]])
    np.testing.assert_array_equal(pic.confirmed[8], [[0, 1], [1, 2]])
    np.testing.assert_array_equal(pic.confirmed_altitude[8], [[0, 990], [1, 1005]])
    np.testing.assert_array_equal(pic.tentative_altitude, [[0, 50]])


def test_a_2d_picture_has_no_altitude_and_3d_plots_draw(air, tmp_path):
    pytest.importorskip("matplotlib")
    run2 = RunResult(
        SCENARIO,  # type: ignore[arg-type]
        "none",
        [frame(0, [1], [[0.0, 0.0, 1.0, 1.0]], CV_2D)],
        [tracks(CV_2D, [4], [[1.5, -2.0, 0.25, 3.0]])],
    )
    assert not picture_data(run2).altitude
    s, frames = air
    run = run_frames(s, frames)
    assert picture_data(run).altitude
    out = plot_run(run, tmp_path / "air.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# -- recordings -----------------------------------------------------------------------------
MODELS = [
    H1,
    XYZ,
    RangeBearing(position=(1.5, -2.0)),
    RangeBearing(position=(1.5, -2.0)).for_state(CV_3D),
    RangeAzimuthElevation(position=(1.0, 2.0, 3.5)),
    RangeAzimuthElevation(position=(0.0, 0.0, 10.0), state=StateLayout(("x", "y", "z", "vz"))),
    LinearMeasurement(np.array([[1.0, 0.0, 0.0, 0.0]])),
    LinearMeasurement(np.array([[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]]), state=CV_3D),
    LinearMeasurement(np.array([[0.0, 1.0, 0.0]]), state=None),
]


@pytest.mark.parametrize("model", MODELS, ids=lambda m: repr(m)[:60])
def test_every_model_round_trips(model):
    rec = json.loads(json.dumps(model_record(model)))
    assert _model(rec, "here") == model


def test_model_records():
    assert model_record(XYZ) == "xyz"
    assert model_record(RangeAzimuthElevation(position=(1.0, 2.0, 3.5))) == {
        "range_azimuth_elevation": {"position": [1.0, 2.0, 3.5]}
    }
    assert model_record(LinearMeasurement(np.array([[1.0, 0.0, 0.0, 0.0]]))) == {
        "matrix": [[1.0, 0.0, 0.0, 0.0]]
    }  # as before
    with pytest.raises(DetectionError, match="here: model.range_azimuth_elevation.position must"):
        _model({"range_azimuth_elevation": {"position": [1.0, 2.0]}}, "here")


def test_a_3d_recording_round_trips(air, tmp_path):
    s, _ = air
    frames = simulate(s)
    write_recording(frames, tmp_path)
    first = (tmp_path / "truth.jsonl").read_text().splitlines()[0]
    assert first == '{"state_layout": ["x", "y", "z", "vx", "vy", "vz"]}'
    back = read_recording(s, tmp_path / "detections.jsonl")
    assert len(back) == len(frames)
    for a, b in zip(frames, back, strict=True):
        assert b.truth_state == CV_3D and b.truth_states.shape[1] == 6
        assert np.array_equal(a.truth_ids, b.truth_ids)
        assert np.array_equal(a.truth_states, b.truth_states)
        for x, y in zip(a.scans, b.scans, strict=True):
            assert x.model == y.model
            assert np.array_equal(x.z, y.z) and np.array_equal(x.R, y.R)
            assert np.array_equal(x.origin, y.origin)
    replay = run_recorded(s, tmp_path / "detections.jsonl")
    direct = run_frames(s, frames)
    assert replay.tracks_csv() == direct.tracks_csv()
    assert replay.summary() | {"seed": None} == direct.summary() | {"seed": None}


def test_initial_tracks_of_any_state_round_trip(air, tmp_path):
    s, frames = air
    rng = np.random.default_rng(1)
    x = rng.normal(size=(2, 6))
    A = rng.normal(size=(2, 6, 6))
    P = A @ np.swapaxes(A, 1, 2) + 6 * np.eye(6)
    init = InitialTracks(np.array([0, 3]), x, P)
    first = Frame(0, frames[0].time, frames[0].truth_ids, frames[0].truth_states, (), init, CV_3D)
    lines = list(initial_track_lines([first]))
    assert lines[0] == '{"state_layout": ["x", "y", "z", "vx", "vy", "vz"]}\n'
    path = tmp_path / "initial_tracks.jsonl"
    path.write_text("".join(lines))
    back = read_initial_tracks(s, path)
    assert np.array_equal(back.target_ids, [0, 3])
    assert np.array_equal(back.x, x) and np.array_equal(back.P, P)
    # a state of 4 numbers in a file of the 6-entry state names its file and line
    bad = list(lines)
    bad[2] = (
        bad[2]
        .replace('"x": [', '"x": [')
        .replace(json.dumps(x[1].tolist())[1:-1], ", ".join(map(repr, x[1, :4].tolist())))
    )
    path.write_text("".join(bad))
    with pytest.raises(DetectionError, match=rf"{path}:3: x must be a list of 6 numbers"):
        read_initial_tracks(s, path)


@pytest.fixture(scope="module")
def recording_2d(tmp_path_factory):
    d = tmp_path_factory.mktemp("rec2d")
    s = load_scenario(ROOT / "scenarios" / "paper_single_scan.yaml")
    frames = simulate(s)
    write_recording(frames, d)
    return s, frames, d


def test_an_old_2d_recording_still_reads(recording_2d, tmp_path):
    """Files written before states were named (no layout line) are the 2-D [x, y, vx, vy]."""
    s, frames, d = recording_2d
    for name in ("truth.jsonl", "initial_tracks.jsonl"):
        lines = (d / name).read_text().splitlines(keepends=True)
        assert lines[0] == '{"state_layout": ["x", "y", "vx", "vy"]}\n'
        (tmp_path / name).write_text("".join(lines[1:]))
    (tmp_path / "detections.jsonl").write_bytes((d / "detections.jsonl").read_bytes())
    back = read_recording(s, tmp_path / "detections.jsonl")
    new = read_recording(s, d / "detections.jsonl")
    for a, b, c in zip(frames, back, new, strict=True):
        assert b.truth_state == CV_2D
        assert np.array_equal(a.truth_states, b.truth_states)
        assert np.array_equal(b.truth_states, c.truth_states)
    assert np.array_equal(back[0].initial.x, frames[0].initial.x)
    assert np.array_equal(back[0].initial.P, frames[0].initial.P)
    old = run_recorded(s, tmp_path / "detections.jsonl")
    assert old.tracks_csv() == run_frames(s, frames).tracks_csv()


def test_a_truth_state_of_the_wrong_length_names_file_and_line(air, tmp_path):
    s, frames = air
    write_recording(frames, tmp_path)
    truth = tmp_path / "truth.jsonl"
    lines = truth.read_text().splitlines(keepends=True)
    rec = json.loads(lines[4])
    rec["state"] = rec["state"][:4]
    lines[4] = json.dumps(rec) + "\n"
    truth.write_text("".join(lines))
    with pytest.raises(DetectionError, match=rf"{truth}:5: state must be a list of 6 numbers"):
        read_recording(s, tmp_path / "detections.jsonl")
    # without its layout line a file is of the 2-D state, which is not this scenario's
    truth.write_text("".join(lines[1:]))
    with pytest.raises(
        DetectionError, match=rf"{truth}:1: the recorded truth state \[x, y, vx, vy\]"
    ):
        read_recording(s, tmp_path / "detections.jsonl")


@pytest.mark.parametrize(
    ("first", "expect"),
    [
        ('{"state_layout": ["x", "y", "vx"]}\n', r"truth state \[x, y, vx\] .* not the scenario's"),
        ('{"state_layout": "xyz"}\n', "state_layout must be a list of entry names"),
        ('{"state_layout": ["x", "x"]}\n', "state_layout: entry names must differ"),
        ('{"state_layout": ["x", "y", "vx", "vy"], "id": 1}\n', "has no other field"),
    ],
)
def test_bad_layout_lines(recording_2d, tmp_path, first, expect):
    s, _, d = recording_2d
    lines = (d / "truth.jsonl").read_text().splitlines(keepends=True)
    (tmp_path / "truth.jsonl").write_text(first + "".join(lines[1:]))
    (tmp_path / "detections.jsonl").write_bytes((d / "detections.jsonl").read_bytes())
    (tmp_path / "initial_tracks.jsonl").write_bytes((d / "initial_tracks.jsonl").read_bytes())
    with pytest.raises(DetectionError, match=rf"truth\.jsonl:1: .*{expect}"):
        read_recording(s, tmp_path / "detections.jsonl")
    # the layout line anywhere but first
    (tmp_path / "truth.jsonl").write_text("".join(lines[:3]) + lines[0] + "".join(lines[3:]))
    with pytest.raises(
        DetectionError, match=r"truth\.jsonl:4: 'state_layout' belongs on the first"
    ):
        read_recording(s, tmp_path / "detections.jsonl")
