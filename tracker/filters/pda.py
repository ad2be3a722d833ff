"""Probabilistic data association (PDA) state update: a moment-matched Gaussian mixture.

A track with prediction ``x^-, P^-`` and weighted alternatives -- missed with probability
beta_0, updated with detection j with probability beta_j (the JPDA marginals of
:mod:`tracker.association.jpda`, eq_joint_association_probability; docs/strategies.md), with
beta_0 + sum_j beta_j = 1 -- has the posterior mixture

    beta_0 N(x^-, P^-) + sum_j beta_j N(x_j, P_j),

where ``x_j, P_j`` is the Kalman update of the prediction with detection j alone (Joseph form,
:func:`tracker.filters.kalman.update`; every detection has its own H_j and R_j, so 1-D and 2-D
sensors mix). Its first two moments are the PDA estimate:

    x^+ = beta_0 x^- + sum_j beta_j x_j,
    P^+ = beta_0 P^- + sum_j beta_j P_j + sum_{j = 0 ..} beta_j (x_j - x^+)(x_j - x^+)^T

(x_0 = x^-). With the same H and R for every detection of a track this is the textbook form of
Bar-Shalom's PDA filter,

    x^+ = x^- + K nu,  nu = sum_j beta_j nu_j,
    P^+ = beta_0 P^- + (1 - beta_0) (I - K H) P^- + K (sum_j beta_j nu_j nu_j^T - nu nu^T) K^T,

and with one detection of probability 1 it is the Kalman update; the tests hold it to both.

Everything is vectorised over the tracks and all their alternatives: the Kalman updates are one
batched call per measurement dimension, the mixture moments sums over the alternatives of each
track (a product with the tracks x alternatives matrix of their probabilities for a small scan,
segment sums over the coordinate form above ``DENSE_WEIGHTS_MAX`` entries). No inverse is
formed (the gain comes from Cholesky solves in :mod:`tracker.filters.kalman`); the output
covariances are symmetric.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tracker.errors import InputError
from tracker.filters.kalman import update
from tracker.linalg import symmetrize

__all__ = ["PdaAlternatives", "mixture_moments", "pda_update"]

#: Largest accepted |beta_0 + sum_j beta_j - 1| of a track.
BETA_SUM_TOL = 1e-9

#: Up to this many tracks x alternatives the sums over each track's alternatives are one
#: product with the dense matrix of their probabilities (a few calls); above it, segment sums
#: over the coordinate form (``np.bincount``, memory linear in the alternatives).
DENSE_WEIGHTS_MAX = 1 << 16


@dataclass(frozen=True)
class PdaAlternatives:
    """The detection alternatives of the tracks that share one measurement dimension n.

    track : int array (M,)
        The track (row of ``x``) of every alternative.
    dz : float array (M, n)
        Innovation z_j - h_j(x^-) of the alternative.
    H : float array (M, n, d)
        Measurement matrix (or Jacobian at x^-) of the detection.
    R : float array (M, n, n)
        Measurement noise covariance of the detection.
    beta : float array (M,)
        Probability of the alternative (beta_ij).
    """

    track: NDArray[np.intp]
    dz: NDArray[np.float64]
    H: NDArray[np.float64]
    R: NDArray[np.float64]
    beta: NDArray[np.float64]

    @classmethod
    def of(
        cls, track: ArrayLike, dz: ArrayLike, H: ArrayLike, R: ArrayLike, beta: ArrayLike
    ) -> PdaAlternatives:
        """Alternatives from array-likes, checked for consistent shapes."""
        t = np.asarray(track, dtype=np.intp).reshape(-1)
        m = t.size
        z = np.asarray(dz, dtype=float).reshape(m, -1)
        n = z.shape[1]
        h = np.asarray(H, dtype=float)
        r = np.asarray(R, dtype=float).reshape(m, n, n)
        if h.ndim != 3 or h.shape[:2] != (m, n):
            raise InputError(f"H must have shape ({m}, {n}, d), got {h.shape}", "H")
        b = np.asarray(beta, dtype=float).reshape(m)
        return cls(t, z, h, r, b)


def _segment_sum(idx: NDArray[np.intp], values: NDArray[np.float64], n: int) -> NDArray:
    """Sum of ``values (M, ...)`` per ``idx``, shape ``(n, ...)``."""
    tail = values.shape[1:]
    w = int(np.prod(tail)) if tail else 1
    flat = values.reshape(values.shape[0], w)
    bins = (idx[:, None] * w + np.arange(w)[None, :]).ravel()
    out = np.bincount(bins, weights=flat.ravel(), minlength=n * w)
    return out.reshape((n, *tail))


def pda_update(
    x: ArrayLike,
    P: ArrayLike,
    beta_miss: ArrayLike,
    alternatives: Sequence[PdaAlternatives],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The PDA update of every track: the moments of its mixture of alternatives.

    Parameters
    ----------
    x, P : float arrays (N, d), (N, d, d)
        Predicted states and covariances.
    beta_miss : float array (N,)
        beta_0 of every track: the probability that none of its alternatives is right.
    alternatives :
        One :class:`PdaAlternatives` per measurement dimension (any number of alternatives per
        track, in any order). For every track beta_0 + sum_j beta_j must be 1 (to
        :data:`BETA_SUM_TOL`).

    Returns
    -------
    x_new, P_new : (N, d), (N, d, d)
        x^+ and P^+ (symmetric) of the module docstring; a track without alternatives and
        beta_0 = 1 keeps its prediction.
    """
    x = np.asarray(x, dtype=float)
    P = np.asarray(P, dtype=float)
    n_trk, dim = x.shape
    if P.shape != (n_trk, dim, dim):
        raise InputError(f"P must have shape ({n_trk}, {dim}, {dim}), got {P.shape}", "P")
    b0 = np.broadcast_to(np.asarray(beta_miss, dtype=float), (n_trk,))
    groups = [g for g in alternatives if g.track.size]
    for g in groups:
        if g.H.shape[-1] != dim:
            raise InputError(f"H must have {dim} columns, got {g.H.shape[-1]}", "H")
        if g.track.min() < 0 or g.track.max() >= n_trk:
            raise InputError("an alternative's track index is out of range", "track")
    track = np.concatenate([g.track for g in groups]) if groups else np.zeros(0, np.intp)
    beta = np.concatenate([g.beta for g in groups]) if groups else np.zeros(0)
    if np.any(b0 < 0.0) or np.any(beta < 0.0) or not np.isfinite(beta).all():
        raise InputError("the probabilities beta must be finite and >= 0", "beta")
    total = b0 + np.bincount(track, weights=beta, minlength=n_trk)
    bad = np.flatnonzero(~(np.abs(total - 1.0) <= BETA_SUM_TOL))
    if bad.size:
        i = int(bad[0])
        raise InputError(
            f"the probabilities of track {i} sum to {total[i]!r}, not 1 (beta_0 + sum_j beta_j)",
            "beta",
        )
    # the Kalman posterior of every alternative, one batched update per dimension
    xs, Ps = [], []
    for g in groups:
        xj, Pj = update(x[g.track], P[g.track], g.dz, g.H, g.R)
        xs.append(xj)
        Ps.append(Pj)
    xj = np.concatenate(xs) if groups else np.zeros((0, dim))
    Pj = np.concatenate(Ps) if groups else np.zeros((0, dim, dim))
    return mixture_moments(x, P, b0, track, beta, xj, Pj)


def mixture_moments(
    x: NDArray[np.float64],
    P: NDArray[np.float64],
    beta_miss: NDArray[np.float64],
    track: NDArray[np.intp],
    beta: NDArray[np.float64],
    xj: NDArray[np.float64],
    Pj: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The first two moments of every track's mixture beta_0 N(x, P) + sum_j beta_j N(x_j, P_j)
    (the module docstring), from the alternatives' posteriors already at hand: ``track (M,)``,
    ``beta (M,)``, ``xj (M, d)``, ``Pj (M, d, d)`` in coordinate form. The probabilities are
    not checked here (:func:`pda_update` checks them)."""
    n_trk, dim = x.shape
    m = track.size
    if n_trk * m > DENSE_WEIGHTS_MAX:
        x_new = beta_miss[:, None] * x + _segment_sum(track, beta[:, None] * xj, n_trk)
        d0 = x - x_new
        dj = xj - x_new[track]
        P_new = beta_miss[:, None, None] * (P + d0[:, :, None] @ d0[:, None, :])
        P_new = P_new + _segment_sum(
            track, beta[:, None, None] * (Pj + dj[:, :, None] @ dj[:, None, :]), n_trk
        )
        return x_new, symmetrize(P_new)
    # the sums over each track's alternatives as products with the (tracks x alternatives)
    # matrix of their probabilities
    W = np.zeros((n_trk, m))
    W[track, np.arange(m)] = beta
    x_new = beta_miss[:, None] * x + W @ xj
    d0 = x - x_new
    dj = xj - x_new[track]
    spread = (Pj + dj[:, :, None] @ dj[:, None, :]).reshape(m, dim * dim)
    P_new = beta_miss[:, None, None] * (P + d0[:, :, None] @ d0[:, None, :])
    return x_new, symmetrize(P_new + (W @ spread).reshape(n_trk, dim, dim))
