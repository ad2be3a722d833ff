"""Trackers over a scenario's frames: the one builder and frame loop of ``tracker run`` and
``tracker compare``, and the outputs of ``tracker run``.

==========  ======================================================================
variants    strategy labels ``NAME`` or ``NAME:KEY=VALUE,...``, checked against the registry
build       ``build_tracker``: a Tracker from a scenario and an optional strategy label
loop        ``track_frames``: the frame loop, one step per sensor scan, every scan yielded
result      ``RunResult``: the tracks of every frame, ``summary.json``, ``tracks.csv``
run         ``run_frames``, ``run_scenario``, ``run_recorded``: the job of ``tracker run``
==========  ======================================================================

See docs/architecture.md. This package imports nothing from :mod:`tracker.experiments`, which
builds on it.
"""

from tracker.runner.build import build_tracker
from tracker.runner.loop import TrackedFrame, TrackedScan, sensor_params, track_frames
from tracker.runner.result import TRACK_COLUMNS, RunResult, track_rows
from tracker.runner.run import run_frames, run_recorded, run_scenario

__all__ = [
    "TRACK_COLUMNS",
    "RunResult",
    "TrackedFrame",
    "TrackedScan",
    "build_tracker",
    "run_frames",
    "run_recorded",
    "run_scenario",
    "sensor_params",
    "track_frames",
    "track_rows",
]
