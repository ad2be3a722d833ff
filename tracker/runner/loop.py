"""The one frame loop of ``tracker run`` and ``tracker compare``: a tracker stepped through a
scenario's frames, one ``Tracker.step`` per sensor scan.

Every frame holds one scan per sensor that scans at that frame, in the scenario's sensor order.
Each scan is one step at its time (scans of one frame are dt = 0 apart) with that sensor's P_D,
beta_FD and beta_NT (``Scenario.association_params``). A scan holds at most one detection per
target, so sensors that see the same targets are processed one after the other. An empty scan is
still a step: every track is predicted and counts a miss. A frame at which no sensor scans leaves
the tracks as they were after the previous scan. The scans go to the tracker as arrays (no
Detection objects are built).

The loop yields, per frame, every scan with the tracks after it (what the comparison needs to
know which detection, of which origin, updated which track) and the tracks after the frame
(what ``tracker run`` keeps for ``tracks.csv``).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass

from tracker.association.strategy import AssociationParams
from tracker.core import Tracker
from tracker.simulation.frames import Frame, SensorScan
from tracker.simulation.scenario import Scenario
from tracker.types import Track


@dataclass(frozen=True)
class TrackedScan:
    """One sensor scan and the live tracks right after its step."""

    scan: SensorScan
    tracks: Sequence[Track]


@dataclass(frozen=True)
class TrackedFrame:
    """One frame: its scans, each with the tracks after it, and the tracks after the frame
    (after its last scan; those of the previous frame when no sensor scans)."""

    frame: Frame
    scans: tuple[TrackedScan, ...]
    tracks: Sequence[Track]


def sensor_params(scenario: Scenario) -> dict[str, AssociationParams]:
    """The association parameters of every sensor's scans, by sensor name."""
    return {s.name: scenario.association_params(s.name) for s in scenario.sensors}


def track_frames(
    tracker: Tracker, scenario: Scenario, frames: Iterable[Frame]
) -> Iterator[TrackedFrame]:
    """Step ``tracker`` through ``frames`` (see the module docstring), one frame at a time."""
    params = sensor_params(scenario)
    for frame in frames:
        scans = tuple(
            TrackedScan(scan, tracker.step(scan.time, scan, params.get(scan.sensor)))
            for scan in frame.scans
        )
        yield TrackedFrame(frame, scans, scans[-1].tracks if scans else tracker.tracks)
