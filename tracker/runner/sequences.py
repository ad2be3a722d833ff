"""``tracker track``: a tracker over a directory of recorded detection sequences, one file per
sequence (KITTI's layout), with results written in KITTI's tracking format.

Every frame 0 .. the sequence's last is one scan at ``frame * dt`` (a frame without boxes is an
empty scan: the tracks are predicted and miss). A box of the configured type (and score at
least ``min_score``) is a detection of its bird's-eye centre (:mod:`tracker.config.sequences`)
with the box's other fields as attributes. A result box is a confirmed track (updated in the
frame, with ``report: updated``): its centre from the track's state, the rest of the box from
the detection it last took, its score that detection's.
"""

from __future__ import annotations

import time as clock
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tracker.config.sequences import SequenceConfig
from tracker.core import Tracker
from tracker.errors import InputError
from tracker.filters.measurement import H1, MeasurementModel
from tracker.formats.kitti import (
    KittiBoxes,
    read_ab3dmot_detections,
    read_kitti_tracking,
    write_kitti_tracking,
)
from tracker.runner.build import tracker_from_spec
from tracker.trackset import TENTATIVE

#: The attributes of a detection of a box: the fields that are not its bird's-eye centre.
BOX_FIELDS = ("type", "box2d", "hwl", "y", "rot_y", "alpha", "truncated", "occluded")


def read_sequence(config: SequenceConfig, path: Path) -> KittiBoxes:
    """The boxes of one sequence file in the configured format, of the configured type and at
    least ``min_score``."""
    boxes = (read_ab3dmot_detections if config.format == "ab3dmot" else read_kitti_tracking)(path)
    keep = boxes.type == config.type
    if config.min_score is not None:
        keep &= ~(boxes.score < config.min_score)  # a box without a score (nan) is kept
    return boxes.take(np.flatnonzero(keep))


@dataclass(frozen=True)
class BoxScan:
    """One frame's boxes as an array scan (:class:`tracker.scan.ArrayScan`): bird's-eye
    centres ``z (m, 2)`` with the configured ``R``, their scores and attributes."""

    model: MeasurementModel
    z: NDArray[np.float64]
    R: NDArray[np.float64]
    score: NDArray[np.float64]
    attributes: tuple[dict[str, Any], ...]


def frame_scans(boxes: KittiBoxes, config: SequenceConfig) -> Iterator[tuple[int, BoxScan]]:
    """(frame, its scan) for every frame 0 .. the last frame with a box."""
    groups = boxes.frame_groups()
    last = max(groups, default=-1)
    empty = np.zeros(0, np.intp)
    for frame in range(last + 1):
        rows = groups.get(frame, empty)
        z = boxes.xyz[rows][:, [0, 2]]
        R = np.broadcast_to(config.R, (rows.size, 2, 2))
        yield frame, BoxScan(H1, z, R, boxes.score[rows], _attributes(boxes, rows))


def _attributes(boxes: KittiBoxes, rows: NDArray[np.intp]) -> tuple[dict[str, Any], ...]:
    """The box fields other than the bird's-eye centre (:data:`BOX_FIELDS`) of ``rows``."""
    columns = {
        "type": boxes.type[rows].tolist(),
        "box2d": boxes.box2d[rows].tolist(),
        "hwl": boxes.hwl[rows].tolist(),
        "y": boxes.xyz[rows, 1].tolist(),
        "rot_y": boxes.rot_y[rows].tolist(),
        "alpha": boxes.alpha[rows].tolist(),
        "truncated": boxes.truncated[rows].tolist(),
        "occluded": boxes.occluded[rows].tolist(),
    }
    return tuple(
        dict(zip(BOX_FIELDS, values, strict=True)) for values in zip(*columns.values(), strict=True)
    )


@dataclass(frozen=True)
class SequenceResult:
    """The result boxes of one sequence and how long its tracking took."""

    boxes: KittiBoxes
    frames: int
    seconds: float


def track_sequence(tracker: Tracker, boxes: KittiBoxes, config: SequenceConfig) -> SequenceResult:
    """Track one sequence from a fresh ``tracker`` (reset first); its result boxes. With
    ``config.from_birth`` the frames of a track before its confirmation are kept too, and
    written only if it is confirmed later (a delayed decision: the files are written at the
    end)."""
    tracker.reset()
    parts: list[_Reported] = []
    confirmed: list[NDArray[np.int64]] = []
    frames = 0
    start = clock.perf_counter()
    for frame, scan in frame_scans(boxes, config):
        tracks = tracker.step(frame * config.dt, scan)
        frames += 1
        shown = tracks.confirmed_mask
        confirmed.append(tracks.ids[shown])
        if config.from_birth:
            shown = shown | (tracks.statuses == TENTATIVE)
        keep = shown & (tracks.attributes != None)  # noqa: E711 (elementwise)
        if config.report == "updated":
            keep &= tracks.detections >= 0
        if keep.any():
            parts.append(
                _Reported(
                    frame,
                    tracks.ids[keep],
                    tracks.positions[keep],
                    tracks.attributes[keep],
                    tracks.detection_scores[keep],
                )
            )
    if config.from_birth:
        parts = _of_tracks(parts, np.concatenate([np.zeros(0, np.int64), *confirmed]))
    seconds = clock.perf_counter() - start
    return SequenceResult(_result_boxes(parts), frames, seconds)


def _of_tracks(parts: Sequence[_Reported], ids: NDArray[np.int64]) -> list[_Reported]:
    """The rows of ``parts`` whose track id is one of ``ids``."""
    out = []
    for p in parts:
        k = np.isin(p.ids, ids)
        if k.any():
            out.append(_Reported(p.frame, p.ids[k], p.positions[k], p.attributes[k], p.scores[k]))
    return out


@dataclass(frozen=True)
class _Reported:
    """The reported tracks of one frame: ids, bird's-eye positions, attributes, scores."""

    frame: int
    ids: NDArray[np.int64]
    positions: NDArray[np.float64]
    attributes: NDArray[np.object_]
    scores: NDArray[np.float64]


def _result_boxes(parts: Sequence[_Reported]) -> KittiBoxes:
    """The result boxes of every reported track: its centre, the rest from its attributes."""
    if not parts:
        return KittiBoxes.empty()
    attrs = [a for p in parts for a in p.attributes.tolist()]

    def column(key: str) -> NDArray[Any]:
        return np.array([a[key] for a in attrs])

    centre = np.concatenate([p.positions for p in parts])
    return KittiBoxes(
        frame=np.concatenate([np.full(p.ids.size, p.frame, np.int64) for p in parts]),
        track_id=np.concatenate([p.ids for p in parts]),
        type=column("type"),
        box2d=column("box2d"),
        hwl=column("hwl"),
        xyz=np.stack([centre[:, 0], column("y"), centre[:, 1]], axis=1),
        rot_y=column("rot_y"),
        alpha=column("alpha"),
        truncated=column("truncated"),
        occluded=column("occluded"),
        score=np.concatenate([p.scores for p in parts]),
    )


def build_sequence_tracker(config: SequenceConfig, strategy: str | None = None) -> Tracker:
    """The configuration's tracker (``strategy``: a name or variant label overriding its
    strategy, as for ``tracker run``)."""
    return tracker_from_spec(
        config.tracker, config.params, strategy, score_model=config.score_model
    )


def sequence_files(directory: Path, names: Sequence[str] | None = None) -> list[Path]:
    """The sequence files ``NNNN.txt`` of ``directory`` (all, in name order, or ``names``)."""
    if not directory.is_dir():
        raise InputError("not a directory", str(directory))
    if names is None:
        files = sorted(p for p in directory.glob("*.txt") if p.is_file())
        if not files:
            raise InputError("has no sequence files (*.txt)", str(directory))
        return files
    files = [directory / (n if n.endswith(".txt") else f"{n}.txt") for n in names]
    for f in files:
        if not f.is_file():
            raise InputError("no such sequence file", str(f))
    return files


def track_directory(
    tracker: Tracker,
    config: SequenceConfig,
    directory: str | Path,
    out: str | Path,
    names: Sequence[str] | None = None,
) -> dict[str, SequenceResult]:
    """Track every sequence of ``directory`` (or ``names``) and write ``out/data/NNNN.txt``
    (all files together, atomically); the results by sequence name."""
    results = {}
    for path in sequence_files(Path(directory), names):
        results[path.stem] = track_sequence(tracker, read_sequence(config, path), config)
    write_kitti_tracking(out, {name: r.boxes for name, r in results.items()})
    return results
