"""The scan engine: :class:`Tracker` (tracker.py), the steps of one scan it runs (steps.py),
its pluggable lifecycle parts (protocols.py), the checks of its arguments (checks.py) and what
a scan decided (decision.py). docs/architecture.md, "One scan", reads alongside."""

from tracker.core.decision import (
    CONFIRMED_HIT,
    STARTED,
    TENTATIVE_HIT,
    UNUSED,
    ScanDecision,
    scan_decision,
)
from tracker.core.protocols import Initiation, StartTracks, TrackLogic
from tracker.core.steps import (
    check_finite,
    check_scan_time,
    initiate_tracks,
    predict_tracks,
    prepare_scan,
    update_pairs,
    update_rows,
)
from tracker.core.tracker import Tracker

__all__ = [
    "CONFIRMED_HIT",
    "STARTED",
    "TENTATIVE_HIT",
    "UNUSED",
    "Initiation",
    "ScanDecision",
    "StartTracks",
    "TrackLogic",
    "Tracker",
    "check_finite",
    "check_scan_time",
    "initiate_tracks",
    "predict_tracks",
    "prepare_scan",
    "scan_decision",
    "update_pairs",
    "update_rows",
]
