"""Run a tracker over the frames of a scenario and summarise the result.

``run_scenario`` is the main job of ``tracker run``: simulate the detections, step a
:class:`~tracker.core.Tracker` built from the scenario's tracker section through every frame, and
collect one row per track per frame plus a summary. ``run_recorded`` does the same with the
detections (and truth) of a recording written by ``tracker simulate``.

Frames and scans: every frame holds one scan per sensor that scans at that frame, in the
scenario's sensor order. Each scan is one ``Tracker.step`` at its time (scans of one frame are
dt = 0 apart), with that sensor's P_D, beta_FD and beta_NT (``Scenario.association_params``).
A frame at which no sensor scans leaves the tracks as they were after the previous scan.
"""

from __future__ import annotations

import copy
import csv
import io
import json
import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from tracker.association.strategy import AssociationParams
from tracker.core import Tracker
from tracker.io import atomic_open_all
from tracker.metrics import duplicate_tracks, gospa, gospa_assignment
from tracker.simulation.frames import Frame, SensorScan
from tracker.simulation.scenario import Scenario
from tracker.simulation.simulate import simulate
from tracker.types import Track, TrackStatus


def build_tracker(scenario: Scenario, strategy: str | None = None, **kwargs: Any) -> Tracker:
    """A Tracker configured from the scenario's tracker section (``strategy`` overrides it).

    Its ``params`` are those of the first sensor; ``run_frames`` sets each scan's sensor's.
    """
    spec = scenario.tracker
    name = strategy or spec.strategy
    return Tracker(
        motion=spec.motion,
        strategy=name,
        strategy_options=spec.strategy_options if name == spec.strategy else None,
        params=scenario.association_params(),
        lifecycle=spec.lifecycle,
        initiation=copy.deepcopy(spec.initiation),  # an initiation may keep per-tracker memory
        start_tracks=spec.start_tracks,
        birth_gate=spec.birth_gate,
        **kwargs,
    )


@dataclass
class RunResult:
    """Tracks of every frame (``tracks[k]`` after frame k) and per-frame scores."""

    scenario: Scenario
    strategy: str
    frames: list[Frame]
    tracks: list[list[Track]]
    gospa: list[float] = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        """Counts of the last frame and scores over all frames (means over frames: None
        without frames).

        Per frame, on the confirmed tracks with the scenario's GOSPA ``c`` and ``p``: false
        tracks and missed targets are those the GOSPA assignment leaves unassigned; duplicate
        tracks are the false tracks within ``c`` (``< c``) of a target the assignment gave to
        another track (:func:`tracker.metrics.duplicate_tracks`).
        """
        last = self.frames[-1] if self.frames else None
        confirmed_last = [t for t in self.tracks[-1] if t.confirmed] if self.tracks else []
        sq_err, n_err = 0.0, 0
        c, p = self.scenario.gospa_c, self.scenario.gospa_p
        false_n: list[int] = []
        missed_n: list[int] = []
        duplicate_n: list[int] = []
        for frame, tracks in zip(self.frames, self.tracks, strict=True):
            est = np.array([t.position for t in tracks if t.confirmed]).reshape(-1, 2)
            truth = frame.truth_states[:, :2]
            pairs = gospa_assignment(truth, est, c=c, p=p)
            if len(pairs):
                d = truth[pairs[:, 0]] - est[pairs[:, 1]]
                sq_err += float(np.sum(d * d))
                n_err += len(pairs)
            false_n.append(len(est) - len(pairs))
            missed_n.append(len(truth) - len(pairs))
            duplicate_n.append(duplicate_tracks(truth, est, c, p))

        def per_frame(counts: list[int]) -> float | None:
            return float(np.mean(counts)) if counts else None

        return {
            "scenario": self.scenario.name,
            "strategy": self.strategy,
            "frames": len(self.frames),
            "truth_objects": int(len(last.truth_ids)) if last is not None else 0,
            "confirmed_tracks": len(confirmed_last),
            "position_rmse": math.sqrt(sq_err / n_err) if n_err else None,
            "matched_track_frames": n_err,
            "mean_gospa": float(np.mean(self.gospa)) if self.gospa else None,
            "tracks_started": int(max((t.id for ts in self.tracks for t in ts), default=-1) + 1),
            "false_tracks_per_frame": per_frame(false_n),
            "missed_targets_per_frame": per_frame(missed_n),
            "duplicate_tracks_per_frame": per_frame(duplicate_n),
        }

    def tracks_csv(self) -> str:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(TRACK_COLUMNS)
        for frame, tracks in zip(self.frames, self.tracks, strict=True):
            w.writerows(track_rows(frame.index, frame.time, tracks))
        return buf.getvalue()

    def write(self, out_dir: str | Path) -> None:
        """Write ``tracks.csv`` and ``summary.json`` into ``out_dir`` (created), atomically.

        Both are written to temporary files and renamed only when both are complete
        (``tracker.io.atomic_open_all``): an error or an interruption while writing leaves
        both previous files as they were.
        """
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        tracks_text = self.tracks_csv()
        summary_text = json.dumps(self.summary(), indent=2) + "\n"
        with atomic_open_all(out / "tracks.csv", out / "summary.json") as (ft, fs):
            ft.write(tracks_text)
            fs.write(summary_text)


#: Columns of ``tracks.csv``: one row per live track per frame.
TRACK_COLUMNS = (
    "frame",
    "time",
    "track_id",
    "status",
    "x",
    "y",
    "vx",
    "vy",
    "var_x",
    "cov_xy",
    "var_y",
    "hits",
    "misses",
    "detection",
)


def track_rows(frame: int, time: float, tracks: list[Track]) -> list[list[Any]]:
    """The ``tracks.csv`` rows (:data:`TRACK_COLUMNS`) of the tracks after one frame.

    Floats in repr precision. Written a frame at a time, the rows can be streamed to a file
    (``tracker.io.atomic_open`` and ``csv.writer``) without keeping the tracks in memory.
    """
    rows = []
    for t in tracks:
        s, P = t.state, t.covariance
        rows.append(
            [
                frame,
                repr(float(time)),
                t.id,
                str(t.status),
                *(repr(float(v)) for v in s),
                repr(float(P[0, 0])),
                repr(float(P[0, 1])),
                repr(float(P[1, 1])),
                t.hits,
                t.misses,
                t.detection,
            ]
        )
    return rows


def step_frame(
    tracker: Tracker, frame: Frame, params: dict[str, AssociationParams]
) -> Iterator[tuple[SensorScan, list[Track]]]:
    """Run one ``Tracker.step`` per sensor scan of ``frame`` (scenario sensor order, dt = 0
    apart), each with its sensor's ``params``; yield every scan with the tracks after it.

    A scan holds at most one detection per target, so sensors that see the same targets are
    processed one after the other. An empty scan is still a step: every track is predicted and
    counts a miss. The scans go to the tracker as arrays (no Detection objects are built).
    """
    for scan in frame.scans:
        yield scan, tracker.step(scan.time, scan, params.get(scan.sensor))


def sensor_params(scenario: Scenario) -> dict[str, AssociationParams]:
    """The association parameters of every sensor's scans, by sensor name."""
    return {s.name: scenario.association_params(s.name) for s in scenario.sensors}


def run_frames(
    scenario: Scenario, frames: list[Frame], strategy: str | None = None, **kwargs: Any
) -> RunResult:
    """Step a tracker built from ``scenario`` through ``frames``, one step per sensor scan."""
    tracker = build_tracker(scenario, strategy, **kwargs)
    params = sensor_params(scenario)
    result = RunResult(scenario, tracker.strategy.name, frames, [])
    for frame in frames:
        tracks = tracker.tracks
        for _scan, after in step_frame(tracker, frame, params):
            tracks = after
        result.tracks.append(tracks)
        est = np.array([t.position for t in tracks if t.status == TrackStatus.CONFIRMED])
        g = gospa(frame.truth_states[:, :2], est.reshape(-1, 2), scenario.gospa_c, scenario.gospa_p)
        result.gospa.append(g.total)
    return result


def run_scenario(
    scenario: Scenario, strategy: str | None = None, seed: int | None = None, **kwargs: Any
) -> RunResult:
    """Simulate ``scenario`` (its seed unless given) and track it."""
    return run_frames(scenario, simulate(scenario, seed), strategy, **kwargs)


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
    from tracker.simulation.recorded import read_recording

    frames = read_recording(scenario, detections, truth)
    return run_frames(scenario, frames, strategy, **kwargs)
