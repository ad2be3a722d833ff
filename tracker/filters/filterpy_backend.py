"""Per-track prediction and update through filterpy's own filter objects.

``filterpy.kalman.KalmanFilter`` serves linear measurement models and
``filterpy.kalman.ExtendedKalmanFilter`` nonlinear ones. The tracker selects this path with
``Tracker(filter_backend="filterpy")``; the default batched path (:mod:`tracker.filters.kalman`)
implements the same equations on arrays of tracks and is tested equal to this one.

filterpy is imported where it is used: it loads scipy.stats, which would add about half a second
to ``import tracker`` for every user of the batched path.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from tracker.filters.measurement import MeasurementModel
from tracker.linalg import symmetrize


def predict(
    x: NDArray[np.float64], P: NDArray[np.float64], F: NDArray[np.float64], Q: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """filterpy ``KalmanFilter.predict`` for each track; F, Q (4, 4) or (N, 4, 4)."""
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
    from filterpy.kalman import ExtendedKalmanFilter, KalmanFilter

    dim_x = x.shape[0]
    if model.linear:
        kf = KalmanFilter(dim_x=dim_x, dim_z=model.dim)
        kf.x = x.copy()
        kf.P = P.copy()
        kf.update(np.asarray(z, float), R=R, H=np.asarray(model.jacobian(x)))
        return np.asarray(kf.x, float).reshape(dim_x), symmetrize(np.asarray(kf.P, float))
    ekf = ExtendedKalmanFilter(dim_x=dim_x, dim_z=model.dim)
    ekf.x = x.copy()
    ekf.P = P.copy()
    ekf.update(
        np.asarray(z, float),
        HJacobian=lambda s: np.asarray(model.jacobian(np.ravel(s))),
        Hx=lambda s: np.asarray(model.h(np.ravel(s))),
        R=R,
        residual=model.residual,
    )
    return np.asarray(ekf.x, float).reshape(dim_x), symmetrize(np.asarray(ekf.P, float))
