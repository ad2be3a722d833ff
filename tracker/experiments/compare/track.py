"""Track the frames of one run with one strategy and record what the comparison metrics need.

Unlike :func:`tracker.runner.run_frames`, which keeps the tracks after each frame only, this
records every scan of a frame (a frame with several sensors is several scans, see
:func:`tracker.runner.step_frame`), so that every detection that updated a track is known
with its origin label, whichever scan it was in.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from tracker.core import Tracker
from tracker.experiments.compare.variants import variant_of
from tracker.runner import build_tracker, sensor_params, step_frame
from tracker.simulation.frames import UNKNOWN_ORIGIN, Frame
from tracker.simulation.scenario import Scenario
from tracker.types import CLUTTER


@dataclass(frozen=True)
class FrameRecord:
    """One frame as the metrics see it.

    track_ids (m,), track_positions (m, 2): the confirmed tracks after the frame's last scan.
    detection_origins (k,): origin label of every detection of the frame (-1 clutter).
    update_origins (a,), update_tracks (a,): for every detection that updated or started a track
    in any scan of the frame, its origin label and the track's id.
    """

    track_ids: NDArray[np.int64]
    track_positions: NDArray[np.float64]
    detection_origins: NDArray[np.int64]
    update_origins: NDArray[np.int64]
    update_tracks: NDArray[np.int64]


def _origins(labels: NDArray[np.int64]) -> NDArray[np.int64]:
    """Origin labels with an unknown origin (a recording without them) counted as clutter."""
    return np.where(labels == UNKNOWN_ORIGIN, CLUTTER, labels).astype(np.int64)


def variant_tracker(scenario: Scenario, label: str) -> Tracker:
    """The tracker of ``scenario`` with the strategy variant ``label`` (``NAME`` or
    ``NAME:KEY=VALUE,...``): its options are added to the scenario's ``tracker.options`` when
    the scenario's strategy is NAME, and replace them otherwise."""
    v = variant_of(label)
    if not v.options:
        return build_tracker(scenario, v.name)
    spec = scenario.tracker
    base = dict(spec.strategy_options) if spec.strategy == v.name else {}
    spec = replace(spec, strategy=v.name, strategy_options={**base, **dict(v.options)})
    return build_tracker(replace(scenario, tracker=spec))


def track_records(scenario: Scenario, frames: list[Frame], strategy: str) -> list[FrameRecord]:
    """Run a tracker built from ``scenario`` with ``strategy`` (a name or a variant label,
    see :func:`variant_tracker`) over ``frames``."""
    tracker = variant_tracker(scenario, strategy)
    params = sensor_params(scenario)
    records = []
    for frame in frames:
        u_origin: list[int] = []
        u_track: list[int] = []
        tracks = tracker.tracks
        for scan, tracks in step_frame(tracker, frame, params):
            origins = _origins(scan.origin)
            for t in tracks:
                if t.detection >= 0:
                    u_origin.append(int(origins[t.detection]))
                    u_track.append(t.id)
        confirmed = [t for t in tracks if t.confirmed]
        records.append(
            FrameRecord(
                track_ids=np.array([t.id for t in confirmed], np.int64),
                track_positions=np.array([t.position for t in confirmed], float).reshape(-1, 2),
                detection_origins=_origins(
                    np.concatenate([s.origin for s in frame.scans] or [np.zeros(0, np.int64)])
                ),
                update_origins=np.array(u_origin, np.int64),
                update_tracks=np.array(u_track, np.int64),
            )
        )
    return records
