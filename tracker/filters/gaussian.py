"""Gaussian filters as one component: the :class:`Filter` protocol the scan engine calls, and
the batched Kalman filter, extended where a model is nonlinear (the default).

A filter predicts a stack of tracks with a motion model, projects them into a measurement
model's space (the predicted measurement and its covariance, from which the gate forms
S = H P H^T + R and its Cholesky factor), and updates rows of tracks with one detection each
from that factor. The engine (docs/architecture.md, "One scan") calls it once per scan for the
prediction, once per measurement model for the projection, and once for every (track,
detection) pair it updates; how a track combines its pairs (one detection, or the mixture of
jpda's alternatives) is the scan plan's business, not the filter's.

Built in (:func:`tracker.filters.registry.make_filter`):

* ``"ekf"`` -- :class:`ExtendedKalmanFilter`: the Kalman filter, exact for linear models, with
  the Jacobian at the prediction for a nonlinear motion or measurement model
  (:mod:`tracker.filters.kalman`);
* ``"ukf"`` -- :class:`~tracker.filters.unscented.UnscentedKalmanFilter`: sigma points for the
  nonlinear models, batched over tracks;
* ``filter_backend="filterpy"`` -- either through filterpy's per-track ``KalmanFilter``,
  ``ExtendedKalmanFilter`` and ``UnscentedKalmanFilter`` objects
  (:mod:`tracker.filters.filterpy_backend`), the reference the batched filters are tested
  against.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from tracker.filters import kalman
from tracker.filters.measurement import LinearMeasurement, MeasurementModel
from tracker.filters.motion import MotionModel
from tracker.linalg import symmetrize

Array = NDArray[np.float64]

FilterBackend = Literal["batched", "filterpy"]


@runtime_checkable
class Filter(Protocol):
    """Predict, project and update a stack of Gaussian tracks ``x (N, d)``, ``P (N, d, d)``.

    The measurement models handed to it are bound to the motion model's state
    (:meth:`MeasurementModel.for_state <tracker.filters.measurement.MeasurementModel>`).
    """

    @property
    def name(self) -> str:
        """The filter's name (``"ekf"``, ``"ukf"``), as scenario files and summaries give it."""

    def predict(self, motion: MotionModel, x: Array, P: Array, dt: float) -> tuple[Array, Array]:
        """The prediction of every track by ``dt``: (x^-, P^-), P^- symmetric."""

    def project(self, model: MeasurementModel, x: Array, P: Array) -> tuple[Array, Array]:
        """The predicted measurement of every track and its covariance without R:
        ``(z_hat (N, n), C (N, n, n))`` (h(x^-) and H P^- H^T for the Kalman filter), so that
        S = C + R."""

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
        """The update of every row ``x (K, d)``, ``P (K, d, d)`` (predicted) with its detection
        ``z (K, n)``, ``R (K, n, n)``: ``L`` is the lower Cholesky factor of S = C + R of
        :meth:`project` and ``y = L^-1 (z - z_hat)`` the whitened innovation, as the gate
        computed them. Returns (x^+, P^+), P^+ symmetric."""


@dataclass(frozen=True)
class ExtendedKalmanFilter:
    """The batched Kalman filter, extended where a model is nonlinear (the default filter).

    Predict: x^- = F x, P^- = F P F^T + Q for a linear motion model; x^- = f(x, dt),
    P^- = J P J^T + Q with J = df/dx at x for a nonlinear one. Project: h(x^-) and
    H P^- H^T, H the measurement Jacobian at x^-. Update: the Joseph form from the gate's
    factor of S (:func:`tracker.filters.kalman.update_factored`). The equations of filterpy's
    ``KalmanFilter`` and ``ExtendedKalmanFilter``, on arrays of tracks.
    """

    @property
    def name(self) -> str:
        """``"ekf"``."""
        return "ekf"

    def predict(self, motion: MotionModel, x: Array, P: Array, dt: float) -> tuple[Array, Array]:
        """The prediction of the class docstring."""
        if motion.linear:
            return kalman.predict(x, P, motion.F(dt), motion.Q(dt))
        J = motion.jacobian(x, dt)
        x_pred = np.asarray(motion.f(x, dt), dtype=float)
        P_pred = J @ P @ np.swapaxes(J, -1, -2) + motion.Q(dt)
        return x_pred, symmetrize(P_pred)

    def project(self, model: MeasurementModel, x: Array, P: Array) -> tuple[Array, Array]:
        """h(x^-) and H P^- H^T (one H for a linear model)."""
        z_pred = model.h(x)
        if isinstance(model, LinearMeasurement):  # one H for every track: (n, d)
            return z_pred, symmetrize(model.H @ P @ model.H.T)
        H = model.jacobian(x)
        return z_pred, symmetrize(H @ P @ np.swapaxes(H, -1, -2))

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
        """The Joseph-form update from the gate's factor (H the Jacobian at x^-; one H for
        every row of a linear model, which matmul broadcasts as it would its Jacobian)."""
        H = model.H if isinstance(model, LinearMeasurement) else model.jacobian(x)
        return kalman.update_factored(x, P, H, R, L, y)
