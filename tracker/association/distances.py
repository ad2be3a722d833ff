"""Association distances (docs/strategies.md; paper eq_d_Asso_LL, eq_inno_based_distance) and
the chi-square gate.

All functions broadcast over leading dimensions: ``dz`` has shape ``(..., n)`` and ``S`` has shape
``(..., n, n)``. They work from a Cholesky factor of ``S`` and triangular solves
(:mod:`tracker.linalg`), never from an explicit inverse.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import special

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
    return float(2.0 * special.gammaincinv(0.5 * dof, p))
