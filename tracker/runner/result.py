"""What ``tracker run`` produces: the tracks of every frame, their summary (``summary.json``)
and their rows (``tracks.csv``, :data:`TRACK_COLUMNS`)."""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from tracker.io import atomic_open_all
from tracker.metrics import duplicate_tracks, gospa_assignment, identity_events
from tracker.simulation.frames import Frame
from tracker.simulation.scenario import Scenario
from tracker.types import Track
from tracker.version import __version__


@dataclass
class RunResult:
    """Tracks of every frame (``tracks[k]`` after frame k) and per-frame scores.

    ``has_truth``: whether the frames carry the truth (a replay without a truth file does not;
    the scores against the truth are then "n/a", None in summary.json). ``seed``: the
    simulation seed (None for a replay). ``options``: the strategy's options.
    """

    scenario: Scenario
    strategy: str
    frames: list[Frame]
    tracks: list[Sequence[Track]]
    gospa: list[float] = field(default_factory=list)
    has_truth: bool = True
    seed: int | None = None
    options: dict[str, Any] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        """What the run did (summary.json; docs/scenarios.md, "tracker run").

        Counts of the last frame, of the whole run, and scores over all frames (means over
        frames; None without frames or without truth). Per frame, on the confirmed tracks with
        the scenario's GOSPA ``c`` and ``p``: false tracks and missed targets are those the
        GOSPA assignment leaves unassigned; duplicate tracks are the false tracks within ``c``
        (``< c``) of a target the assignment gave to another track
        (:func:`tracker.metrics.duplicate_tracks`); ID switches are counted on the GOSPA
        holders of the targets (:func:`tracker.metrics.identity_events`).
        """
        last = self.frames[-1] if self.frames else None
        confirmed_last = [t for t in self.tracks[-1] if t.confirmed] if self.tracks else []
        sq_err, n_err = 0.0, 0
        c, p = self.scenario.gospa_c, self.scenario.gospa_p
        false_n: list[int] = []
        missed_n: list[int] = []
        duplicate_n: list[int] = []
        holder_ids: list[np.ndarray] = []
        for frame, tracks in zip(self.frames, self.tracks, strict=True):
            conf = [t for t in tracks if t.confirmed]
            est = np.array([t.position for t in conf]).reshape(-1, 2)
            truth = frame.truth_states[:, :2]
            pairs = gospa_assignment(truth, est, c=c, p=p)
            if len(pairs):
                d = truth[pairs[:, 0]] - est[pairs[:, 1]]
                sq_err += float(np.sum(d * d))
                n_err += len(pairs)
            false_n.append(len(est) - len(pairs))
            missed_n.append(len(truth) - len(pairs))
            duplicate_n.append(duplicate_tracks(truth, est, c, p))
            ids = np.array([t.id for t in conf], np.int64)
            hold = np.full(len(truth), -1, np.int64)
            if len(pairs):
                hold[pairs[:, 0]] = ids[pairs[:, 1]]
            holder_ids.append(hold)
        scored = self.has_truth and bool(self.frames)

        def per_frame(counts: list[int]) -> float | None:
            return float(np.mean(counts)) if scored else None

        switches = None
        if scored:
            events = identity_events(
                [f.time for f in self.frames], [f.truth_ids for f in self.frames], holder_ids
            )
            switches = int(events.id_switches.sum())
        ever_confirmed = {t.id for ts in self.tracks for t in ts if t.confirmed}
        started = max((t.id for ts in self.tracks for t in ts), default=-1) + 1
        spec = getattr(self.scenario, "tracker", None)
        return {
            "scenario": self.scenario.name,
            "strategy": self.strategy,
            "strategy_options": dict(self.options),
            "seed": self.seed,
            "version": __version__,
            "settings": _settings(self.scenario) if spec is not None else {},
            "frames": len(self.frames),
            "truth": self.has_truth,
            "truth_objects": int(len(last.truth_ids)) if last is not None and scored else None,
            "confirmed_tracks": len(confirmed_last),
            "tracks_confirmed": len(ever_confirmed),
            "tentative_tracks_started": int(started),
            "id_switches": switches,
            "position_rmse": math.sqrt(sq_err / n_err) if scored and n_err else None,
            "matched_track_frames": n_err if scored else None,
            "mean_gospa": float(np.mean(self.gospa)) if scored and self.gospa else None,
            "gospa_c": c,
            "gospa_p": p,
            "false_tracks_per_frame": per_frame(false_n),
            "missed_targets_per_frame": per_frame(missed_n),
            "duplicate_tracks_per_frame": per_frame(duplicate_n),
        }

    def tracks_csv(self) -> str:
        """tracks.csv as text: one row per track per frame (columns ``TRACK_COLUMNS``), in frame
        then id order."""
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


def track_rows(frame: int, time: float, tracks: Sequence[Track]) -> list[list[Any]]:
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


def _settings(scenario: Scenario) -> dict[str, Any]:
    """The tracker's settings of a run, per sensor where they differ (summary.json)."""
    spec = scenario.tracker
    per_sensor = {s.name: scenario.association_params(s.name) for s in scenario.sensors}
    return {
        "gate": spec.gate,
        "birth_gate": spec.birth_gate,
        "start_tracks": spec.start_tracks,
        "p_d": {k: v.p_d for k, v in per_sensor.items()},
        "beta_fd": {k: v.beta_fd for k, v in per_sensor.items()},
        "beta_nt": {k: v.beta_nt for k, v in per_sensor.items()},
        "motion": repr(spec.motion),
        "lifecycle": repr(spec.lifecycle),
        "initiation": repr(spec.initiation),
    }
