"""Association distances (docs/strategies.md; paper eq_d_Asso_LL, eq_inno_based_distance) and
the chi-square gate.

All functions broadcast over leading dimensions: ``dz`` has shape ``(..., n)`` and ``S`` has shape
``(..., n, n)``. They work from a Cholesky factor of ``S`` and triangular solves
(:mod:`tracker.linalg`), never from an explicit inverse; :func:`pair_distances` gives both
distances of every track x measurement pair of a grid (closed form for n <= 2).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tracker.lazy import gammaincinv
from tracker.linalg import LOG_2PI, log_det_from_cholesky, whitened_innovation


def mahalanobis_sq(dz: ArrayLike, S: ArrayLike) -> NDArray[np.float64]:
    """Squared Mahalanobis distance d2_Maha = dz^T S^-1 dz (paper, section II).

    Parameters
    ----------
    dz : array (..., n)
        Innovations z - h(x^-).
    S : array (..., n, n)
        Innovation covariances H P^- H^T + R, symmetric positive definite.

    Returns
    -------
    array (...)
    """
    y, _ = whitened_innovation(dz, S)
    return np.sum(y * y, axis=-1)


def asso_ll_sq(dz: ArrayLike, S: ArrayLike, p_d: ArrayLike = 1.0) -> NDArray[np.float64]:
    """Association log-likelihood distance (paper eq_inno_based_distance, eq_d_Asso_LL).

    d2_AssoLL = d2_Maha + ln|S| + n ln(2 pi) - 2 ln P_D = -2 ln( N(z; h(x^-), S) V_z P_D )
    with V_z = 1 unit. ``p_d`` broadcasts over the leading dimensions; P_D = 0 gives +inf (the
    pair is impossible).
    """
    y, L = whitened_innovation(dz, S)
    n = np.shape(dz)[-1]
    with np.errstate(divide="ignore"):
        log_pd = np.log(np.asarray(p_d, dtype=float))
    return np.sum(y * y, axis=-1) + log_det_from_cholesky(L) + n * LOG_2PI - 2.0 * log_pd


def pair_distances(
    z_pred: NDArray[np.float64],
    HPHt: NDArray[np.float64],
    z: NDArray[np.float64],
    R: NDArray[np.float64],
    out: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
    work: Sequence[NDArray[np.float64]] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """d2_Maha and d2_AssoLL (P_D = 1) of every (track i, measurement j) pair of a grid.

    ``z_pred (..., N, n)`` = H xhat_i, ``HPHt (..., N, n, n)``, ``z (..., M, n)``,
    ``R (..., M, n, n)``: dz_ij = z_j - H xhat_i, S_ij = H P_i H^T + R_j. Returns two arrays
    (..., N, M), equal to :func:`mahalanobis_sq` and :func:`asso_ll_sq` of the pair arrays
    (eq_d_Asso_LL with P_D = 1), with one factorisation of each S_ij for both.

    For n = 1 and n = 2 the pair covariances are never stored as (..., N, M, n, n): with
    S = [[s00, s01], [s01, s11]], d2_Maha = (s11 dz0^2 - 2 s01 dz0 dz1 + s00 dz1^2) / |S| and
    ln|S| = ln(s00 s11 - s01^2) (n = 1: dz^2 / s and ln s), computed plane by plane, several
    times faster than a Cholesky of every pair. Other n use :func:`whitened_innovation`.
    ``out`` = (maha, asso) arrays (..., N, M) to write into; ``work``: six scratch arrays of
    that shape for n = 2 (then no temporaries are allocated).
    """
    n = z_pred.shape[-1]
    shape = np.broadcast_shapes(z_pred.shape[:-2], z.shape[:-2]) + (
        z_pred.shape[-2],
        z.shape[-2],
    )
    maha, asso = out if out is not None else (np.empty(shape), np.empty(shape))
    if n == 1:
        s = HPHt[..., :, None, 0, 0] + R[..., None, :, 0, 0]
        d = np.subtract(z[..., None, :, 0], z_pred[..., :, None, 0], out=maha)
        d *= d
        d /= s
        np.log(s, out=asso)
        asso += d
        asso += LOG_2PI
        return maha, asso
    if n != 2:
        dz = z[..., None, :, :] - z_pred[..., :, None, :]
        y, L = whitened_innovation(dz, HPHt[..., :, None, :, :] + R[..., None, :, :, :])
        np.sum(y * y, axis=-1, out=maha)
        np.add(maha, log_det_from_cholesky(L) + n * LOG_2PI, out=asso)
        return maha, asso
    s00, s01, s11, d0, d1, t = work if work is not None else (None,) * 6
    s00 = np.add(HPHt[..., :, None, 0, 0], R[..., None, :, 0, 0], out=s00)
    s01 = np.add(HPHt[..., :, None, 0, 1], R[..., None, :, 0, 1], out=s01)
    s11 = np.add(HPHt[..., :, None, 1, 1], R[..., None, :, 1, 1], out=s11)
    d0 = np.subtract(z[..., None, :, 0], z_pred[..., :, None, 0], out=d0)
    d1 = np.subtract(z[..., None, :, 1], z_pred[..., :, None, 1], out=d1)
    det = np.multiply(s00, s11, out=asso)
    t = np.multiply(s01, s01, out=t)
    det -= t
    np.multiply(d0, d0, out=maha)
    maha *= s11
    np.multiply(d0, d1, out=t)
    t *= s01
    t *= 2.0
    maha -= t
    np.multiply(d1, d1, out=t)
    t *= s00
    maha += t
    maha /= det
    np.log(det, out=asso)
    asso += maha
    asso += 2.0 * LOG_2PI
    return maha, asso


def gate_threshold(gate_probability: float, dim: int | ArrayLike) -> NDArray[np.float64] | float:
    """Chi-square gate on d2_Maha: the ``gate_probability`` quantile of chi2 with ``dim`` dof.

    A target-originated measurement falls inside the gate with probability ``gate_probability``
    (P_G). ``gate_probability = 1`` gives an infinite gate (no gating).
    """
    if not 0.0 < gate_probability <= 1.0:
        raise ValueError(f"gate probability must be in (0, 1], got {gate_probability}")
    if gate_probability == 1.0:
        return np.full(np.shape(dim), np.inf) if np.ndim(dim) else math.inf
    if np.ndim(dim) == 0:
        return _chi2_ppf(float(gate_probability), float(np.asarray(dim)))
    dims = np.asarray(dim)
    uniq, inverse = np.unique(dims, return_inverse=True)
    values = np.array([_chi2_ppf(float(gate_probability), float(n)) for n in uniq.tolist()])
    return values[inverse].reshape(dims.shape)


@functools.lru_cache(maxsize=256)
def _chi2_ppf(p: float, dof: float) -> float:
    """chi2.ppf(p, dof) = 2 P^-1(dof / 2, p) (the regularised lower incomplete gamma function's
    inverse, as scipy.stats computes it), once per (p, dof): the gates of a scan ask for a
    handful. scipy.special rather than scipy.stats keeps ``import tracker`` light."""
    return float(2.0 * gammaincinv(0.5 * dof, p))
