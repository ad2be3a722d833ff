"""Checks of the built-in motion models' parameters: numbers, spectral densities, turn rates,
axes strings and covariances, each an InputError naming the parameter."""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tracker.errors import InputError
from tracker.filters.state import AXES

Array = NDArray[np.float64]


def real_number(value: object, where: str, what: str, minimum: float | None = 0.0) -> float:
    """``value`` as a float: a real number (not a bool), finite and ``>= minimum``."""
    ok = (
        isinstance(value, numbers.Real)
        and not isinstance(value, bool | np.bool_)
        and math.isfinite(float(value))
        and (minimum is None or float(value) >= minimum)
    )
    if not ok:
        bound = "" if minimum is None else f" and >= {minimum:g}"
        raise InputError(f"{what} must be finite{bound}, got {value!r}", where)
    return float(value)  # type: ignore[arg-type]


def density(value: object, where: str = "q") -> float:
    """A spectral density / diffusion coefficient: finite and >= 0."""
    return real_number(value, where, f"spectral density {where}")


def density_pair(value: object, where: str = "q") -> tuple[float, float]:
    """``q`` or ``(q_x, q_y)``: the densities of the x and y axes."""
    if isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_):
        q = density(value, where)
        return (q, q)
    if isinstance(value, str) or not isinstance(value, Sequence | np.ndarray) or len(value) != 2:
        raise InputError(
            f"must be a spectral density >= 0 or a pair (q_x, q_y) of them, got {value!r}",
            where,
        )
    return (density(value[0], where), density(value[1], where))


def turn_rate(value: object, where: str = "omega") -> float:
    """A turn rate [rad/s]: finite, either sign (counter-clockwise positive)."""
    return real_number(value, where, "the turn rate", minimum=None)


def axes_string(axes: object, where: str = "axes") -> str:
    """A non-empty string of distinct axis letters of ``"xyz"`` in that order."""
    if not isinstance(axes, str) or not axes:
        raise InputError(f"must be a non-empty string of axes such as 'xy', got {axes!r}", where)
    unknown = sorted({a for a in axes if a not in AXES})
    if unknown:
        raise InputError(
            f"unknown axis {', '.join(map(repr, unknown))} in {axes!r} (axes are x, y, z)", where
        )
    repeated = sorted({a for a in axes if axes.count(a) > 1})
    if repeated:
        raise InputError(f"axis {', '.join(map(repr, repeated))} repeated in {axes!r}", where)
    if list(axes) != sorted(axes, key=AXES.index):
        raise InputError(f"axes must be in the order x, y, z, got {axes!r}", where)
    return axes


def covariance(value: object, k: int, axes: str, where: str = "V") -> Array:
    """A finite (k, k) covariance, symmetrised, read-only."""
    try:
        V = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"V must be a finite {k}x{k} matrix, got {value!r}", where) from None
    if V.shape != (k, k) or not np.all(np.isfinite(V)):
        raise InputError(
            f"V must be a finite {k}x{k} matrix (axes {axes!r}), got shape {V.shape}", where
        )
    V = 0.5 * (V + V.T)
    V.setflags(write=False)
    return V


def check_q_or_V(model: Any, name: str) -> None:
    """Exactly one of ``model.q`` (a spectral density) or ``model.V`` (a k x k covariance for
    the k ``model.axes``), checked and stored as a float or a symmetric array."""
    if (model.q is None) == (model.V is None):
        raise InputError(f"{name} needs exactly one of q or V", "motion")
    axes = axes_string(model.axes)
    if model.q is not None:
        object.__setattr__(model, "q", density(model.q))
    if model.V is not None:
        object.__setattr__(model, "V", covariance(model.V, len(axes), axes))
