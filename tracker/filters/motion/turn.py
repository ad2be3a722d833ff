"""Coordinated turns in the x-y plane: at a known rate (linear, ``[x, y, vx, vy]``) and with the
rate in the state (nonlinear, ``[x, y, vx, vy, omega]``), and the turn terms both use."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tracker.errors import InputError
from tracker.filters.motion.base import LinearModel, MemoModel
from tracker.filters.motion.params import density, density_pair, turn_rate
from tracker.filters.state import CV_2D, StateLayout

Array = NDArray[np.float64]


def turn_terms(theta: Any) -> tuple[Any, Any, Any, Any]:
    """``(sin(theta)/theta, (1 - cos theta)/theta, cos theta, sin theta)`` for the turn angle
    theta = omega dt, without 0/0 or cancellation: (1 - cos theta)/theta =
    2 sin^2(theta/2)/theta (1 and 0 at theta = 0)."""
    theta = np.asarray(theta, dtype=float)
    s, c, h = np.sin(theta), np.cos(theta), np.sin(0.5 * theta)
    zero = theta == 0.0
    if not zero.any():
        return s / theta, 2.0 * h * h / theta, c, s
    safe = np.where(zero, 1.0, theta)
    return np.where(zero, 1.0, s / safe), np.where(zero, 0.0, 2.0 * h * h / safe), c, s


#: Below this |theta| the turn-rate derivatives are summed from their Taylor series.
TURN_SERIES_BELOW = 0.5
#: d/dtheta [sin(theta)/theta] = (theta cos theta - sin theta)/theta^2
#:   = theta sum_{k>=1} (-1)^k 2k theta^(2(k-1)) / (2k+1)!
_G1 = [(-1) ** k * 2 * k / math.factorial(2 * k + 1) for k in range(1, 13)]
#: d/dtheta [(1 - cos theta)/theta] = (theta sin theta - (1 - cos theta))/theta^2
#:   = sum_{k>=0} (-1)^k (2k+1) theta^(2k) / (2k+2)!
_G2 = [(-1) ** k * (2 * k + 1) / math.factorial(2 * k + 2) for k in range(0, 12)]


def _series(x: Any, coefficients: list[float]) -> Any:
    """sum_k c_k x^k by Horner's rule (the operations of numpy.polynomial's polyval, without
    importing that package at ``import tracker``)."""
    out = coefficients[-1] + x * 0.0
    for c in reversed(coefficients[:-1]):
        out = c + out * x
    return out


def turn_term_derivatives(theta: Any) -> tuple[Any, Any]:
    """The derivatives in theta of sin(theta)/theta and (1 - cos theta)/theta (their closed
    forms cancel for small theta: a Taylor series below :data:`TURN_SERIES_BELOW`)."""
    theta = np.asarray(theta, dtype=float)
    small = np.abs(theta) < TURN_SERIES_BELOW
    ts = np.where(small, theta, 0.0)
    tl = np.where(small, 1.0, theta)
    t2 = ts * ts
    g1_series = ts * _series(t2, _G1)
    g2_series = _series(t2, _G2)
    s, c = np.sin(tl), np.cos(tl)
    g1_closed = (tl * c - s) / (tl * tl)
    g2_closed = (tl * s - 2.0 * np.sin(0.5 * tl) ** 2) / (tl * tl)
    return np.where(small, g1_series, g1_closed), np.where(small, g2_series, g2_closed)


def _turn_noise(dt: float, qx: float, qy: float, d: int) -> Array:
    """The white-noise-acceleration Q of x and y in ``[x, y, vx, vy, ...]`` (d entries):
    q_x and q_y on the two axes, as Stone Soup's turn models."""
    Q = np.zeros((d, d))
    for i, q in ((0, qx), (1, qy)):
        Q[i, i] = q * dt**3 / 3.0
        Q[i, i + 2] = Q[i + 2, i] = q * dt**2 / 2.0
        Q[i + 2, i + 2] = q * dt
    return Q


@dataclass(frozen=True, eq=False)
class KnownTurnRate(LinearModel):
    """Coordinated turn at a known rate ``omega`` [rad/s] (counter-clockwise positive) in the
    x-y plane, state ``[x, y, vx, vy]`` (Li & Jilkov 2003, the coordinated-turn model with
    known turn rate; Bar-Shalom et al. 2001, sec. 11.7.1; Stone Soup's
    ``KnownTurnRate(turn_noise_diff_coeffs=(q_x, q_y), turn_rate=omega)``).

    With theta = omega dt::

        F(dt) = [[1, 0, sin(theta)/omega,       -(1 - cos theta)/omega],
                 [0, 1, (1 - cos theta)/omega,   sin(theta)/omega     ],
                 [0, 0, cos theta,              -sin theta            ],
                 [0, 0, sin theta,               cos theta            ]]

    computed as dt sinc(theta) and dt sin(theta/2) sinc(theta/2), so that omega = 0 is the
    constant-velocity F exactly (no division by zero).

    ``q`` [m^2/s^3] >= 0, or a pair ``(q_x, q_y)``: white acceleration along x and along y
    (not rotated with the turn), as Stone Soup's::

        Q(dt) = [[q_x dt^3/3, 0, q_x dt^2/2, 0], [0, q_y dt^3/3, 0, q_y dt^2/2],
                 [q_x dt^2/2, 0, q_x dt,     0], [0, q_y dt^2/2, 0, q_y dt    ]]
    """

    omega: float
    q: float | tuple[float, float]
    _memo: dict[float, tuple[Array | None, Array]] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        object.__setattr__(self, "omega", turn_rate(self.omega))
        object.__setattr__(self, "q", density_pair(self.q))

    @property
    def state(self) -> StateLayout:
        """``[x, y, vx, vy]``."""
        return CV_2D

    def _compute(self, dt: float) -> tuple[Array | None, Array]:
        S, C, c, s = (float(v) for v in turn_terms(self.omega * dt))
        F = np.array(
            [
                [1.0, 0.0, dt * S, -dt * C],
                [0.0, 1.0, dt * C, dt * S],
                [0.0, 0.0, c, -s],
                [0.0, 0.0, s, c],
            ]
        )
        qx, qy = self.q  # type: ignore[misc]
        return F, _turn_noise(dt, qx, qy, 4)

    def _key(self) -> tuple[Any, ...]:
        return (self.omega, self.q)


#: The state of :class:`CoordinatedTurn`.
CT_2D = StateLayout(("x", "y", "vx", "vy", "omega"))


@dataclass(frozen=True, eq=False)
class CoordinatedTurn(MemoModel):
    """Coordinated turn with the turn rate in the state, ``[x, y, vx, vy, omega]``
    (nonlinear; Li & Jilkov 2003, the coordinated-turn model with unknown turn rate;
    Bar-Shalom et al. 2001, sec. 11.7.2; Stone Soup's ``ConstantTurn(linear_noise_coeffs=
    (q_x, q_y), turn_noise_coeff=q_omega)`` in the order ``[x, vx, y, vy, omega]``).

    With theta = omega dt, S = sin(theta)/omega, C = (1 - cos theta)/omega::

        f(x, dt) = [x + S vx - C vy,
                    y + C vx + S vy,
                    cos(theta) vx - sin(theta) vy,
                    sin(theta) vx + cos(theta) vy,
                    omega]

    S and C are computed as dt sinc(theta) and dt sin(theta/2) sinc(theta/2): exact at
    omega = 0 (the constant-velocity prediction) and accurate near it. The Jacobian's last
    column, df/domega = [vx S' - vy C', vx C' + vy S', -dt (vx sin + vy cos),
    dt (vx cos - vy sin), 1] with S' = dt^2 d/dtheta sinc(theta) and C' likewise, takes the
    derivatives from their Taylor series for |theta| < :data:`TURN_SERIES_BELOW` (their
    closed forms cancel there); the Jacobian at omega = 0 has df/domega = [-vy dt^2/2,
    vx dt^2/2, -vy dt, vx dt, 1].

    ``q`` (or ``(q_x, q_y)``) [m^2/s^3] >= 0 and ``q_omega`` [rad^2/s^3] >= 0::

        Q(dt) = KnownTurnRate's Q(dt) with Q[omega, omega] = q_omega dt

    Being nonlinear, it has no F(dt): :meth:`F` raises InputError (a Jacobian at some omega
    would silently turn every prediction into that turn); the filter uses :meth:`f` and
    :meth:`jacobian`.
    """

    q: float | tuple[float, float]
    q_omega: float
    _memo: dict[float, tuple[Array | None, Array]] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        object.__setattr__(self, "q", density_pair(self.q))
        object.__setattr__(self, "q_omega", density(self.q_omega, "q_omega"))

    @property
    def state(self) -> StateLayout:
        """``[x, y, vx, vy, omega]``."""
        return CT_2D

    @property
    def linear(self) -> bool:
        """False: the turn rate multiplies the velocity."""
        return False

    def F(self, dt: float) -> Array:
        """Not defined: InputError (class docstring)."""
        raise InputError(
            f"{type(self).__name__} is nonlinear (the turn rate is in the state): it has no "
            "F(dt); predict with f(x, dt) and jacobian(x, dt)",
            "motion",
        )

    def _compute(self, dt: float) -> tuple[Array | None, Array]:
        qx, qy = self.q  # type: ignore[misc]
        Q = _turn_noise(dt, qx, qy, 5)
        Q[4, 4] = self.q_omega * dt
        return None, Q

    def f(self, x: Array, dt: float) -> Array:
        """f(x, dt) of the class docstring for states ``x (..., 5)``."""
        x = np.asarray(x, dtype=float)
        px, py, vx, vy, w = (x[..., i] for i in range(5))
        S, C, c, s = turn_terms(w * dt)
        S, C = dt * S, dt * C
        out = np.empty(x.shape)
        out[..., 0] = px + S * vx - C * vy
        out[..., 1] = py + C * vx + S * vy
        out[..., 2] = c * vx - s * vy
        out[..., 3] = s * vx + c * vy
        out[..., 4] = w
        return out

    def jacobian(self, x: Array, dt: float) -> Array:
        """df/dx at ``x (..., 5)``, shape (..., 5, 5) (class docstring)."""
        x = np.asarray(x, dtype=float)
        vx, vy, w = x[..., 2], x[..., 3], x[..., 4]
        theta = w * dt
        S, C, c, s = turn_terms(theta)
        S, C = dt * S, dt * C
        g1, g2 = turn_term_derivatives(theta)
        dS, dC = dt * dt * g1, dt * dt * g2
        J = np.zeros(x.shape[:-1] + (5, 5))
        J[..., 0, 0] = J[..., 1, 1] = J[..., 4, 4] = 1.0
        J[..., 0, 2], J[..., 0, 3] = S, -C
        J[..., 1, 2], J[..., 1, 3] = C, S
        J[..., 2, 2], J[..., 2, 3] = c, -s
        J[..., 3, 2], J[..., 3, 3] = s, c
        J[..., 0, 4] = vx * dS - vy * dC
        J[..., 1, 4] = vx * dC + vy * dS
        J[..., 2, 4] = -dt * (vx * s + vy * c)
        J[..., 3, 4] = dt * (vx * c - vy * s)
        return J

    def _key(self) -> tuple[Any, ...]:
        return (self.q, self.q_omega)
