"""``tracker track`` over MOTChallenge detections: image-plane boxes tracked by their centres.

A MOTChallenge detection line ``frame,-1,bb_left,bb_top,bb_width,bb_height,conf,...`` becomes
a 2-D position detection (H1) of its box centre (u, v) = (bb_left + bb_width / 2, bb_top +
bb_height / 2), in pixels, with the configured R [px^2]; ``conf`` is its score and
``{"size": [bb_width, bb_height]}`` its attributes. A result box is centred on the track's
position with the size of the detection it last took, its confidence that detection's.

Sequences are found as MOTChallenge lays them out, ``DIR/SEQ/det/det.txt``, or as one file a
sequence, ``DIR/SEQ.txt``; results go to ``OUT/data/SEQ.txt`` (the layout TrackEval reads).
Frames count from 1, as in MOTChallenge.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tracker.errors import InputError
from tracker.filters.measurement import H1
from tracker.formats.kitti import frame_groups
from tracker.formats.motchallenge import MotBoxes, read_motchallenge

#: MOTChallenge's first frame.
FIRST_FRAME = 1


def mot_sequence_files(directory: Path, names: Sequence[str] | None = None) -> dict[str, Path]:
    """The detection file of every sequence of ``directory`` (or of ``names``), by name:
    ``SEQ/det/det.txt`` where the directory has such sequences, else ``SEQ.txt``."""
    nested = {p.parents[1].name: p for p in sorted(directory.glob("*/det/det.txt"))}
    flat = {p.stem: p for p in sorted(directory.glob("*.txt")) if p.is_file()}
    found = nested or flat
    if names is None:
        if not found:
            raise InputError("has no sequences (SEQ/det/det.txt or SEQ.txt)", str(directory))
        return found
    missing = [n for n in names if n not in found]
    if missing:
        raise InputError(f"no sequence {missing[0]!r} (SEQ/det/det.txt or SEQ.txt)", str(directory))
    return {n: found[n] for n in names}


def read_mot_sequence(path: Path, min_score: float | None) -> MotBoxes:
    """The boxes of one MOTChallenge detection file with ``conf >= min_score``."""
    boxes = read_motchallenge(path)
    if min_score is None:
        return boxes
    return boxes.take(np.flatnonzero(~(boxes.conf < min_score)))


def mot_frame_scans(
    boxes: MotBoxes, R: NDArray[np.float64], scan_type: Any
) -> Iterator[tuple[int, Any]]:
    """(frame, its scan) for every frame 1 .. the last frame with a box; ``scan_type`` builds
    a scan from (model, z, R, score, attributes)."""
    groups = frame_groups(boxes.frame)
    empty = np.zeros(0, np.intp)
    for frame in range(FIRST_FRAME, max(groups, default=FIRST_FRAME - 1) + 1):
        rows = groups.get(frame, empty)
        b = boxes.box[rows]
        z = b[:, :2] + 0.5 * b[:, 2:]
        size = b[:, 2:].tolist()
        attributes = tuple({"size": s} for s in size)
        Rs = np.broadcast_to(R, (rows.size, 2, 2))
        yield frame, scan_type(H1, z, Rs, boxes.conf[rows], attributes)


def mot_result_boxes(
    frame: NDArray[np.int64],
    track_id: NDArray[np.int64],
    centre: NDArray[np.float64],
    attributes: list[Any],
    score: NDArray[np.float64],
) -> MotBoxes:
    """Result boxes centred on the tracks' positions with their detections' sizes."""
    if not frame.size:
        return MotBoxes.empty()
    size = np.array([a["size"] for a in attributes], dtype=float).reshape(-1, 2)
    box = np.concatenate([centre - 0.5 * size, size], axis=1)
    return MotBoxes(frame, track_id, box, score)
