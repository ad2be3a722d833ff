"""What ``tracker run`` produces: the tracks of every frame, their summary (``summary.json``)
and their rows (``tracks.csv``, :data:`TRACK_COLUMNS`)."""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from tracker.io import atomic_open_all
from tracker.metrics import duplicate_tracks, gospa_assignment
from tracker.simulation.frames import Frame
from tracker.simulation.scenario import Scenario
from tracker.types import Track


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
