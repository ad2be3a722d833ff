"""Association distances (docs/strategies.md; paper eq_d_Asso_LL, eq_inno_based_distance) and
the chi-square gate.

All functions broadcast over leading dimensions: ``dz`` has shape ``(..., n)`` and ``S`` has shape
``(..., n, n)``. They work from a Cholesky factor of ``S`` and triangular solves
(:mod:`tracker.linalg`), never from an explicit inverse. :func:`asso_ll_from_maha` is the one
place where d2_AssoLL is summed from d2_Maha and ln|S|: :func:`asso_ll_sq`,
:func:`pair_distances` (both distances of every track x measurement pair of a grid, closed form
for n <= 2), the gated pairs of a scan (:meth:`ScanPairs.neg_log_likelihood2
<tracker.association.pairs.ScanPairs.neg_log_likelihood2>`) and the association-LL matrix's
track entries (:func:`tracker.association.assoll.pair_costs`) all call it.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tracker.lazy import gammaincinv
from tracker.linalg import LOG_2PI, log_det_from_cholesky, whitened_innovation


def neg2_log(p: float) -> float:
    """-2 ln p, +inf for p = 0 (an impossible event)."""
    return math.inf if p <= 0.0 else -2.0 * math.log(p)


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


def asso_ll_from_maha(
    d2_maha: NDArray[np.float64],
    log_det_s: NDArray[np.float64],
    dim: int | NDArray[np.intp],
    p_d: ArrayLike = 1.0,
    *,
    log_det: bool = True,
    dim_term: bool = True,
    out: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """d2_AssoLL from d2_Maha and ln|S| (paper eq_inno_based_distance, eq_d_Asso_LL):

        d2_AssoLL = d2_Maha + ln|S| + n ln(2 pi) - 2 ln P_D = -2 ln( N(z; h(x^-), S) V_z P_D )

    with V_z = 1 unit. It is the entry of the association-LL matrix for "detection j hits track
    i" (eq_large_assignment_matrix, as a cost -2 x the log factor), and with P_D = 1 it is
    -2 ln N(z; h(x^-), S), the likelihood of JPDA and of the track logic.

    ``d2_maha``, ``log_det_s`` and ``dim`` (the measurement dimension n, an int or one per
    entry) have one shape; ``p_d`` is a number or an array that broadcasts against them
    (P_D = 0 gives +inf: the pair is impossible). ``log_det=False`` leaves out ln|S| and
    ``dim_term=False`` leaves out n ln(2 pi) (the ablations of ``gnn-assoll``); with both left
    out the entry is d2_Maha - 2 ln P_D. ``out``: an array of the result's shape to write into,
    none of the inputs. The terms are added in the order d2_Maha, -2 ln P_D, ln|S|,
    n ln(2 pi), so that every caller gets the same bits.
    """
    total = d2_maha
    if not isinstance(p_d, float | int):
        with np.errstate(divide="ignore"):
            total = np.add(total, -2.0 * np.log(np.asarray(p_d, dtype=float)), out=out)
    elif p_d != 1.0:  # -2 ln 1 = 0 is not added
        total = np.add(total, neg2_log(p_d), out=out)
    if log_det:
        total = np.add(total, log_det_s, out=out)
    if dim_term:
        total = np.add(total, dim * LOG_2PI, out=out)
    if total is d2_maha:  # d2_Maha alone: a copy (x + -0.0 is x)
        total = np.add(total, -0.0, out=out)
    return total


def asso_ll_sq(dz: ArrayLike, S: ArrayLike, p_d: ArrayLike = 1.0) -> NDArray[np.float64]:
    """Association log-likelihood distance d2_AssoLL of innovations ``dz`` with covariances
    ``S`` (paper eq_inno_based_distance, eq_d_Asso_LL; :func:`asso_ll_from_maha`). ``p_d``
    broadcasts over the leading dimensions; P_D = 0 gives +inf (the pair is impossible).
    """
    y, L = whitened_innovation(dz, S)
    d2 = np.sum(y * y, axis=-1)
    return asso_ll_from_maha(d2, log_det_from_cholesky(L), np.shape(dz)[-1], p_d)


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
        log_det_s = _grid_maha_1d(z_pred, HPHt, z, R, maha)
    elif n == 2:
        log_det_s = _grid_maha_2d(z_pred, HPHt, z, R, maha, asso, work)
    else:
        dz = z[..., None, :, :] - z_pred[..., :, None, :]
        y, L = whitened_innovation(dz, HPHt[..., :, None, :, :] + R[..., None, :, :, :])
        np.sum(y * y, axis=-1, out=maha)
        log_det_s = log_det_from_cholesky(L)
    asso_ll_from_maha(maha, log_det_s, n, out=asso)
    return maha, asso


def _grid_maha_1d(
    z_pred: NDArray[np.float64],
    HPHt: NDArray[np.float64],
    z: NDArray[np.float64],
    R: NDArray[np.float64],
    maha: NDArray[np.float64],
) -> NDArray[np.float64]:
    """n = 1 of :func:`pair_distances`: dz^2 / s into ``maha``; returns ln s (s = S_ij)."""
    s = HPHt[..., :, None, 0, 0] + R[..., None, :, 0, 0]
    d = np.subtract(z[..., None, :, 0], z_pred[..., :, None, 0], out=maha)
    d *= d
    d /= s
    return np.log(s, out=s)


def _grid_maha_2d(
    z_pred: NDArray[np.float64],
    HPHt: NDArray[np.float64],
    z: NDArray[np.float64],
    R: NDArray[np.float64],
    maha: NDArray[np.float64],
    det: NDArray[np.float64],
    work: Sequence[NDArray[np.float64]] | None,
) -> NDArray[np.float64]:
    """n = 2 of :func:`pair_distances`: (s11 dz0^2 - 2 s01 dz0 dz1 + s00 dz1^2) / |S| into
    ``maha``, with |S| in ``det`` and the six arrays ``work`` (or new ones) as scratch; returns
    ln|S| (in the last of ``work``)."""
    s00, s01, s11, d0, d1, t = work if work is not None else (None,) * 6
    s00 = np.add(HPHt[..., :, None, 0, 0], R[..., None, :, 0, 0], out=s00)
    s01 = np.add(HPHt[..., :, None, 0, 1], R[..., None, :, 0, 1], out=s01)
    s11 = np.add(HPHt[..., :, None, 1, 1], R[..., None, :, 1, 1], out=s11)
    d0 = np.subtract(z[..., None, :, 0], z_pred[..., :, None, 0], out=d0)
    d1 = np.subtract(z[..., None, :, 1], z_pred[..., :, None, 1], out=d1)
    np.multiply(s00, s11, out=det)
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
    return np.log(det, out=t)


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
