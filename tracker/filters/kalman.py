"""Batched Kalman prediction and update over a stack of tracks.

This is the fast path of the tracker: the same equations as ``filterpy.kalman.KalmanFilter`` and
``ExtendedKalmanFilter`` (predict ``P = F P F^T + Q``; update with the Joseph form
``P = (I - K H) P (I - K H)^T + K R K^T``), applied to arrays of tracks at once. The tests hold it
equal to filterpy's per-track objects (:mod:`tracker.filters.filterpy_backend`) and to the closed
form on a hand-worked case. The gain comes from a Cholesky factor of S and two triangular solves,
never from an explicit inverse; covariances are symmetrised after every step.

Shapes: ``x (N, 4)``, ``P (N, 4, 4)``; per-update ``H (N, n, 4)``, ``R (N, n, n)``, ``dz (N, n)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from tracker.linalg import (
    backward_solve_transposed,
    cholesky_lower,
    forward_solve_matrix,
    solve_lower,
    symmetrize,
)


def predict(
    x: NDArray[np.float64], P: NDArray[np.float64], F: NDArray[np.float64], Q: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """x^- = F x, P^- = F P F^T + Q (paper eq:dynamicalModel, Q = G V G^T).

    ``F`` and ``Q`` are (4, 4) shared by all tracks, or (N, 4, 4) per track (different dt).
    """
    x_pred = np.einsum("...ij,...j->...i", F, x)
    P_pred = F @ P @ np.swapaxes(F, -1, -2) + Q
    return x_pred, symmetrize(P_pred)


def update(
    x: NDArray[np.float64],
    P: NDArray[np.float64],
    dz: NDArray[np.float64],
    H: NDArray[np.float64],
    R: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Kalman (or EKF, with ``H`` the Jacobian at x^-) update with innovations ``dz``.

    x^+ = x^- + K dz, P^+ = (I - K H) P^- (I - K H)^T + K R K^T (Joseph form, as filterpy).
    """
    S = symmetrize(H @ P @ np.swapaxes(H, -1, -2) + R)
    L = cholesky_lower(S)
    return update_factored(x, P, H, R, L, solve_lower(L, dz))


def update_factored(
    x: NDArray[np.float64],
    P: NDArray[np.float64],
    H: NDArray[np.float64],
    R: NDArray[np.float64],
    L: NDArray[np.float64],
    y: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`update` from a factor already at hand: ``L`` the lower Cholesky factor of
    S = H P H^T + R and ``y = L^-1 dz`` the whitened innovation (as the gate computed them,
    :class:`~tracker.association.pairs.ScanPairs`).

    With W = L^-1 H P: K^T = S^-1 H P = L^-T W and K dz = W^T L^-1 dz = W^T y, so neither S nor
    its factor is formed again.
    """
    W = forward_solve_matrix(L, H @ P)  # (N, n, 4)
    x_new = x + np.einsum("...ji,...j->...i", W, y)
    K = np.swapaxes(backward_solve_transposed(L, W), -1, -2)
    A = np.eye(P.shape[-1]) - K @ H
    P_new = A @ P @ np.swapaxes(A, -1, -2) + K @ R @ np.swapaxes(K, -1, -2)
    return x_new, symmetrize(P_new)
