"""The unscented Kalman filter, batched over tracks: Merwe's scaled sigma points through the
nonlinear models, the Kalman filter's exact equations for the linear ones.

Sources: the unscented transform of S. J. Julier and J. K. Uhlmann ("A New Extension of the
Kalman Filter to Nonlinear Systems", 1997; "Unscented Filtering and Nonlinear Estimation",
Proc. IEEE 92(3), 2004) with the scaled sigma points of E. A. Wan and R. van der Merwe ("The
Unscented Kalman Filter for Nonlinear Estimation", IEEE AS-SPCC 2000; R. van der Merwe's
dissertation, 2004). The sigma points and weights are those of filterpy's
``MerweScaledSigmaPoints`` and the equations those of its ``UnscentedKalmanFilter``
(:mod:`tracker.filters.filterpy_backend` runs that object per track; the tests hold the two
equal).

For a state of d entries, mean x and covariance P, with lambda = alpha^2 (d + kappa) - d:

* sigma points: X_0 = x, X_i = x + s_i, X_{d+i} = x - s_i (i = 1..d), s_i the i-th column of
  the lower Cholesky factor of (lambda + d) P;
* weights: Wm_0 = lambda / (d + lambda), Wc_0 = Wm_0 + 1 - alpha^2 + beta,
  Wm_i = Wc_i = 1 / (2 (d + lambda)) (i = 1..2d);
* the unscented transform of a function g: Y_i = g(X_i), mean y = sum_i Wm_i Y_i, covariance
  sum_i Wc_i (Y_i - y)(Y_i - y)^T.

Shapes: ``x (N, d)``, ``P (N, d, d)``; sigma points ``(N, 2d + 1, d)``. Every step is one array
operation over all tracks and all sigma points (no loop over tracks).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from tracker.errors import InputError
from tracker.filters.gaussian import ExtendedKalmanFilter
from tracker.filters.measurement import MeasurementModel
from tracker.filters.motion import MotionModel
from tracker.linalg import cholesky_lower, forward_solve_matrix, symmetrize

Array = NDArray[np.float64]

#: The Kalman filter, whose prediction, projection and update the unscented filter uses for a
#: linear model.
_KALMAN = ExtendedKalmanFilter()

#: A difference of two stacks of vectors, a - b, broadcast over leading dimensions (a
#: measurement model's ``residual``, which wraps its angles).
Residual = Callable[[Array, Array], Array]


def _is_real(value: object) -> bool:
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool)


@lru_cache(maxsize=64)
def merwe_weights(d: int, alpha: float, beta: float, kappa: float) -> tuple[Array, Array]:
    """The weights ``(Wm, Wc)``, each of shape (2d + 1,), of Merwe's scaled sigma points for a
    state of ``d`` entries (module docstring; Wan & van der Merwe 2000), read-only.

    The same numbers as ``filterpy.kalman.MerweScaledSigmaPoints(d, alpha, beta, kappa)``'s
    ``Wm`` and ``Wc``. InputError naming ``kappa`` unless d + lambda = alpha^2 (d + kappa) > 0
    (the spread of the points is sqrt(d + lambda)).
    """
    lam = alpha**2 * (d + kappa) - d
    if not d + lam > 0.0:
        raise InputError(
            f"alpha^2 (d + kappa) must be > 0 for a state of d = {d} entries, got "
            f"alpha = {alpha!r}, kappa = {kappa!r}",
            "kappa",
        )
    c = 0.5 / (d + lam)
    Wm = np.full(2 * d + 1, c)
    Wc = np.full(2 * d + 1, c)
    Wm[0] = lam / (d + lam)
    Wc[0] = lam / (d + lam) + (1.0 - alpha**2 + beta)
    Wm.setflags(write=False)
    Wc.setflags(write=False)
    return Wm, Wc


def unscented_transform(
    points: Array, Wm: Array, Wc: Array, residual: Residual | None = None
) -> tuple[Array, Array, Array]:
    """The weighted mean and covariance of transformed sigma points ``points (..., k, m)``
    (Julier & Uhlmann 1997, 2004): ``(mean (..., m), cov (..., m, m), dev (..., k, m))``
    with ``dev`` the deviations of the points from the mean.

    Without ``residual``: mean = sum_i Wm_i Y_i, dev_i = Y_i - mean. With one (a measurement
    model's, which wraps angles), the mean is taken relative to the central point so that a set
    of angles straddling the wrap averages to the angle between them, not to the far side:
    mean = Y_0 + sum_i Wm_i residual(Y_i, Y_0), dev_i = residual(Y_i, mean). Either way
    cov = sum_i Wc_i dev_i dev_i^T, symmetrised; no noise is added.
    """
    if residual is None:
        mean = np.einsum("k,...km->...m", Wm, points)
        dev = points - mean[..., None, :]
    else:
        centre = points[..., :1, :]
        mean = points[..., 0, :] + np.einsum(
            "k,...km->...m", Wm, np.asarray(residual(points, centre), dtype=float)
        )
        dev = np.asarray(residual(points, mean[..., None, :]), dtype=float)
    cov = np.swapaxes(dev * Wc[:, None], -1, -2) @ dev
    return mean, symmetrize(cov), dev


@dataclass(frozen=True)
class UnscentedKalmanFilter:
    """The unscented Kalman filter on stacks of tracks (module docstring for the sigma points).

    ``alpha > 0`` sets the spread of the sigma points around the mean, ``beta`` folds in the
    prior's kurtosis (2 is optimal for a Gaussian), ``kappa`` is the secondary scaling (Wan &
    van der Merwe 2000). The default alpha = 0.5 keeps the points within about one standard
    deviation of the mean for the tracker's state sizes (d = 4 to 7).

    Predict (x, P -> x^-, P^-):

    * linear motion model: the Kalman prediction x^- = F x, P^- = F P F^T + Q, which is what the
      unscented transform gives for a linear f (:func:`tracker.filters.kalman.predict`);
    * nonlinear: X the sigma points of (x, P), x^- = sum_i Wm_i f(X_i, dt),
      P^- = sum_i Wc_i (f(X_i) - x^-)(f(X_i) - x^-)^T + Q(dt).

    Project (x^-, P^- -> z_hat, C; the gate forms S = C + R):

    * linear measurement model: z_hat = H x^-, C = H P^- H^T (as the extended Kalman filter);
    * nonlinear: X the sigma points of (x^-, P^-), Z_i = h(X_i),
      z_hat = Z_0 + sum_i Wm_i residual(Z_i, Z_0), dev_i = residual(Z_i, z_hat),
      C = sum_i Wc_i dev_i dev_i^T (:func:`unscented_transform`; angles averaged across their
      wrap through the model's residual).

    Update (with the gate's L = chol(S) and y = L^-1 residual(z, z_hat)):

    * linear measurement model: the Joseph form of the Kalman update
      (:func:`tracker.filters.kalman.update_factored`);
    * nonlinear: the sigma points and measurements of the projection again (the same
      deterministic numbers), Pxz = sum_i Wc_i (X_i - x^-) dev_i^T, and with W = L^-1 Pxz^T
      (a triangular solve): x^+ = x^- + W^T y (= x^- + K (z - z_hat), K = Pxz S^-1) and
      P^+ = P^- - W^T W (= P^- - K S K^T), symmetrised. No inverse is formed.
    """

    alpha: float = 0.5
    beta: float = 2.0
    kappa: float = 0.0

    def __post_init__(self) -> None:
        a, b, k = self.alpha, self.beta, self.kappa
        if not (_is_real(a) and math.isfinite(a) and a > 0):
            raise InputError(f"must be a finite number > 0, got {a!r}", "alpha")
        if not (_is_real(b) and math.isfinite(b)):
            raise InputError(f"must be a finite number, got {b!r}", "beta")
        if not (_is_real(k) and math.isfinite(k)):
            raise InputError(f"must be a finite number, got {k!r}", "kappa")
        object.__setattr__(self, "alpha", float(a))
        object.__setattr__(self, "beta", float(b))
        object.__setattr__(self, "kappa", float(k))

    @property
    def name(self) -> str:
        """``"ukf"``."""
        return "ukf"

    def weights(self, d: int) -> tuple[Array, Array]:
        """``(Wm, Wc)`` for a state of ``d`` entries (:func:`merwe_weights`), read-only."""
        return merwe_weights(int(d), self.alpha, self.beta, self.kappa)

    def sigma_points(self, x: Array, P: Array) -> Array:
        """The 2d + 1 sigma points of every track, shape (..., 2d + 1, d): x, then x + s_i for
        i = 1..d, then x - s_i, s_i the i-th column of the lower Cholesky factor of
        (lambda + d) P (the order and the points of filterpy's ``MerweScaledSigmaPoints``).

        A covariance that is not positive definite gives nan points (as the factor does).
        """
        x = np.asarray(x, dtype=float)
        d = x.shape[-1]
        self.weights(d)  # validates d + lambda > 0
        spread = (self.alpha**2 * (d + self.kappa) - d) + d  # lambda + d, as filterpy's
        S = cholesky_lower(spread * np.asarray(P, dtype=float))
        offsets = np.swapaxes(S, -1, -2)  # row i: column i of the factor
        centre = x[..., None, :]
        return np.concatenate([centre, centre + offsets, centre - offsets], axis=-2)

    def transform(
        self,
        g: Callable[[Array], Array],
        x: Array,
        P: Array,
        residual: Residual | None = None,
    ) -> tuple[Array, Array]:
        """The unscented transform of ``g`` (vectorised over leading dimensions) at (x, P):
        the mean and covariance of g(X_i) for the sigma points X of (x, P)
        (:func:`unscented_transform`)."""
        X = self.sigma_points(x, P)
        Wm, Wc = self.weights(X.shape[-1])
        mean, cov, _ = unscented_transform(np.asarray(g(X), dtype=float), Wm, Wc, residual)
        return mean, cov

    def predict(self, motion: MotionModel, x: Array, P: Array, dt: float) -> tuple[Array, Array]:
        """The prediction of the class docstring."""
        if motion.linear:
            return _KALMAN.predict(motion, x, P, dt)
        X = self.sigma_points(x, P)
        Wm, Wc = self.weights(X.shape[-1])
        x_pred, P_pred, _ = unscented_transform(np.asarray(motion.f(X, dt), dtype=float), Wm, Wc)
        return x_pred, symmetrize(P_pred + motion.Q(dt))

    def _measured(
        self, model: MeasurementModel, x: Array, P: Array
    ) -> tuple[Array, Array, Array, Array, Array]:
        """Sigma points X of (x, P), the weights, the predicted measurement z_hat, C and the
        measurement deviations dev_i = residual(h(X_i), z_hat)."""
        X = self.sigma_points(x, P)
        Wm, Wc = self.weights(X.shape[-1])
        z_hat, C, dev = unscented_transform(
            np.asarray(model.h(X), dtype=float), Wm, Wc, model.residual
        )
        return X, Wc, z_hat, C, dev

    def project(self, model: MeasurementModel, x: Array, P: Array) -> tuple[Array, Array]:
        """z_hat and C of the class docstring (H x^- and H P^- H^T for a linear model)."""
        if model.linear:
            return _KALMAN.project(model, x, P)
        _, _, z_hat, C, _ = self._measured(model, x, P)
        return z_hat, C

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
        """The update of the class docstring, for every row (rows may repeat a track)."""
        if model.linear:
            return _KALMAN.update(model, x, P, z, R, L, y)
        X, Wc, _, _, dev = self._measured(model, x, P)
        dx = X - np.asarray(x, dtype=float)[..., None, :]
        Pzx = np.swapaxes(dev * Wc[:, None], -1, -2) @ dx  # (K, n, d) = Pxz^T
        W = forward_solve_matrix(L, Pzx)  # L^-1 Pxz^T
        x_new = x + np.einsum("...ji,...j->...i", W, y)
        P_new = P - np.swapaxes(W, -1, -2) @ W
        return x_new, symmetrize(P_new)
