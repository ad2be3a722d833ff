"""Motion models: Gaussian transition models x(t + dt) = f(x(t), dt) + w, w ~ N(0, Q(dt)), each
a component that declares its state (:class:`~tracker.filters.state.StateLayout`).

Built in (SI units; ``k`` is the number of axes of a model's ``axes`` string, e.g. 2 for
``"xy"``):

* :class:`ConstantVelocity` -- nearly constant velocity (white-noise acceleration), the model of
  the paper's appendix; state ``[positions, velocities]``, e.g. ``[x, y, vx, vy]`` (paper
  eq_state_vector) or ``[x, y, z, vx, vy, vz]``;
* :class:`ConstantAcceleration` -- nearly constant acceleration (white-noise jerk, or the
  discrete Wiener-process acceleration); state ``[positions, velocities, accelerations]``;
* :class:`Singer` -- acceleration as a first-order Gauss-Markov process (Singer 1970); state as
  ConstantAcceleration's;
* :class:`KnownTurnRate` -- coordinated turn at a known rate (linear); state ``[x, y, vx, vy]``;
* :class:`CoordinatedTurn` -- coordinated turn with the turn rate in the state (nonlinear);
  state ``[x, y, vx, vy, omega]``;
* :class:`Combined` -- independent blocks side by side (e.g. a turn in x-y with a vertical
  constant-velocity block ``[z, vz]``);
* :class:`LinearMotion` -- a linear model from the user's F(dt) and Q(dt).

All of them are frozen dataclasses, equal and hashed by their parameters, and keep F(dt) and
Q(dt) of the last few dt (read-only arrays): a tracker steps with one or two dt.
:func:`check_motion_model` checks any object that claims to be a motion model (the tracker calls
it once, at construction).

Time steps are ``dt >= 0``. ``dt = 0`` gives F = I and Q = 0 for every built-in model: a second
scan at the same time (another sensor) moves no track and adds no noise. (The discrete
Wiener-process acceleration, ``ConstantAcceleration(V=...)``, adds its increment V at every
step of positive length however short; at dt = 0 there is no step.)

Sources: Y. Bar-Shalom, X. R. Li, T. Kirubarajan, *Estimation with Applications to Tracking and
Navigation* (2001), ch. 6 (white-noise acceleration, Wiener-process acceleration); X. R. Li and
V. P. Jilkov, "Survey of maneuvering target tracking, part I: dynamic models", IEEE Trans. AES
39(4), 2003 (the survey below); R. A. Singer, "Estimating optimal tracking filter performance
for manned maneuvering targets", IEEE Trans. AES 6(4), 1970; Stone Soup 1.9.1
(``stonesoup.models.transition.linear`` and ``.nonlinear``), whose F and Q the tests compare
with ours (tests/test_motion_models.py, fixture tests/data/stonesoup_motion.json).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.polynomial import polynomial as _poly
from numpy.typing import ArrayLike, NDArray

from tracker.errors import InputError
from tracker.filters.state import AXES, CV_2D, StateLayout, require_tracking_state

Array = NDArray[np.float64]

#: The dimension of the paper's state ``[x, y, vx, vy]`` (:data:`~tracker.filters.state.CV_2D`).
STATE_DIM = CV_2D.dim

#: How many (dt -> F, Q) a model keeps before it forgets them all.
MEMO_SIZE = 8


# --------------------------------------------------------------------------------------------
# Constant velocity: the paper's appendix, for k = 1, 2 or 3 axes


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


def cv_process_noise(dt: float, V: ArrayLike) -> Array:
    """Q = G(dt) V G(dt)^T for a (k, k) acceleration covariance V (discrete white noise)."""
    V = np.asarray(V, dtype=float)
    G = cv_noise_gain(dt, V.shape[0])
    Q = G @ V @ G.T
    return 0.5 * (Q + Q.T)


def cv_process_noise_continuous(dt: float, q: float, k: int = 2) -> Array:
    """Q of continuous white-noise acceleration with spectral density ``q`` [m^2/s^3] per axis,
    k axes: ``q [[dt^3/3, dt^2/2], [dt^2/2, dt]]`` per axis.

    Delegates to ``filterpy.common.Q_continuous_white_noise`` in the state order (positions,
    then velocities: ``order_by_dim=False``). (filterpy is imported here, on first use: it loads
    scipy.stats, which would make ``import tracker`` slow.)
    """
    from filterpy.common import Q_continuous_white_noise

    return np.asarray(
        Q_continuous_white_noise(
            dim=2, dt=dt, spectral_density=q, block_size=k, order_by_dim=False
        ),
        dtype=float,
    )


# --------------------------------------------------------------------------------------------
# The protocol


@runtime_checkable
class MotionModel(Protocol):
    """A Gaussian motion model on the state :attr:`state`: x(t + dt) = f(x(t), dt) + w,
    w ~ N(0, Q(dt)).

    A linear model (``linear`` True) has f(x, dt) = F(dt) x; the Kalman filter predicts with
    F and Q. A nonlinear one is predicted by the extended Kalman filter (``jacobian``, F at x)
    or the unscented one (``f`` on sigma points); its ``F`` is not used (the built-in
    nonlinear models raise InputError from it).
    """

    @property
    def state(self) -> StateLayout:
        """The state the model moves: its entries' names and order (d entries)."""

    @property
    def linear(self) -> bool:
        """Whether f(x, dt) = F(dt) x."""

    def F(self, dt: float) -> Array:
        """The transition matrix F(dt), shape (d, d) (a linear model's)."""

    def Q(self, dt: float) -> Array:
        """The process noise covariance Q(dt), shape (d, d), symmetric positive semi-definite."""

    def f(self, x: Array, dt: float) -> Array:
        """The predicted states f(x, dt) of states ``x (..., d)``."""

    def jacobian(self, x: Array, dt: float) -> Array:
        """df/dx at ``x (..., d)``, shape (..., d, d) (F(dt) broadcast for a linear model)."""


# --------------------------------------------------------------------------------------------
# Parameter checks


def _number(value: object, where: str, what: str, minimum: float | None = 0.0) -> float:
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


def _density(value: object, where: str = "q") -> float:
    """A spectral density / diffusion coefficient: finite and >= 0."""
    return _number(value, where, f"spectral density {where}")


def _density_pair(value: object, where: str = "q") -> tuple[float, float]:
    """``q`` or ``(q_x, q_y)``: the densities of the x and y axes."""
    if isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_):
        q = _density(value, where)
        return (q, q)
    if isinstance(value, str) or not isinstance(value, Sequence | np.ndarray) or len(value) != 2:
        raise InputError(
            f"must be a spectral density >= 0 or a pair (q_x, q_y) of them, got {value!r}",
            where,
        )
    return (_density(value[0], where), _density(value[1], where))


def _turn_rate(value: object, where: str = "omega") -> float:
    """A turn rate [rad/s]: finite, either sign (counter-clockwise positive)."""
    return _number(value, where, "the turn rate", minimum=None)


def _axes(axes: object, where: str = "axes") -> str:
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


def _covariance(value: object, k: int, axes: str, where: str = "V") -> Array:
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


def _one_of(q: object, V: object, model: str) -> None:
    if (q is None) == (V is None):
        raise InputError(f"{model} needs exactly one of q or V", "motion")


def _check_q_or_V(model: Any, name: str) -> None:
    """Exactly one of ``model.q`` (a spectral density) or ``model.V`` (a k x k covariance for
    the k ``model.axes``), checked and stored as a float or a symmetric array."""
    _one_of(model.q, model.V, name)
    axes = _axes(model.axes)
    if model.q is not None:
        object.__setattr__(model, "q", _density(model.q))
    if model.V is not None:
        object.__setattr__(model, "V", _covariance(model.V, len(axes), axes))


def _array_key(a: Array | None) -> tuple[Any, ...] | None:
    return None if a is None else (a.shape, a.tobytes())


def _layout(axes: str, prefixes: Sequence[str]) -> StateLayout:
    """``[positions, velocities, ...]``: every prefix (``""``, ``"v"``, ``"a"``) over the axes."""
    names = tuple(p + a for p in prefixes for a in axes)
    return CV_2D if names == CV_2D.names else StateLayout(names)


# --------------------------------------------------------------------------------------------
# Shared machinery: memo of F and Q, equality by parameters, the linear model's f and jacobian


class _Model:
    """F/Q memo and parameter equality of the built-in models (``_compute``, ``_key``)."""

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


class _LinearModel(_Model):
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


def _per_axis(block: Array, k: int) -> Array:
    """A per-axis (n, n) block over k axes in the order [derivative 0 of every axis, derivative
    1 of every axis, ...]: ``kron(block, I_k)``."""
    return np.asarray(np.kron(block, np.eye(k)), dtype=np.float64)


# --------------------------------------------------------------------------------------------
# Constant velocity


@dataclass(frozen=True, eq=False)
class ConstantVelocity(_LinearModel):
    """Nearly constant velocity (white-noise acceleration) along 1, 2 or 3 axes.

    State: the positions of ``axes`` then their velocities, e.g. ``[x, y, vx, vy]`` for the
    default ``axes="xy"`` (paper eq_state_vector), ``[x, y, z, vx, vy, vz]`` for ``"xyz"``,
    ``[z, vz]`` for a vertical ``"z"`` block of a :class:`Combined` model.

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

    q: float | None = None
    V: Array | None = field(default=None)
    axes: str = "xy"
    _memo: dict[float, tuple[Array | None, Array]] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        _check_q_or_V(self, "ConstantVelocity")

    @property
    def state(self) -> StateLayout:
        """The positions of :attr:`axes`, then their velocities (``[x, y, vx, vy]`` for
        ``"xy"``, :data:`~tracker.filters.state.CV_2D`)."""
        return _layout(self.axes, ("", "v"))

    def _compute(self, dt: float) -> tuple[Array | None, Array]:
        k = len(self.axes)
        F = cv_transition(dt, k)
        if self.V is not None:
            Q = cv_process_noise(dt, self.V)
        else:
            Q = cv_process_noise_continuous(dt, float(self.q), k)  # type: ignore[arg-type]
        return F, Q

    def _key(self) -> tuple[Any, ...]:
        return (self.q, _array_key(self.V), self.axes)


# --------------------------------------------------------------------------------------------
# Constant acceleration


def ca_transition(dt: float) -> Array:
    """F(dt) of one axis of the constant-acceleration model, ``[pos, vel, acc]``."""
    return np.array([[1.0, dt, dt * dt / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])


@dataclass(frozen=True, eq=False)
class ConstantAcceleration(_LinearModel):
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

    q: float | None = None
    V: Array | None = field(default=None)
    axes: str = "xy"
    _memo: dict[float, tuple[Array | None, Array]] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        _check_q_or_V(self, "ConstantAcceleration")

    @property
    def state(self) -> StateLayout:
        """Positions, velocities, then accelerations of :attr:`axes`."""
        return _layout(self.axes, ("", "v", "a"))

    def _compute(self, dt: float) -> tuple[Array | None, Array]:
        k = len(self.axes)
        F = _per_axis(ca_transition(dt), k)
        if self.V is not None:
            g = np.array([[dt * dt / 2.0], [dt], [1.0 if dt > 0 else 0.0]])
            G = _per_axis(g, k)
            Q = G @ self.V @ G.T
            Q = 0.5 * (Q + Q.T)
        else:
            q = float(self.q)  # type: ignore[arg-type]
            block = np.array(
                [
                    [dt**5 / 20.0, dt**4 / 8.0, dt**3 / 6.0],
                    [dt**4 / 8.0, dt**3 / 3.0, dt**2 / 2.0],
                    [dt**3 / 6.0, dt**2 / 2.0, dt],
                ]
            )
            Q = _per_axis(block * q, k)
        return F, Q

    def _key(self) -> tuple[Any, ...]:
        return (self.q, _array_key(self.V), self.axes)


# --------------------------------------------------------------------------------------------
# Singer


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
class Singer(_LinearModel):
    """Singer's model: the acceleration of every axis is a zero-mean first-order Gauss-Markov
    process, da = -alpha a dt + dW, E[dW^2] = q dt (Singer 1970; Li & Jilkov 2003, sec. on
    the Singer model; Stone Soup's ``Singer(damping_coeff=alpha, noise_diff_coeff=q)`` per
    axis).

    Parameters: ``alpha`` [1/s] >= 0, the reciprocal of the maneuver time constant tau
    (Stone Soup's ``damping_coeff``); ``q`` [m^2/s^5] >= 0, the spectral density of the
    driving white noise (Stone Soup's ``noise_diff_coeff``), q = 2 alpha sigma_m^2 for
    Singer's maneuver variance sigma_m^2 (:meth:`from_maneuver`). ``alpha = 0`` is
    :class:`ConstantAcceleration` with the same q.

    State as :class:`ConstantAcceleration`'s: positions, velocities, accelerations of ``axes``.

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
        object.__setattr__(self, "alpha", _number(self.alpha, "alpha", "the damping alpha"))
        object.__setattr__(self, "q", _density(self.q))
        _axes(self.axes)

    @classmethod
    def from_maneuver(cls, tau: float, sigma: float, axes: str = "xy") -> Singer:
        """Singer's parameterisation: maneuver time constant ``tau`` [s] > 0 and maneuver
        standard deviation ``sigma`` [m/s^2] >= 0: alpha = 1/tau, q = 2 alpha sigma^2."""
        tau = _number(tau, "tau", "the maneuver time constant tau")
        if tau <= 0.0:
            raise InputError(f"the maneuver time constant tau must be > 0, got {tau!r}", "tau")
        sigma = _number(sigma, "sigma", "the maneuver standard deviation sigma")
        alpha = 1.0 / tau
        return cls(alpha=alpha, q=2.0 * alpha * sigma * sigma, axes=axes)

    @property
    def state(self) -> StateLayout:
        """Positions, velocities, then accelerations of :attr:`axes`."""
        return _layout(self.axes, ("", "v", "a"))

    def _compute(self, dt: float) -> tuple[Array | None, Array]:
        k = len(self.axes)
        f, c = singer_terms(self.alpha * dt)
        F1 = np.array([[1.0, dt, dt * dt * f[0]], [0.0, 1.0, dt * f[1]], [0.0, 0.0, f[2]]])
        powers = np.array([[dt**5, dt**4, dt**3], [dt**4, dt**3, dt**2], [dt**3, dt**2, dt]])
        return _per_axis(F1, k), _per_axis(self.q * powers * c, k)

    def _key(self) -> tuple[Any, ...]:
        return (self.alpha, self.q, self.axes)


# --------------------------------------------------------------------------------------------
# Turns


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


def turn_term_derivatives(theta: Any) -> tuple[Any, Any]:
    """The derivatives in theta of sin(theta)/theta and (1 - cos theta)/theta (their closed
    forms cancel for small theta: a Taylor series below :data:`TURN_SERIES_BELOW`)."""
    theta = np.asarray(theta, dtype=float)
    small = np.abs(theta) < TURN_SERIES_BELOW
    ts = np.where(small, theta, 0.0)
    tl = np.where(small, 1.0, theta)
    t2 = ts * ts
    g1_series = ts * _poly.polyval(t2, _G1)
    g2_series = _poly.polyval(t2, _G2)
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
class KnownTurnRate(_LinearModel):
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
        object.__setattr__(self, "omega", _turn_rate(self.omega))
        object.__setattr__(self, "q", _density_pair(self.q))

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
class CoordinatedTurn(_Model):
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
        object.__setattr__(self, "q", _density_pair(self.q))
        object.__setattr__(self, "q_omega", _density(self.q_omega, "q_omega"))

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


# --------------------------------------------------------------------------------------------
# Combined


def _block_diag(blocks: Sequence[Array]) -> Array:
    d = sum(b.shape[-1] for b in blocks)
    out = np.zeros((d, d))
    i = 0
    for b in blocks:
        n = b.shape[-1]
        out[i : i + n, i : i + n] = b
        i += n
    return out


_MODEL_METHODS = ("F", "Q", "f", "jacobian")


@dataclass(frozen=True, eq=False, init=False, repr=False)
class Combined(_Model):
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
                callable(getattr(block, m, None)) for m in _MODEL_METHODS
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


# --------------------------------------------------------------------------------------------
# A user's linear model


@dataclass(frozen=True, eq=False)
class LinearMotion(_LinearModel):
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


# --------------------------------------------------------------------------------------------
# Checking a model


def _call(what: str, fn: Callable[[], Any], where: str) -> Array:
    try:
        return np.asarray(fn(), dtype=float)
    except InputError:
        raise
    except Exception as exc:  # a user model's own failure, reported where it was given
        raise InputError(f"{what} failed: {type(exc).__name__}: {exc}", where) from exc


def _check_square(name: str, M: Array, state: StateLayout, where: str) -> None:
    d = state.dim
    if M.shape != (d, d):
        raise InputError(f"{name} has shape {M.shape}, the state {state} has {d} entries", where)
    if not np.all(np.isfinite(M)):
        raise InputError(f"{name} has entries that are not finite", where)


def _check_turn_rates(motion: object, where: str) -> None:
    omega = getattr(motion, "omega", None)
    if omega is not None and not (isinstance(omega, numbers.Real) and math.isfinite(float(omega))):
        raise InputError(f"the turn rate omega must be finite, got {omega!r}", where)
    for block in getattr(motion, "blocks", ()) or ():
        _check_turn_rates(block, where)


def check_motion_model(motion: object, where: str = "motion") -> None:
    """InputError naming ``where`` unless ``motion`` is a usable motion model: a
    :class:`~tracker.filters.state.StateLayout` ``state`` of a whole tracking state
    (:func:`~tracker.filters.state.require_tracking_state`), a bool ``linear``, a finite turn
    rate ``omega`` where it has one, F(1) (a linear model's) of shape (d, d) and finite,
    Q(1) of shape (d, d), finite, symmetric and positive semi-definite (eigenvalues
    >= -1e-9 max|Q|), and for a nonlinear model f and jacobian at two states of shapes
    (2, d) and (2, d, d), finite."""
    if not all(callable(getattr(motion, m, None)) for m in _MODEL_METHODS):
        raise InputError(
            f"must be a motion model (state, linear, F, Q, f, jacobian) such as "
            f"ConstantVelocity(q=...), got {motion!r}",
            where,
        )
    state = getattr(motion, "state", None)
    if not isinstance(state, StateLayout):
        raise InputError(f"the motion model's state must be a StateLayout, got {state!r}", where)
    require_tracking_state(state, where)
    linear = getattr(motion, "linear", None)
    if not isinstance(linear, bool | np.bool_):
        raise InputError(f"the motion model's linear must be True or False, got {linear!r}", where)
    _check_turn_rates(motion, where)
    m: Any = motion
    d = state.dim
    if linear:
        _check_square("F", _call("F(1.0)", lambda: m.F(1.0), where), state, where)
    Q = _call("Q(1.0)", lambda: m.Q(1.0), where)
    _check_square("Q", Q, state, where)
    scale = float(np.max(np.abs(Q))) if Q.size else 0.0
    asym = float(np.max(np.abs(Q - Q.T))) if Q.size else 0.0
    if asym > 1e-9 * scale:
        raise InputError(
            f"Q is not symmetric (Q(1.0) - Q(1.0)^T has an entry {asym:.3g}, max |Q| is "
            f"{scale:.3g})",
            where,
        )
    if scale > 0.0:
        low = float(np.linalg.eigvalsh(0.5 * (Q + Q.T)).min())
        if low < -1e-9 * scale:
            raise InputError(
                f"Q is not positive semi-definite (Q(1.0) has the eigenvalue {low:.3g}, max |Q| "
                f"is {scale:.3g})",
                where,
            )
    if not linear:
        x = np.zeros((2, d))
        x[1] = 0.5
        fx = _call("f(x, 1.0)", lambda: m.f(x, 1.0), where)
        if fx.shape != (2, d) or not np.all(np.isfinite(fx)):
            raise InputError(
                f"f of states (2, {d}) must be finite of shape (2, {d}), got shape {fx.shape}",
                where,
            )
        J = _call("jacobian(x, 1.0)", lambda: m.jacobian(x, 1.0), where)
        if J.shape != (2, d, d) or not np.all(np.isfinite(J)):
            raise InputError(
                f"jacobian of states (2, {d}) must be finite of shape (2, {d}, {d}), got shape "
                f"{J.shape}",
                where,
            )
