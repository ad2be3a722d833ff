"""The one frame loop of ``tracker run`` and ``tracker compare``: a tracker stepped through a
scenario's frames, one ``Tracker.step`` per sensor scan.

Every frame holds one scan per sensor that scans at that frame, in the scenario's sensor order.
Each scan is one step at its time (scans of one frame are dt = 0 apart) with that sensor's P_D,
beta_FD and beta_NT (``Scenario.association_params``). A scan holds at most one detection per
target, so sensors that see the same targets are processed one after the other. An empty scan is
still a step: every track is predicted and counts a miss. A frame at which no sensor scans leaves
the tracks as they were after the previous scan. The scans go to the tracker as arrays (no
Detection objects are built), except a scan that mixes models (a sensor with ``partial``),
which goes as its detections. A first frame with initial tracks (``tracker.initial_tracks``)
starts them as confirmed tracks (``Tracker.start_confirmed``) before its scans.

The loop yields, per frame, every scan with the tracks after it (what the comparison needs to
know which detection, of which origin, updated which track) and the tracks after the frame
(what ``tracker run`` keeps for ``tracks.csv``).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from tracker.association.strategy import AssociationParams
from tracker.core import Tracker
from tracker.errors import InputError
from tracker.simulation.frames import AnyScan, Frame, MixedScan, SensorScan
from tracker.simulation.scenario import Scenario
from tracker.types import Detection, Track


@dataclass(frozen=True)
class TrackedScan:
    """One sensor scan and the live tracks right after its step."""

    scan: AnyScan
    tracks: Sequence[Track]


@dataclass(frozen=True)
class TrackedFrame:
    """One frame: its scans, each with the tracks after it, and the tracks after the frame
    (after its last scan; those of the previous frame when no sensor scans). ``initial_ids``:
    the ids of the tracks started at this frame from ``frame.initial`` (aligned with its
    ``target_ids``; empty at other frames)."""

    frame: Frame
    scans: tuple[TrackedScan, ...]
    tracks: Sequence[Track]
    initial_ids: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, np.int64))


def sensor_params(scenario: Scenario) -> dict[str, AssociationParams]:
    """The association parameters of every sensor's scans, by sensor name."""
    return {s.name: scenario.association_params(s.name) for s in scenario.sensors}


def track_frames(
    tracker: Tracker, scenario: Scenario, frames: Iterable[Frame]
) -> Iterator[TrackedFrame]:
    """Step ``tracker`` through ``frames`` (see the module docstring), one frame at a time."""
    params = sensor_params(scenario)
    for frame in frames:
        initial_ids = np.zeros(0, np.int64)
        if frame.initial is not None:
            initial_ids = tracker.start_confirmed(frame.time, frame.initial.x, frame.initial.P)
        scans = tuple(
            TrackedScan(scan, _step(tracker, scan, params.get(scan.sensor))) for scan in frame.scans
        )
        tracks = scans[-1].tracks if scans else tracker.tracks
        yield TrackedFrame(frame, scans, tracks, initial_ids)


#: The scenario keys of the parameters a step's error may name (the library names its own
#: arguments: AssociationParams' p_d, beta_fd, beta_nt, gate_probability).
SCENARIO_KEYS = {
    "p_d": "tracker.p_d",
    "beta_fd": "tracker.beta_fd",
    "beta_nt": "tracker.beta_nt",
    "gate_probability": "tracker.gate",
}


def _step(tracker: Tracker, scan: AnyScan, params: AssociationParams | None) -> Sequence[Track]:
    """One step; an error that names a parameter is placed at its scenario key, with the scan."""
    try:
        return tracker.step(scan.time, _scan_input(scan), params, getattr(scan, "pose", None))
    except InputError as exc:
        if exc.where not in SCENARIO_KEYS:
            raise
        detail = f"{exc.detail} (the scan of sensor {scan.sensor!r} at t = {scan.time:g} s)"
        raise exc.relocated(SCENARIO_KEYS[exc.where], detail) from None


def _scan_input(scan: AnyScan) -> SensorScan | Sequence[Detection]:
    """What ``Tracker.step`` takes for a scan: the arrays of one model, or the detections of a
    scan that mixes models."""
    return scan.detections if isinstance(scan, MixedScan) else scan
