"""A linear motion model from the user's functions F(dt) and Q(dt)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tracker.errors import InputError
from tracker.filters.motion.base import MEMO_SIZE, LinearModel
from tracker.filters.state import StateLayout

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class LinearMotion(LinearModel):
    """A linear model from the user's functions: ``LinearMotion(F, Q, state)`` with
    ``F(dt)`` and ``Q(dt)`` returning (d, d) arrays for the state ``state`` (a
    :class:`~tracker.filters.state.StateLayout` or entry names). Their results are kept for
    the last few dt, as read-only copies; :func:`check_motion_model` checks their shapes,
    symmetry and definiteness. Equal when the functions and the state are the same.
    """

    transition: Callable[[float], ArrayLike]
    noise: Callable[[float], ArrayLike]
    state: StateLayout  # type: ignore[misc]
    _memo: dict[float, tuple[Array | None, Array]] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        for name in ("transition", "noise"):
            if not callable(getattr(self, name)):
                raise InputError(
                    f"must be a function of dt returning a matrix, got {getattr(self, name)!r}",
                    "F" if name == "transition" else "Q",
                )
        state = self.state
        if not isinstance(state, StateLayout):
            if isinstance(state, str) or not isinstance(state, Sequence):
                raise InputError(f"must be a StateLayout or entry names, got {state!r}", "state")
            state = StateLayout(tuple(state))
        object.__setattr__(self, "state", state)

    def F(self, dt: float) -> Array:
        """``transition(dt)`` (a read-only copy, kept for the last few dt)."""
        return self._one("F", self.transition, dt)

    def Q(self, dt: float) -> Array:
        """``noise(dt)`` (a read-only copy, kept for the last few dt)."""
        return self._one("Q", self.noise, dt)

    def _one(self, which: str, fn: Callable[[float], ArrayLike], dt: float) -> Array:
        memo: dict[Any, Array] = self._memo  # type: ignore[assignment]
        key = (which, float(dt))
        hit = memo.get(key)
        if hit is None:
            hit = np.array(fn(float(dt)), dtype=float)
            hit.setflags(write=False)
            if len(memo) >= 2 * MEMO_SIZE:
                memo.clear()
            memo[key] = hit
        return hit

    def _key(self) -> tuple[Any, ...]:
        return (self.transition, self.noise, self.state)
