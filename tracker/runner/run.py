"""Run a tracker over the frames of a scenario: the job of ``tracker run``.

``run_scenario`` simulates the detections, steps a tracker built from the scenario's tracker
section (:func:`~tracker.runner.build.build_tracker`) through every frame
(:func:`~tracker.runner.loop.track_frames`) and keeps the tracks after every frame with the
frame's GOSPA (:class:`~tracker.runner.result.RunResult`). ``run_recorded`` does the same with
the detections (and truth) of a recording written by ``tracker simulate``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from tracker.filters.state import CV_2D
from tracker.metrics import gospa
from tracker.runner.build import build_tracker
from tracker.runner.loop import track_frames
from tracker.runner.result import RunResult, metric_axes, positions
from tracker.simulation.frames import Frame
from tracker.simulation.recorded import (
    TRUTH_FILE,
    frames_truth_layout,
    read_recording,
    scenario_truth_layout,
    truth_positions,
)
from tracker.simulation.scenario import Scenario
from tracker.simulation.simulate import simulate


def run_frames(
    scenario: Scenario,
    frames: list[Frame],
    strategy: str | None = None,
    *,
    has_truth: bool = True,
    seed: int | None = None,
    **kwargs: Any,
) -> RunResult:
    """Step a tracker built from ``scenario`` (``strategy``: a name or a variant label, see
    :func:`~tracker.runner.build.build_tracker`) through ``frames``, one step per sensor scan.
    ``has_truth`` and ``seed`` are recorded in the result (its summary). The frame's GOSPA
    compares the confirmed tracks with the truth on the axes both states have
    (:func:`~tracker.runner.result.metric_axes`)."""
    tracker = build_tracker(scenario, strategy, **kwargs)
    state = getattr(getattr(tracker, "motion", None), "state", CV_2D)
    result = RunResult(
        scenario,
        tracker.strategy.name,
        frames,
        [],
        has_truth=has_truth,
        seed=seed,
        options=strategy_options(tracker.strategy),
        state=state,
    )
    c, p = scenario.gospa_c, scenario.gospa_p
    truth_state = frames_truth_layout(frames) if frames else scenario_truth_layout(scenario)
    axes = metric_axes(truth_state, state)
    for step in track_frames(tracker, scenario, frames):
        result.tracks.append(step.tracks)
        est = positions([t for t in step.tracks if t.confirmed], axes)
        result.gospa.append(gospa(truth_positions(step.frame, axes), est, c, p).total)
    return result


def run_scenario(
    scenario: Scenario, strategy: str | None = None, seed: int | None = None, **kwargs: Any
) -> RunResult:
    """Simulate ``scenario`` (its seed unless given) and track it."""
    seed = scenario.seed if seed is None else seed
    return run_frames(scenario, simulate(scenario, seed), strategy, seed=seed, **kwargs)


def run_recorded(
    scenario: Scenario,
    detections: str | Path,
    truth: str | Path | None = None,
    strategy: str | None = None,
    **kwargs: Any,
) -> RunResult:
    """Track the recorded ``detections`` (JSON Lines) with the scenario's sensors and tracker.

    ``truth`` defaults to ``truth.jsonl`` beside the detections file when that exists;
    without truth the frames have no truth objects (metrics count every track as false).
    """
    frames = read_recording(scenario, detections, truth)
    beside = Path(detections).with_name(TRUTH_FILE)
    has_truth = truth is not None or (beside.exists() and beside != Path(detections))
    return run_frames(scenario, frames, strategy, has_truth=has_truth, **kwargs)


def strategy_options(strategy: object) -> dict[str, Any]:
    """The options of a strategy object (the fields of its dataclass), for summary.json."""
    if dataclasses.is_dataclass(strategy) and not isinstance(strategy, type):
        return {f.name: getattr(strategy, f.name) for f in dataclasses.fields(strategy) if f.init}
    return {}
