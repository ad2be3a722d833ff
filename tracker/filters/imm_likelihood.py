"""The measurement side of the IMM filter, on arrays: every model's predicted measurement, the
mixture likelihood of detections in the log domain, the mode-probability update, the
moment-matched predicted measurement and the association distance of a mixture
(docs/imm.md, "Likelihood" and "Association distance").

A track's r models predict the measurement z_j with covariance S_j = C_j + R (C_j = H_j P_j^-
H_j^T for the Kalman filter, the unscented transform of h for the ukf); with the predicted
mode probabilities c_j the measurement density is the mixture

    p(z) = sum_j c_j N(z; z_j, S_j),

computed as ln p(z) = logsumexp_j (ln c_j + ln N(z; z_j, S_j)), each
ln N = -1/2 (|y_j|^2 + ln|S_j| + n ln 2 pi) from the lower Cholesky factor L_j of S_j and the
whitened innovation y_j = L_j^-1 (z - z_j) (no inverse; :mod:`tracker.linalg`). It is finite
wherever the sum is, however small the c_j or far the detection: no term is exponentiated
before the largest is taken out.

Shapes: ``N`` tracks, ``r`` models, ``n`` the measurement dimension, ``K`` (track, detection)
pairs, ``M`` detections.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tracker.linalg import (
    LOG_2PI,
    cholesky_lower,
    log_det_from_cholesky,
    solve_lower,
    symmetrize,
)

Array = NDArray[np.float64]

#: z - z_hat in the measurement's space (a measurement model's ``residual``: angles wrapped).
Residual = Callable[[Array, Array], Array]


def subtract(z: Array, z_hat: Array) -> Array:
    """z - z_hat (the residual of a linear measurement)."""
    return np.asarray(z, dtype=float) - np.asarray(z_hat, dtype=float)


def logsumexp(a: Array, axis: int = -1) -> Array:
    """ln sum exp(a) along ``axis``, the largest term taken out first: -inf where every term is
    -inf (an impossible event), nan where a term is nan."""
    a = np.asarray(a, dtype=float)
    if a.shape[axis] == 2:
        return _logsumexp2(a, axis)
    m = np.max(a, axis=axis, keepdims=True)
    shift = np.where(np.isfinite(m), m, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.log(np.sum(np.exp(a - shift), axis=axis, keepdims=True)) + shift
    return np.squeeze(out, axis=axis)


def _logsumexp2(a: Array, axis: int) -> Array:
    """:func:`logsumexp` of two terms a_0, a_1 along ``axis``: ln(e^(a_0 - m) + e^(a_1 - m))
    + m with m = max(a_0, a_1) (0 where m is not finite), the general form's operations on
    the two terms without the stacked intermediates."""
    a0, a1 = np.take(a, 0, axis=axis), np.take(a, 1, axis=axis)
    m = np.maximum(a0, a1)
    shift = np.where(np.isfinite(m), m, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        e = np.exp(a0 - shift)
        e += np.exp(a1 - shift)
        out = np.log(e, out=e)
    out += shift
    return out


@dataclass(frozen=True)
class ImmProjection:
    """Every track's models in one measurement space (:func:`tracker.filters.imm.project`).

    ``z (N, r, n)``: each model's predicted measurement z_j; ``C (N, r, n, n)``: its
    covariance without R (S_j = C_j + R); ``log_mu (N, r)``: the predicted mode
    log-probabilities ln c_j; ``residual``: the measurement model's z - z_hat; ``gated``: the
    :class:`PairLikelihood` of the group's gated pairs, in their order, as the gate computed
    them (:func:`tracker.association.imm_pairs.imm_gated_pairs`; None: not at hand), which the
    update takes instead of computing them again.
    """

    z: Array
    C: Array
    log_mu: Array
    residual: Residual = subtract
    gated: PairLikelihood | None = None


@dataclass(frozen=True)
class PairLikelihood:
    """The likelihood of (track, detection) pairs (:func:`pair_likelihoods`).

    ``track (K,)``: the track of each pair; ``log_model (K, r)``: ln N(z; z_j, S_j);
    ``log_lik (K,)``: ln sum_j c_j N(z; z_j, S_j); ``L (K, r, n, n)`` and ``y (K, r, n)``:
    every model's Cholesky factor of S_j and whitened innovation, which the update reuses.
    """

    track: NDArray[np.intp]
    log_model: Array
    log_lik: Array
    L: Array
    y: Array


def model_log_densities(
    z_hat: Array, C: Array, z: Array, R: Array, residual: Residual = subtract
) -> tuple[Array, Array, Array]:
    """ln N(z; z_hat, C + R) with its factor and whitened innovation, broadcast over leading
    dimensions (``z_hat (..., n)``, ``C (..., n, n)``, ``z (..., n)``, ``R (..., n, n)``):
    ``(log_density (...), L (..., n, n), y (..., n))`` (module docstring; the terms summed in
    the order |y|^2, ln|S|, n ln 2 pi of d2_AssoLL). A covariance that is not positive
    definite gives nan."""
    L, y, d2 = model_factors(z_hat, C, z, R, residual)
    return log_density(d2, L), L, y


def model_factors(
    z_hat: Array, C: Array, z: Array, R: Array, residual: Residual = subtract
) -> tuple[Array, Array, Array]:
    """The first half of :func:`model_log_densities`: the factor L of C + R, the whitened
    innovation y and d2 = |y|^2, ``(L (..., n, n), y (..., n), d2 (...))``."""
    L = cholesky_lower(np.asarray(C) + np.asarray(R))
    y = solve_lower(L, residual(np.asarray(z, dtype=float), z_hat))
    return L, y, np.sum(y * y, axis=-1)


def log_density(d2: Array, L: Array) -> Array:
    """The second half of :func:`model_log_densities`: ln N = -1/2 (d2 + ln|S| + n ln 2 pi)
    from d2 and the factor L of S."""
    return -0.5 * (d2 + log_det_from_cholesky(L) + L.shape[-1] * LOG_2PI)


def pair_likelihoods(
    proj: ImmProjection, track: ArrayLike, z: ArrayLike, R: ArrayLike
) -> PairLikelihood:
    """The mixture log-likelihood of every (track, detection) pair: ``track (K,)`` the rows of
    ``proj``, ``z (K, n)`` the detections, ``R (K, n, n)`` (or one ``(n, n)``) their noise
    covariances (module docstring; :class:`PairLikelihood`)."""
    track = np.asarray(track, dtype=np.intp)
    z = np.asarray(z, dtype=float)
    R = np.asarray(R, dtype=float)
    R_pair = R[:, None] if R.ndim == 3 else R
    log_model, L, y = model_log_densities(
        proj.z[track], proj.C[track], z[:, None, :], R_pair, proj.residual
    )
    log_lik = logsumexp(proj.log_mu[track] + log_model, axis=-1)
    return PairLikelihood(track, log_model, log_lik, L, y)


def dense_log_likelihood(proj: ImmProjection, z: ArrayLike, R: ArrayLike) -> Array:
    """ln sum_j c_j N(z_m; z_j, S_j) of every track x detection, shape (N, M), for detections
    ``z (M, n)`` with ``R (M, n, n)`` (or one ``(n, n)``)."""
    z = np.asarray(z, dtype=float)
    R = np.asarray(R, dtype=float)
    R_grid = R[None, :, None] if R.ndim == 3 else R
    log_model, _, _ = model_log_densities(
        proj.z[:, None], proj.C[:, None], z[None, :, None, :], R_grid, proj.residual
    )
    return logsumexp(proj.log_mu[:, None, :] + log_model, axis=-1)


def mode_log_posterior(log_c: Array, log_model: Array, log_lik: Array) -> Array:
    """The updated mode log-probabilities ln mu_j = ln c_j + ln Lambda_j - ln sum_i c_i
    Lambda_i (Blom & Bar-Shalom 1988; docs/imm.md, "Update"): ``log_c (K, r)``,
    ``log_model (K, r)`` = ln Lambda_j, ``log_lik (K,)``. A pair whose every Lambda_j is 0
    keeps ln c_j."""
    with np.errstate(invalid="ignore"):
        post = log_c + log_model - log_lik[:, None]
    return np.where(np.isneginf(log_lik)[:, None], log_c, post)


def mixture_covariance(w: Array, C: Array, x: Array) -> Array:
    """The covariance of a Gaussian mixture about its mean m = sum_j w_j x_j,

        sum_j w_j (C_j + (x_j - m)(x_j - m)^T)
          = sum_j w_j C_j + sum_{i<k} w_i w_k (x_i - x_k)(x_i - x_k)^T,

    for weights ``w (..., r)`` that sum to 1 over their last axis, component covariances
    ``C (..., r, n, n)`` and means ``x (..., r, n)`` (each broadcast against ``w``'s leading
    axes): ``(..., n, n)``. The spread is summed over pairs of components (one outer product
    per pair, r = 2 has one), which needs neither the mean nor a sum that cancels. For r = 2
    the sums are written out, w_1 C_1 + w_2 C_2 + w_1 w_2 (x_1 - x_2)(x_1 - x_2)^T in that
    order (:func:`_mixture_covariance2`)."""
    r, n = w.shape[-1], C.shape[-1]
    if r == 2:
        return _mixture_covariance2(w, C, x)
    lead = w.shape[:-1]
    covs = w[..., None, :] @ np.reshape(C, C.shape[:-2] + (n * n,))
    i, k = np.triu_indices(r, 1)
    diff = x[..., i, :] - x[..., k, :]  # (..., r (r - 1) / 2, n)
    outer = np.reshape(diff[..., :, None] * diff[..., None, :], diff.shape[:-1] + (n * n,))
    spread = (w[..., i] * w[..., k])[..., None, :] @ outer
    return np.reshape(covs + spread, lead + (n, n))


def _mixture_covariance2(w: Array, C: Array, x: Array) -> Array:
    """:func:`mixture_covariance` for r = 2: w_1 C_1 + w_2 C_2 + (w_1 w_2) (x_1 - x_2)(x_1 -
    x_2)^T, the products and sums of the general form in its order, in two buffers."""
    w1, w2 = w[..., 0, None, None], w[..., 1, None, None]
    out = np.multiply(w1, C[..., 0, :, :])
    tmp = np.multiply(w2, C[..., 1, :, :], out=np.empty_like(out))
    out += tmp
    diff = x[..., 0, :] - x[..., 1, :]
    outer = diff[..., :, None] * diff[..., None, :]  # once, however many weights share it
    np.multiply(outer, w1 * w2, out=tmp)
    out += tmp
    return out


def moment_matched_measurement(proj: ImmProjection) -> tuple[Array, Array]:
    """The mixture's predicted measurement and covariance without R, ``(z_bar (N, n),
    C_bar (N, n, n))``, for a Mahalanobis gate or cost with S_bar = C_bar + R
    (docs/imm.md, "Moment-matched measurement"):

        z_bar = sum_j c_j z_j,  C_bar = sum_j c_j (C_j + (z_j - z_bar)(z_j - z_bar)^T)

    with the differences taken by the measurement's ``residual``, about the most probable
    model's z_j, so that bearings on both sides of the wrap average to the bearing between.
    """
    mu = np.exp(proj.log_mu)
    best = np.argmax(proj.log_mu, axis=-1)
    ref = np.take_along_axis(proj.z, best[:, None, None], axis=1)  # (N, 1, n)
    u = proj.residual(proj.z, ref)  # each z_j about the most probable one
    z_bar = ref[:, 0] + (mu[:, None, :] @ u)[:, 0]
    return z_bar, symmetrize(mixture_covariance(mu, proj.C, u))


def mixture_asso_ll(log_lik: ArrayLike, p_d: ArrayLike = 1.0) -> Array:
    """The association log-likelihood distance of a mixture (docs/imm.md, "Association
    distance"):

        d2 = -2 ln sum_j c_j N(z; z_j, S_j) - 2 ln P_D,

    which for r = 1 is the paper's d2_AssoLL = d2_Maha + ln|S| + n ln(2 pi) - 2 ln P_D
    (eq_d_Asso_LL). P_D = 0 gives +inf (the pair is impossible)."""
    with np.errstate(divide="ignore"):
        neg2_log_pd = -2.0 * np.log(np.asarray(p_d, dtype=float))
    return -2.0 * np.asarray(log_lik, dtype=float) + neg2_log_pd
