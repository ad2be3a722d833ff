"""Array constructors and row gathers for the per-scan paths, where numpy's own Python wrapper
or indexing costs more than the handful of entries of a small scan."""

from __future__ import annotations

import numpy as np
from numpy.typing import DTypeLike, NDArray


def filled(shape: int | tuple[int, ...], value: object, dtype: DTypeLike) -> NDArray:
    """``np.full(shape, value, dtype)`` in two calls at C speed."""
    out: NDArray = np.empty(shape, dtype)
    out.fill(value)
    return out


def take_rows(a: NDArray, index: NDArray) -> NDArray:
    """``a[index]`` for an integer ``index`` by numpy's take (a new array of those rows, several
    times faster than indexing for rows of a few entries, such as paths or small matrices); a
    boolean mask by indexing."""
    index = np.asarray(index)
    if index.dtype == bool:
        return a[index]
    return np.take(a, index, axis=0)
