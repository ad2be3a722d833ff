"""Detection scores in simulations and recordings: a sensor's ``scores`` draws the confidences
of its target and clutter detections from the given normals on a stream of their own; scores
and attributes survive a recording (write -> read) exactly; bad records name file:line."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tracker.errors import DetectionError, InputError, ScenarioError
from tracker.lifecycle.confidence import fit_score_model
from tracker.simulation.frames import SensorScan
from tracker.simulation.recorded import read_recording, write_recording
from tracker.simulation.scenario import scenario_from_text
from tracker.simulation.simulate import simulate

SCENARIO = """\
name: scored
seed: 11
timing: {frames: 80, dt: 1.0}
region: {x: [-1000, 1000], y: [-1000, 1000]}
targets:
  - {state: [-300, -300, 10, 10], motion: {q: 0.01}}
  - {state: [300, -300, -10, 10], motion: {q: 0.01}}
  - {state: [-300, 300, 10, -10], motion: {q: 0.01}}
sensors:
  - name: radar
    model: H1
    p_d: 0.9
    clutter: {rate: 20}
    noise: {R: [[25, 0], [0, 25]]}
SCORES
tracker:
  strategy: gnn-assoll
"""


def _scenario(scores: str = "    scores: {target: [6.0, 1.5], clutter: [2.0, 1.5]}"):
    return scenario_from_text(SCENARIO.replace("SCORES\n", scores + "\n" if scores else ""))


def _all(frames, field):
    return np.concatenate([getattr(s, field) for f in frames for s in f.scans])


def test_scores_follow_the_sensors_normals_and_leave_the_detections_alone():
    """Target scores ~ N(6, 1.5^2), clutter ~ N(2, 1.5^2): means within 4 standard errors,
    standard deviations within 4 of theirs; the logistic fit recovers the exact log ratio
    (slope (6 - 2) / 1.5^2, intercept (2^2 - 6^2) / (2 * 1.5^2)); z, R and origins equal the
    scenario's without scores (a stream of their own)."""
    frames = simulate(_scenario())
    score, origin = _all(frames, "score"), _all(frames, "origin")
    for mask, mean in ((origin >= 0, 6.0), (origin == -1, 2.0)):
        s = score[mask]
        n = s.size
        assert n > 150
        assert abs(s.mean() - mean) < 4 * 1.5 / np.sqrt(n)
        assert abs(s.std(ddof=1) - 1.5) < 4 * 1.5 / np.sqrt(2 * (n - 1))
    model = fit_score_model(score[origin >= 0], score[origin == -1], kind="logistic")
    assert model.slope == pytest.approx(4.0 / 2.25, rel=0.15)
    assert model.intercept == pytest.approx(-32.0 / 4.5, rel=0.15)
    plain = simulate(_scenario(""))
    for field in ("z", "R", "origin"):
        np.testing.assert_array_equal(_all(frames, field), _all(plain, field))
    assert all(s.score is None for f in plain for s in f.scans)


def test_scores_and_attributes_survive_a_recording(tmp_path):
    """Simulated scores come back bit for bit; a scan given attributes and partial scores by
    hand comes back with nan and null where a detection had none."""
    s = _scenario()
    frames = simulate(s)
    scan = frames[3].scans[0]
    m = scan.size
    score = scan.score.copy()
    score[0] = np.nan
    attributes = tuple({"box": [1.0, 2.0], "cls": "car"} if j % 2 else None for j in range(m))
    frames[3] = type(frames[3])(
        frames[3].index,
        frames[3].time,
        frames[3].truth_ids,
        frames[3].truth_states,
        (
            SensorScan(
                scan.sensor,
                scan.time,
                scan.model,
                scan.z,
                scan.R,
                scan.origin,
                None,
                score,
                attributes,
            ),
        ),
        None,
        frames[3].truth_state,
    )
    write_recording(frames, tmp_path)
    back = read_recording(s, tmp_path / "detections.jsonl")
    for a, b in zip(frames, back, strict=True):
        (sa,), (sb,) = a.scans, b.scans
        np.testing.assert_array_equal(sa.z, sb.z)
        np.testing.assert_array_equal(sa.score, sb.score)  # nan where it was nan
    assert back[3].scans[0].attributes == attributes
    assert back[4].scans[0].attributes is None
    d = back[3].scans[0].detections
    assert np.isnan(d[0].score) and d[1].attributes == {"box": [1.0, 2.0], "cls": "car"}


def test_bad_scores_and_attributes_are_errors_naming_the_line(tmp_path):
    s = _scenario()
    write_recording(simulate(s), tmp_path)
    path = tmp_path / "detections.jsonl"
    lines = path.read_text().splitlines(keepends=True)
    for field, value, message in (
        ("score", "high", "score must be a number"),
        ("attributes", [1, 2], "attributes must be a JSON object"),
    ):
        rec = json.loads(lines[4])
        rec[field] = value
        path.write_text("".join(lines[:4] + [json.dumps(rec) + "\n"] + lines[5:]))
        with pytest.raises(DetectionError) as err:
            read_recording(s, path)
        assert f"{path}:5" in str(err.value) and message in str(err.value)


def test_a_bad_scores_section_names_its_key():
    with pytest.raises(ScenarioError, match=r"scores.clutter: needs \[mean, std\]"):
        _scenario("    scores: {target: [6.0, 1.5], clutter: [2.0]}")
    with pytest.raises(ScenarioError, match=r"scores.target\[1\]: must be > 0"):
        _scenario("    scores: {target: [6.0, 0.0], clutter: [2.0, 1.0]}")


def test_a_scenario_tracker_takes_a_score_model_and_the_class_test():
    """``tracker.score_model`` reaches the Tracker; with the simulated scores the evidence of
    a track is the sum of l(s) = slope s + intercept over its detections (hand formula); a
    logic with confirm_evidence and no model is refused when the tracker is built."""
    from tracker.runner.build import build_tracker

    text = SCENARIO.replace(
        "SCORES\n", "    scores: {target: [6.0, 1.5], clutter: [2.0, 1.5]}\n"
    ).replace(
        "  strategy: gnn-assoll\n",
        "  strategy: gnn-assoll\n  score_model: {logistic: {slope: 1.78, intercept: -7.1}}\n"
        "  lifecycle: {logic: score, confirm_evidence: 0.0}\n",
    )
    s = scenario_from_text(text)
    t = build_tracker(s)
    assert (t.score_model.slope, t.score_model.intercept) == (1.78, -7.1)
    frames = simulate(s)
    taken: dict[int, float] = {}
    for f in frames[:10]:
        (scan,) = f.scans
        tracks = t.step(f.time, scan)
        lr = 1.78 * scan.score - 7.1
        for tr in tracks:
            if tr.detection >= 0:
                taken[tr.id] = taken.get(tr.id, 0.0) + lr[tr.detection]
            assert tr.evidence == pytest.approx(taken.get(tr.id, 0.0), abs=1e-9)
    no_model = scenario_from_text(
        SCENARIO.replace("SCORES\n", "").replace(
            "  strategy: gnn-assoll\n",
            "  strategy: gnn-assoll\n  lifecycle: {logic: score, confirm_evidence: 0.0}\n",
        )
    )
    with pytest.raises(InputError) as err:
        build_tracker(no_model)
    assert err.value.where == "lifecycle.confirm_evidence"


def test_scored_clutter_has_the_detections_of_heavy_clutter():
    """The bundled scored_clutter.yaml is heavy_clutter.yaml with scores: the same truth and
    the same detections, every one with a score; its score model is the exact log ratio of its
    sensor's two normals (slope (6 - 2) / 1.5^2, intercept (4 - 36) / (2 * 1.5^2))."""
    from pathlib import Path

    from tracker.runner.build import build_tracker
    from tracker.simulation.scenario import load_scenario

    root = Path(__file__).resolve().parents[1] / "scenarios"
    scored, plain = (
        load_scenario(root / "scored_clutter.yaml"),
        load_scenario(root / "heavy_clutter.yaml"),
    )
    a, b = simulate(scored), simulate(plain)
    for field in ("z", "R", "origin"):
        np.testing.assert_array_equal(_all(a, field), _all(b, field))
    assert np.isfinite(_all(a, "score")).all()
    model = build_tracker(scored).score_model
    assert model.slope == pytest.approx(4.0 / 2.25, abs=1e-4)
    assert model.intercept == pytest.approx(-32.0 / 4.5, abs=1e-4)
