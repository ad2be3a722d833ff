"""Independent motion models side by side: one model of the blocks' states concatenated."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tracker.errors import InputError
from tracker.filters.motion.base import MemoModel
from tracker.filters.motion.protocol import MODEL_METHODS
from tracker.filters.state import StateLayout

Array = NDArray[np.float64]


def _block_diag(blocks: Sequence[Array]) -> Array:
    """The square blocks along the diagonal of one matrix, zeros elsewhere."""
    d = sum(b.shape[-1] for b in blocks)
    out = np.zeros((d, d))
    i = 0
    for b in blocks:
        n = b.shape[-1]
        out[i : i + n, i : i + n] = b
        i += n
    return out


@dataclass(frozen=True, eq=False, init=False, repr=False)
class Combined(MemoModel):
    """Independent motion models side by side (Stone Soup's
    ``CombinedLinearGaussianTransitionModel`` / ``CombinedGaussianTransitionModel``).

    ``Combined(ConstantVelocity(q=1, axes="x"), ConstantVelocity(q=1, axes="y"))`` moves
    ``[x, vx, y, vy]``; ``Combined(CoordinatedTurn(q, q_omega), ConstantVelocity(q=0.1,
    axes="z"))`` is a turn in the x-y plane with a vertical constant-velocity block,
    ``[x, y, vx, vy, omega, z, vz]``.

    State: the blocks' states concatenated (their entries' names must differ). With B_i the
    blocks::

        F(dt) = blockdiag(F_i(dt)), Q(dt) = blockdiag(Q_i(dt)),
        f(x, dt) = [f_i(x_i, dt)], jacobian(x, dt) = blockdiag(jacobian_i(x_i, dt))

    It is linear iff every block is; F(dt) of a combination with a nonlinear block raises
    InputError.
    """

    blocks: tuple[Any, ...]
    _state: StateLayout
    _slices: tuple[slice, ...]
    _memo: dict[float, tuple[Array | None, Array]]

    def __init__(self, *blocks: Any) -> None:
        if not blocks:
            raise InputError("needs at least one motion model", "blocks")
        names: list[str] = []
        owner: dict[str, int] = {}
        slices = []
        for i, block in enumerate(blocks):
            state = getattr(block, "state", None)
            if not isinstance(state, StateLayout) or not all(
                callable(getattr(block, m, None)) for m in MODEL_METHODS
            ):
                raise InputError(
                    f"block {i} must be a motion model (state, F, Q, f, jacobian), got {block!r}",
                    "blocks",
                )
            for n in state.names:
                if n in owner:
                    raise InputError(
                        f"the entry {n!r} is in block {owner[n]} ({blocks[owner[n]]!r}) and in "
                        f"block {i} ({block!r}): the blocks' entries must differ",
                        "blocks",
                    )
                owner[n] = i
            slices.append(slice(len(names), len(names) + state.dim))
            names.extend(state.names)
        object.__setattr__(self, "blocks", tuple(blocks))
        object.__setattr__(self, "_state", StateLayout(tuple(names)))
        object.__setattr__(self, "_slices", tuple(slices))
        object.__setattr__(self, "_memo", {})

    def __repr__(self) -> str:
        return f"Combined({', '.join(map(repr, self.blocks))})"

    @property
    def state(self) -> StateLayout:
        """The blocks' states concatenated."""
        return self._state

    @property
    def linear(self) -> bool:
        """Whether every block is linear."""
        return all(bool(b.linear) for b in self.blocks)

    def F(self, dt: float) -> Array:
        """blockdiag(F_i(dt)) (read-only; kept for the last few dt); InputError when a block
        is nonlinear."""
        F = self._matrices(dt)[0]
        if F is None:
            bad = next(b for b in self.blocks if not b.linear)
            raise InputError(
                f"Combined has the nonlinear block {bad!r}: it has no F(dt); predict with "
                "f(x, dt) and jacobian(x, dt)",
                "motion",
            )
        return F

    def _compute(self, dt: float) -> tuple[Array | None, Array]:
        Q = _block_diag([np.asarray(b.Q(dt), dtype=float) for b in self.blocks])
        if not self.linear:
            return None, Q
        return _block_diag([np.asarray(b.F(dt), dtype=float) for b in self.blocks]), Q

    def f(self, x: Array, dt: float) -> Array:
        """Every block's f on its entries of ``x (..., d)``."""
        x = np.asarray(x, dtype=float)
        parts = [
            np.asarray(b.f(x[..., sl], dt), dtype=float)
            for b, sl in zip(self.blocks, self._slices, strict=True)
        ]
        return np.concatenate(parts, axis=-1)

    def jacobian(self, x: Array, dt: float) -> Array:
        """blockdiag of the blocks' Jacobians at their entries of ``x (..., d)``."""
        x = np.asarray(x, dtype=float)
        d = self._state.dim
        J = np.zeros(x.shape[:-1] + (d, d))
        for b, sl in zip(self.blocks, self._slices, strict=True):
            J[..., sl, sl] = b.jacobian(x[..., sl], dt)
        return J

    def _key(self) -> tuple[Any, ...]:
        return self.blocks
