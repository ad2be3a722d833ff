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

filterpy is imported where it is used: it loads scipy.stats, which would add about half a second
to ``import tracker`` for every user of the batched path.
"""

from __future__ import annotations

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


def predict(
    x: NDArray[np.float64], P: NDArray[np.float64], F: NDArray[np.float64], Q: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """filterpy ``KalmanFilter.predict`` for each track; F, Q (d, d) or (N, d, d)."""
    from filterpy.kalman import KalmanFilter

    n, dim_x = x.shape
    Fs = np.broadcast_to(F, (n, dim_x, dim_x))
    Qs = np.broadcast_to(Q, (n, dim_x, dim_x))
    x_out = np.empty_like(x)
    P_out = np.empty_like(P)
    kf = KalmanFilter(dim_x=dim_x, dim_z=1)
    for i in range(n):
        kf.x = x[i].copy()
        kf.P = P[i].copy()
        kf.predict(F=Fs[i], Q=Qs[i])
        x_out[i] = kf.x
        P_out[i] = kf.P
    return x_out, symmetrize(P_out)


def update_one(
    x: NDArray[np.float64],
    P: NDArray[np.float64],
    z: NDArray[np.float64],
    R: NDArray[np.float64],
    model: MeasurementModel,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """One track, one detection: filterpy KalmanFilter (linear) or ExtendedKalmanFilter update."""
    kf = _kalman_update(x, P, z, R, model)
    return np.asarray(kf.x, float).reshape(x.shape[0]), symmetrize(np.asarray(kf.P, float))


def _kalman_update(x: Array, P: Array, z: Array, R: Array, model: MeasurementModel) -> Any:
    """:func:`update_one`'s filterpy object after its update (its x, P and
    log_likelihood)."""
    from filterpy.kalman import ExtendedKalmanFilter as FilterpyEKF
    from filterpy.kalman import KalmanFilter

    dim_x = x.shape[0]
    kf: Any
    if model.linear:
        kf = KalmanFilter(dim_x=dim_x, dim_z=model.dim)
        kf.x = x.copy()
        kf.P = P.copy()
        kf.update(np.asarray(z, float), R=R, H=np.asarray(model.jacobian(x)))
    else:
        kf = FilterpyEKF(dim_x=dim_x, dim_z=model.dim)
        kf.x = x.copy()
        kf.P = P.copy()
        kf.update(
            np.asarray(z, float),
            HJacobian=lambda s: np.asarray(model.jacobian(np.ravel(s))),
            Hx=lambda s: np.asarray(model.h(np.ravel(s))),
            R=R,
            residual=model.residual,
        )
    return kf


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
        n, d = x.shape
        x_out = np.empty_like(x)
        P_out = np.empty((n, d, d))
        kf: Any
        if isinstance(self.method, UnscentedKalmanFilter):
            from filterpy.kalman import UnscentedKalmanFilter as FilterpyUKF

            kf = FilterpyUKF(
                dim_x=d,
                dim_z=1,
                dt=dt,
                hx=_not_used,
                fx=motion.f,
                points=_merwe_points(self.method, d),
            )
            kf.Q = Q
            for i in range(n):
                kf.x = x[i].copy()
                kf.P = np.array(P[i], float)
                kf.predict(dt=dt)
                x_out[i] = kf.x
                P_out[i] = kf.P
        else:
            kf = _motion_ekf_class()(dim_x=d, dim_z=1)
            kf.motion, kf.dt, kf.Q = motion, dt, Q
            for i in range(n):
                kf.x = x[i].copy()
                kf.P = np.array(P[i], float)
                kf.F = np.asarray(motion.jacobian(x[i], dt), float)
                kf.predict()
                x_out[i] = np.ravel(kf.x)
                P_out[i] = kf.P
        return x_out, symmetrize(P_out)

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
        """:meth:`update_rows` (``L`` and ``y`` are not used)."""
        x_new, P_new, _ = self._update_rows(model, x, P, z, R, likelihood=False)
        return x_new, P_new

    def update_rows(
        self, model: MeasurementModel, x: Array, P: Array, z: Array, R: Array
    ) -> tuple[Array, Array, Array]:
        """Per row ``x (K, d)``, ``P (K, d, d)`` with its detection ``z (K, n)``,
        ``R (K, n, n)``: filterpy ``KalmanFilter.update`` (linear model, H = its Jacobian),
        ``ExtendedKalmanFilter.update`` (HJacobian, Hx and residual of the model) under the
        extended filter or ``UnscentedKalmanFilter.update`` (hx = h, residual_z = residual and
        the mean of :func:`~tracker.filters.unscented.unscented_transform`, from the sigma
        points of (x, P)) under the unscented one.

        Returns ``(x^+ (K, d), P^+ (K, d, d), log_likelihood (K,))``, the last filterpy's
        ``log_likelihood``, ln N(z; z_hat, S) of the row's detection.
        """
        return self._update_rows(model, x, P, z, R, likelihood=True)

    def _update_rows(
        self,
        model: MeasurementModel,
        x: Array,
        P: Array,
        z: Array,
        R: Array,
        likelihood: bool,
    ) -> tuple[Array, Array, Array]:
        """:meth:`update_rows`; the log-likelihoods are nan unless ``likelihood`` (filterpy
        computes them through scipy.stats, the larger part of the update's time)."""
        x = np.asarray(x, float)
        P = np.asarray(P, float)
        z = np.asarray(z, float)
        R = np.broadcast_to(np.asarray(R, float), (x.shape[0], model.dim, model.dim))
        k, d = x.shape
        x_out = np.empty_like(x)
        P_out = np.empty((k, d, d))
        ll = np.full(k, np.nan)
        if model.linear or not isinstance(self.method, UnscentedKalmanFilter):
            for i in range(k):
                kf = _kalman_update(x[i], P[i], z[i], R[i], model)
                x_out[i] = np.ravel(kf.x)
                P_out[i] = kf.P
                if likelihood:
                    ll[i] = kf.log_likelihood
            return x_out, symmetrize(P_out), ll
        from filterpy.kalman import UnscentedKalmanFilter as FilterpyUKF

        points = _merwe_points(self.method, d)
        ukf = FilterpyUKF(
            dim_x=d,
            dim_z=model.dim,
            dt=0.0,
            hx=lambda s: np.asarray(model.h(s), float),
            fx=_not_used,
            points=points,
            z_mean_fn=_wrapped_mean(model),
            residual_z=model.residual,
        )
        for i in range(k):
            ukf.x = x[i].copy()
            ukf.P = P[i].copy()
            ukf.sigmas_f = points.sigma_points(ukf.x, ukf.P)
            ukf.update(z[i], R=R[i])
            x_out[i] = ukf.x
            P_out[i] = ukf.P
            if likelihood:
                ll[i] = ukf.log_likelihood
        return x_out, symmetrize(P_out), ll
