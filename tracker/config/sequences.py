"""The configuration of ``tracker track``: how a directory of recorded detection sequences (one
file per sequence, KITTI's layout) becomes scans, and the tracker that tracks them.

    name: kitti_pointrcnn_car
    detections:
      format: ab3dmot            # ab3dmot (comma separated PointRCNN boxes), kitti, or
                                 # motchallenge (image boxes tracked by their centres, px)
      type: Car                  # the boxes of this class only (KITTI's formats)
      dt: 0.1                    # s between frames
      min_score: null            # boxes below are dropped before tracking (null: none)
      noise: {R: [[0.1, 0], [0, 0.2]]}   # bird's-eye (x, z) covariance of a box centre, m^2
      score_model: {logistic: {slope: 0.9, intercept: -3.0}}   # optional (docs/lifecycle.md)
    output:
      report: updated            # confirmed tracks updated in the frame, or every confirmed
      from_birth: false          # true: a confirmed track also from its first detection on
      fill_gaps: false           # true: also its predictions between two of its detections
    tracker: {...}               # the scenario file's tracker section (docs/scenarios.md)

A box becomes a 2-D position detection (H1) of its bird's-eye centre: the camera frame's x
(right) and z (forward) are the state's x and y; everything else of the box (its type, 2-D box,
height / width / length, camera y, heading, observation angle, score) travels as the detection's
attributes and score, and comes back on the track that takes it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from tracker.association.params import AssociationParams
from tracker.config.lifecycle import parse_lifecycle
from tracker.config.score_model import parse_score_model
from tracker.config.tracker_section import (
    TrackerSpec,
    parse_tracker,
    per_sensor,
    tracker_state,
)
from tracker.lifecycle.confidence import ScoreModel
from tracker.nodes import Node
from tracker.yamlio import load_yaml

FORMATS = ("ab3dmot", "kitti", "motchallenge")
REPORTS = ("updated", "confirmed")
TOP_KEYS = ("name", "description", "detections", "output", "tracker")
#: The sensor name of the detections (``tracker.p_d`` etc. may be given per this name).
SENSOR = "detector"


@dataclass(frozen=True)
class SequenceConfig:
    """A validated ``tracker track`` configuration (module docstring)."""

    name: str
    format: Literal["ab3dmot", "kitti", "motchallenge"]
    type: str
    dt: float
    min_score: float | None
    R: NDArray[np.float64]
    score_model: ScoreModel | None
    report: Literal["updated", "confirmed"]
    from_birth: bool
    fill_gaps: bool
    tracker: TrackerSpec
    params: AssociationParams
    source: str


def _required(spec_value: object, node: Node, key: str) -> float:
    value = per_sensor(spec_value, SENSOR)  # type: ignore[arg-type]
    if value is None:
        raise node.error(f"give tracker.{key}: recorded detections have no region to derive it")
    return float(value)


def parse_sequence_config(data: Any, marks: dict, file: str) -> SequenceConfig:
    """The configuration of a parsed YAML document (ScenarioError with file:line)."""
    root = Node(data, (), marks, file).mapping(
        ("name", "description", "detections", "output", "tracker")
    )
    det = root.child("detections").mapping(
        ("format", "type", "dt", "min_score", "noise", "score_model")
    )
    noise = det.child("noise").mapping(("R",))
    out = root.child("output", {}).mapping(("report", "from_birth", "fill_gaps"))
    min_score = det.child("min_score", None)
    tracker_node = root.child("tracker", {})
    spec = parse_tracker(tracker_node, [SENSOR])
    params = AssociationParams(
        p_d=_required(spec.p_d, tracker_node, "p_d"),
        beta_fd=_required(spec.beta_fd, tracker_node, "beta_fd"),
        beta_nt=_required(spec.beta_nt, tracker_node, "beta_nt"),
        gate_probability=spec.gate,
    )
    lifecycle = parse_lifecycle(
        tracker_node.child("lifecycle", {}), params, tracker_state(spec.motion).position
    )
    score_model = parse_score_model(det.child("score_model", None))
    if spec.score_model is not None:
        if score_model is not None:
            raise tracker_node.error(
                "give the score model once: detections.score_model or tracker.score_model",
                "score_model",
            )
        score_model = spec.score_model
    report = out.child("report", "updated").string(REPORTS)
    fill_gaps = out.child("fill_gaps", False).boolean()
    if fill_gaps and report != "updated":
        raise out.error("fill_gaps needs report: updated (report: confirmed writes every frame)")
    if score_model is None and getattr(lifecycle, "confirm_evidence", None) is not None:
        raise tracker_node.child("lifecycle").error(
            "confirm_evidence needs detections.score_model", "confirm_evidence"
        )
    return SequenceConfig(
        name=root.child("name", Path(file).stem).string(),
        format=det.child("format", "ab3dmot").string(FORMATS),  # type: ignore[arg-type]
        type=det.child("type", "Car").string(),
        dt=det.child("dt", 0.1).number(0.0, low_open=True),
        min_score=None if min_score.value is None else min_score.number(),
        R=noise.child("R").covariance(2),
        score_model=score_model,
        report=report,  # type: ignore[arg-type]
        from_birth=out.child("from_birth", False).boolean(),
        fill_gaps=fill_gaps,
        tracker=replace(spec, lifecycle=lifecycle),
        params=params,
        source=file,
    )


def load_sequence_config(path: str | Path) -> SequenceConfig:
    """Load and validate a ``tracker track`` configuration file."""
    data, marks = load_yaml(path)
    return parse_sequence_config(data, marks, str(path))
