"""Nearly constant velocity (the paper's appendix) and nearly constant acceleration along 1, 2
or 3 axes: F(dt), G(dt), and Q from a spectral density q or an increment covariance V."""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tracker.filters.motion.base import LinearModel, array_key, axes_layout, per_axis
from tracker.filters.motion.params import check_q_or_V
from tracker.filters.state import CV_2D, StateLayout

Array = NDArray[np.float64]

#: The dimension of the paper's state ``[x, y, vx, vy]`` (:data:`~tracker.filters.state.CV_2D`).
STATE_DIM = CV_2D.dim


def cv_transition(dt: float, k: int = 2) -> Array:
    """F(dt) of the paper's appendix, shape (2k, 2k) for k axes (default 2: (4, 4)):
    positions ``+= dt *`` velocities."""
    F = np.eye(2 * k)
    for i in range(k):
        F[i, k + i] = dt
    return F


def cv_noise_gain(dt: float, k: int = 2) -> Array:
    """G(dt) of the paper's appendix, shape (2k, k) (default (4, 2)): acceleration -> state,
    ``dt^2/2`` on the positions and ``dt`` on the velocities."""
    G = np.zeros((2 * k, k))
    half = dt * dt / 2.0
    for i in range(k):
        G[i, i] = half
        G[k + i, i] = dt
    return G


def _gain_noise(G: Array, V: Array) -> Array:
    """G V G^T, symmetrised."""
    Q = G @ V @ G.T
    return 0.5 * (Q + Q.T)


def cv_process_noise(dt: float, V: ArrayLike) -> Array:
    """Q = G(dt) V G(dt)^T for a (k, k) acceleration covariance V (discrete white noise)."""
    V = np.asarray(V, dtype=float)
    return _gain_noise(cv_noise_gain(dt, V.shape[0]), V)


def cv_process_noise_continuous(dt: float, q: float, k: int = 2) -> Array:
    """Q of continuous white-noise acceleration with spectral density ``q`` [m^2/s^3] per axis,
    k axes: ``q [[dt^3/3, dt^2/2], [dt^2/2, dt]]`` per axis.

    Delegates to ``filterpy.common.Q_continuous_white_noise`` in the state order (positions,
    then velocities: ``order_by_dim=False``). filterpy is imported on first use: it loads
    scipy.stats, which ``import tracker`` does not need.
    """
    from filterpy.common import Q_continuous_white_noise

    return np.asarray(
        Q_continuous_white_noise(
            dim=2, dt=dt, spectral_density=q, block_size=k, order_by_dim=False
        ),
        dtype=float,
    )


def ca_transition(dt: float) -> Array:
    """F(dt) of one axis of the constant-acceleration model, ``[pos, vel, acc]``."""
    return np.array([[1.0, dt, dt * dt / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])


@dataclass(frozen=True, eq=False)
class _DensityOrIncrement(LinearModel):
    """The parameters of :class:`ConstantVelocity` and :class:`ConstantAcceleration`: exactly
    one of ``q`` (a spectral density) or ``V`` (a k x k covariance), along ``axes``."""

    q: float | None = None
    V: Array | None = field(default=None)
    axes: str = "xy"
    _memo: dict[float, tuple[Array | None, Array]] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        check_q_or_V(self, type(self).__name__)

    def _key(self) -> tuple[Any, ...]:
        return (self.q, array_key(self.V), self.axes)


@dataclass(frozen=True, eq=False)
class ConstantVelocity(_DensityOrIncrement):
    """Nearly constant velocity (white-noise acceleration) along 1, 2 or 3 axes.

    State: the positions of ``axes`` then their velocities, e.g. ``[x, y, vx, vy]`` for the
    default ``axes="xy"`` (paper eq_state_vector), ``[x, y, z, vx, vy, vz]`` for ``"xyz"``,
    ``[z, vz]`` for a vertical ``"z"`` block of a
    :class:`~tracker.filters.motion.combined.Combined` model.

    F(dt) = [[I, dt I], [0, I]] (k x k blocks, k axes), the paper's appendix.

    Give exactly one of

    * ``q`` -- continuous white acceleration with spectral density q [m^2/s^3] on every axis
      (Bar-Shalom et al. 2001, sec. 6.2.2; Li & Jilkov 2003, the "white-noise acceleration"
      model; Stone Soup's ``ConstantVelocity(noise_diff_coeff=q)`` per axis)::

          Q(dt) = q [[dt^3/3 I, dt^2/2 I], [dt^2/2 I, dt I]]

      (``filterpy.common.Q_continuous_white_noise(dim=2)`` per axis);
    * ``V`` -- the (k, k) covariance of a piecewise-constant acceleration nu of the discrete
      model x(k+1) = F x(k) + G nu(k) (paper eq:dynamicalModel), G(dt) = [dt^2/2 I; dt I]::

          Q(dt) = G(dt) V G(dt)^T

      (``filterpy.common.Q_discrete_white_noise(dim=2, var)`` per axis for V = var I).
    """

    @functools.cached_property  # asked for in every scan; the model is frozen
    def state(self) -> StateLayout:
        """The positions of :attr:`axes`, then their velocities (``[x, y, vx, vy]`` for
        ``"xy"``, :data:`~tracker.filters.state.CV_2D`)."""
        return axes_layout(self.axes, ("", "v"))

    def _compute(self, dt: float) -> tuple[Array | None, Array]:
        k = len(self.axes)
        F = cv_transition(dt, k)
        if self.V is not None:
            Q = cv_process_noise(dt, self.V)
        else:
            Q = cv_process_noise_continuous(dt, float(self.q), k)  # type: ignore[arg-type]
        return F, Q


@dataclass(frozen=True, eq=False)
class ConstantAcceleration(_DensityOrIncrement):
    """Nearly constant acceleration along 1, 2 or 3 axes.

    State: positions, velocities, then accelerations of ``axes``, e.g. ``[x, y, vx, vy, ax,
    ay]`` for the default ``"xy"``.

    F(dt) = [[I, dt I, dt^2/2 I], [0, I, dt I], [0, 0, I]].

    Give exactly one of

    * ``q`` -- continuous white jerk with spectral density q [m^2/s^5] on every axis
      (Bar-Shalom et al. 2001, sec. 6.2.3; Stone Soup's ``ConstantAcceleration(q)``;
      ``filterpy.common.Q_continuous_white_noise(dim=3)``), per axis::

          Q(dt) = q [[dt^5/20, dt^4/8, dt^3/6],
                     [dt^4/8,  dt^3/3, dt^2/2],
                     [dt^3/6,  dt^2/2, dt    ]]

    * ``V`` -- the (k, k) covariance of the acceleration increment of the discrete
      Wiener-process acceleration model (Bar-Shalom et al. 2001, sec. 6.3.3),
      G(dt) = [dt^2/2 I; dt I; I]::

          Q(dt) = G(dt) V G(dt)^T  (dt > 0; Q(0) = 0)

      (``filterpy.common.Q_discrete_white_noise(dim=3, var)`` per axis for V = var I, dt > 0).
    """

    @functools.cached_property  # asked for in every scan; the model is frozen
    def state(self) -> StateLayout:
        """Positions, velocities, then accelerations of :attr:`axes`."""
        return axes_layout(self.axes, ("", "v", "a"))

    def _compute(self, dt: float) -> tuple[Array | None, Array]:
        k = len(self.axes)
        F = per_axis(ca_transition(dt), k)
        if self.V is not None:
            g = np.array([[dt * dt / 2.0], [dt], [1.0 if dt > 0 else 0.0]])
            Q = _gain_noise(per_axis(g, k), self.V)
        else:
            q = float(self.q)  # type: ignore[arg-type]
            block = np.array(
                [
                    [dt**5 / 20.0, dt**4 / 8.0, dt**3 / 6.0],
                    [dt**4 / 8.0, dt**3 / 3.0, dt**2 / 2.0],
                    [dt**3 / 6.0, dt**2 / 2.0, dt],
                ]
            )
            Q = per_axis(block * q, k)
        return F, Q
