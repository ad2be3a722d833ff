"""Surveillance reports of real aircraft and ships: ADS-B state vectors and AIS position reports.

Three readers, each returning :class:`Reports` (one row per report, arrays):

- :func:`read_opensky_csv`: OpenSky Network state vectors as a comma-separated file with a
  header (the layout of Stone Soup's demo ``OpenSky_Plane_States.csv``): columns ``time`` (Unix
  seconds), ``icao24``, ``lat``, ``lon``, ``velocity`` (m/s), ``heading`` (deg), ``vertrate``
  (m/s), ``geoaltitude`` and ``baroaltitude`` (m); other columns are ignored. The heights are
  read from ``geoaltitude`` (or ``altitude="baroaltitude"``). Times must not decrease (the
  files are written scan by scan) unless ``sort=True``.
- :func:`read_traffic_json`: the ``traffic`` package's records (pandas' ``to_json(orient=
  "records")``: a JSON array of objects, or JSON Lines, gzip-compressed when the name ends in
  ``.gz``): ``timestamp`` (ms since the Unix epoch), ``icao24``, ``latitude``, ``longitude``,
  ``altitude`` (ft, barometric), ``groundspeed`` (kt), ``track`` (deg), ``vertical_rate``
  (ft/min), converted to metres and seconds. The records come flight by flight, so they are
  sorted by time (stable) unless ``sort=False``, which refuses times that decrease.
- :func:`read_ais_csv`: AIS reports as a comma-separated file with a header (the layout of
  Stone Soup's demo ``SolentAIS_20160112_130211.csv``): ``Time`` (``YYYY-MM-DD hh:mm:ss[.fff]``,
  UTC), ``MMSI``, ``Latitude_degrees``, ``Longitude_degrees``, ``COG_degrees``, ``SOG_knots``.
  AIS's "not available" values (ITU-R M.1371: COG 360, SOG 102.3 kt) are NaN. Times must not
  decrease unless ``sort=True``.

Every report's time is in seconds since the Unix epoch, 1970-01-01 00:00:00 UTC
(:data:`UNIX_EPOCH`). ``identity`` (the ICAO 24-bit address, the MMSI) is a truth label: it is
for scoring (:mod:`tracker.metrics.identity_scores`), never for a tracker.

Errors are :class:`~tracker.errors.InputError` naming ``file:line`` (``file: record i`` for a
JSON array) and the column: a file that cannot be read, a header without a needed column, a
line with another number of fields than the header, a value that is not a number or not finite
(an empty field is NaN in the optional columns, an error in time, identity, latitude and
longitude), a latitude outside [-90, 90] or a longitude outside [-180, 180], times that
decrease where the reader does not sort. The first error in the file is reported. Fields are
split at commas (the files have no quoted fields).

Duplicate reports (the same identity and time) are handled by ``duplicates``:

- ``"drop"`` (the default): a repeat identical to an earlier report in every value read is
  dropped (its line is listed in :attr:`Reports.dropped`); two reports of one identity at one
  time that differ are an error naming both lines;
- ``"first"``: every report after the first of its identity and time is dropped;
- ``"error"``: any duplicate is an error; ``"keep"``: all are kept.
"""

from __future__ import annotations

import gzip
import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tracker.errors import InputError, did_you_mean, shown
from tracker.formats.kitti import Column, _convert, _lines, field_array
from tracker.geodetic import LocalFrame

__all__ = [
    "DUPLICATES",
    "UNIX_EPOCH",
    "Reports",
    "ground_velocity",
    "read_ais_csv",
    "read_opensky_csv",
    "read_traffic_json",
]

#: The epoch of :attr:`Reports.time`.
UNIX_EPOCH = "1970-01-01T00:00:00Z"
#: The choices of ``duplicates``.
DUPLICATES = ("drop", "first", "error", "keep")

FOOT = 0.3048  # m
KNOT = 1852.0 / 3600.0  # m/s
FEET_PER_MINUTE = FOOT / 60.0  # m/s

_FLOATS = ("lat", "lon", "alt", "speed", "course", "vertical_rate")


@dataclass(frozen=True)
class Reports:
    """Surveillance reports, one row per report, in time order.

    ``time`` (N,) seconds since :data:`UNIX_EPOCH`; ``identity`` (N,) str, the truth label
    (ICAO address, MMSI); ``lat``, ``lon`` (N,) WGS84 degrees; ``alt`` (N,) height [m], NaN
    where the report has none; ``speed`` (N,) over ground [m/s], ``course`` (N,) over ground
    [deg clockwise from north], ``vertical_rate`` (N,) [m/s], NaN where absent; ``line`` (N,)
    each report's line in its file (its record number for a JSON array). ``source`` names the
    file, ``dropped`` lists the lines of the duplicates dropped.
    """

    time: NDArray[np.float64]
    identity: NDArray[np.str_]
    lat: NDArray[np.float64]
    lon: NDArray[np.float64]
    alt: NDArray[np.float64] = None  # type: ignore[assignment]
    speed: NDArray[np.float64] = None  # type: ignore[assignment]
    course: NDArray[np.float64] = None  # type: ignore[assignment]
    vertical_rate: NDArray[np.float64] = None  # type: ignore[assignment]
    line: NDArray[np.int64] = None  # type: ignore[assignment]
    source: str = ""
    dropped: NDArray[np.int64] = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        n = int(np.asarray(self.time).reshape(-1).shape[0])
        for f in fields(self):
            if f.name == "source":
                continue
            value = getattr(self, f.name)
            dtype: Any
            if f.name == "dropped":
                dtype, shape = np.int64, (-1,)
                value = np.zeros(0, np.int64) if value is None else value
            elif f.name == "identity":
                dtype, shape = np.str_, (n,)
            elif f.name == "line":
                dtype, shape = np.int64, (n,)
                value = np.arange(1, n + 1) if value is None else value
            else:
                dtype, shape = np.float64, (n,)
                value = np.full(n, np.nan) if value is None else value
            if shape == (-1,):
                array = np.asarray(value, dtype=dtype).reshape(-1)
            else:
                array = field_array(value, dtype, shape, f"Reports.{f.name}")
            object.__setattr__(self, f.name, array)

    def __len__(self) -> int:
        return int(self.time.shape[0])

    def take(self, index: Any) -> Reports:
        """The rows ``index`` selects (a boolean mask or integer indices), in that order."""
        kept = {
            f.name: getattr(self, f.name)[index]
            for f in fields(self)
            if f.name not in ("source", "dropped")
        }
        return Reports(**kept, source=self.source, dropped=self.dropped)

    def identities(self) -> tuple[NDArray[np.str_], NDArray[np.int64]]:
        """The distinct identities (sorted) and the number of reports of each."""
        ids, counts = np.unique(self.identity, return_counts=True)
        return ids, counts.astype(np.int64)

    def enu(self, frame: LocalFrame | None = None) -> tuple[NDArray[np.float64], LocalFrame]:
        """East, north, up [m] (N, 3) of the reports in ``frame`` (default: the frame at the
        centre of the data, :meth:`tracker.geodetic.LocalFrame.centred`), a missing height
        taken as 0 (the ellipsoid); and the frame."""
        if frame is None:
            frame = LocalFrame.centred(self.lat, self.lon)
        return frame.to_enu(self.lat, self.lon, np.nan_to_num(self.alt, nan=0.0)), frame

    def ground_velocity(
        self, frame: LocalFrame, speed_std: float, course_std: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Every report's velocity over ground (N, 2) [m/s, east and north of ``frame``] and its
        covariance (N, 2, 2), from its speed and course (:func:`ground_velocity`, with the
        speed's and the course's standard deviations ``speed_std`` [m/s] and ``course_std``
        [deg]), turned from the report's own north to the frame's
        (:meth:`LocalFrame.velocity_to_enu <tracker.geodetic.LocalFrame.velocity_to_enu>`).
        NaN rows where the report has no speed: such a report is a position only."""
        v, C = ground_velocity(self.speed, self.course, speed_std, course_std)
        lat, lon = self.lat, self.lon
        # the horizontal block M of the rotation from the report's east-north to the frame's
        cols = [frame.velocity_to_enu(lat, lon, np.tile(a, (len(self), 1))) for a in np.eye(3)[:2]]
        M = np.stack([c[:, :2] for c in cols], axis=-1)  # (N, 2, 2), columns: east, north
        v = np.einsum("nij,nj->ni", M, v)
        C = M @ C @ np.swapaxes(M, -1, -2)
        return v, 0.5 * (C + np.swapaxes(C, -1, -2))


def ground_velocity(
    speed: ArrayLike, course: ArrayLike, speed_std: float, course_std: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The velocity over ground v (N, 2) [m/s, east, north] and its covariance (N, 2, 2) from a
    report's speed s [m/s] and course c [deg clockwise from north], whose errors have the
    standard deviations ``speed_std`` [m/s] and ``course_std`` [deg], as a measurement of the
    track's velocity (with the position: :data:`tracker.filters.measurement.XY_VXVY`).

    v = s (sin c, cos c). To first order its error is ds along the course and s dc across it,
    so the covariance is speed_std^2 along and (s course_std)^2 + speed_std^2 across: the floor
    speed_std^2 across keeps it positive definite at s = 0, where the course says nothing and
    the error of a speed of zero has no direction. A report with a speed and no course (AIS's
    "not available", NaN) is v = 0 with the covariance of a velocity of length s in a uniformly
    random direction, s^2 / 2 per axis, plus speed_std^2. A report without a speed is NaN."""
    s = np.asarray(speed, dtype=float).reshape(-1)
    c = np.asarray(course, dtype=float).reshape(-1)
    if s.shape != c.shape:
        raise InputError(f"speed {s.shape} and course {c.shape} differ in length", "course")
    for key, value in (("speed_std", speed_std), ("course_std", course_std)):
        if not (np.isfinite(value) and value > 0):
            raise InputError(f"must be finite and > 0, got {value}", key)
    known = np.isfinite(c)
    rad = np.radians(np.where(known, c, 0.0))
    along = np.stack([np.sin(rad), np.cos(rad)], axis=-1)
    across = np.stack([np.cos(rad), -np.sin(rad)], axis=-1)
    v = np.where(known[:, None], s[:, None] * along, 0.0)
    var_across = (s * np.radians(course_std)) ** 2 + speed_std**2
    C = speed_std**2 * along[:, :, None] * along[:, None, :]
    C += var_across[:, None, None] * across[:, :, None] * across[:, None, :]
    unknown = (0.5 * s**2 + speed_std**2)[:, None, None] * np.eye(2)
    C = np.where(known[:, None, None], C, unknown)
    absent = ~np.isfinite(s)
    v[absent], C[absent] = np.nan, np.nan
    return v, C


# -- the common steps of the three readers ---------------------------------------------------
@dataclass(frozen=True)
class _Field:
    """A report field read from column ``column``; ``kind`` "float", "str" or "time"
    (a float field may be empty where not ``required``), ``scale`` converts to SI."""

    name: str
    column: str
    kind: str = "float"
    required: bool = False
    scale: float = 1.0


class _Errors:
    """The errors found, by (row, column number): the first in the file is reported."""

    def __init__(self, place: Callable[[int], str]) -> None:
        self.place = place
        self.found: list[tuple[int, int, str]] = []

    def add(self, row: int, col: int, message: str) -> None:
        self.found.append((row, col, message))

    def raise_first(self) -> None:
        if self.found:
            row, _, message = min(self.found)
            raise InputError(message, self.place(row))


def _check_choice(duplicates: str) -> None:
    if duplicates not in DUPLICATES:
        raise InputError(
            f"{shown(duplicates)} is not one of {', '.join(DUPLICATES)}"
            + did_you_mean(duplicates, DUPLICATES),
            "duplicates",
        )


def _finish(
    values: dict[str, NDArray[Any]],
    lines: NDArray[np.int64],
    labels: Mapping[str, str],
    errors: _Errors,
    place: Callable[[int], str],
    *,
    source: str,
    sort: bool,
    duplicates: str,
    hint: str,
) -> Reports:
    """The range, order and duplicate checks shared by the readers, then the reports."""
    n = len(lines)
    for name, bound in (("lat", 90.0), ("lon", 180.0)):
        bad = np.flatnonzero(~(np.abs(values[name]) <= bound) & np.isfinite(values[name]))
        if bad.size:
            i = int(bad[0])
            errors.add(
                i,
                0,
                f"{labels[name]}: {float(values[name][i])!r} is not in [-{bound:g}, {bound:g}]",
            )
    errors.raise_first()
    time = values["time"]
    if sort:
        order = np.argsort(time, kind="stable")
    else:
        down = np.flatnonzero(time[1:] < time[:-1])
        if down.size:
            i = int(down[0]) + 1
            errors.add(
                i,
                0,
                f"{labels['time']}: time {float(time[i])!r} s after {float(time[i - 1])!r} s at "
                f"{place(i - 1)}; {hint}",
            )
            errors.raise_first()
        order = np.arange(n)
    values = {k: v[order] for k, v in values.items()}
    lines = lines[order]
    keep = np.ones(n, dtype=bool)
    if duplicates != "keep" and n > 1:
        keep = _duplicates(values, lines, labels, place, duplicates)
    rows = {k: v[keep] for k, v in values.items()}
    return Reports(**rows, line=lines[keep], source=source, dropped=np.sort(lines[~keep]))


def _duplicates(
    values: dict[str, NDArray[Any]],
    lines: NDArray[np.int64],
    labels: Mapping[str, str],
    place: Callable[[int], str],
    duplicates: str,
) -> NDArray[np.bool_]:
    """The rows to keep under ``duplicates`` (rows in time order)."""
    _, ident = np.unique(values["identity"], return_inverse=True)
    by = np.lexsort((lines, values["time"], ident))  # by identity, time, then line
    same = (np.diff(ident[by]) == 0) & (np.diff(values["time"][by]) == 0)
    later = by[1:][same]  # a report after one of the same identity and time
    first = by[:-1][same]
    keep = np.ones(len(lines), dtype=bool)
    if not later.size:
        return keep
    # the earliest report of each group: follow runs back to their start
    start = np.arange(len(by))
    run_start = np.maximum.accumulate(np.where(np.r_[True, ~same], start, 0))
    group_first = by[run_start][1:][same]
    if duplicates == "first":
        keep[later] = False
        return keep
    differs = np.zeros(later.size, dtype=bool)
    for name in _FLOATS:
        a, b = values[name][later], values[name][group_first]
        differs |= ~((a == b) | (np.isnan(a) & np.isnan(b)))
    if duplicates == "error" or differs.any():
        k = int(np.argmin(np.where(differs | (duplicates == "error"), lines[later], np.inf)))
        i, j = int(first[k]), int(later[k])
        what = "a repeat of" if not differs[k] else "another report than"
        who, when = str(values["identity"][j]), float(values["time"][j])
        raise InputError(
            f"{labels['identity']} {who!r} at time {when!r} s: "
            f"{what} {place(i)} (same identity and time); duplicates={duplicates!r} "
            + ("refuses duplicates" if duplicates == "error" else "drops only exact repeats")
            + "; read with duplicates='first' to keep the first",
            place(j),
        )
    keep[later] = False
    return keep


# -- comma-separated files with a header -----------------------------------------------------
def _read_header_csv(
    path: str | Path, fmt: str, wanted: tuple[_Field, ...]
) -> tuple[dict[str, NDArray[Any]], NDArray[np.int64], dict[str, str], _Errors, Callable]:
    """The fields ``wanted`` of a header CSV: values, line numbers, each field's column label
    and the errors found."""
    path = Path(path)
    rows = _lines(path)
    header = next(rows, None)
    if header is None:
        raise InputError(f"an empty file: {fmt} starts with a header line", str(path))
    head_line, head_text, _ = header
    names = [c.strip() for c in head_text.split(",")]
    labels: dict[str, str] = {}
    index: dict[str, int] = {}
    for f in wanted:
        if f.column not in names:
            if not f.required:
                continue
            raise InputError(
                f"no column {f.column!r}{did_you_mean(f.column, names)}: {fmt} needs "
                f"{', '.join(repr(w.column) for w in wanted if w.required)}; the header has "
                f"{', '.join(map(repr, names))}",
                f"{path}:{head_line}",
            )
        j = names.index(f.column)
        index[f.name] = j
        labels[f.name] = f"column {j + 1} {f.column!r}"
    texts: list[list[str]] = []
    lines: list[int] = []
    count_error: InputError | None = None
    for lineno, text, cut in rows:
        parts = text.split(",")
        if len(parts) != len(names):
            what = "the line is cut short" if cut and len(parts) < len(names) else "a line of"
            count_error = InputError(
                f"{what} {len(parts)} fields, the header has {len(names)}", f"{path}:{lineno}"
            )
            break
        texts.append(parts)
        lines.append(lineno)
    line_array = np.array(lines, dtype=np.int64)

    def place(i: int) -> str:
        return f"{path}:{line_array[i]}"

    errors = _Errors(place)
    values: dict[str, NDArray[Any]] = {}
    n = len(texts)
    for f in wanted:
        if f.name not in index:
            values[f.name] = np.full(n, np.nan)
            continue
        j = index[f.name]
        column = [r[j].strip() for r in texts]
        array: NDArray[Any]
        if f.kind == "str":
            array = np.array(column, dtype=np.str_).reshape(n)
            empty = np.flatnonzero(array == "")
            if empty.size:
                errors.add(int(empty[0]), j, f"{labels[f.name]}: is empty")
        elif f.kind == "time":
            array = _datetimes(column, labels[f.name], j, errors)
        else:
            have = np.array([bool(t) for t in column], dtype=bool) if not f.required else None
            array = np.full(n, np.nan)
            sub = column if have is None else [t for t, h in zip(column, have, strict=True) if h]
            got, bad = _convert(Column(f.column, "float"), sub)
            rows_of = np.arange(n) if have is None else np.flatnonzero(have)
            array[rows_of] = got
            if bad is not None:
                errors.add(int(rows_of[bad[0]]), j, f"{labels[f.name]}: {bad[1]}")
            array = array * f.scale
        values[f.name] = array
    if count_error is not None:
        errors.raise_first()  # the errors of the lines before it
        raise count_error
    return values, line_array, labels, errors, place


def _datetimes(texts: list[str], label: str, col: int, errors: _Errors) -> NDArray[np.float64]:
    """``YYYY-MM-DD hh:mm:ss[.fff]`` (UTC) texts as seconds since the Unix epoch."""
    try:
        stamps = np.array(texts, dtype="datetime64[us]")
        if np.isnat(stamps).any():
            raise ValueError
    except ValueError:
        for i, t in enumerate(texts):
            try:
                if np.isnat(np.datetime64(t, "us")):
                    raise ValueError
            except ValueError:
                errors.add(
                    i, col, f"{label}: {shown(t)} is not a date and time YYYY-MM-DD hh:mm:ss[.fff]"
                )
                break
        return np.zeros(len(texts))
    return stamps.astype(np.int64) / 1e6


_OPENSKY = (
    _Field("time", "time", required=True),
    _Field("identity", "icao24", "str", required=True),
    _Field("lat", "lat", required=True),
    _Field("lon", "lon", required=True),
    _Field("speed", "velocity"),
    _Field("course", "heading"),
    _Field("vertical_rate", "vertrate"),
)
_ORDER_HINT = "this reader requires times in file order (read with sort=True to sort them)"


def read_opensky_csv(
    path: str | Path,
    *,
    altitude: str = "geoaltitude",
    sort: bool = False,
    duplicates: str = "drop",
) -> Reports:
    """OpenSky state vectors from a CSV with a header (see the module docstring); heights from
    the column ``altitude`` (``"geoaltitude"``, the GNSS height, or ``"baroaltitude"``)."""
    _check_choice(duplicates)
    if altitude not in ("geoaltitude", "baroaltitude"):
        raise InputError(f"{shown(altitude)} is not geoaltitude or baroaltitude", "altitude")
    wanted = _OPENSKY + (_Field("alt", altitude),)
    values, lines, labels, errors, place = _read_header_csv(path, "an OpenSky CSV", wanted)
    labels.setdefault("alt", altitude)
    return _finish(
        values,
        lines,
        labels,
        errors,
        place,
        source=str(path),
        sort=sort,
        duplicates=duplicates,
        hint=_ORDER_HINT,
    )


_AIS = (
    _Field("time", "Time", "time", required=True),
    _Field("identity", "MMSI", "str", required=True),
    _Field("lat", "Latitude_degrees", required=True),
    _Field("lon", "Longitude_degrees", required=True),
    _Field("course", "COG_degrees"),
    _Field("speed", "SOG_knots", scale=KNOT),
)
#: AIS's "not available" course (deg) and speed (kt) (ITU-R M.1371, message 1: 3600 and 1023
#: in tenths).
AIS_NO_COURSE = 360.0
AIS_NO_SPEED = 102.3


def read_ais_csv(path: str | Path, *, sort: bool = False, duplicates: str = "drop") -> Reports:
    """AIS position reports from a CSV with a header (see the module docstring)."""
    _check_choice(duplicates)
    values, lines, labels, errors, place = _read_header_csv(path, "an AIS CSV", _AIS)
    course, speed = values["course"], values["speed"]
    values["course"] = np.where(course >= AIS_NO_COURSE, np.nan, course)
    values["speed"] = np.where(speed >= AIS_NO_SPEED * KNOT - 1e-9, np.nan, speed)
    values["alt"] = np.full(len(lines), np.nan)
    values["vertical_rate"] = np.full(len(lines), np.nan)
    return _finish(
        values,
        lines,
        labels,
        errors,
        place,
        source=str(path),
        sort=sort,
        duplicates=duplicates,
        hint=_ORDER_HINT,
    )


# -- the traffic package's JSON records ------------------------------------------------------
_TRAFFIC = (
    _Field("time", "timestamp", required=True, scale=1e-3),
    _Field("identity", "icao24", "str", required=True),
    _Field("lat", "latitude", required=True),
    _Field("lon", "longitude", required=True),
    _Field("alt", "altitude", scale=FOOT),
    _Field("speed", "groundspeed", scale=KNOT),
    _Field("course", "track"),
    _Field("vertical_rate", "vertical_rate", scale=FEET_PER_MINUTE),
)


def _json_records(path: Path) -> tuple[list[Any], Callable[[int], str]]:
    """The records of a JSON array or JSON Lines file, and how to name record i."""
    try:
        if path.name.endswith(".gz"):
            with gzip.open(path, "rb") as fh:
                data = fh.read()
        else:
            data = path.read_bytes()
    except (OSError, EOFError) as e:
        raise InputError(
            f"cannot read the file: {getattr(e, 'strerror', None) or e}", str(path)
        ) from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        at = data.count(b"\n", 0, e.start) + 1
        raise InputError(f"not UTF-8 text (byte {e.start})", f"{path}:{at}") from None
    stripped = text.lstrip()
    try:
        if stripped.startswith("["):
            array: list[Any] = json.loads(text)
            return array, lambda i: f"{path}: record {i + 1}"
        numbers: list[int] = []
        records: list[Any] = []
        for n, line in enumerate(text.split("\n"), 1):
            if line.strip():
                try:
                    records.append(json.loads(line))
                except json.JSONDecodeError as e:
                    raise InputError(
                        f"not JSON: {e.msg} (column {e.colno})", f"{path}:{n}"
                    ) from None
                numbers.append(n)
        return records, lambda i: f"{path}:{numbers[i]}"
    except json.JSONDecodeError as e:
        raise InputError(f"not JSON: {e.msg} (column {e.colno})", f"{path}:{e.lineno}") from None


_NUMBER = (int, float)


def _finite(v: float) -> bool:
    """math.isfinite, False for an int beyond the float range (which it cannot convert)."""
    try:
        return math.isfinite(v)
    except OverflowError:
        return False


def _numbers(column: list[Any], required: bool) -> NDArray[np.float64] | None:
    """The column as floats when every value is a finite int or float (or None where the key
    is optional, NaN then), found without a Python loop per value; None when some value is
    not, for the per-value check to name the first."""
    kinds = set(map(type, column))
    if not required:
        kinds.discard(type(None))
    if not kinds <= {int, float}:
        return None
    try:
        values = np.array(column, dtype=np.float64)
    except OverflowError:  # an int beyond the float range
        return None
    allowed = 0 if required else column.count(None)  # None -> NaN
    return values if values.size - np.count_nonzero(np.isfinite(values)) == allowed else None


def read_traffic_json(path: str | Path, *, sort: bool = True, duplicates: str = "drop") -> Reports:
    """The ``traffic`` package's ADS-B records (see the module docstring), read with the json
    module. A record without a needed key, or with one that is null or not a number, is an
    error naming the record; an optional key that is null or absent is NaN."""
    _check_choice(duplicates)
    path = Path(path)
    records, place = _json_records(path)
    n = len(records)
    errors = _Errors(place)
    not_object = [i for i, r in enumerate(records) if not isinstance(r, dict)]
    if not_object:
        i = not_object[0]
        raise InputError(f"a record must be an object, got {shown(records[i])}", place(i))
    values: dict[str, NDArray[Any]] = {}
    labels = {f.name: f"key {f.column!r}" for f in _TRAFFIC}
    for j, f in enumerate(_TRAFFIC):
        column = [r.get(f.column) for r in records]
        if f.kind == "str":
            bad = [i for i, v in enumerate(column) if not (isinstance(v, str) and v)]
            if bad:
                errors.add(bad[0], j, _missing(f, records[bad[0]], "a non-empty string"))
                values[f.name] = np.full(n, "", dtype=np.str_)
            else:
                values[f.name] = np.array(column, dtype=np.str_).reshape(n)
            continue
        numbers = _numbers(column, f.required)
        if numbers is not None:
            values[f.name] = numbers.reshape(n) * f.scale
            continue
        bad = [
            i
            for i, v in enumerate(column)
            if not (type(v) in _NUMBER and _finite(v)) and (f.required or v is not None)
        ]
        if bad:
            i = bad[0]
            errors.add(i, j, _missing(f, records[i], "a finite number"))
            values[f.name] = np.zeros(n)
            continue
        values[f.name] = np.array(column, dtype=np.float64).reshape(n) * f.scale
    return _finish(
        values,
        np.arange(1, n + 1, dtype=np.int64),
        labels,
        errors,
        place,
        source=str(path),
        sort=sort,
        duplicates=duplicates,
        hint="read with sort=True (the default) to sort them",
    )


def _missing(f: _Field, record: dict[str, Any], what: str) -> str:
    if f.column not in record:
        return f"no key {f.column!r}{did_you_mean(f.column, record)}; the record has " + ", ".join(
            map(repr, record)
        )
    return f"key {f.column!r}: {shown(record[f.column])} is not {what}"
