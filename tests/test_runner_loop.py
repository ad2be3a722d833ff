"""The one tracker builder and frame loop of ``tracker run`` and ``tracker compare``
(tracker.runner.build, tracker.runner.loop): one step per sensor scan with that sensor's
parameters, every scan yielded, a frame without scans keeping the tracks, and a strategy label
with options building the tracker that the same options in the scenario file build."""

from dataclasses import replace
from pathlib import Path

import numpy as np

from tracker.runner import build_tracker, run_frames, track_frames
from tracker.simulation.scenario import load_scenario, scenario_from_text
from tracker.simulation.simulate import simulate

ROOT = Path(__file__).resolve().parents[1]
CROSSING = ROOT / "scenarios" / "crossing.yaml"
HETEROGENEOUS = ROOT / "scenarios" / "heterogeneous_sensors.yaml"


def same_tracks(a, b) -> bool:
    return [t.id for t in a] == [t.id for t in b] and all(
        np.array_equal(s.state, t.state) and np.array_equal(s.covariance, t.covariance)
        for s, t in zip(a, b, strict=True)
    )


def test_every_scan_is_one_step_with_its_sensors_parameters():
    sc = load_scenario(HETEROGENEOUS)
    frames = simulate(sc, 7)[:15]
    steps = list(track_frames(build_tracker(sc), sc, frames))
    # the same frames stepped by hand: one Tracker.step per scan, each with its sensor's params
    by_hand = build_tracker(sc)
    sensor_order = [s.name for s in sc.sensors]
    assert max(len(f.scans) for f in frames) > 1  # the scenario has frames with several scans
    for step, frame in zip(steps, frames, strict=True):
        assert step.frame is frame
        assert [s.scan for s in step.scans] == list(frame.scans)
        sensors = [s.scan.sensor for s in step.scans]
        assert sensors == sorted(sensors, key=sensor_order.index)
        for scanned in step.scans:
            scan = scanned.scan
            expected = by_hand.step(scan.time, scan, sc.association_params(scan.sensor))
            assert same_tracks(scanned.tracks, expected)
        assert same_tracks(step.tracks, step.scans[-1].tracks)


def test_a_frame_without_scans_keeps_the_tracks():
    sc = load_scenario(CROSSING)
    frames = simulate(sc, 3)[:10]
    frames[6] = replace(frames[6], scans=())
    steps = list(track_frames(build_tracker(sc), sc, frames))
    assert steps[6].scans == ()
    assert len(steps[5].tracks) > 0
    assert same_tracks(steps[6].tracks, steps[5].tracks)


def test_a_label_with_options_is_the_tracker_of_those_options_in_the_file():
    # covariances that differ per detection, so that ln|S| changes assignments
    text = (ROOT / "scenarios" / "closely_spaced_mixed_r.yaml").read_text()
    old = "\n  strategy: gnn-maha\n"
    assert old in text
    options = "\n  strategy: gnn-assoll\n  options: {log_det: false}\n"
    in_file = scenario_from_text(text.replace(old, options))
    sc = scenario_from_text(text)
    frames = simulate(sc, 5)
    by_label = run_frames(sc, frames, "gnn-assoll:log_det=false")
    assert by_label.tracks_csv() == run_frames(in_file, frames).tracks_csv()
    assert by_label.tracks_csv() != run_frames(sc, frames, "gnn-assoll").tracks_csv()
    s = build_tracker(sc, "gnn-assoll:log_det=false").strategy
    assert (s.name, s.log_det) == ("gnn-assoll", False)
