"""The Ornstein-Uhlenbeck velocity model: every axis's velocity a mean-reverting (first-order
Gauss-Markov) process, so that its variance stays bounded over long coasts, with its F and Q
terms summed without cancellation for small k dt."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tracker.errors import InputError
from tracker.filters.motion.base import LinearModel, axes_layout, per_axis
from tracker.filters.motion.params import axes_string, density, real_number
from tracker.filters.state import StateLayout

Array = NDArray[np.float64]

#: Below this u = k dt the position variance term c00 is summed from its Taylor series
#: (:class:`OrnsteinUhlenbeck`); above it, from its closed form.
OU_SERIES_BELOW = 1.0
_NS = 32  # terms: 2^m / m! < 1e-17 relative for u < 1 well before m = 32
#: c00(u) = (u - 2 (1 - e^-u) + (1 - e^-2u) / 2) / u^3 = sum_{m>=3} (-1)^m (2 - 2^(m-1)) / m!
#: u^(m-3)
_C00 = [(-1) ** m * (2 - 2 ** (m - 1)) / math.factorial(m) for m in range(3, 3 + _NS)]


def _phi1(u: float) -> float:
    """(1 - e^-u) / u, 1 at u = 0 (expm1: no cancellation)."""
    return 1.0 if u == 0.0 else -math.expm1(-u) / u


def _c00(u: float) -> float:
    if u < OU_SERIES_BELOW:
        out = 0.0
        for c in reversed(_C00):
            out = out * u + c
        return out
    return (u + 2.0 * math.expm1(-u) - 0.5 * math.expm1(-2.0 * u)) / u**3


def ou_terms(u: float) -> tuple[Array, Array]:
    """The dimensionless F and Q terms of one axis at u = k dt >= 0: ``(f (2,), c (2, 2))``
    with F[0, 1] = dt f[0], F[1, 1] = f[1] and Q[i, j] = q dt^(3-i-j) c[i, j]
    (:class:`OrnsteinUhlenbeck`)."""
    e1 = _phi1(u)
    c01 = 0.5 * e1 * e1
    c = np.array([[_c00(u), c01], [c01, _phi1(2.0 * u)]])
    return np.array([e1, math.exp(-u)]), c


@dataclass(frozen=True, eq=False)
class OrnsteinUhlenbeck(LinearModel):
    """Nearly constant velocity with mean reversion: the velocity of every axis is an
    Ornstein-Uhlenbeck process, dv = -k v dt + dW, E[dW^2] = q dt, and dx = v dt (Stone
    Soup's ``OrnsteinUhlenbeck(noise_diff_coeff=q, damping_coeff=k)`` per axis; Li & Jilkov
    2003, the first-order Gauss-Markov velocity). A target whose speed is bounded (a ship, a
    car, a pedestrian) keeps a bounded velocity spread however long it coasts: the velocity
    variance tends to q / (2k), where the constant-velocity model's grows as q dt without end.

    Parameters: ``k`` [1/s] >= 0, the reciprocal of the velocity's correlation time tau;
    ``q`` [m^2/s^3] >= 0, the spectral density of the driving white acceleration (q = 2 k
    sigma^2 for a stationary velocity std sigma per axis: :meth:`from_speed`). ``k = 0`` is
    :class:`~tracker.filters.motion.constant.ConstantVelocity` with the same q.

    State as ConstantVelocity's: the positions of ``axes`` then their velocities (``[x, y,
    vx, vy]`` for ``"xy"``), so that it shares an IMM's common state with the
    constant-velocity models without a map.

    With u = k dt, per axis ``[pos, vel]``::

        F(dt) = [[1, (1 - e^-u) / k],
                 [0, e^-u          ]]

        Q(dt) = q [[(u - 2 (1 - e^-u) + (1 - e^-2u) / 2) / k^3, (1 - e^-u)^2 / (2 k^2)],
                   [(1 - e^-u)^2 / (2 k^2),                     (1 - e^-2u) / (2 k)   ]]

    i.e. Q = q int_0^dt g(t) g(t)^T dt with g(t) the last column of F(t). Written as
    Q[0, 0] = q dt^3 c00(u), ..., F[0, 1] = dt (1 - e^-u) / u, the term c00 cancels
    catastrophically for small u; below :data:`OU_SERIES_BELOW` (= 1) it is summed from its
    Taylor series (exact coefficients, Horner's rule), above it from the closed form divided
    through by u^3; the others use expm1. Q(a + b) = F(b) Q(a) F(b)^T + Q(b) and F(a + b) =
    F(b) F(a): two scans dt/2 apart predict as one scan dt apart.
    """

    k: float
    q: float
    axes: str = "xy"
    _memo: dict[float, tuple[Array | None, Array]] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        object.__setattr__(self, "k", real_number(self.k, "k", "the damping k"))
        object.__setattr__(self, "q", density(self.q))
        axes_string(self.axes)

    @classmethod
    def from_speed(cls, tau: float, sigma: float, axes: str = "xy") -> OrnsteinUhlenbeck:
        """The velocity's correlation time ``tau`` [s] > 0 and stationary standard deviation
        ``sigma`` [m/s] >= 0 per axis: k = 1/tau, q = 2 k sigma^2."""
        tau = real_number(tau, "tau", "the correlation time tau")
        if tau <= 0.0:
            raise InputError(f"the correlation time tau must be > 0, got {tau!r}", "tau")
        sigma = real_number(sigma, "sigma", "the velocity standard deviation sigma")
        k = 1.0 / tau
        return cls(k=k, q=2.0 * k * sigma * sigma, axes=axes)

    @functools.cached_property  # asked for in every scan; the model is frozen
    def state(self) -> StateLayout:
        """The positions of :attr:`axes`, then their velocities."""
        return axes_layout(self.axes, ("", "v"))

    def _compute(self, dt: float) -> tuple[Array | None, Array]:
        f, c = ou_terms(self.k * dt)
        F1 = np.array([[1.0, dt * f[0]], [0.0, f[1]]])
        powers = np.array([[dt**3, dt**2], [dt**2, dt]])
        return per_axis(F1, len(self.axes)), per_axis(self.q * powers * c, len(self.axes))

    def _key(self) -> tuple[Any, ...]:
        return (self.k, self.q, self.axes)
