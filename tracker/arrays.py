"""Array constructors for the per-scan paths, where numpy's own Python wrapper costs more
than the handful of entries of a small scan."""

from __future__ import annotations

import numpy as np
from numpy.typing import DTypeLike, NDArray


def filled(shape: int | tuple[int, ...], value: object, dtype: DTypeLike) -> NDArray:
    """``np.full(shape, value, dtype)`` in two calls at C speed."""
    out: NDArray = np.empty(shape, dtype)
    out.fill(value)
    return out
