"""Tracks and detections as pandas data frames (the ``[pandas]`` extra).

:func:`tracks_frame` gives one row per live track per frame, the tidy form of ``tracks.csv``
(docs/scenarios.md) with names a notebook can use directly::

    frame  time  track_id  status  x  y  vx  vy  std_x  std_y  std_vx  std_vy
    var_x  cov_xy  var_y  hits  misses  detection  detection_score  evidence  [mu_0 ...]

the state's entries by their names (:class:`~tracker.filters.state.StateLayout`), the standard
deviation of every entry (``std_<name>``, the square root of P's diagonal), the position
covariance by its upper triangle as in tracks.csv, the detection each track last took (its
index in the scan, -1 for none; its score, nan for none), the track's score evidence
(``Track.evidence``) and, for IMM tracks, the mode probabilities ``mu_<j>`` in the order of the
model set. ``RunResult.to_frame()`` is this table of a run.

:func:`detection_scans` reads detections from a data frame, one row per detection, with the
column names the user's: one scan per distinct time, in time order, each an array scan that
``Tracker.step`` takes. pandas is imported when a function is called, never by ``import
tracker``.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tracker.errors import InputError
from tracker.filters.measurement import MeasurementModel, measurement_model
from tracker.filters.state import CV_2D, StateLayout
from tracker.runner.columns import covariance_columns, covariance_index
from tracker.types import Track

if TYPE_CHECKING:
    import pandas as pd


def _pandas() -> Any:
    try:
        import pandas
    except ImportError:
        raise InputError("needs pandas: pip install 'tracker[pandas]'", "pandas") from None
    return pandas


def tracks_frame(
    frames: Iterable[tuple[int, float, Sequence[Track]]], layout: StateLayout = CV_2D
) -> pd.DataFrame:
    """The tracks of every ``(frame index, time, tracks after it)`` as one data frame (module
    docstring for the columns), in frame then track order; ``layout`` names the state's
    entries (the tracker's :attr:`~tracker.core.Tracker.layout`)."""
    pd = _pandas()
    names = layout.names
    cov_names, cov_index = covariance_columns(layout), covariance_index(layout)
    rows: dict[str, list[Any]] = {
        k: []
        for k in (
            "frame",
            "time",
            "track_id",
            "status",
            "hits",
            "misses",
            "detection",
            "detection_score",
            "evidence",
        )
    }
    states: list[NDArray[np.float64]] = []
    covs: list[NDArray[np.float64]] = []
    modes: list[NDArray[np.float64] | None] = []
    for frame, time, tracks in frames:
        for t in tracks:
            if len(t.state) != layout.dim:
                raise InputError(
                    f"track {t.id} has {len(t.state)} state entries, the state {layout} "
                    f"{layout.dim}",
                    "layout",
                )
            rows["frame"].append(int(frame))
            rows["time"].append(float(time))
            rows["track_id"].append(t.id)
            rows["status"].append(str(t.status))
            rows["hits"].append(t.hits)
            rows["misses"].append(t.misses)
            rows["detection"].append(t.detection)
            rows["detection_score"].append(t.detection_score)
            rows["evidence"].append(t.evidence)
            states.append(t.state)
            covs.append(t.covariance)
            modes.append(t.mode_probabilities)
    n = len(states)
    x = np.array(states, dtype=float).reshape(n, layout.dim)
    P = np.array(covs, dtype=float).reshape(n, layout.dim, layout.dim)
    table: dict[str, Any] = {k: rows[k] for k in ("frame", "time", "track_id", "status")}
    for j, name in enumerate(names):
        table[name] = x[:, j]
    std = np.sqrt(np.maximum(np.diagonal(P, axis1=1, axis2=2), 0.0))
    for j, name in enumerate(names):
        table[f"std_{name}"] = std[:, j]
    for name, (a, b) in zip(cov_names, cov_index, strict=True):
        table[name] = P[:, a, b]
    for k in ("hits", "misses", "detection", "detection_score", "evidence"):
        table[k] = rows[k]
    known = [m for m in modes if m is not None]
    if known:
        r = len(known[0])
        mu = np.array([np.full(r, np.nan) if m is None else m for m in modes]).reshape(n, r)
        for j in range(r):
            table[f"mu_{j}"] = mu[:, j]
    out = pd.DataFrame(table)
    return out.astype({"frame": "int64", "track_id": "int64", "hits": "int64"})


@dataclass(frozen=True)
class FrameScan:
    """One scan read from a data frame: an array scan (:class:`~tracker.scan.ArrayScan`)."""

    model: MeasurementModel
    z: NDArray[np.float64]
    R: NDArray[np.float64]
    score: NDArray[np.float64] | None
    attributes: tuple[Mapping[str, Any], ...] | None


def detection_scans(
    df: pd.DataFrame,
    z: Sequence[str],
    R: ArrayLike | None = None,
    R_columns: Sequence[str] | None = None,
    time: str = "time",
    score: str | None = None,
    attributes: Sequence[str] = (),
    model: MeasurementModel | str = "H1",
) -> Iterator[tuple[float, FrameScan]]:
    """(time, scan) for every distinct value of the column ``time``, in increasing order.

    ``z``: the columns of the measurement, in the model's order (``("x", "y")`` for H1).
    ``R``: one (n, n) covariance for every detection, or ``R_columns``: the n*n columns of each
    row's covariance in row-major order. ``score``: the column of the detector's confidence.
    ``attributes``: columns carried as each detection's attributes (a dict per detection).
    A missing column or a bad value is an InputError naming the column (and the row's index).
    """
    m = measurement_model(model) if isinstance(model, str) else model
    n = m.dim
    if len(z) != n:
        raise InputError(f"model {m.name} has {n} entries, got {len(z)} columns", "z")
    wanted = [time, *z, *(R_columns or ()), *([score] if score else []), *attributes]
    missing = [c for c in wanted if c not in df.columns]
    if missing:
        raise InputError(f"no column {missing[0]!r} (columns: {list(df.columns)})", "df")
    if (R is None) == (R_columns is None):
        raise InputError("give R (one covariance) or R_columns (a covariance per row)", "R")
    if R_columns is not None and len(R_columns) != n * n:
        raise InputError(f"needs {n * n} columns for {n} x {n}, got {len(R_columns)}", "R")
    R_fixed = None if R is None else np.asarray(R, dtype=float)
    if R_fixed is not None and R_fixed.shape != (n, n):
        raise InputError(f"must be {n} x {n}, got shape {R_fixed.shape}", "R")
    times = _numbers(df, time)
    for t in np.unique(times):
        rows = df[times == t]
        zs = np.stack([_numbers(rows, c) for c in z], axis=1)
        if R_fixed is not None:
            Rs = np.broadcast_to(R_fixed, (len(rows), n, n))
        else:
            Rs = np.stack([_numbers(rows, c) for c in R_columns or ()], axis=1).reshape(-1, n, n)
        scores = None if score is None else _numbers(rows, score)
        attrs = None
        if attributes:
            values = rows[list(attributes)].to_dict("records")
            attrs = tuple(values)
        yield float(t), FrameScan(m, zs, Rs, scores, attrs)


def _numbers(df: pd.DataFrame, column: str) -> NDArray[np.float64]:
    """The column as floats; an InputError naming the column and the first bad row."""
    values = df[column].to_numpy()
    try:
        out = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        for i, v in zip(df.index, values, strict=True):
            try:
                float(v)
            except (TypeError, ValueError):
                raise InputError(f"not a number: {v!r} (row {i})", column) from None
        raise
    return out
