"""Association distances (DESIGN.md section 4; paper eq_d_Asso_LL, eq_inno_based_distance).

All functions broadcast over leading dimensions: ``dz`` has shape ``(..., n)`` and ``S`` has shape
``(..., n, n)``. They work from a Cholesky factor of ``S`` and triangular solves, never from an
explicit inverse. For the small ``n`` of tracking (1 to 6) the factorisation is unrolled over the
matrix dimension and vectorised over the leading dimensions, which is several times faster than
``numpy.linalg.cholesky`` on a stack of tiny matrices; larger ``n`` uses LAPACK.

A matrix that is not positive definite gives ``nan`` in the element-wise routines; the validating
entry points (``cholesky``) raise instead.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import special

LOG_2PI = math.log(2.0 * math.pi)
_UNROLL_MAX = 6


def cholesky_lower(S: ArrayLike) -> NDArray[np.float64]:
    """Lower Cholesky factor of a stack of symmetric matrices, shape ``(..., n, n)``.

    Entries of a matrix that is not positive definite come out as ``nan`` (no exception), so a
    caller can locate the offending element with ``np.isnan``.
    """
    S = np.asarray(S, dtype=float)
    n = S.shape[-1]
    if S.shape[-2] != n:
        raise ValueError(f"S must be square in its last two axes, got shape {S.shape}")
    if n > _UNROLL_MAX:
        with np.errstate(invalid="ignore"):
            try:
                return np.linalg.cholesky(S)
            except np.linalg.LinAlgError:
                out = np.full_like(S, np.nan)
                flat_in = S.reshape(-1, n, n)
                flat_out = out.reshape(-1, n, n)
                for k in range(flat_in.shape[0]):  # rare error path only
                    try:
                        flat_out[k] = np.linalg.cholesky(flat_in[k])
                    except np.linalg.LinAlgError:
                        pass
                return out
    L = np.zeros_like(S)
    with np.errstate(invalid="ignore", divide="ignore"):
        for j in range(n):
            diag = S[..., j, j] - np.sum(L[..., j, :j] ** 2, axis=-1)
            # sqrt of a non-positive pivot -> nan (or 0): marks a non-PD matrix
            ljj = np.sqrt(np.where(diag > 0.0, diag, np.nan))
            L[..., j, j] = ljj
            for i in range(j + 1, n):
                L[..., i, j] = (S[..., i, j] - np.sum(L[..., i, :j] * L[..., j, :j], axis=-1)) / ljj
    return L


#: Smallest Cholesky pivot, relative to its diagonal entry, of a matrix accepted as positive
#: definite (:func:`is_positive_definite`): the pivot d_j = L_jj^2 satisfies d_j / S_jj <= 1 with
#: equality for a diagonal matrix, and d_j / S_jj = 1 - rho^2 for a 2 x 2 matrix of correlation
#: rho. A singular matrix (perfectly correlated R) rounds to pivots of about 1e-16 instead of 0.
PD_RTOL = 1e-12


def is_positive_definite(S: ArrayLike, rtol: float = PD_RTOL) -> NDArray[np.bool_]:
    """Whether each matrix of a stack ``(..., n, n)`` is numerically positive definite.

    True when every entry is finite and every Cholesky pivot ``L_jj^2`` exceeds ``rtol * S_jj``.
    The test is invariant under a positive diagonal scaling of ``S`` (units, coordinates of
    1e7 m or variances of 1e-12 m^2 alike) and rejects a singular matrix whose factorisation
    rounds to a tiny positive pivot (a perfectly correlated R), which a plain ``pivot > 0`` test
    accepts about one time in twenty.
    """
    S = np.asarray(S, dtype=float)
    finite = np.isfinite(S).all(axis=(-1, -2))
    S_ok = np.where(finite[..., None, None], S, 1.0)
    L = cholesky_lower(S_ok)
    with np.errstate(invalid="ignore"):
        pivots = np.diagonal(L, axis1=-2, axis2=-1) ** 2
        diag = np.diagonal(S_ok, axis1=-2, axis2=-1)
        ok = np.all(pivots > rtol * diag, axis=-1)  # nan (not PD) compares False
    return finite & ok


def solve_lower(L: NDArray[np.float64], b: ArrayLike) -> NDArray[np.float64]:
    """Forward substitution ``L y = b`` for stacks: ``L (..., n, n)``, ``b (..., n)``."""
    b = np.asarray(b, dtype=float)
    n = L.shape[-1]
    shape = np.broadcast_shapes(L.shape[:-2], b.shape[:-1]) + (n,)
    y = np.empty(shape)
    for i in range(n):
        acc = b[..., i] - np.sum(L[..., i, :i] * y[..., :i], axis=-1)
        y[..., i] = acc / L[..., i, i]
    return y


def whitened_innovation(dz: ArrayLike, S: ArrayLike) -> tuple[NDArray, NDArray]:
    """Return ``(y, L)`` with ``L L^T = S`` and ``y = L^-1 dz``; ``|y|^2`` is d2_Maha."""
    L = cholesky_lower(S)
    return solve_lower(L, dz), L


def log_det_from_cholesky(L: NDArray[np.float64]) -> NDArray[np.float64]:
    """ln|S| = 2 sum ln diag(L), for ``L`` the lower Cholesky factor of ``S``."""
    return 2.0 * np.sum(np.log(np.diagonal(L, axis1=-2, axis2=-1)), axis=-1)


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
