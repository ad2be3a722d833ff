"""Track the frames of one run with one strategy and record what the comparison metrics need.

The tracker and the frame loop are those of ``tracker run``
(:func:`tracker.runner.build.build_tracker`, :func:`tracker.runner.loop.track_frames`); where
``tracker run`` keeps the tracks after each frame only, this records every scan of a frame (a
frame with several sensors is several scans), so that every detection that updated a track is
known with its origin label, whichever scan it was in.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from tracker.filters.state import StateLayout
from tracker.runner.build import build_tracker
from tracker.runner.loop import TrackedFrame, track_frames
from tracker.runner.result import metric_axes, positions, tracks_layout
from tracker.simulation.frames import UNKNOWN_ORIGIN, Frame
from tracker.simulation.recorded import truth_layout
from tracker.simulation.scenario import Scenario
from tracker.types import CLUTTER


@dataclass(frozen=True)
class FrameRecord:
    """One frame as the metrics see it.

    track_ids (m,), track_positions (m, s): the confirmed tracks after the frame's last scan,
    their positions along ``axes`` (the axes the truth and the tracker's state have,
    :func:`~tracker.runner.result.metric_axes`: x-y in 2-D, x-y-z in 3-D).
    detection_origins (k,): origin label of every detection of the frame (-1 clutter).
    update_origins (a,), update_tracks (a,): for every detection that updated or started a track
    in any scan of the frame, its origin label and the track's id.
    live_tracks: the ids of the tracks alive after any scan of the frame.
    initial_tracks, initial_targets: the tracks started from the truth at this frame
    (``tracker.initial_tracks``) and their targets; empty at other frames.
    """

    track_ids: NDArray[np.int64]
    track_positions: NDArray[np.float64]
    detection_origins: NDArray[np.int64]
    update_origins: NDArray[np.int64]
    update_tracks: NDArray[np.int64]
    live_tracks: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, np.int64))
    initial_tracks: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, np.int64))
    initial_targets: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, np.int64))
    axes: tuple[str, ...] = ("x", "y")


def _origins(labels: NDArray[np.int64]) -> NDArray[np.int64]:
    """Origin labels with an unknown origin (a recording without them) counted as clutter."""
    return np.where(labels == UNKNOWN_ORIGIN, CLUTTER, labels).astype(np.int64)


def frame_record(step: TrackedFrame, state: StateLayout | None = None) -> FrameRecord:
    """The record of one frame of the frame loop; ``state``: the tracker's state layout
    (default: that of the frame's tracks, else the truth's)."""
    u_origin: list[int] = []
    u_track: list[int] = []
    for scanned in step.scans:
        origins = _origins(scanned.scan.origin)
        for t in scanned.tracks:
            if t.detection >= 0:
                u_origin.append(int(origins[t.detection]))
                u_track.append(t.id)
    live = [t.id for scanned in step.scans for t in scanned.tracks]
    initial = step.frame.initial
    confirmed = [t for t in step.tracks if t.confirmed]
    truth = truth_layout(step.frame)
    axes = metric_axes(truth, state or tracks_layout(step.tracks) or truth)
    return FrameRecord(
        track_ids=np.array([t.id for t in confirmed], np.int64),
        track_positions=positions(confirmed, axes),
        detection_origins=_origins(
            np.concatenate([s.origin for s in step.frame.scans] or [np.zeros(0, np.int64)])
        ),
        update_origins=np.array(u_origin, np.int64),
        update_tracks=np.array(u_track, np.int64),
        live_tracks=np.unique(np.array(live, np.int64)),
        initial_tracks=np.asarray(step.initial_ids, np.int64),
        initial_targets=(
            np.zeros(0, np.int64) if initial is None else np.asarray(initial.target_ids, np.int64)
        ),
        axes=axes,
    )


def track_records(scenario: Scenario, frames: list[Frame], strategy: str) -> list[FrameRecord]:
    """Run a tracker built from ``scenario`` with ``strategy`` (a name or a variant label
    ``NAME:KEY=VALUE,...``, see :func:`~tracker.runner.build.build_tracker`) over ``frames``."""
    tracker = build_tracker(scenario, strategy)
    state = getattr(getattr(tracker, "motion", None), "state", None)
    return [frame_record(step, state) for step in track_frames(tracker, scenario, frames)]
