"""The prior of a new track shared by the initiations: the entries a layout names as
positions, and the prior variances of every entry of a state."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from tracker.errors import InputError
from tracker.filters.state import StateLayout


def check_positive(value: float, key: str) -> None:
    number = isinstance(value, int | float | np.floating | np.integer) and not isinstance(
        value, bool
    )
    if not (number and np.isfinite(value) and value > 0):
        raise InputError(f"{key} must be finite and > 0, got {value}", key)


def prior_variances(
    state: StateLayout,
    position_std: float,
    velocity_std: float,
    acceleration_std: float,
    turn_rate_std: float,
    other_std: float,
) -> NDArray[np.float64]:
    """The prior variance of every entry of ``state``, by its kind (position, velocity,
    acceleration, turn rate, other)."""
    std = {
        "position": position_std,
        "velocity": velocity_std,
        "acceleration": acceleration_std,
        "turn-rate": turn_rate_std,
        "other": other_std,
    }
    return np.array([std[kind] ** 2 for kind in state.kinds()])


def position_columns(state: StateLayout) -> slice | list[int]:
    """The position entries of ``state`` as an index (a slice where they lead: the same
    operations as ``[:, :2]`` for the paper's state)."""
    pos = state.position
    if pos == tuple(range(len(pos))):
        return slice(0, len(pos))
    return list(pos)
