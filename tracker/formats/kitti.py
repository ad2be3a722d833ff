"""KITTI tracking text files: ground truth, tracking-format results and AB3DMOT's detections.

Three layouts, one row per box, frames in file order (they must not decrease):

- **ground truth** (``label_02/NNNN.txt``), 17 columns separated by white space::

      frame track_id type truncated occluded alpha x1 y1 x2 y2 h w l x y z rot_y

  ``type`` is ``Car``, ``Van``, ``Truck``, ``Pedestrian``, ``Person_sitting``, ``Cyclist``,
  ``Tram``, ``Misc`` or ``DontCare``; a DontCare region has track id -1, the 2-D box only and
  -1000 for its h w l. Positions are in the rectified camera-0 frame (x right, y down, z
  forward, metres; x y z is the bottom centre of the box), the 2-D box in pixels of image 2.
- **tracking format** (what a tracker writes and the KITTI devkit reads, ``data/NNNN.txt``):
  the same 17 columns and an optional 18th, ``score`` (NaN where a line has none).
- **AB3DMOT detections** (``det_pointrcnn_Car/NNNN.txt``), 15 columns separated by commas::

      frame,type,x1,y1,x2,y2,score,h,w,l,x,y,z,rot_y,alpha

  ``type`` is AB3DMOT's class code, 1 Pedestrian, 2 Car, 3 Cyclist (read as the name); these
  files have no track id (-1), truncation or occlusion (-1).

Every bad line is an :class:`~tracker.errors.InputError` whose message names ``file:line`` and
the column: a line cut short or with the wrong number of columns, a value that is not a number
(or not an integer where one must be), a value that is not finite, an integer out of its range
(truncated -1..2, occluded -1..3, track id >= -1, frame >= 0), frames that decrease, a negative
box size (x2 < x1 or y2 < y1, unless the 2-D box is KITTI's "none", -1 -1 -1 -1; h, w or l
below 0, unless all three are KITTI's "none", -1000). A file that cannot be read is an
``InputError`` naming the file. An empty file (or one of blank lines) has no boxes.

:func:`write_kitti_tracking` writes a tracker's results in the devkit's layout,
``DIR/data/NNNN.txt`` for every sequence, through :func:`tracker.io.atomic_open_all`: either
every file is replaced whole, or (on an error) none is touched.

:class:`Column`, :class:`TableFormat` and :func:`read_columns` are the text-table reader that
:mod:`tracker.formats.motchallenge` shares.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tracker.errors import InputError, shown
from tracker.io import atomic_open_all

#: KITTI's h w l of a box without a 3-D extent (DontCare regions).
NO_3D_SIZE = -1000.0
#: KITTI's x1 y1 x2 y2 of a box without a 2-D extent (the devkit's "no 2-D box" in results).
NO_2D_BOX = -1.0
#: AB3DMOT's class codes in its detection files (``det_id2str`` of its KITTI set-up).
AB3DMOT_TYPES: dict[int, str] = {1: "Pedestrian", 2: "Car", 3: "Cyclist"}


# -- reading a text table ---------------------------------------------------------------------
@dataclass(frozen=True)
class Column:
    """One column of a text table: ``kind`` is ``"int"``, ``"float"`` or ``"str"``; an int
    column may have a range ``low..high`` (None: open); a float column must be finite."""

    name: str
    kind: str
    low: int | None = None
    high: int | None = None
    note: str = ""


@dataclass(frozen=True)
class TableFormat:
    """A table's columns in order; ``sep`` None splits on white space, else on that string;
    the last ``optional`` columns may be left out of a line."""

    name: str
    columns: tuple[Column, ...]
    sep: str | None = None
    optional: int = 0

    def number(self, name: str) -> int:
        """The 1-based position of column ``name``."""
        return next(i for i, c in enumerate(self.columns, 1) if c.name == name)

    def label(self, name: str) -> str:
        """``column 11 'h'``: how a message names a column."""
        return f"column {self.number(name)} {name!r}"

    def layout(self) -> str:
        sep = " " if self.sep is None else self.sep
        return sep.join(c.name for c in self.columns)


_INT = re.compile(r"[+-]?\d+")
_FLOAT = re.compile(
    r"[+-]?(?:\d+\.?\d*(?:[eE][+-]?\d+)?|\.\d+(?:[eE][+-]?\d+)?|nan|inf|infinity)", re.IGNORECASE
)


def _lines(path: Path) -> Iterator[tuple[int, str, bool]]:
    """(line number, stripped text, cut) of every non-blank line; ``cut`` is True for a last
    line with no newline after it (a file that may have been cut short)."""
    try:
        data = path.read_bytes()
    except OSError as e:
        raise InputError(f"cannot read the file: {e.strerror or e}", str(path)) from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        lineno = data.count(b"\n", 0, e.start) + 1
        raise InputError(
            f"not UTF-8 text (byte {e.start} of the file)", f"{path}:{lineno}"
        ) from None
    parts = text.split("\n")
    for n, line in enumerate(parts, 1):
        stripped = line.strip()
        if stripped:
            yield n, stripped, n == len(parts)


def _parse(column: Column, text: str) -> int | float | str:
    """The value of one field, or ValueError with the reason (the caller adds the place)."""
    if column.kind == "str":
        if not text:
            raise ValueError("is empty")
        return text
    if column.kind == "int":
        if _INT.fullmatch(text):
            number = int(text)
        elif _FLOAT.fullmatch(text) and math.isfinite(v := float(text)) and v.is_integer():
            number = int(v)
        else:
            raise ValueError(f"{shown(text)} is not an integer")
        if (column.low is not None and number < column.low) or (
            column.high is not None and number > column.high
        ):
            low = "" if column.low is None else column.low
            high = "" if column.high is None else column.high
            note = f" ({column.note})" if column.note else ""
            raise ValueError(f"{number} is not in {low}..{high}{note}")
        return number
    if not _FLOAT.fullmatch(text):
        raise ValueError(f"{shown(text)} is not a number")
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"{shown(text)} is not finite")
    return value


def _count_message(fmt: TableFormat, n: int, cut: bool) -> str:
    total = len(fmt.columns)
    least = total - fmt.optional
    expected = f"{least}" if not fmt.optional else f"{least} to {total}"
    if n < least:
        missing = fmt.columns[n]
        what = "the line is cut short" if cut else "too few columns"
        return (
            f"{what}: {n} columns, {fmt.name} has {expected} ({fmt.layout()}); "
            f"{fmt.label(missing.name)} and after are missing"
        )
    return (
        f"too many columns: {n}, {fmt.name} has {expected} ({fmt.layout()}); "
        f"column {total + 1} and after are extra"
    )


_DTYPES: dict[str, Any] = {"int": np.int64, "float": np.float64, "str": np.str_}


def _first_bad(column: Column, texts: list[str], rows: Iterator[int]) -> tuple[int, str] | None:
    """The first of ``rows`` whose text ``column`` rejects, with the reason."""
    for i in rows:
        try:
            _parse(column, texts[i])
        except ValueError as e:
            return i, str(e)
    return None


def _convert(column: Column, texts: list[str]) -> tuple[NDArray[Any], tuple[int, str] | None]:
    """A column's texts as an array (numpy's bulk conversion), and its first bad row with the
    reason, or None. Rows are checked one by one only where the bulk conversion fails or finds
    a value out of range, so that a bad value is reported as :func:`_parse` words it."""
    n = len(texts)
    if column.kind == "str":
        bad = _first_bad(column, texts, (i for i in range(n) if not texts[i]))
        return np.array(texts, dtype=np.str_).reshape(n), bad
    joined = "".join(texts)
    plain = joined.isascii() and "_" not in joined
    try:
        if not plain:
            raise ValueError
        array = np.array(texts, dtype=_DTYPES[column.kind]).reshape(n)
    except (ValueError, OverflowError):
        bad = _first_bad(column, texts, iter(range(n)))
        if bad is None:  # numpy refused what the column accepts: integral floats for an int
            array = np.array([_parse(column, t) for t in texts], dtype=_DTYPES[column.kind])
        else:
            array = np.zeros(n, dtype=_DTYPES[column.kind])
        return array.reshape(n), bad
    if column.kind == "float":
        suspect = np.flatnonzero(~np.isfinite(array))
    else:
        low = np.iinfo(np.int64).min if column.low is None else column.low
        high = np.iinfo(np.int64).max if column.high is None else column.high
        suspect = np.flatnonzero((array < low) | (array > high))
    return array, _first_bad(column, texts, (int(i) for i in suspect))


def read_columns(
    path: str | Path, fmt: TableFormat, order: str | None = "frame"
) -> tuple[dict[str, NDArray[Any]], NDArray[np.int64]]:
    """Every non-blank line of ``path`` parsed by ``fmt``: the values by column (a float
    column left out of a line is NaN there, another column -1) and each row's line number.
    With ``order`` (a column name), that column must not decrease from one line to the next.
    The error reported is the first in the file (the first column of its line)."""
    path = Path(path)
    total = len(fmt.columns)
    least = total - fmt.optional
    rows: list[list[str]] = []
    lines: list[int] = []
    count_error: InputError | None = None
    for lineno, text, cut in _lines(path):
        parts = text.split(fmt.sep) if fmt.sep is not None else text.split()
        if not least <= len(parts) <= total:
            count_error = InputError(_count_message(fmt, len(parts), cut), f"{path}:{lineno}")
            break
        if fmt.sep is not None:
            parts = [p.strip() for p in parts]
        rows.append(parts)
        lines.append(lineno)
    n = len(rows)
    values: dict[str, NDArray[Any]] = {}
    errors: list[tuple[int, int, str]] = []  # (row, column, message)
    for j, column in enumerate(fmt.columns):
        have = [i for i, r in enumerate(rows) if len(r) > j] if j >= least else None
        texts = [r[j] for r in rows] if have is None else [rows[i][j] for i in have]
        array, bad = _convert(column, texts)
        if have is not None:
            full = np.full(n, np.nan if column.kind == "float" else -1, dtype=array.dtype)
            full[np.array(have, dtype=np.intp)] = array
            array = full
            if bad is not None:
                bad = (have[bad[0]], bad[1])
        if bad is not None:
            errors.append((bad[0], j, f"{fmt.label(column.name)}: {bad[1]}"))
        values[column.name] = array
    if order is not None and n > 1 and not errors:
        ordered = values[order]
        down = np.flatnonzero(ordered[1:] < ordered[:-1])
        if down.size:
            i = int(down[0]) + 1
            errors.append(
                (
                    i,
                    fmt.number(order) - 1,
                    f"{fmt.label(order)}: {order} {ordered[i]} after {order} {ordered[i - 1]}; "
                    f"a file's {order}s must not decrease",
                )
            )
    if errors:
        row, _, message = min(errors)
        raise InputError(message, f"{path}:{lines[row]}")
    if count_error is not None:
        raise count_error
    return values, np.array(lines, dtype=np.int64)


def floats(values: NDArray[Any]) -> NDArray[np.float64]:
    """A column's values as floats."""
    return np.asarray(values, dtype=np.float64)


def number_text(value: float) -> str:
    """A float as the shortest text that reads back to the same number (``repr``)."""
    return repr(float(value))


def row_place(prefix: str) -> Callable[[int], str]:
    """``where`` of the writers' errors: ``"<prefix>, row <i>"``."""
    return lambda i: f"{prefix}, row {i}"


def sequence_file_name(name: str | int) -> str:
    """``NNNN.txt`` for sequence ``name`` (an int is written with four digits)."""
    if isinstance(name, int | np.integer):
        if name < 0:
            raise InputError(f"a sequence number must be >= 0, got {name}", "sequence")
        return f"{int(name):04d}.txt"
    text = str(name)
    if not text or text in (".", "..") or any(c in text for c in "/\\\0") or text != text.strip():
        raise InputError(f"{shown(text)} is not a plain file name", "sequence")
    return f"{text}.txt"


# -- the boxes -------------------------------------------------------------------------------
def field_array(value: Any, dtype: Any, shape: tuple[int, ...], name: str) -> NDArray[Any]:
    """``value`` as an array of ``dtype`` and ``shape`` (an empty one reshaped to it), else a
    ValueError naming the field ``name`` (e.g. ``"KittiBoxes.hwl"``)."""
    a = np.asarray(value, dtype=dtype)
    if a.size == 0:
        a = a.reshape((0,) + shape[1:])
    if a.shape != shape:
        raise ValueError(f"{name} has shape {a.shape}, expected {shape}")
    return a


@dataclass(frozen=True)
class KittiBoxes:
    """Boxes of one KITTI sequence, one row per box, in file order.

    ``frame`` (N,) int; ``track_id`` (N,) int (-1: DontCare or no identity); ``type`` (N,) str;
    ``truncated`` (N,) int (-1..2), ``occluded`` (N,) int (-1..3); ``alpha`` (N,) observation
    angle (rad); ``box2d`` (N, 4) x1 y1 x2 y2 (px); ``hwl`` (N, 3) height, width, length (m);
    ``xyz`` (N, 3) the box's bottom centre in the camera frame (m); ``rot_y`` (N,) yaw about the
    camera's y axis (rad); ``score`` (N,) confidence, NaN where the file has none.

    The constructor converts sequences to arrays; ``alpha`` defaults to -10 (KITTI's
    "unknown"), ``truncated`` and ``occluded`` to 0, ``score`` to NaN.
    """

    frame: NDArray[np.int64]
    track_id: NDArray[np.int64]
    type: NDArray[np.str_]
    box2d: NDArray[np.float64]
    hwl: NDArray[np.float64]
    xyz: NDArray[np.float64]
    rot_y: NDArray[np.float64]
    alpha: NDArray[np.float64] = None  # type: ignore[assignment]
    truncated: NDArray[np.int64] = None  # type: ignore[assignment]
    occluded: NDArray[np.int64] = None  # type: ignore[assignment]
    score: NDArray[np.float64] = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        n = int(np.asarray(self.frame).reshape(-1).shape[0])
        defaults = {"alpha": -10.0, "truncated": 0, "occluded": 0, "score": np.nan}
        spec: dict[str, tuple[Any, tuple[int, ...]]] = {
            "frame": (np.int64, (n,)),
            "track_id": (np.int64, (n,)),
            "type": (np.str_, (n,)),
            "box2d": (np.float64, (n, 4)),
            "hwl": (np.float64, (n, 3)),
            "xyz": (np.float64, (n, 3)),
            "rot_y": (np.float64, (n,)),
            "alpha": (np.float64, (n,)),
            "truncated": (np.int64, (n,)),
            "occluded": (np.int64, (n,)),
            "score": (np.float64, (n,)),
        }
        for name, (dtype, shape) in spec.items():
            value = getattr(self, name)
            if value is None:
                value = np.full(shape, defaults[name], dtype=dtype)
            object.__setattr__(self, name, field_array(value, dtype, shape, f"KittiBoxes.{name}"))

    def __len__(self) -> int:
        return int(self.frame.shape[0])

    @classmethod
    def empty(cls) -> KittiBoxes:
        """No boxes."""
        return cls(
            np.zeros(0, np.int64),
            np.zeros(0, np.int64),
            np.zeros(0, np.str_),
            np.zeros((0, 4)),
            np.zeros((0, 3)),
            np.zeros((0, 3)),
            np.zeros(0),
        )

    def take(self, index: Any) -> KittiBoxes:
        """The rows ``index`` selects (a boolean mask or integer indices), in that order."""
        return KittiBoxes(**{f.name: getattr(self, f.name)[index] for f in fields(self)})

    def frame_groups(self) -> dict[int, NDArray[np.intp]]:
        """The row indices of every frame that has boxes, by frame, in file order."""
        return frame_groups(self.frame)


def frame_groups(frame: NDArray[np.int64]) -> dict[int, NDArray[np.intp]]:
    """The row indices of every value of ``frame``, by value, each in row order."""
    if not len(frame):
        return {}
    frames, inverse = np.unique(frame, return_inverse=True)
    order = np.argsort(inverse, kind="stable")
    bounds = np.searchsorted(inverse[order], np.arange(len(frames) + 1))
    return {int(f): order[bounds[i] : bounds[i + 1]] for i, f in enumerate(frames)}


# -- the three layouts ------------------------------------------------------------------------
_FRAME = Column("frame", "int", low=0)
_TRACK = Column("track_id", "int", low=-1, note="-1 is a DontCare region or no identity")
_TRUNCATED = Column("truncated", "int", low=-1, high=2, note="KITTI tracking: 0, 1, 2; -1 unset")
_OCCLUDED = Column("occluded", "int", low=-1, high=3, note="KITTI tracking: 0..3; -1 unset")
_BOX = tuple(Column(n, "float") for n in ("x1", "y1", "x2", "y2"))
_BOX3D = tuple(Column(n, "float") for n in ("h", "w", "l", "x", "y", "z", "rot_y"))

LABEL_FORMAT = TableFormat(
    "KITTI tracking ground truth",
    (_FRAME, _TRACK, Column("type", "str"), _TRUNCATED, _OCCLUDED, Column("alpha", "float"))
    + _BOX
    + _BOX3D,
)
TRACKING_FORMAT = TableFormat(
    "KITTI tracking format",
    LABEL_FORMAT.columns + (Column("score", "float"),),
    optional=1,
)
AB3DMOT_FORMAT = TableFormat(
    "AB3DMOT detections",
    (_FRAME, Column("type", "int", note=f"AB3DMOT's class codes {AB3DMOT_TYPES}"))
    + _BOX
    + (Column("score", "float"),)
    + _BOX3D
    + (Column("alpha", "float"),),
    sep=",",
)


def check_boxes(boxes: KittiBoxes, fmt: TableFormat, where: Callable[[int], str]) -> None:
    """InputError at ``where(row)`` for the first box of negative size: x2 < x1 or y2 < y1
    (unless the 2-D box is -1 -1 -1 -1, none), h, w or l < 0 (unless all are -1000, none)."""
    x1, y1, x2, y2 = boxes.box2d.T
    no_2d = np.all(boxes.box2d == NO_2D_BOX, axis=1)
    for big, small, name in ((x2, x1, "x2"), (y2, y1, "y2")):
        bad = np.flatnonzero(~no_2d & (big < small))
        if bad.size:
            i = int(bad[0])
            other = "x1" if name == "x2" else "y1"
            raise InputError(
                f"{fmt.label(name)}: {name} {big[i]} < {other} {small[i]}, a box of negative "
                f"size (a box without a 2-D extent is -1 -1 -1 -1)",
                where(i),
            )
    no_3d = np.all(boxes.hwl == NO_3D_SIZE, axis=1)
    bad_rows = np.flatnonzero(~no_3d & np.any(boxes.hwl < 0, axis=1))
    if bad_rows.size:
        i = int(bad_rows[0])
        j = int(np.flatnonzero(boxes.hwl[i] < 0)[0])
        name = "hwl"[j]
        raise InputError(
            f"{fmt.label(name)}: {name} {boxes.hwl[i, j]} is negative, a box of negative size "
            f"(a box without a 3-D extent has h w l -1000 -1000 -1000)",
            where(i),
        )


def _boxes(values: dict[str, NDArray[Any]], types: NDArray[np.str_]) -> KittiBoxes:
    n = len(values["frame"])

    def col(name: str, default: float) -> NDArray[np.float64]:
        return floats(values[name]) if name in values else np.full(n, default)

    def ints(name: str) -> NDArray[np.int64]:
        if name in values:
            return np.asarray(values[name], dtype=np.int64)
        return np.full(n, -1, dtype=np.int64)

    return KittiBoxes(
        frame=ints("frame"),
        track_id=ints("track_id"),
        type=types,
        box2d=np.column_stack([col(k, np.nan) for k in ("x1", "y1", "x2", "y2")]).reshape(n, 4),
        hwl=np.column_stack([col(k, np.nan) for k in ("h", "w", "l")]).reshape(n, 3),
        xyz=np.column_stack([col(k, np.nan) for k in ("x", "y", "z")]).reshape(n, 3),
        rot_y=col("rot_y", np.nan),
        alpha=col("alpha", -10.0),
        truncated=ints("truncated"),
        occluded=ints("occluded"),
        score=col("score", np.nan),
    )


def _read(path: str | Path, fmt: TableFormat) -> KittiBoxes:
    values, lines = read_columns(path, fmt)
    types = values["type"]
    if fmt is AB3DMOT_FORMAT:
        unknown = np.flatnonzero(~np.isin(types, list(AB3DMOT_TYPES)))
        if unknown.size:
            i = int(unknown[0])
            raise InputError(
                f"{fmt.label('type')}: {types[i]} is not one of AB3DMOT's class codes "
                f"{AB3DMOT_TYPES}",
                f"{path}:{lines[i]}",
            )
        names = np.array(list(AB3DMOT_TYPES.values()), dtype=np.str_)
        codes = np.array(list(AB3DMOT_TYPES), dtype=np.int64)
        types = names[np.searchsorted(codes, types)]
    boxes = _boxes(values, types)
    check_boxes(boxes, fmt, lambda i: f"{path}:{lines[i]}")
    return boxes


def read_kitti_labels(path: str | Path) -> KittiBoxes:
    """KITTI tracking ground truth (``label_02/NNNN.txt``, 17 columns); score is NaN."""
    return _read(path, LABEL_FORMAT)


def read_kitti_tracking(path: str | Path) -> KittiBoxes:
    """A tracking-format file (a tracker's results or detections, 17 or 18 columns: the ground
    truth's and ``score``, NaN on a line without it)."""
    return _read(path, TRACKING_FORMAT)


def read_ab3dmot_detections(path: str | Path) -> KittiBoxes:
    """AB3DMOT's comma-separated detections (``frame,type,x1,...,alpha``); track id,
    truncated and occluded are -1, type is the class name of the code."""
    return _read(path, AB3DMOT_FORMAT)


# -- writing ----------------------------------------------------------------------------------
def _check_for_writing(boxes: KittiBoxes, where: Callable[[int], str]) -> None:
    """What the reader would reject, rejected before anything is written."""
    fmt = TRACKING_FORMAT
    for column in fmt.columns:
        if column.kind == "str":
            for i, text in enumerate(boxes.type):
                if not text or text != "".join(text.split()):
                    raise InputError(
                        f"{fmt.label('type')}: {shown(str(text))} is not one word", where(i)
                    )
            continue
        if column.kind == "int":
            value = getattr(boxes, column.name)
            low = -np.inf if column.low is None else column.low
            high = np.inf if column.high is None else column.high
            bad = np.flatnonzero((value < low) | (value > high))
            if bad.size:
                i = int(bad[0])
                raise InputError(
                    f"{fmt.label(column.name)}: {value[i]} is not in "
                    f"{'' if column.low is None else column.low}.."
                    f"{'' if column.high is None else column.high}",
                    where(i),
                )
    named = {
        "alpha": boxes.alpha,
        **dict(zip(("x1", "y1", "x2", "y2"), boxes.box2d.T, strict=True)),
        **dict(zip(("h", "w", "l"), boxes.hwl.T, strict=True)),
        **dict(zip(("x", "y", "z"), boxes.xyz.T, strict=True)),
        "rot_y": boxes.rot_y,
    }
    for name, value in named.items():
        bad = np.flatnonzero(~np.isfinite(value))
        if bad.size:
            i = int(bad[0])
            raise InputError(f"{fmt.label(name)}: {value[i]} is not finite", where(i))
    bad = np.flatnonzero(np.isinf(boxes.score))
    if bad.size:
        i = int(bad[0])
        raise InputError(
            f"{fmt.label('score')}: {boxes.score[i]} is not finite (NaN: no score)", where(i)
        )
    check_boxes(boxes, fmt, where)


def kitti_tracking_lines(boxes: KittiBoxes) -> Iterator[str]:
    """The lines of a tracking-format file, in frame order (stable): ``frame track_id type
    truncated occluded alpha x1 y1 x2 y2 h w l x y z rot_y score`` (no score where it is NaN).
    Floats are written in their shortest exact form, so a file reads back to the same numbers.
    """
    for i in np.argsort(boxes.frame, kind="stable"):
        numbers = [boxes.alpha[i], *boxes.box2d[i], *boxes.hwl[i], *boxes.xyz[i], boxes.rot_y[i]]
        if not np.isnan(boxes.score[i]):
            numbers.append(boxes.score[i])
        head = (
            f"{boxes.frame[i]} {boxes.track_id[i]} {boxes.type[i]} {boxes.truncated[i]} "
            f"{boxes.occluded[i]} "
        )
        yield head + " ".join(number_text(v) for v in numbers) + "\n"


def write_kitti_tracking(
    directory: str | Path, sequences: Mapping[str, KittiBoxes] | Mapping[int, KittiBoxes]
) -> list[Path]:
    """Write results in the KITTI devkit's layout: ``directory/data/NNNN.txt`` for every
    sequence (a name, or a number written with four digits), tracking format with the score.

    Every box is checked first (an ``InputError`` naming the sequence and row, and no file
    written); the files are then written together and renamed into place at the end
    (:func:`tracker.io.atomic_open_all`). A sequence with no boxes gets an empty file, which
    the devkit needs. Returns the files' paths.
    """
    data = Path(directory) / "data"
    names = [sequence_file_name(k) for k in sequences]
    if len(set(names)) != len(names):
        raise InputError(f"two sequences share a file name: {sorted(names)}", "sequences")
    boxes: Sequence[KittiBoxes] = list(sequences.values())
    for name, b in zip(names, boxes, strict=True):
        _check_for_writing(b, row_place(f"sequence {name[:-4]}"))
    data.mkdir(parents=True, exist_ok=True)
    paths = [data / name for name in names]
    with atomic_open_all(*paths) as files:
        for f, b in zip(files, boxes, strict=True):
            f.writelines(kitti_tracking_lines(b))
    return paths
