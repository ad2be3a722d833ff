"""Shared numerics of the filters, the scan and the association: Cholesky factors of stacks
of small symmetric matrices, triangular solves, log-determinants, the positive-definiteness test.

Everything broadcasts over leading dimensions: a matrix argument has shape ``(..., n, n)`` and a
vector ``(..., n)``. Inverses are never formed: a quadratic form or a gain comes from a Cholesky
factor and triangular solves. For the small ``n`` of tracking (1 to 6) the factorisation is
unrolled over the matrix dimension and vectorised over the leading dimensions, a few numpy calls
for the whole stack (benchmarks/README.md, "bench_small.py"); larger ``n`` uses LAPACK.

A matrix that is not positive definite gives ``nan`` in the element-wise routines, so a caller can
locate the offending element; :func:`is_positive_definite` is the validating test.

This module imports nothing from the package: it is the bottom layer (docs/architecture.md,
"Layers").
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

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
    if n == 2:  # the loop below written out for the common 2 x 2 (the same operations)
        return _cholesky_2x2(S)
    L = np.zeros(S.shape)
    with np.errstate(invalid="ignore", divide="ignore"):
        for j in range(n):
            diag = S[..., j, j] - np.sum(L[..., j, :j] ** 2, axis=-1)
            # sqrt of a non-positive pivot -> nan (or 0): marks a non-PD matrix
            ljj = np.sqrt(np.where(diag > 0.0, diag, np.nan))
            L[..., j, j] = ljj
            for i in range(j + 1, n):
                L[..., i, j] = (S[..., i, j] - np.sum(L[..., i, :j] * L[..., j, :j], axis=-1)) / ljj
    return L


@np.errstate(invalid="ignore", divide="ignore")  # made once: cheaper than a with per call
def _cholesky_2x2(S: NDArray[np.float64]) -> NDArray[np.float64]:
    L = np.zeros(S.shape)
    d0 = S[..., 0, 0]
    l00 = np.sqrt(np.where(d0 > 0.0, d0, np.nan))
    l10 = S[..., 1, 0] / l00
    d1 = S[..., 1, 1] - l10**2
    L[..., 0, 0] = l00
    L[..., 1, 0] = l10
    L[..., 1, 1] = np.sqrt(np.where(d1 > 0.0, d1, np.nan))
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
    if S.shape[-2:] == (2, 2):
        return _is_positive_definite_2x2(S, rtol)
    finite = np.isfinite(S).all(axis=(-1, -2))
    S_ok = np.where(finite[..., None, None], S, 1.0)
    L = cholesky_lower(S_ok)
    with np.errstate(invalid="ignore"):
        pivots = np.diagonal(L, axis1=-2, axis2=-1) ** 2
        diag = np.diagonal(S_ok, axis1=-2, axis2=-1)
        ok = np.all(pivots > rtol * diag, axis=-1)  # nan (not PD) compares False
    return finite & ok


@np.errstate(invalid="ignore", divide="ignore", over="ignore")  # made once, not per call
def _is_positive_definite_2x2(S: NDArray[np.float64], rtol: float) -> NDArray[np.bool_]:
    """:func:`is_positive_definite` of a stack of 2 x 2 matrices, written out.

    The same pivots as the Cholesky factor: the first, ``L_00^2 = S_00``, exceeds
    ``rtol * S_00`` exactly when ``S_00 > 0``; the second is ``L_11^2`` with
    ``L_11 = sqrt(S_11 - L_10^2)``, ``L_10 = S_10 / sqrt(S_00)``, computed as the factor does.
    A non-finite ``S_10`` or ``S_11`` makes the second comparison false by itself (nan compares
    false; an infinite entry gives a nan pivot, or a pivot of inf against a bound of inf), so
    only ``S_00`` and ``S_01`` are tested for finiteness explicitly.
    """
    s00, s11 = S[..., 0, 0], S[..., 1, 1]
    l10 = S[..., 1, 0] / np.sqrt(s00)
    l11 = np.sqrt(s11 - l10 * l10)
    ok = (s00 > 0.0) & (s00 < math.inf) & (l11 * l11 > rtol * s11)
    return ok & np.isfinite(S[..., 0, 1])


def _stack_shape(a: tuple[int, ...], b: tuple[int, ...]) -> tuple[int, ...]:
    """The broadcast of two stacks' leading shapes (without numpy's call when they are equal)."""
    return a if a == b else np.broadcast_shapes(a, b)


def solve_lower(L: NDArray[np.float64], b: ArrayLike) -> NDArray[np.float64]:
    """Forward substitution ``L y = b`` for stacks: ``L (..., n, n)``, ``b (..., n)``."""
    b = np.asarray(b, dtype=float)
    n = L.shape[-1]
    y = np.empty(_stack_shape(L.shape[:-2], b.shape[:-1]) + (n,))
    if n == 2:
        y[..., 0] = b[..., 0] / L[..., 0, 0]
        y[..., 1] = (b[..., 1] - L[..., 1, 0] * y[..., 0]) / L[..., 1, 1]
        return y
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
    return 2.0 * np.log(L.diagonal(axis1=-2, axis2=-1)).sum(axis=-1)


def symmetrize(P: NDArray[np.float64]) -> NDArray[np.float64]:
    """(P + P^T) / 2 over the last two axes."""
    return 0.5 * (P + P.swapaxes(-1, -2))


def forward_solve_matrix(L: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.float64]:
    """Solve L Y = B for lower-triangular L (..., n, n) and B (..., n, k)."""
    n = L.shape[-1]
    Y = np.empty(_stack_shape(L.shape[:-2], B.shape[:-2]) + B.shape[-2:])
    if n == 2:
        Y[..., 0, :] = B[..., 0, :] / L[..., 0, 0, None]
        Y[..., 1, :] = (B[..., 1, :] - L[..., 1, 0, None] * Y[..., 0, :]) / L[..., 1, 1, None]
        return Y
    for i in range(n):
        acc = B[..., i, :] - np.einsum("...j,...jk->...k", L[..., i, :i], Y[..., :i, :])
        Y[..., i, :] = acc / L[..., i, i, None]
    return Y


def backward_solve_transposed(L: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray:
    """Solve L^T X = B for lower-triangular L (..., n, n) and B (..., n, k)."""
    n = L.shape[-1]
    X = np.empty(_stack_shape(L.shape[:-2], B.shape[:-2]) + B.shape[-2:])
    if n == 2:
        X[..., 1, :] = B[..., 1, :] / L[..., 1, 1, None]
        X[..., 0, :] = (B[..., 0, :] - L[..., 1, 0, None] * X[..., 1, :]) / L[..., 0, 0, None]
        return X
    for i in range(n - 1, -1, -1):
        acc = B[..., i, :] - np.einsum("...j,...jk->...k", L[..., i + 1 :, i], X[..., i + 1 :, :])
        X[..., i, :] = acc / L[..., i, i, None]
    return X
