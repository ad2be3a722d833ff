"""The names and the (row, column) entries of the position covariance columns that
``tracks.csv`` and the pandas tables share (docs/formats.md)."""

from __future__ import annotations

from functools import cache

from tracker.filters.state import StateLayout


@cache
def covariance_columns(layout: StateLayout) -> tuple[str, ...]:
    """The names of the position covariance's upper triangle (``var_x``, ``cov_xy``, ...), in
    the order of :func:`covariance_index`."""
    axes = layout.axes
    return tuple(
        f"var_{a}" if i == j else f"cov_{a}{b}"
        for i, a in enumerate(axes)
        for j, b in enumerate(axes)
        if j >= i
    )


@cache
def covariance_index(layout: StateLayout) -> tuple[tuple[int, int], ...]:
    """The (row, column) of P of every covariance column of
    :func:`tracker.runner.result.track_columns`."""
    pos = layout.position
    return tuple((a, b) for i, a in enumerate(pos) for b in pos[i:])
