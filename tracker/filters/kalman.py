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

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from tracker.linalg import (
    backward_solve_transposed,
    cholesky_lower,
    forward_solve_matrix,
    solve_lower,
    symmetrize,
)


def _eye(n: int) -> NDArray[np.float64]:
    """The (n, n) identity, made once per n (read-only)."""
    eye = _EYES.get(n)
    if eye is None:
        eye = _EYES[n] = np.eye(n)
        eye.setflags(write=False)
    return eye


_EYES: dict[int, NDArray[np.float64]] = {}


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
    ``P`` and ``H`` may be shared by all rows, (4, 4) and (n, 4): H P^- is then formed once.
    """
    HP = H @ P
    S = symmetrize(HP @ np.swapaxes(H, -1, -2) + R)
    L = cholesky_lower(S)
    return update_factored(x, P, H, R, L, solve_lower(L, dz), HP)


class SharedGain(NamedTuple):
    """What :func:`update` forms alike for every row when the rows share their prior covariance
    P (d, d), H (n, d) and R (n, n): the Cholesky factor ``L (1, n, n)`` of S = H P H^T + R,
    ``W = L^-1 H P (1, n, d)`` and the posterior covariance ``P (1, d, d)`` (read-only)."""

    L: NDArray[np.float64]
    W: NDArray[np.float64]
    P: NDArray[np.float64]


def shared_gain(
    P: NDArray[np.float64], H: NDArray[np.float64], R: NDArray[np.float64]
) -> SharedGain:
    """The :class:`SharedGain` of rows with the prior covariance ``P (d, d)``, ``H (n, d)`` and
    ``R (n, n)``, by :func:`update`'s operations on one row."""
    HP = H @ P
    R1 = R[None]
    L = cholesky_lower(symmetrize(HP @ H.T + R1))
    W, Kt = _whitened_gain(L, HP)
    P_new = _joseph(P, H, R1, Kt)
    for a in (L, W, P_new):
        a.setflags(write=False)
    return SharedGain(L, W, P_new)


def update_shared(
    x: NDArray[np.float64], dz: NDArray[np.float64], gain: SharedGain
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`update` of rows ``x (k, d)`` with innovations ``dz (k, n)`` that share one prior
    covariance, H and R, from their :func:`shared_gain`: x^+ = x^- + W^T L^-1 dz per row and
    the one P^+ for all (new arrays; :func:`update`'s values bit for bit)."""
    k = x.shape[0]
    y = solve_lower(gain.L, dz)
    W = np.repeat(gain.W, k, axis=0)  # update's layout of W: the same summation below
    return _corrected(x, W, y), np.repeat(gain.P, k, axis=0)


def update_factored(
    x: NDArray[np.float64],
    P: NDArray[np.float64],
    H: NDArray[np.float64],
    R: NDArray[np.float64],
    L: NDArray[np.float64],
    y: NDArray[np.float64],
    HP: NDArray[np.float64] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`update` from a factor already at hand: ``L`` the lower Cholesky factor of
    S = H P H^T + R and ``y = L^-1 dz`` the whitened innovation (as the gate computed them,
    :class:`~tracker.association.pairs.ScanPairs`); ``HP``, H P when the caller has it.

    With W = L^-1 H P: K^T = S^-1 H P = L^-T W and K dz = W^T L^-1 dz = W^T y, so neither S nor
    its factor is formed again.
    """
    if HP is None:
        HP = H @ P
    W, Kt = _whitened_gain(L, HP)
    return _corrected(x, W, y), _joseph(P, H, R, Kt)


def selection(H: NDArray[np.float64]) -> NDArray[np.intp] | None:
    """The columns that the rows of ``H (n, d)`` pick when H is a selection matrix (every entry
    0 or 1, exactly one 1 in each row, in distinct columns: H x = x[cols]); None otherwise."""
    if H.ndim != 2:
        return None
    ones = H == 1.0
    if not np.all(ones | (H == 0.0)) or not np.all(np.count_nonzero(ones, axis=1) == 1):
        return None
    cols = np.argmax(ones, axis=1)
    return cols if np.unique(cols).size == cols.size else None


def update_selected(
    x: NDArray[np.float64],
    P: NDArray[np.float64],
    cols: NDArray[np.intp],
    R: NDArray[np.float64],
    L: NDArray[np.float64],
    y: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`update_factored` of rows ``x (k, d)``, ``P (k, d, d)`` (finite) for an H that is a
    selection matrix (:func:`selection`, H x = x[cols]): H P is the rows ``cols`` of P and
    I - K H the identity less K's columns at ``cols``, which are the products' values exactly
    (every term but one of each sum is a zero); the rest is :func:`update_factored`'s."""
    HP = P[..., cols, :]  # a new array: the layout of the product's
    W, Kt = _whitened_gain(L, HP)
    K = Kt.swapaxes(-1, -2)
    d = P.shape[-1]
    A = np.empty(K.shape[:-2] + (d, d))
    A[...] = _eye(d)
    c0 = int(cols[0])
    if np.array_equal(cols, np.arange(c0, c0 + cols.size)):  # a run: a slice, not a gather
        A[..., c0 : c0 + cols.size] -= K
    else:
        A[..., cols] -= K
    return _corrected(x, W, y), _joseph_of(A, P, R, K)


def _whitened_gain(
    L: NDArray[np.float64], HP: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """W = L^-1 H P and K^T = L^-T W. For n = 2 the two triangular solves are written out on
    the rows of H P (the operations of :func:`~tracker.linalg.forward_solve_matrix` and
    :func:`~tracker.linalg.backward_solve_transposed`, in their order)."""
    if L.shape[-1] == 2 and (HP.ndim == 2 or L.shape[:-2] == HP.shape[:-2]):
        l00, l10, l11 = L[..., 0, 0, None], L[..., 1, 0, None], L[..., 1, 1, None]
        shape = L.shape[:-2] + HP.shape[-2:]
        W = np.empty(shape)
        w0 = np.divide(HP[..., 0, :], l00, out=W[..., 0, :])
        W[..., 1, :] = (HP[..., 1, :] - l10 * w0) / l11
        Kt = np.empty(shape)
        k1 = np.divide(W[..., 1, :], l11, out=Kt[..., 1, :])
        Kt[..., 0, :] = (w0 - l10 * k1) / l00
        return W, Kt
    W = forward_solve_matrix(L, HP)  # (N, n, d)
    return W, backward_solve_transposed(L, W)


def _joseph(
    P: NDArray[np.float64], H: NDArray[np.float64], R: NDArray[np.float64], Kt: NDArray[np.float64]
) -> NDArray[np.float64]:
    """P^+ = (I - K H) P (I - K H)^T + K R K^T (Joseph form, as filterpy), symmetrised."""
    K = Kt.swapaxes(-1, -2)
    return _joseph_of(_eye(P.shape[-1]) - K @ H, P, R, K)


def _joseph_of(
    A: NDArray[np.float64], P: NDArray[np.float64], R: NDArray[np.float64], K: NDArray[np.float64]
) -> NDArray[np.float64]:
    """A P A^T + K R K^T symmetrised, for A = I - K H (:func:`_joseph`)."""
    return symmetrize(A @ P @ A.swapaxes(-1, -2) + K @ R @ K.swapaxes(-1, -2))


def _corrected(
    x: NDArray[np.float64], W: NDArray[np.float64], y: NDArray[np.float64]
) -> NDArray[np.float64]:
    """x^+ = x^- + K dz = x^- + W^T y per row (W = L^-1 H P, y = L^-1 dz)."""
    return x + np.einsum("...ji,...j->...i", W, y)
