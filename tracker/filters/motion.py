"""Motion models: the white-noise-acceleration constant-velocity model of the paper's appendix.

State order is ``[x, y, vx, vy]`` (paper eq_state_vector), SI units.

Discrete form (paper eq:dynamicalModel): x(k+1) = F(dt) x(k) + G(dt) nu(k), nu ~ N(0, V) with a
2x2 acceleration covariance V, hence Q = G V G^T. Continuous form: white acceleration with spectral
density q per axis, Q as ``filterpy.common.Q_continuous_white_noise``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tracker.errors import InputError
from tracker.filters.state import CV_2D, StateLayout

#: The dimension of the paper's state ``[x, y, vx, vy]`` (:data:`~tracker.filters.state.CV_2D`).
STATE_DIM = CV_2D.dim


def cv_transition(dt: float) -> NDArray[np.float64]:
    """F(dt) of the paper's appendix, shape (4, 4)."""
    F = np.eye(STATE_DIM)
    F[0, 2] = F[1, 3] = dt
    return F


def cv_noise_gain(dt: float) -> NDArray[np.float64]:
    """G(dt) of the paper's appendix, shape (4, 2): acceleration -> state."""
    return np.array([[dt * dt / 2.0, 0.0], [0.0, dt * dt / 2.0], [dt, 0.0], [0.0, dt]])


def cv_process_noise(dt: float, V: ArrayLike) -> NDArray[np.float64]:
    """Q = G(dt) V G(dt)^T for a 2x2 acceleration covariance V (discrete white noise)."""
    G = cv_noise_gain(dt)
    Q = G @ np.asarray(V, dtype=float) @ G.T
    return 0.5 * (Q + Q.T)


def cv_process_noise_continuous(dt: float, q: float) -> NDArray[np.float64]:
    """Q of continuous white-noise acceleration with spectral density ``q`` [m^2/s^3] per axis.

    Delegates to ``filterpy.common.Q_continuous_white_noise`` and reorders from filterpy's
    ``[x, vx, y, vy]`` blocks to the state order ``[x, y, vx, vy]``. (filterpy is imported
    here, on first use: it loads scipy.stats, which would make ``import tracker`` slow.)
    """
    from filterpy.common import Q_continuous_white_noise

    return np.asarray(
        Q_continuous_white_noise(
            dim=2, dt=dt, spectral_density=q, block_size=2, order_by_dim=False
        ),
        dtype=float,
    )


@runtime_checkable
class MotionModel(Protocol):
    """A Gaussian motion model on the state :attr:`state`: x(t + dt) = f(x(t), dt) + w,
    w ~ N(0, Q(dt)).

    A linear model (``linear`` True) has f(x, dt) = F(dt) x; the Kalman filter predicts with
    F and Q. A nonlinear one is predicted by the extended Kalman filter (``jacobian``, F at x)
    or the unscented one (``f`` on sigma points); its ``F`` is not used.
    """

    @property
    def state(self) -> StateLayout:
        """The state the model moves: its entries' names and order (d entries)."""

    @property
    def linear(self) -> bool:
        """Whether f(x, dt) = F(dt) x."""

    def F(self, dt: float) -> NDArray[np.float64]:
        """The transition matrix F(dt), shape (d, d) (a linear model's)."""

    def Q(self, dt: float) -> NDArray[np.float64]:
        """The process noise covariance Q(dt), shape (d, d), symmetric positive semi-definite."""

    def f(self, x: NDArray[np.float64], dt: float) -> NDArray[np.float64]:
        """The predicted states f(x, dt) of states ``x (..., d)``."""

    def jacobian(self, x: NDArray[np.float64], dt: float) -> NDArray[np.float64]:
        """df/dx at ``x (..., d)``, shape (..., d, d) (F(dt) broadcast for a linear model)."""


@dataclass(frozen=True)
class ConstantVelocity:
    """Constant-velocity model with white-noise acceleration.

    Give either ``V`` (2x2 acceleration covariance of the discrete model, Q = G V G^T) or ``q``
    (spectral density of the continuous model). ``dt = 0`` gives F = I, Q = 0.
    """

    q: float | None = None
    V: NDArray[np.float64] | None = field(default=None)
    #: F and Q of the last few dt (a tracker steps with one or two dt), read-only arrays
    _memo: dict[float, tuple[NDArray[np.float64], NDArray[np.float64]]] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        if (self.q is None) == (self.V is None):
            raise InputError("ConstantVelocity needs exactly one of q or V", "motion")
        if self.q is not None and not (
            isinstance(self.q, int | float)
            and not isinstance(self.q, bool)
            and np.isfinite(self.q)
            and self.q >= 0
        ):
            raise InputError(f"spectral density q must be finite and >= 0, got {self.q!r}", "q")
        if self.V is not None:
            try:
                V = np.asarray(self.V, dtype=float)
            except (TypeError, ValueError):
                raise InputError(f"V must be a finite 2x2 matrix, got {self.V!r}", "V") from None
            if V.shape != (2, 2) or not np.all(np.isfinite(V)):
                raise InputError(f"V must be a finite 2x2 matrix, got shape {V.shape}", "V")
            object.__setattr__(self, "V", 0.5 * (V + V.T))

    @property
    def state(self) -> StateLayout:
        """``[x, y, vx, vy]`` (paper eq_state_vector)."""
        return CV_2D

    @property
    def linear(self) -> bool:
        """True: f(x, dt) = F(dt) x."""
        return True

    def f(self, x: NDArray[np.float64], dt: float) -> NDArray[np.float64]:
        """F(dt) x for states ``x (..., 4)``."""
        return np.asarray(x, dtype=float) @ self.F(dt).T

    def jacobian(self, x: NDArray[np.float64], dt: float) -> NDArray[np.float64]:
        """F(dt) broadcast to (..., 4, 4)."""
        F = self.F(dt)
        return np.broadcast_to(F, np.shape(x)[:-1] + F.shape)

    def F(self, dt: float) -> NDArray[np.float64]:
        """F(dt) of the paper's appendix (read-only; kept for the last few dt)."""
        return self._matrices(dt)[0]

    def Q(self, dt: float) -> NDArray[np.float64]:
        """Q(dt) = G V G^T, or of the continuous model with density q (read-only; kept for the last
        few dt)."""
        return self._matrices(dt)[1]

    def _matrices(self, dt: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        dt = float(dt)
        hit = self._memo.get(dt)
        if hit is None:
            F = cv_transition(dt)
            if self.V is not None:
                Q = cv_process_noise(dt, self.V)
            else:
                Q = cv_process_noise_continuous(dt, float(self.q))  # type: ignore[arg-type]
            F.setflags(write=False)
            Q.setflags(write=False)
            if len(self._memo) >= 8:
                self._memo.clear()
            hit = self._memo[dt] = (F, Q)
        return hit

    def __hash__(self) -> int:
        return hash((self.q, None if self.V is None else self.V.tobytes()))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ConstantVelocity):
            return NotImplemented
        if self.q != other.q:
            return False
        if self.V is None or other.V is None:
            return self.V is None and other.V is None
        return bool(np.array_equal(self.V, other.V))
