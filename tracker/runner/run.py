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

import numpy as np

from tracker.metrics import gospa
from tracker.runner.build import build_tracker
from tracker.runner.loop import track_frames
from tracker.runner.result import RunResult
from tracker.simulation.frames import Frame
from tracker.simulation.recorded import TRUTH_FILE, read_recording
from tracker.simulation.scenario import Scenario
from tracker.simulation.simulate import simulate
from tracker.types import TrackStatus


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
    ``has_truth`` and ``seed`` are recorded in the result (its summary)."""
    tracker = build_tracker(scenario, strategy, **kwargs)
    result = RunResult(
        scenario,
        tracker.strategy.name,
        frames,
        [],
        has_truth=has_truth,
        seed=seed,
        options=strategy_options(tracker.strategy),
    )
    c, p = scenario.gospa_c, scenario.gospa_p
    for step in track_frames(tracker, scenario, frames):
        result.tracks.append(step.tracks)
        est = np.array([t.position for t in step.tracks if t.status == TrackStatus.CONFIRMED])
        result.gospa.append(gospa(step.frame.truth_states[:, :2], est.reshape(-1, 2), c, p).total)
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
