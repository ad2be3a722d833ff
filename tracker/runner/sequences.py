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
from tracker.formats.motchallenge import MotBoxes, write_motchallenge_results
from tracker.runner.build import tracker_from_spec
from tracker.runner.mot_sequences import (
    mot_frame_scans,
    mot_result_boxes,
    mot_sequence_files,
    read_mot_sequence,
)
from tracker.trackset import TENTATIVE, TrackList

#: The attributes of a detection of a box: the fields that are not its bird's-eye centre.
BOX_FIELDS = ("type", "box2d", "hwl", "y", "rot_y", "alpha", "truncated", "occluded")


def read_sequence(config: SequenceConfig, path: Path) -> KittiBoxes | MotBoxes:
    """The boxes of one sequence file in the configured format, of the configured type (KITTI's
    formats) and at least ``min_score``."""
    if config.format == "motchallenge":
        return read_mot_sequence(path, config.min_score)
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


def frame_scans(
    boxes: KittiBoxes | MotBoxes, config: SequenceConfig
) -> Iterator[tuple[int, BoxScan]]:
    """(frame, its scan) for every frame 0 (MOTChallenge: 1) .. the last frame with a box."""
    if isinstance(boxes, MotBoxes):
        yield from mot_frame_scans(boxes, config.R, BoxScan)
        return
    groups = boxes.frame_groups()
    last = max(groups, default=-1)
    # the boxes frame by frame (each frame's in file order), so that a frame's are one slice
    # of arrays made once for the whole sequence
    order = np.concatenate(list(groups.values())) if groups else np.zeros(0, np.intp)
    bev = boxes.xyz[order][:, [0, 2]]
    score = boxes.score[order]
    attributes = _attributes(boxes, order)
    bounds = np.cumsum([0] + [g.size for g in groups.values()]).tolist()
    span = {frame: (bounds[i], bounds[i + 1]) for i, frame in enumerate(groups)}
    # every frame's R: the first rows of one broadcast of the configured R (made once)
    R_all = np.broadcast_to(config.R, (max((g.size for g in groups.values()), default=0), 2, 2))
    for frame in range(last + 1):
        lo, hi = span.get(frame, (0, 0))
        yield frame, BoxScan(H1, bev[lo:hi], R_all[: hi - lo], score[lo:hi], attributes[lo:hi])


def _attributes(boxes: KittiBoxes, rows: NDArray[np.intp]) -> tuple[dict[str, Any], ...]:
    """The box fields other than the bird's-eye centre (:data:`BOX_FIELDS`) of ``rows``."""
    columns = (
        boxes.type[rows].tolist(),
        boxes.box2d[rows].tolist(),
        boxes.hwl[rows].tolist(),
        boxes.xyz[rows, 1].tolist(),
        boxes.rot_y[rows].tolist(),
        boxes.alpha[rows].tolist(),
        boxes.truncated[rows].tolist(),
        boxes.occluded[rows].tolist(),
    )
    # a dict display per box (a third of dict(zip(BOX_FIELDS, ...))'s time), in BOX_FIELDS order
    return tuple(
        {
            "type": kind,
            "box2d": box2d,
            "hwl": hwl,
            "y": y,
            "rot_y": rot_y,
            "alpha": alpha,
            "truncated": truncated,
            "occluded": occluded,
        }
        for kind, box2d, hwl, y, rot_y, alpha, truncated, occluded in zip(*columns, strict=True)
    )


@dataclass(frozen=True)
class SequenceResult:
    """The result boxes of one sequence and how long its tracking took."""

    boxes: KittiBoxes | MotBoxes
    frames: int
    seconds: float


def track_sequence(
    tracker: Tracker, boxes: KittiBoxes | MotBoxes, config: SequenceConfig
) -> SequenceResult:
    """Track one sequence from a fresh ``tracker`` (reset first); its result boxes.

    Two delayed decisions (the files are written at the end) are the configuration's:
    ``from_birth`` keeps the frames of a track before its confirmation and writes them if it
    is confirmed later; ``fill_gaps`` keeps a track's frames without a detection (its
    predicted position) and writes them if it takes a detection later.
    """
    tracker.reset()
    parts: list[_Reported] = []
    confirmed: list[NDArray[np.int64]] = [np.zeros(0, np.int64)]
    frames = 0
    start = clock.perf_counter()
    for frame, scan in frame_scans(boxes, config):
        tracks = tracker.step(frame * config.dt, scan)
        frames += 1
        confirmed_now = tracks.confirmed_mask
        if config.from_birth:
            confirmed.append(tracks.ids[confirmed_now])
        keep = _shown(tracks, config, confirmed_now)
        n_kept = np.count_nonzero(keep)
        if n_kept:
            # every track shown (the common case): the returned arrays themselves, which no
            # later scan writes into
            shown = slice(None) if n_kept == keep.size else keep
            parts.append(
                _Reported(
                    frame,
                    tracks.ids[shown],
                    tracks.positions[shown],
                    tracks.attributes[shown],
                    tracks.detection_scores[shown],
                    tracks.detections[shown] >= 0,
                )
            )
    ever_confirmed = np.concatenate(confirmed) if config.from_birth else None
    rows = _written(_joined(parts), ever_confirmed, config.fill_gaps) if parts else None
    seconds = clock.perf_counter() - start
    if isinstance(boxes, MotBoxes):
        return SequenceResult(_mot_result(rows), frames, seconds)
    return SequenceResult(_result_boxes(rows), frames, seconds)


def _shown(
    tracks: TrackList, config: SequenceConfig, confirmed: NDArray[np.bool_]
) -> NDArray[np.bool_]:
    """The tracks of a frame that may be written: the confirmed ones (and the tentative ones,
    ``from_birth``) that have a detection's box; with ``report: updated`` only those updated
    in the frame, unless ``fill_gaps`` keeps the others for :func:`_written` to decide.
    ``confirmed``: the tracks' confirmed mask."""
    shown = confirmed
    if config.from_birth:
        shown = shown | (tracks.statuses == TENTATIVE)
    keep = shown & (tracks.attributes != None)  # noqa: E711 (elementwise)
    if config.report == "updated" and not config.fill_gaps:
        keep &= tracks.detections >= 0
    return keep


@dataclass(frozen=True)
class _Reported:
    """The reported tracks of one frame: ids, bird's-eye positions, attributes, scores, and
    whether each took a detection in the frame."""

    frame: int
    ids: NDArray[np.int64]
    positions: NDArray[np.float64]
    attributes: NDArray[np.object_]
    scores: NDArray[np.float64]
    updated: NDArray[np.bool_]


@dataclass(frozen=True)
class _Rows:
    """The reported rows of every frame of a sequence, one after the other (a frame's in its
    order): each row's frame and the columns of :class:`_Reported`."""

    frame: NDArray[np.int64]
    ids: NDArray[np.int64]
    positions: NDArray[np.float64]
    attributes: NDArray[np.object_]
    scores: NDArray[np.float64]
    updated: NDArray[np.bool_]

    def take(self, rows: NDArray[np.bool_]) -> _Rows:
        """The rows ``rows`` (a mask)."""
        return _Rows(
            self.frame[rows],
            self.ids[rows],
            self.positions[rows],
            self.attributes[rows],
            self.scores[rows],
            self.updated[rows],
        )


def _joined(parts: Sequence[_Reported]) -> _Rows:
    """The rows of ``parts`` (at least one frame's) in one set of columns, frame by frame."""
    sizes = [p.ids.size for p in parts]
    return _Rows(
        np.repeat(np.array([p.frame for p in parts], np.int64), sizes),
        np.concatenate([p.ids for p in parts]),
        np.concatenate([p.positions for p in parts]),
        np.concatenate([p.attributes for p in parts]),
        np.concatenate([p.scores for p in parts]),
        np.concatenate([p.updated for p in parts]),
    )


def _written(rows: _Rows, confirmed: NDArray[np.int64] | None, fill_gaps: bool) -> _Rows:
    """The rows to write: of a track among ``confirmed`` (None: every track), and with
    ``fill_gaps`` a row without a detection only before its track's last detection."""
    if confirmed is None and not fill_gaps:
        return rows
    ids = rows.ids
    keep = np.ones(ids.size, dtype=bool) if confirmed is None else np.isin(ids, confirmed)
    if fill_gaps:
        frame, updated = rows.frame, rows.updated
        track, row_track = np.unique(ids, return_inverse=True)
        last = np.full(track.size, -1, np.int64)
        np.maximum.at(last, row_track[updated], frame[updated])
        keep &= frame <= last[row_track]
    return rows.take(keep)


def _result_boxes(rows: _Rows | None) -> KittiBoxes:
    """The result boxes of every reported row (None: none): its centre, the rest from its
    attributes."""
    if rows is None or not rows.ids.size:
        return KittiBoxes.empty()
    attrs = rows.attributes.tolist()

    def column(key: str) -> NDArray[Any]:
        return np.array([a[key] for a in attrs])

    centre = rows.positions
    return KittiBoxes(
        frame=rows.frame,
        track_id=rows.ids,
        type=column("type"),
        box2d=column("box2d"),
        hwl=column("hwl"),
        xyz=np.stack([centre[:, 0], column("y"), centre[:, 1]], axis=1),
        rot_y=column("rot_y"),
        alpha=column("alpha"),
        truncated=column("truncated"),
        occluded=column("occluded"),
        score=rows.scores,
    )


def _mot_result(rows: _Rows | None) -> MotBoxes:
    """The MOTChallenge result boxes of every reported row (None: none;
    :mod:`.mot_sequences`)."""
    if rows is None or not rows.ids.size:
        return MotBoxes.empty()
    return mot_result_boxes(
        rows.frame, rows.ids, rows.positions, rows.attributes.tolist(), rows.scores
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
    """Track every sequence of ``directory`` (or ``names``) and write ``out/data/NAME.txt``
    in the format's results layout (all files together, atomically); the results by name."""
    directory = Path(directory)
    if not directory.is_dir():
        raise InputError("not a directory", str(directory))
    if config.format == "motchallenge":
        files = mot_sequence_files(directory, names)
    else:
        files = {p.stem: p for p in sequence_files(directory, names)}
    results = {
        name: track_sequence(tracker, read_sequence(config, path), config)
        for name, path in files.items()
    }
    found = {name: r.boxes for name, r in results.items()}
    if config.format == "motchallenge":
        write_motchallenge_results(Path(out) / "data", found)  # type: ignore[arg-type]
    else:
        write_kitti_tracking(out, found)  # type: ignore[arg-type]
    return results
