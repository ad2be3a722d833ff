"""The filters through filterpy's own per-track filter objects: the reference the batched
filters (:mod:`tracker.filters.gaussian`, :mod:`tracker.filters.unscented`) are tested against.

:class:`FilterpyFilter` runs the :class:`~tracker.filters.gaussian.Filter` protocol of an
extended or unscented Kalman filter one track at a time with

* ``filterpy.kalman.KalmanFilter`` for a linear motion model's prediction and a linear
  measurement model's update (under either method);
* ``filterpy.kalman.ExtendedKalmanFilter`` for the extended filter's nonlinear models: the
  prediction with F the motion model's Jacobian at x and x moved by f (``predict_x``
  overridden, as filterpy's documentation recommends for a nonlinear f), the update with the
  measurement model's Jacobian, h and residual;
* ``filterpy.kalman.UnscentedKalmanFilter`` with ``MerweScaledSigmaPoints(d, alpha, beta,
  kappa)`` for the unscented filter's nonlinear models.

The tracker selects this path with ``filter_backend="filterpy"``
(:func:`~tracker.filters.registry.make_filter`). The module functions :func:`predict` and
:func:`update_one` are the Kalman / extended Kalman steps of one track for callers that step
tracks one by one.

filterpy is imported where it is used: it loads scipy.stats, which ``import tracker`` and the
batched path do not need.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tracker.errors import InputError
from tracker.filters.gaussian import ExtendedKalmanFilter, Filter
from tracker.filters.measurement import MeasurementModel
from tracker.filters.motion import MotionModel
from tracker.filters.unscented import UnscentedKalmanFilter
from tracker.linalg import symmetrize

Array = NDArray[np.float64]


def _each_row(
    kf: Any, x: Array, P: Array, step: Callable[[Any, int], object]
) -> tuple[Array, Array]:
    """Every row i of ``x (K, d)``, ``P (K, d, d)`` through the filterpy object ``kf``: its x
    and P set to the row's, ``step(kf, i)``, its x and P read back. Returns (x, P), P
    symmetrised."""
    k, d = x.shape
    x_out = np.empty((k, d))
    P_out = np.empty((k, d, d))
    for i in range(k):
        kf.x = np.array(x[i], dtype=float)
        kf.P = np.array(P[i], dtype=float)
        step(kf, i)
        x_out[i] = np.ravel(kf.x)
        P_out[i] = kf.P
    return x_out, symmetrize(P_out)


def predict(
    x: NDArray[np.float64], P: NDArray[np.float64], F: NDArray[np.float64], Q: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """filterpy ``KalmanFilter.predict`` for each track; F, Q (d, d) or (N, d, d)."""
    from filterpy.kalman import KalmanFilter

    n, dim_x = x.shape
    Fs = np.broadcast_to(F, (n, dim_x, dim_x))
    Qs = np.broadcast_to(Q, (n, dim_x, dim_x))
    kf = KalmanFilter(dim_x=dim_x, dim_z=1)
    return _each_row(kf, x, P, lambda kf, i: kf.predict(F=Fs[i], Q=Qs[i]))


def update_one(
    x: NDArray[np.float64],
    P: NDArray[np.float64],
    z: NDArray[np.float64],
    R: NDArray[np.float64],
    model: MeasurementModel,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """One track, one detection: filterpy KalmanFilter (linear) or ExtendedKalmanFilter update."""
    kf = _kalman_object(model, x.shape[0])
    kf.x = x.copy()
    kf.P = P.copy()
    _kalman_update(kf, z, R, model)
    return np.asarray(kf.x, float).reshape(x.shape[0]), symmetrize(np.asarray(kf.P, float))


def _kalman_object(model: MeasurementModel, dim_x: int) -> Any:
    """filterpy's ``KalmanFilter`` for a linear ``model``, its ``ExtendedKalmanFilter``
    otherwise."""
    from filterpy.kalman import ExtendedKalmanFilter as FilterpyEKF
    from filterpy.kalman import KalmanFilter

    if model.linear:
        return KalmanFilter(dim_x=dim_x, dim_z=model.dim)
    return FilterpyEKF(dim_x=dim_x, dim_z=model.dim)


def _kalman_update(kf: Any, z: Array, R: Array, model: MeasurementModel) -> None:
    """The update of :func:`_kalman_object`'s ``kf`` (its x and P set) with ``z``, ``R``: H the
    model's Jacobian; for the extended filter its h and residual too."""
    if model.linear:
        kf.update(np.asarray(z, float), R=R, H=np.asarray(model.jacobian(kf.x)))
    else:
        kf.update(
            np.asarray(z, float),
            HJacobian=lambda s: np.asarray(model.jacobian(np.ravel(s))),
            Hx=lambda s: np.asarray(model.h(np.ravel(s))),
            R=R,
            residual=model.residual,
        )


@lru_cache(maxsize=1)
def _motion_ekf_class() -> type:
    """filterpy's ExtendedKalmanFilter whose ``predict_x`` moves x by a motion model's f (set
    ``motion`` and ``dt`` on the instance); its F is the Jacobian at x, set by the caller."""
    from filterpy.kalman import ExtendedKalmanFilter as FilterpyEKF

    class MotionEKF(FilterpyEKF):  # type: ignore[misc]
        motion: MotionModel
        dt: float
        x: Array

        def predict_x(self, u: object = 0) -> None:
            state = np.asarray(self.x, dtype=np.float64)
            self.x = np.asarray(self.motion.f(state, self.dt), dtype=np.float64)

    return MotionEKF


def _merwe_points(method: UnscentedKalmanFilter, d: int) -> Any:
    from filterpy.kalman import MerweScaledSigmaPoints

    return MerweScaledSigmaPoints(d, alpha=method.alpha, beta=method.beta, kappa=method.kappa)


def _wrapped_mean(model: MeasurementModel) -> Any:
    """filterpy's ``z_mean_fn`` for ``model``: Z_0 + sum_i Wm_i residual(Z_i, Z_0), the mean of
    :func:`tracker.filters.unscented.unscented_transform` (angles averaged across the wrap)."""

    def mean(sigmas: Array, Wm: Array) -> Array:
        sigmas = np.asarray(sigmas, float)
        return sigmas[0] + np.asarray(Wm) @ np.asarray(model.residual(sigmas, sigmas[0]), float)

    return mean


def _not_used(*args: object) -> Array:
    raise AssertionError("filterpy's UnscentedKalmanFilter stepped where it should not be")


def _unscented_object(model: MeasurementModel, points: Any) -> Any:
    """filterpy's ``UnscentedKalmanFilter`` that updates with ``model``: hx = h, residual_z =
    residual and the mean of :func:`~tracker.filters.unscented.unscented_transform`."""
    from filterpy.kalman import UnscentedKalmanFilter as FilterpyUKF

    return FilterpyUKF(
        dim_x=points.n,
        dim_z=model.dim,
        dt=0.0,
        hx=lambda s: np.asarray(model.h(s), float),
        fx=_not_used,
        points=points,
        z_mean_fn=_wrapped_mean(model),
        residual_z=model.residual,
    )


@dataclass(frozen=True)
class FilterpyFilter:
    """The :class:`~tracker.filters.gaussian.Filter` ``method`` (an
    :class:`~tracker.filters.gaussian.ExtendedKalmanFilter` or an
    :class:`~tracker.filters.unscented.UnscentedKalmanFilter`) through filterpy's per-track
    objects (module docstring): one object per track or row, a Python loop over them.

    ``name`` is the method's (``"ekf"``, ``"ukf"``); the backend is reported on its own.

    filterpy has no step that projects a track without a detection, so :meth:`project` is the
    method's batched projection: h(x^-) and H P^- H^T for the extended filter, the unscented
    transform of h for the unscented one. :meth:`update` ignores the gate's ``L`` and ``y``:
    filterpy forms S = C + R and the innovation itself, from the row's z and R.
    """

    method: Filter

    def __post_init__(self) -> None:
        if not isinstance(self.method, ExtendedKalmanFilter | UnscentedKalmanFilter):
            raise InputError(
                f"the filterpy backend runs the filters 'ekf' and 'ukf', not {self.method!r}",
                "filter_backend",
            )

    @property
    def name(self) -> str:
        """The method's name."""
        return self.method.name

    def predict(self, motion: MotionModel, x: Array, P: Array, dt: float) -> tuple[Array, Array]:
        """Per track: filterpy ``KalmanFilter.predict(F, Q)`` for a linear motion model; for a
        nonlinear one ``ExtendedKalmanFilter.predict`` (F = df/dx at x, x^- = f(x, dt)) under
        the extended filter, ``UnscentedKalmanFilter.predict(dt)`` (fx = motion.f) under the
        unscented one."""
        Q = np.asarray(motion.Q(dt), float)
        if motion.linear:
            return predict(x, P, np.asarray(motion.F(dt), float), Q)
        x = np.asarray(x, float)
        d = x.shape[1]
        kf: Any
        if isinstance(self.method, UnscentedKalmanFilter):
            from filterpy.kalman import UnscentedKalmanFilter as FilterpyUKF

            points = _merwe_points(self.method, d)
            kf = FilterpyUKF(dim_x=d, dim_z=1, dt=dt, hx=_not_used, fx=motion.f, points=points)
            kf.Q = Q
            return _each_row(kf, x, P, lambda kf, i: kf.predict(dt=dt))

        def ekf_step(kf: Any, i: int) -> None:
            kf.F = np.asarray(motion.jacobian(x[i], dt), float)
            kf.predict()

        kf = _motion_ekf_class()(dim_x=d, dim_z=1)
        kf.motion, kf.dt, kf.Q = motion, dt, Q
        return _each_row(kf, x, P, ekf_step)

    def project(self, model: MeasurementModel, x: Array, P: Array) -> tuple[Array, Array]:
        """The method's batched projection (class docstring)."""
        return self.method.project(model, x, P)

    def update(
        self,
        model: MeasurementModel,
        x: Array,
        P: Array,
        z: Array,
        R: Array,
        L: Array,
        y: Array,
    ) -> tuple[Array, Array]:
        """:meth:`update_rows` without the likelihoods (``L`` and ``y`` are not used)."""
        x_new, P_new, _ = self.update_rows(model, x, P, z, R, likelihood=False)
        return x_new, P_new

    def update_rows(
        self,
        model: MeasurementModel,
        x: Array,
        P: Array,
        z: Array,
        R: Array,
        likelihood: bool = True,
    ) -> tuple[Array, Array, Array]:
        """Per row ``x (K, d)``, ``P (K, d, d)`` with its detection ``z (K, n)``,
        ``R (K, n, n)``: filterpy ``KalmanFilter.update`` (linear model, H = its Jacobian),
        ``ExtendedKalmanFilter.update`` (HJacobian, Hx and residual of the model) under the
        extended filter or ``UnscentedKalmanFilter.update`` (hx = h, residual_z = residual and
        the mean of :func:`~tracker.filters.unscented.unscented_transform`, from the sigma
        points of (x, P)) under the unscented one.

        Returns ``(x^+ (K, d), P^+ (K, d, d), log_likelihood (K,))``, the last filterpy's
        ``log_likelihood``, ln N(z; z_hat, S) of the row's detection; nan unless
        ``likelihood`` (filterpy computes it through scipy.stats, the larger part of the
        update's time).
        """
        x = np.asarray(x, float)
        z = np.asarray(z, float)
        R = np.broadcast_to(np.asarray(R, float), (x.shape[0], model.dim, model.dim))
        ll = np.full(x.shape[0], np.nan)
        kf: Any
        if model.linear or not isinstance(self.method, UnscentedKalmanFilter):
            kf = _kalman_object(model, x.shape[1])

            def step(kf: Any, i: int) -> None:
                _kalman_update(kf, z[i], R[i], model)
                if likelihood:
                    ll[i] = kf.log_likelihood

        else:
            points = _merwe_points(self.method, x.shape[1])
            kf = _unscented_object(model, points)

            def step(kf: Any, i: int) -> None:
                kf.sigmas_f = points.sigma_points(kf.x, kf.P)
                kf.update(z[i], R=R[i])
                if likelihood:
                    ll[i] = kf.log_likelihood

        x_new, P_new = _each_row(kf, x, np.asarray(P, float), step)
        return x_new, P_new, ll
