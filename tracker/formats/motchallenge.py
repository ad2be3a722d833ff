"""MOTChallenge text files: ground truth, detections and results, one box a line::

    frame,id,bb_left,bb_top,bb_width,bb_height,conf,x,y,z

10 columns separated by commas (frames count from 1 in MOTChallenge; a detection's id is -1;
x y z are -1 where the file has no world position). Frames are kept in file order and must not
decrease, except with ``read_motchallenge(path, sort=True)``, which sorts the rows by frame
(stable) instead: MOT16/17 ground-truth files are ordered by track, not by frame.

Every bad line is an :class:`~tracker.errors.InputError` naming ``file:line`` and the column,
as for :mod:`tracker.formats.kitti`: a line cut short or with the wrong number of columns, a
value that is not a number (an integer for frame and id), a value that is not finite, frame < 0,
id < -1, frames that decrease, a negative bb_width or bb_height. A file that cannot be read
names the file; an empty file has no boxes.

:func:`write_motchallenge` writes one file, :func:`write_motchallenge_results` one file per
sequence (``DIR/NAME.txt``, MOTChallenge's results layout), through :mod:`tracker.io`'s atomic
writes: a file is replaced whole or not at all.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tracker.errors import InputError
from tracker.formats.kitti import (
    Column,
    TableFormat,
    field_array,
    floats,
    number_text,
    read_columns,
    row_place,
    sequence_file_name,
)
from tracker.io import atomic_open_all

MOT_FORMAT = TableFormat(
    "MOTChallenge",
    (
        Column("frame", "int", low=0),
        Column("id", "int", low=-1, note="-1 is a detection without identity"),
        Column("bb_left", "float"),
        Column("bb_top", "float"),
        Column("bb_width", "float"),
        Column("bb_height", "float"),
        Column("conf", "float"),
        Column("x", "float"),
        Column("y", "float"),
        Column("z", "float"),
    ),
    sep=",",
)


@dataclass(frozen=True)
class MotBoxes:
    """Boxes of one MOTChallenge file, one row per box, in file order.

    ``frame`` (N,) int; ``track_id`` (N,) int (-1: a detection); ``box`` (N, 4) bb_left,
    bb_top, bb_width, bb_height (px); ``conf`` (N,) confidence (ground truth: 1 to score the
    box, 0 to ignore it); ``xyz`` (N, 3) world position (-1 where there is none). The
    constructor converts sequences to arrays; ``conf`` defaults to 1, ``xyz`` to -1.
    """

    frame: NDArray[np.int64]
    track_id: NDArray[np.int64]
    box: NDArray[np.float64]
    conf: NDArray[np.float64] = None  # type: ignore[assignment]
    xyz: NDArray[np.float64] = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        n = int(np.asarray(self.frame).reshape(-1).shape[0])
        if self.conf is None:
            object.__setattr__(self, "conf", np.ones(n))
        if self.xyz is None:
            object.__setattr__(self, "xyz", np.full((n, 3), -1.0))
        spec: dict[str, tuple[Any, tuple[int, ...]]] = {
            "frame": (np.int64, (n,)),
            "track_id": (np.int64, (n,)),
            "box": (np.float64, (n, 4)),
            "conf": (np.float64, (n,)),
            "xyz": (np.float64, (n, 3)),
        }
        for name, (dtype, shape) in spec.items():
            value = field_array(getattr(self, name), dtype, shape, f"MotBoxes.{name}")
            object.__setattr__(self, name, value)

    def __len__(self) -> int:
        return int(self.frame.shape[0])

    @classmethod
    def empty(cls) -> MotBoxes:
        """No boxes."""
        return cls(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, 4)))

    def take(self, index: Any) -> MotBoxes:
        """The rows ``index`` selects (a boolean mask or integer indices), in that order."""
        return MotBoxes(**{f.name: getattr(self, f.name)[index] for f in fields(self)})


def _check_sizes(boxes: MotBoxes, where: Callable[[int], str]) -> None:
    for j, name in ((2, "bb_width"), (3, "bb_height")):
        bad = np.flatnonzero(boxes.box[:, j] < 0)
        if bad.size:
            i = int(bad[0])
            raise InputError(
                f"{MOT_FORMAT.label(name)}: {boxes.box[i, j]} is negative, a box of negative size",
                where(i),
            )


def read_motchallenge(path: str | Path, sort: bool = False) -> MotBoxes:
    """A MOTChallenge file (ground truth, detections or results). Frames must not decrease,
    unless ``sort``: then the rows are sorted by frame (stable, so a frame's rows keep their
    file order)."""
    values, lines = read_columns(path, MOT_FORMAT, order=None if sort else "frame")
    n = len(lines)
    boxes = MotBoxes(
        frame=np.asarray(values["frame"], dtype=np.int64),
        track_id=np.asarray(values["id"], dtype=np.int64),
        box=np.column_stack(
            [floats(values[k]) for k in ("bb_left", "bb_top", "bb_width", "bb_height")]
        ).reshape(n, 4),
        conf=floats(values["conf"]),
        xyz=np.column_stack([floats(values[k]) for k in ("x", "y", "z")]).reshape(n, 3),
    )
    _check_sizes(boxes, lambda i: f"{path}:{lines[i]}")
    if sort:
        boxes = boxes.take(np.argsort(boxes.frame, kind="stable"))
    return boxes


def _check_for_writing(boxes: MotBoxes, where: Callable[[int], str]) -> None:
    for name, value, low in (("frame", boxes.frame, 0), ("id", boxes.track_id, -1)):
        bad = np.flatnonzero(value < low)
        if bad.size:
            i = int(bad[0])
            raise InputError(f"{MOT_FORMAT.label(name)}: {value[i]} is below {low}", where(i))
    columns = np.column_stack([boxes.box, boxes.conf, boxes.xyz])
    names = [c.name for c in MOT_FORMAT.columns[2:]]
    bad_rows = np.flatnonzero(~np.all(np.isfinite(columns), axis=1))
    if bad_rows.size:
        i = int(bad_rows[0])
        j = int(np.flatnonzero(~np.isfinite(columns[i]))[0])
        raise InputError(f"{MOT_FORMAT.label(names[j])}: {columns[i, j]} is not finite", where(i))
    _check_sizes(boxes, where)


def motchallenge_lines(boxes: MotBoxes) -> Iterator[str]:
    """The lines of a MOTChallenge file in frame order (stable); floats in their shortest
    exact form."""
    for i in np.argsort(boxes.frame, kind="stable"):
        numbers = [*boxes.box[i], boxes.conf[i], *boxes.xyz[i]]
        yield (
            f"{boxes.frame[i]},{boxes.track_id[i]},"
            + ",".join(number_text(v) for v in numbers)
            + "\n"
        )


def write_motchallenge(path: str | Path, boxes: MotBoxes) -> Path:
    """Write ``boxes`` to the MOTChallenge file ``path`` (replaced whole, or not at all)."""
    path = Path(path)
    _check_for_writing(boxes, row_place(path.name))
    with atomic_open_all(path) as (f,):
        f.writelines(motchallenge_lines(boxes))
    return path


def write_motchallenge_results(
    directory: str | Path, sequences: Mapping[str, MotBoxes] | Mapping[int, MotBoxes]
) -> list[Path]:
    """Write one MOTChallenge file per sequence, ``directory/NAME.txt`` (a number is written
    with four digits), all checked first and renamed into place together."""
    directory = Path(directory)
    names = [sequence_file_name(k) for k in sequences]
    if len(set(names)) != len(names):
        raise InputError(f"two sequences share a file name: {sorted(names)}", "sequences")
    boxes = list(sequences.values())
    for name, b in zip(names, boxes, strict=True):
        _check_for_writing(b, row_place(f"sequence {name[:-4]}"))
    directory.mkdir(parents=True, exist_ok=True)
    paths = [directory / name for name in names]
    with atomic_open_all(*paths) as files:
        for f, b in zip(files, boxes, strict=True):
            f.writelines(motchallenge_lines(b))
    return paths
