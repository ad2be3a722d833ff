"""A scenario sensor on a moving platform: its detections are in its own frame at the
platform's pose, replays rebuild the pose from the scenario, and the tracks are in the world."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from tracker.errors import ScenarioError
from tracker.runner import run_recorded, run_scenario
from tracker.simulation.recorded import write_recording
from tracker.simulation.scenario import load_scenario
from tracker.simulation.simulate import simulate

CROSSING = Path(__file__).resolve().parent.parent / "scenarios" / "crossing.yaml"
PLATFORM = "    platform: {start: [0, -500], heading: 90, speed: 8, turn_rate: 1.5}\n"


def _scenario(tmp_path: Path, text: str | None = None) -> Path:
    base = CROSSING.read_text()
    text = text or base.replace(
        "    noise: {R: [[25, 0], [0, 25]]}\n", "    noise: {R: [[25, 0], [0, 9]]}\n" + PLATFORM
    )
    path = tmp_path / "platform.yaml"
    path.write_text(text)
    return path


def test_the_platform_follows_its_path():
    """Constant speed and turn rate: a circle of radius v / w through the start."""
    from tracker.simulation.sensors import Platform

    p = Platform(start=(0.0, -500.0), heading=math.pi / 2, speed=8.0, turn_rate=0.05)
    for t in (0.0, 10.0, 31.4):
        pose = p.pose_at(t)
        centre = np.array([-8.0 / 0.05, -500.0])
        assert np.linalg.norm(pose.translation - centre) == pytest.approx(8.0 / 0.05, rel=1e-12)
        assert math.atan2(pose.rotation[1, 0], pose.rotation[0, 0]) == pytest.approx(
            math.remainder(math.pi / 2 + 0.05 * t, 2 * math.pi), abs=1e-12
        )


def test_detections_are_in_the_sensor_frame_with_the_sensor_noise(tmp_path):
    """Moved into the world with the scan's pose, a target's detection minus the truth is the
    sensor-frame noise rotated: whitened by C R C^T its squared norm averages n = 2."""
    sc = load_scenario(_scenario(tmp_path))
    frames = simulate(sc, seed=3)
    d2 = []
    for f in frames:
        truth = {int(i): x[:2] for i, x in zip(f.truth_ids, f.truth_states, strict=True)}
        for scan in f.scans:
            assert scan.pose is not None
            zw, Rw = scan.pose.to_world(scan.z, np.asarray(scan.R))
            for z, R, o in zip(zw, Rw, scan.origin.tolist(), strict=True):
                if o >= 0:
                    e = z - truth[o]
                    d2.append(float(e @ np.linalg.solve(R, e)))
    assert len(d2) > 150
    assert np.mean(d2) == pytest.approx(2.0, abs=0.35)  # chi2(2) mean, 4 sigma for ~200 draws


def test_tracks_are_in_the_world_and_a_replay_equals_the_run(tmp_path):
    path = _scenario(tmp_path)
    sc = load_scenario(path)
    direct = run_scenario(sc, "gnn-assoll", seed=3)
    write_recording(simulate(sc, seed=3), tmp_path / "rec")
    replay = run_recorded(sc, tmp_path / "rec" / "detections.jsonl", strategy="gnn-assoll")
    for a, b in zip(direct.tracks, replay.tracks, strict=True):
        assert [t.id for t in a] == [t.id for t in b]
        np.testing.assert_array_equal([t.state for t in a], [t.state for t in b])
    s = direct.summary()  # the four targets held in the world frame, as a fixed sensor holds them
    fixed = run_scenario(load_scenario(CROSSING), "gnn-assoll", seed=3).summary()
    assert s["confirmed_tracks"] == fixed["confirmed_tracks"] == 4
    assert s["id_switches"] == 0
    assert s["mean_gospa"] < 1.5 * fixed["mean_gospa"], (s["mean_gospa"], fixed["mean_gospa"])


def test_a_platform_needs_a_position_model(tmp_path):
    text = (
        CROSSING.read_text()
        .replace("    model: H1\n", "    model: H11\n")
        .replace("    noise: {R: [[25, 0], [0, 25]]}\n", "    noise: {R: [[25]]}\n" + PLATFORM)
    )
    with pytest.raises(
        ScenarioError, match="platform: a sensor on a platform measures the position"
    ):
        load_scenario(_scenario(tmp_path, text))
