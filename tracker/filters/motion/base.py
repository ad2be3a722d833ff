"""What the built-in motion models share: F(dt) and Q(dt) kept for the last few dt, equality by
parameters, and the linear model's f and Jacobian."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tracker.filters.state import CV_2D, StateLayout

Array = NDArray[np.float64]

#: How many (dt -> F, Q) a model keeps before it forgets them all.
MEMO_SIZE = 8


class MemoModel:
    """F/Q memo and parameter equality of the built-in models: a subclass computes F and Q of
    one dt (``_compute``; F None for a nonlinear model) and names its parameters (``_key``)."""

    _memo: dict[float, tuple[Array | None, Array]]

    def _compute(self, dt: float) -> tuple[Array | None, Array]:
        raise NotImplementedError

    def _key(self) -> tuple[Any, ...]:
        raise NotImplementedError

    def _matrices(self, dt: float) -> tuple[Array | None, Array]:
        dt = float(dt)
        hit = self._memo.get(dt)
        if hit is None:
            F, Q = self._compute(dt)
            for M in (F, Q):
                if M is not None:
                    M.setflags(write=False)
            if len(self._memo) >= MEMO_SIZE:
                self._memo.clear()
            hit = self._memo[dt] = (F, Q)
        return hit

    def Q(self, dt: float) -> Array:
        """Q(dt) of the class docstring (read-only; kept for the last few dt)."""
        return self._matrices(dt)[1]

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return self._key() == other._key()  # type: ignore[attr-defined]

    def __hash__(self) -> int:
        return hash((type(self).__name__, self._key()))


class LinearModel(MemoModel):
    """A linear model: f(x, dt) = F(dt) x, jacobian = F(dt)."""

    @property
    def linear(self) -> bool:
        """True: f(x, dt) = F(dt) x."""
        return True

    def F(self, dt: float) -> Array:
        """F(dt) of the class docstring (read-only; kept for the last few dt)."""
        F = self._matrices(dt)[0]
        assert F is not None
        return F

    def f(self, x: Array, dt: float) -> Array:
        """F(dt) x for states ``x (..., d)``."""
        return np.asarray(x, dtype=float) @ self.F(dt).T

    def jacobian(self, x: Array, dt: float) -> Array:
        """F(dt) broadcast to (..., d, d)."""
        F = self.F(dt)
        return np.broadcast_to(F, np.shape(x)[:-1] + F.shape)


def per_axis(block: Array, k: int) -> Array:
    """A per-axis (n, n) block over k axes in the order [derivative 0 of every axis, derivative
    1 of every axis, ...]: ``kron(block, I_k)``."""
    return np.asarray(np.kron(block, np.eye(k)), dtype=np.float64)


def array_key(a: Array | None) -> tuple[Any, ...] | None:
    """An array as a hashable value (shape and bytes), None as None."""
    return None if a is None else (a.shape, a.tobytes())


def axes_layout(axes: str, prefixes: Sequence[str]) -> StateLayout:
    """``[positions, velocities, ...]``: every prefix (``""``, ``"v"``, ``"a"``) over the axes."""
    names = tuple(p + a for p in prefixes for a in axes)
    return CV_2D if names == CV_2D.names else StateLayout(names)
