"""The command line: the main job, its outputs, and bad input (one line, exit status 2)."""

import csv
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CROSSING = ROOT / "scenarios" / "crossing.yaml"


def tracker(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "tracker.cli", *args],
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_run_writes_tracks_and_summary(tmp_path):
    out = tmp_path / "out"
    r = tracker("run", str(CROSSING), "--out", str(out))
    assert r.returncode == 0, r.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["frames"] == 60
    assert summary["strategy"] == "gnn-maha"
    assert summary["confirmed_tracks"] == summary["truth_objects"] == 4
    assert summary["position_rmse"] < 5.0
    assert set(summary) == {
        "scenario",
        "strategy",
        "strategy_options",
        "seed",
        "version",
        "settings",
        "frames",
        "truth",
        "truth_objects",
        "confirmed_tracks",
        "tracks_confirmed",
        "tentative_tracks_started",
        "id_switches",
        "position_rmse",
        "matched_track_frames",
        "mean_gospa",
        "gospa_c",
        "gospa_p",
        "false_tracks_per_frame",
        "missed_targets_per_frame",
        "duplicate_tracks_per_frame",
    }
    # per frame: duplicates are some of the false tracks; at most 4 targets are missed
    assert 0 <= summary["duplicate_tracks_per_frame"] <= summary["false_tracks_per_frame"]
    assert 0 <= summary["missed_targets_per_frame"] <= 4
    f, d, m = (
        summary[k]
        for k in (
            "false_tracks_per_frame",
            "duplicate_tracks_per_frame",
            "missed_targets_per_frame",
        )
    )
    assert f"per frame: {f:.2f} false tracks ({d:.2f} duplicates), {m:.2f} missed" in r.stdout
    rows = list(csv.DictReader((out / "tracks.csv").open()))
    assert {"frame", "time", "track_id", "status", "x", "y", "vx", "vy", "var_x"} <= set(rows[0])
    last = [r for r in rows if r["frame"] == "59" and r["status"] == "confirmed"]
    assert len(last) == 4


def scenario_with(tmp_path: Path, old: str, new: str) -> Path:
    text = CROSSING.read_text()
    assert old in text
    p = tmp_path / "bad.yaml"
    p.write_text(text.replace(old, new))
    return p


@pytest.mark.parametrize(
    ("make", "expect"),
    [
        (lambda d: d / "missing.yaml", "missing.yaml: no such file"),
        (lambda d: _write(d, "a: [1,\n"), "bad.yaml:2: not valid YAML"),
        (lambda d: _write(d, ""), "bad.yaml: the file is empty"),
        (lambda d: _write_bytes(d, b"\x00\x01\x02binary"), "binary file"),
        (
            lambda d: scenario_with(d, "[[25, 0], [0, 25]]", "[[25, 30], [30, 25]]"),
            "bad.yaml:18: sensors[0].noise.R: matrix is not positive definite",
        ),
        (
            lambda d: scenario_with(d, "p_d: 0.9", "p_d: .nan"),
            "bad.yaml:16: sensors[0].p_d: must be finite",
        ),
        (
            lambda d: scenario_with(d, "strategy: gnn-maha", "strategy: gnn-mahal"),
            "did you mean 'gnn-maha'",
        ),
        (
            lambda d: scenario_with(
                d, "strategy: gnn-maha", "strategy: gnn-maha\n  options: {non_assignment_cost: -1}"
            ),
            "tracker.options.non_assignment_cost: non_assignment_cost must be a finite number",
        ),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, make, expect):
    r = tracker("run", str(make(tmp_path)))
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1
    assert expect in lines[0]


def _write(d: Path, text: str) -> Path:
    p = d / "bad.yaml"
    p.write_text(text)
    return p


def _write_bytes(d: Path, data: bytes) -> Path:
    p = d / "bad.yaml"
    p.write_bytes(data)
    return p


def test_version_and_python_m_tracker():
    """``tracker --version`` prints the installed distribution's version (package metadata);
    ``python -m tracker`` is the same command; help text has no doubled percent signs."""
    from importlib.metadata import version

    r = tracker("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"tracker {version('tracker')}"
    m = subprocess.run(
        [sys.executable, "-m", "tracker", "compare", "--help"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert m.returncode == 0 and "%%" not in m.stdout
    assert re.search(r"95\s+%\s+intervals", m.stdout)


def test_run_plot_draws_tracks_over_truth_and_detections(tmp_path):
    pytest.importorskip("matplotlib")
    from test_compare import assert_drawn

    out = tmp_path / "pic" / "crossing.png"
    r = tracker("run", str(CROSSING), "--plot", str(out))
    assert r.returncode == 0, r.stderr
    assert f"drew {out}" in r.stdout
    assert_drawn(out)
    # a name that is not a PNG is refused before any work, nothing written
    bad = tmp_path / "pic.jpg"
    r = tracker("run", str(CROSSING), "--plot", str(bad), "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "--plot: the picture is a PNG file" in r.stderr
    assert not bad.exists() and not (tmp_path / "o").exists()


def test_plot_run_is_a_library_function(tmp_path):
    pytest.importorskip("matplotlib")
    from test_compare import assert_drawn

    from tracker.runner import run_scenario
    from tracker.runner.picture import plot_run
    from tracker.simulation.scenario import load_scenario

    result = run_scenario(load_scenario(CROSSING))
    path = plot_run(result, tmp_path / "x.png", title="crossing")
    assert path == tmp_path / "x.png"
    assert_drawn(path)


@pytest.mark.parametrize(
    ("args", "expect"),
    [
        (["run", str(CROSSING), "--seed", "-5"], "--seed: must be >= 0, got -5"),
        (["simulate", str(CROSSING), "--seed", "x", "--out", "OUT"], "--seed: expected a whole"),
        (["run", str(CROSSING), "--seed", str(2**128)], "--seed: must be <= "),
        (
            [
                "compare",
                str(CROSSING),
                "--strategies",
                "gnn-maha",
                "--runs",
                "10**12",
                "--out",
                "OUT",
            ],
            "--runs: expected a whole number",
        ),
        (
            [
                "compare",
                str(CROSSING),
                "--strategies",
                "gnn-maha",
                "--runs",
                "1000000000000",
                "--out",
                "OUT",
            ],
            "--runs: must be <= 1,000,000",
        ),
        (
            [
                "compare",
                str(CROSSING),
                "--strategies",
                "gnn-maha",
                "--runs",
                "2",
                "--workers",
                "100000",
                "--out",
                "OUT",
            ],
            "--workers: must be <= 256",
        ),
    ],
)
def test_command_line_values_are_checked_before_any_work(tmp_path, args, expect):
    out = tmp_path / "out"
    r = tracker(*[str(out) if a == "OUT" else a for a in args])
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.count("\n") == 1 and expect in r.stderr
    assert not out.exists()


def test_out_of_memory_is_one_line_and_exit_2(monkeypatch, capsys):
    """A MemoryError (a dense scan under mht) ends the command with one line, not a traceback."""
    import tracker.runner
    from tracker.cli import main

    def exhausted(*args, **kwargs):
        raise MemoryError

    monkeypatch.setattr(tracker.runner, "run_scenario", exhausted)
    assert main(["run", str(CROSSING)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("tracker: error: out of memory")


def test_picture_data_of_a_hand_made_scene():
    """What the picture draws, worked by hand: 2-D detections where they are, a range-bearing
    detection at sensor + r (cos b, sin b), a 1-D detection counted as not drawn, the truth path
    per target, confirmed paths per id and tentative positions."""
    import math
    from types import SimpleNamespace

    import numpy as np

    from tracker import H1, H11, RangeBearing, TrackStatus
    from tracker.runner.picture import picture_data
    from tracker.runner.result import RunResult
    from tracker.simulation.frames import Frame, SensorScan
    from tracker.types import Track

    rb = RangeBearing(position=(10.0, -5.0))
    frames = [
        Frame(
            k,
            float(k),
            np.array([7]),
            np.array([[float(k), 2.0 * k, 1.0, 2.0]]),
            (
                SensorScan(
                    "a",
                    float(k),
                    H1,
                    np.array([[1.0, 2.0], [3.0, 4.0 + k]]),
                    np.ones((2, 2, 2)),
                    np.zeros(2, np.int64),
                ),
                SensorScan(
                    "b",
                    float(k),
                    rb,
                    np.array([[100.0, math.pi / 2]]),
                    np.ones((1, 2, 2)),
                    np.zeros(1, np.int64),
                ),
                SensorScan(
                    "c", float(k), H11, np.array([[5.0]]), np.ones((1, 1, 1)), np.zeros(1, np.int64)
                ),
            ),
        )
        for k in range(2)
    ]

    def track(i, status, x, y):
        return Track(i, status, 0.0, np.array([x, y, 0.0, 0.0]), np.eye(4), 1, 0, 0, 1)

    tracks = [
        [track(3, TrackStatus.CONFIRMED, 0.5, 0.5), track(4, TrackStatus.TENTATIVE, 9.0, 9.0)],
        [track(3, TrackStatus.CONFIRMED, 1.5, 2.5)],
    ]
    scen = SimpleNamespace(name="hand", gospa_c=10.0, gospa_p=2.0)
    pic = picture_data(RunResult(scen, "none", frames, tracks))  # type: ignore[arg-type]
    expected = [[1, 2], [3, 4], [10, 95], [1, 2], [3, 5], [10, 95]]
    np.testing.assert_allclose(pic.detections, expected, atol=1e-9)
    np.testing.assert_array_equal(pic.times, [0, 0, 0, 1, 1, 1])
    assert pic.skipped == 2
    np.testing.assert_array_equal(pic.truth[7], [[0.0, 0.0], [1.0, 2.0]])
    np.testing.assert_array_equal(pic.confirmed[3], [[0.5, 0.5], [1.5, 2.5]])
    np.testing.assert_array_equal(pic.tentative, [[9.0, 9.0]])
