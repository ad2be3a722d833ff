"""Singer's model: the acceleration of every axis a first-order Gauss-Markov process (Singer
1970), with its F and Q terms summed without cancellation for small alpha dt."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tracker.errors import InputError
from tracker.filters.motion.base import LinearModel, axes_layout, per_axis
from tracker.filters.motion.params import axes_string, density, real_number
from tracker.filters.state import StateLayout

Array = NDArray[np.float64]


def _horner(coeffs: Sequence[float], u: float) -> float:
    out = 0.0
    for c in reversed(coeffs):
        out = out * u + c
    return out


#: Below this a = alpha dt, the Singer terms are summed from their Taylor series (module
#: docstring of :class:`Singer`); above it, from the closed forms.
SINGER_SERIES_BELOW = 1.0
_NS = 32  # terms: (2a)^m / m! < 1e-17 relative for a < 1 well before m = 32
#: phi2(a) = (a - 1 + e^-a) / a^2 = sum_{m>=2} (-a)^m / m! / a^2
_PHI2 = [(-1) ** m / math.factorial(m) for m in range(2, 2 + _NS)]
#: c00(a) = sum_{m>=5} (-1)^m (4m - 2^m) / (2 m!) a^(m-5)
_C00 = [(-1) ** m * (4 * m - 2**m) / (2 * math.factorial(m)) for m in range(5, 5 + _NS)]
#: c02(a) = sum_{m>=3} (-1)^m (2m - 2^m) / (2 m!) a^(m-3)
_C02 = [(-1) ** m * (2 * m - 2**m) / (2 * math.factorial(m)) for m in range(3, 3 + _NS)]
#: c11(a) = sum_{m>=3} (-1)^m (4 - 2^m) / (2 m!) a^(m-3)
_C11 = [(-1) ** m * (4 - 2**m) / (2 * math.factorial(m)) for m in range(3, 3 + _NS)]


def _phi1(a: float) -> float:
    """(1 - e^-a) / a, 1 at a = 0 (expm1: no cancellation)."""
    return 1.0 if a == 0.0 else -math.expm1(-a) / a


def singer_terms(a: float) -> tuple[Array, Array]:
    """The dimensionless F and Q terms of one Singer axis at a = alpha dt >= 0:
    ``(f (3,), c (3, 3))`` with F[0, 2] = dt^2 f[0], F[1, 2] = dt f[1], F[2, 2] = f[2] and
    Q[i, j] = q dt^(5-i-j) c[i, j] (:class:`Singer`)."""
    e1 = _phi1(a)
    e2 = _phi1(2.0 * a)
    if a < SINGER_SERIES_BELOW:
        phi2 = _horner(_PHI2, a)
        c00 = _horner(_C00, a)
        c02 = _horner(_C02, a)
        c11 = _horner(_C11, a)
    else:
        E1, E2, ea = -math.expm1(-a), -math.expm1(-2.0 * a), math.exp(-a)
        phi2 = (a - E1) / (a * a)
        c00 = ((E2 - 4.0 * a * ea) / a**5 + 2.0 / a**4 - 2.0 / a**3 + 2.0 / (3.0 * a * a)) / 2.0
        c02 = (E2 - 2.0 * a * ea) / (2.0 * a**3)
        c11 = (2.0 / (a * a) + (E2 - 4.0 * E1) / a**3) / 2.0
    c01 = phi2 * phi2 / 2.0
    c12 = e1 * e1 / 2.0
    c22 = e2
    f = np.array([phi2, e1, math.exp(-a)])
    c = np.array([[c00, c01, c02], [c01, c11, c12], [c02, c12, c22]])
    return f, c


@dataclass(frozen=True, eq=False)
class Singer(LinearModel):
    """Singer's model: the acceleration of every axis is a zero-mean first-order Gauss-Markov
    process, da = -alpha a dt + dW, E[dW^2] = q dt (Singer 1970; Li & Jilkov 2003, sec. on
    the Singer model; Stone Soup's ``Singer(damping_coeff=alpha, noise_diff_coeff=q)`` per
    axis).

    Parameters: ``alpha`` [1/s] >= 0, the reciprocal of the maneuver time constant tau
    (Stone Soup's ``damping_coeff``); ``q`` [m^2/s^5] >= 0, the spectral density of the
    driving white noise (Stone Soup's ``noise_diff_coeff``), q = 2 alpha sigma_m^2 for
    Singer's maneuver variance sigma_m^2 (:meth:`from_maneuver`). ``alpha = 0`` is
    :class:`~tracker.filters.motion.constant.ConstantAcceleration` with the same q.

    State as ConstantAcceleration's: positions, velocities, accelerations of ``axes``.

    With a = alpha dt, per axis ``[pos, vel, acc]``::

        F(dt) = [[1, dt, (a - 1 + e^-a) / alpha^2],
                 [0, 1,  (1 - e^-a) / alpha      ],
                 [0, 0,  e^-a                    ]]

        Q(dt) = q [[q00, q01, q02], [q01, q11, q12], [q02, q12, q22]],
        q00 = (1 - e^-2a + 2a + 2a^3/3 - 2a^2 - 4a e^-a) / (2 alpha^5)
        q01 = (a - 1 + e^-a)^2 / (2 alpha^4)
        q02 = (1 - e^-2a - 2a e^-a) / (2 alpha^3)
        q11 = (2a - 4 (1 - e^-a) + 1 - e^-2a) / (2 alpha^3)
        q12 = (1 - e^-a)^2 / (2 alpha^2)
        q22 = (1 - e^-2a) / (2 alpha)

    i.e. Q = q int_0^dt g(t) g(t)^T dt with g(t) the last column of F(t), Stone Soup's
    integral (which it evaluates with ``scipy.integrate.quad``).

    Numerics: written as q00 = q dt^5 c00(a), ..., F[0, 2] = dt^2 phi2(a), the terms c00, c02,
    c11 and phi2 cancel catastrophically for small a (q00 loses all its digits near
    a = 1e-3 in the form above). For a < :data:`SINGER_SERIES_BELOW` (= 1) they are summed
    from their Taylor series in a (32 terms, exact coefficients, Horner's rule: about
    one ulp), above it from the closed forms divided through by a^5 (no overflow for large a,
    a relative error below ~1e-14 at a = 1); (1 - e^-a)/a and (1 - e^-2a)/(2a) use expm1.
    So alpha -> 0 tends smoothly to constant acceleration, and the Q of tiny alpha dt keeps
    its digits.
    """

    alpha: float
    q: float
    axes: str = "xy"
    _memo: dict[float, tuple[Array | None, Array]] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        object.__setattr__(self, "alpha", real_number(self.alpha, "alpha", "the damping alpha"))
        object.__setattr__(self, "q", density(self.q))
        axes_string(self.axes)

    @classmethod
    def from_maneuver(cls, tau: float, sigma: float, axes: str = "xy") -> Singer:
        """Singer's parameterisation: maneuver time constant ``tau`` [s] > 0 and maneuver
        standard deviation ``sigma`` [m/s^2] >= 0: alpha = 1/tau, q = 2 alpha sigma^2."""
        tau = real_number(tau, "tau", "the maneuver time constant tau")
        if tau <= 0.0:
            raise InputError(f"the maneuver time constant tau must be > 0, got {tau!r}", "tau")
        sigma = real_number(sigma, "sigma", "the maneuver standard deviation sigma")
        alpha = 1.0 / tau
        return cls(alpha=alpha, q=2.0 * alpha * sigma * sigma, axes=axes)

    @property
    def state(self) -> StateLayout:
        """Positions, velocities, then accelerations of :attr:`axes`."""
        return axes_layout(self.axes, ("", "v", "a"))

    def _compute(self, dt: float) -> tuple[Array | None, Array]:
        k = len(self.axes)
        f, c = singer_terms(self.alpha * dt)
        F1 = np.array([[1.0, dt, dt * dt * f[0]], [0.0, 1.0, dt * f[1]], [0.0, 0.0, f[2]]])
        powers = np.array([[dt**5, dt**4, dt**3], [dt**4, dt**3, dt**2], [dt**3, dt**2, dt]])
        return per_axis(F1, k), per_axis(self.q * powers * c, k)

    def _key(self) -> tuple[Any, ...]:
        return (self.alpha, self.q, self.axes)
