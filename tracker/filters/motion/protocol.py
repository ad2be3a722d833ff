"""The motion model's protocol, and :func:`check_motion_model`, which checks any object that
claims to be one (the tracker calls it once, at construction)."""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from tracker.errors import InputError
from tracker.filters.state import StateLayout, require_tracking_state

Array = NDArray[np.float64]

#: The methods every motion model has.
MODEL_METHODS = ("F", "Q", "f", "jacobian")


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


def _checked_state(motion: object, where: str) -> tuple[StateLayout, bool]:
    """The model's state and ``linear``, checked: the methods of a motion model, a whole
    tracking state, a bool ``linear`` and finite turn rates."""
    if not all(callable(getattr(motion, m, None)) for m in MODEL_METHODS):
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
    return state, bool(linear)


def _check_noise(m: Any, state: StateLayout, where: str) -> None:
    """Q(1) of shape (d, d), finite, symmetric and positive semi-definite."""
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


def _check_nonlinear(m: Any, d: int, where: str) -> None:
    """f and jacobian at two states: shapes (2, d) and (2, d, d), finite."""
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


def check_motion_model(motion: object, where: str = "motion") -> None:
    """InputError naming ``where`` unless ``motion`` is a usable motion model: a
    :class:`~tracker.filters.state.StateLayout` ``state`` of a whole tracking state
    (:func:`~tracker.filters.state.require_tracking_state`), a bool ``linear``, a finite turn
    rate ``omega`` where it has one, F(1) (a linear model's) of shape (d, d) and finite,
    Q(1) of shape (d, d), finite, symmetric and positive semi-definite (eigenvalues
    >= -1e-9 max|Q|), and for a nonlinear model f and jacobian at two states of shapes
    (2, d) and (2, d, d), finite."""
    state, linear = _checked_state(motion, where)
    m: Any = motion
    if linear:
        _check_square("F", _call("F(1.0)", lambda: m.F(1.0), where), state, where)
    _check_noise(m, state, where)
    if not linear:
        _check_nonlinear(m, state.dim, where)
