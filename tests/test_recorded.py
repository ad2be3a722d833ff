"""Recorded data: simulate -> write -> replay gives exactly the tracks of the direct run, and the
reader rejects every malformed line naming file:line (and the detection's index)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tracker.errors import DetectionError
from tracker.runner import run_recorded, run_scenario
from tracker.simulation.recorded import read_recording, write_recording
from tracker.simulation.scenario import load_scenario
from tracker.simulation.simulate import simulate

ROOT = Path(__file__).resolve().parents[1]
REPLAYED = [
    "crossing",
    "heterogeneous_sensors",
    "births_deaths",
    "paper_single_scan",
    "closely_spaced_partial",
]


def scenario_path(name: str) -> Path:
    return ROOT / "scenarios" / f"{name}.yaml"


@pytest.mark.parametrize("name", REPLAYED)
def test_replay_gives_exactly_the_tracks_of_the_direct_run(tmp_path, name):
    s = load_scenario(scenario_path(name))
    seed = s.seed + 3
    write_recording(simulate(s, seed), tmp_path)
    direct = run_scenario(s, seed=seed)
    replay = run_recorded(s, tmp_path / "detections.jsonl")
    assert replay.tracks_csv() == direct.tracks_csv()
    # the same summary, but for the seed: a replay has none (its detections are given)
    a, b = replay.summary(), direct.summary()
    assert a.pop("seed") is None and b.pop("seed") == seed
    assert a == b
    assert len(replay.tracks_csv().splitlines()) > 1


def test_recording_round_trips_every_number(tmp_path):
    s = load_scenario(scenario_path("heterogeneous_sensors"))
    frames = simulate(s)
    write_recording(frames, tmp_path)
    back = read_recording(s, tmp_path / "detections.jsonl")
    assert len(back) == len(frames)
    for a, b in zip(frames, back, strict=True):
        assert a.time == b.time
        assert np.array_equal(a.truth_ids, b.truth_ids)
        assert np.array_equal(a.truth_states, b.truth_states)
        assert [sc.sensor for sc in a.scans] == [sc.sensor for sc in b.scans]
        for x, y in zip(a.scans, b.scans, strict=True):
            assert x.model == y.model
            assert np.array_equal(x.z, y.z) and np.array_equal(x.R, y.R)
            assert np.array_equal(x.origin, y.origin)


def test_without_truth_the_frames_have_no_truth(tmp_path):
    s = load_scenario(scenario_path("crossing"))
    write_recording(simulate(s), tmp_path)
    (tmp_path / "truth.jsonl").unlink()
    frames = read_recording(s, tmp_path / "detections.jsonl")
    assert all(f.truth_ids.size == 0 for f in frames)
    assert sum(f.n_detections for f in frames) > 0


def tracker_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "tracker.cli", *args], capture_output=True, text=True, timeout=300
    )


@pytest.mark.slow
def test_cli_simulate_then_replay_equals_run(tmp_path):
    path = str(scenario_path("heterogeneous_sensors"))
    r = tracker_cli("simulate", path, "--out", str(tmp_path / "rec"), "--seed", "9")
    assert r.returncode == 0, r.stderr
    first = (tmp_path / "rec" / "detections.jsonl").read_bytes()
    r = tracker_cli("simulate", path, "--out", str(tmp_path / "rec2"), "--seed", "9")
    assert (tmp_path / "rec2" / "detections.jsonl").read_bytes() == first  # byte-identical
    det = str(tmp_path / "rec" / "detections.jsonl")
    r1 = tracker_cli("run", path, "--seed", "9", "--out", str(tmp_path / "direct"))
    r2 = tracker_cli("run", path, "--detections", det, "--out", str(tmp_path / "replay"))
    assert r1.returncode == 0 and r2.returncode == 0, r1.stderr + r2.stderr
    assert (tmp_path / "direct" / "tracks.csv").read_bytes() == (
        tmp_path / "replay" / "tracks.csv"
    ).read_bytes()
    a, b = (json.loads((tmp_path / d / "summary.json").read_text()) for d in ("replay", "direct"))
    assert a.pop("seed") is None and b.pop("seed") == 9
    assert a == b


def test_cli_replay_without_truth_says_so(tmp_path):
    path = str(scenario_path("crossing"))
    assert tracker_cli("simulate", path, "--out", str(tmp_path / "rec")).returncode == 0
    (tmp_path / "rec" / "truth.jsonl").unlink()
    det = str(tmp_path / "rec" / "detections.jsonl")
    r = tracker_cli("run", path, "--detections", det, "--out", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    assert "last frame: no truth, 4 confirmed tracks" in r.stdout
    assert "position RMSE n/a; mean GOSPA n/a" in r.stdout
    assert "ID switches n/a" in r.stdout and "per frame:" not in r.stdout
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["truth"] is False and summary["mean_gospa"] is None


# -- reader errors ----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    d = tmp_path_factory.mktemp("rec")
    s = load_scenario(scenario_path("heterogeneous_sensors"))
    write_recording(simulate(s), d)
    return s, (d / "detections.jsonl").read_text().splitlines(keepends=True), d


def first_line(lines, sensor):
    return next(i for i, line in enumerate(lines) if json.loads(line)["sensor"] == sensor)


def edit(rec: dict, **changes) -> str:
    rec = dict(rec)
    for k, v in changes.items():
        if v is DELETE:
            del rec[k]
        else:
            rec[k] = v
    return json.dumps(rec) + "\n"


DELETE = object()
R_BAD = [[4.0, 5.0], [5.0, 4.0]]


def cases():
    """(name, function(lines) -> (new lines, 0-based line index), expected message part)."""

    def at(which, **changes):
        def f(lines):
            i = first_line(lines, which)
            out = list(lines)
            out[i] = edit(json.loads(lines[i]), **changes)
            return out, i

        return f

    def raw(text, where=0):
        def f(lines):
            out = list(lines)
            out[where] = text
            return out, where

        return f

    def swap_first_frames(lines):
        # move a frame-1 line before the frame-0 lines
        j = next(i for i, line in enumerate(lines) if json.loads(line)["frame"] == 2)
        out = list(lines)
        out.insert(0, out.pop(j))
        return out, 1  # the first frame-0 line now comes after a frame-2 line

    return [
        ("bad json", raw('{"frame": 0, "time": 0.0,\n'), "not valid JSON"),
        ("not an object", raw("[1, 2]\n"), "expected a JSON object"),
        ("empty line", raw("\n"), "empty line"),
        ("binary", raw('{"frame": \x00}\n'), "binary data"),
        ("missing z", at("camera", z=DELETE), "missing field 'z'"),
        ("unknown field", at("camera", origen=1), "unknown field 'origen'; did you mean 'origin'?"),
        ("z shape", at("camera", z=[1.0, 2.0, 3.0]), "detection 0 (frame 0, sensor 'camera'): z"),
        ("z type", at("camera", z="abc"), "z must be a list of 2 numbers"),
        (
            "z nan",
            raw(
                '{"frame": 0, "time": 0.0, "sensor": "camera", "model": "H1", '
                '"z": [NaN, 1.0], "R": [[1, 0], [0, 1]]}\n'
            ),
            "NaN is not allowed",
        ),
        (
            "z inf",
            raw(
                '{"frame": 0, "time": 0.0, "sensor": "camera", "model": "H1", '
                '"z": [1e400, 1.0], "R": [[1, 0], [0, 1]]}\n'
            ),
            "z[0] must be finite",
        ),
        ("R not pd", at("camera", R=R_BAD), "detection 0 (frame 0, sensor 'camera'): R is not pos"),
        ("R not symmetric", at("camera", R=[[4.0, 1.0], [0.0, 4.0]]), "R is not symmetric"),
        ("R shape", at("line", R=[[4.0, 0.0], [0.0, 4.0]]), "R must be a 1 x 1 list of lists"),
        ("frame type", at("camera", frame=0.5), "frame must be an integer"),
        ("frame range", at("camera", frame=10_000), "beyond the scenario's last frame"),
        ("time mismatch", at("camera", time=0.25), "is not the scenario's time of frame 0"),
        ("time backwards", swap_first_frames, "time goes backwards"),
        ("unknown sensor", at("camera", sensor="camra"), "did you mean 'camera'?"),
        ("not scanning", at("line", frame=1, time=1.0), "sensor 'line' does not scan at frame 1"),
        ("model mismatch", at("camera", model="H2"), "is not sensor 'camera''s model"),
        ("unknown model", at("camera", model="H7"), "unknown model 'H7'"),
        ("origin", at("camera", origin=-5), "origin must be >= -1"),
        ("bool frame", at("camera", frame=True), "frame must be an integer"),
    ]


CASES = cases()


@pytest.mark.parametrize(("name", "make", "expect"), CASES, ids=[c[0] for c in CASES])
def test_reader_rejects_bad_lines_with_file_and_line(recording, tmp_path, name, make, expect):
    s, lines, _ = recording
    new, i = make(lines)
    p = tmp_path / "detections.jsonl"
    p.write_text("".join(new))
    with pytest.raises(DetectionError) as exc:
        read_recording(s, p)
    msg = str(exc.value)
    assert msg.startswith(f"{p}:{i + 1}:") or msg.startswith(f"{p}:{i + 1} ")
    assert expect in msg


def test_truth_reader_errors(recording, tmp_path):
    s, lines, d = recording
    (tmp_path / "detections.jsonl").write_text("".join(lines))
    truth = (d / "truth.jsonl").read_text().splitlines(keepends=True)
    assert truth[0] == '{"state_layout": ["x", "y", "vx", "vy"]}\n'  # the layout line first
    bad = list(truth)
    bad[3] = bad[2]  # the same id twice in frame 0
    (tmp_path / "truth.jsonl").write_text("".join(bad))
    with pytest.raises(DetectionError, match=r"truth\.jsonl:4: truth id \d+ appears twice"):
        read_recording(s, tmp_path / "detections.jsonl")
    bad = list(truth)
    bad[1] = bad[1].replace('"state": [', '"state": [1.0, ')
    (tmp_path / "truth.jsonl").write_text("".join(bad))
    with pytest.raises(DetectionError, match=r"truth\.jsonl:2: state must be a list of 4"):
        read_recording(s, tmp_path / "detections.jsonl")


def test_cli_replay_error_is_one_line_exit_2(recording, tmp_path):
    s, lines, _ = recording
    bad = list(lines)
    bad[3] = bad[3].replace('"R": [[', '"R": [[-')
    p = tmp_path / "detections.jsonl"
    p.write_text("".join(bad))
    r = tracker_cli("run", str(scenario_path("heterogeneous_sensors")), "--detections", str(p))
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    (line,) = r.stderr.strip().splitlines()
    assert f"{p}:4: detection" in line and "R is not positive definite" in line
    r = tracker_cli("run", str(scenario_path("crossing")), "--detections", str(tmp_path / "no"))
    assert r.returncode == 2 and "no such file" in r.stderr


@pytest.mark.slow
@pytest.mark.parametrize("field", ["model", "sensor", "huge-key"])
def test_a_huge_string_in_a_recording_is_rejected_in_bounded_memory(tmp_path, field):
    """A 64 MiB string where a short name belongs: a one-line error, no did-you-mean search over
    it (that took about 3 GiB), the message cut to a readable length, and the process's peak
    memory (ru_maxrss of the child) well below a gigabyte."""
    import resource

    path = str(scenario_path("crossing"))
    assert tracker_cli("simulate", path, "--out", str(tmp_path / "rec")).returncode == 0
    det = tmp_path / "rec" / "detections.jsonl"
    lines = det.read_text().splitlines(keepends=True)
    rec = json.loads(lines[0])
    huge = "H" * (64 * 2**20)
    if field == "huge-key":
        rec[huge] = 1
    else:
        rec[field] = huge
    lines[0] = json.dumps(rec) + "\n"
    det.write_text("".join(lines))
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    r = tracker_cli("run", path, "--detections", str(det))
    peak_kib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.count("\n") == 1 and len(r.stderr) < 400, r.stderr[:400]
    assert "detections.jsonl:1" in r.stderr
    assert max(peak_kib, before) < 1024 * 1024  # KiB: below 1 GiB
