"""Probabilistic data association (PDA) state update: the moments of a Gaussian mixture.

A track with prediction ``x^-, P^-`` and weighted alternatives -- missed with probability
beta_0, updated with detection j with probability beta_j (the JPDA marginals of
:mod:`tracker.association.jpda`, eq_joint_association_probability; docs/strategies.md), with
beta_0 + sum_j beta_j = 1 -- has the posterior mixture

    beta_0 N(x^-, P^-) + sum_j beta_j N(x_j, P_j),

where ``x_j, P_j`` is the Kalman update of the prediction with detection j alone (every
detection has its own H_j and R_j, so 1-D and 2-D sensors mix). Its first two moments are the
PDA estimate (:func:`mixture_moments`):

    x^+ = beta_0 x^- + sum_j beta_j x_j,
    P^+ = beta_0 P^- + sum_j beta_j P_j + sum_{j = 0 ..} beta_j (x_j - x^+)(x_j - x^+)^T

(x_0 = x^-). With the same H and R for every detection of a track this is the textbook form of
Bar-Shalom's PDA filter,

    x^+ = x^- + K nu,  nu = sum_j beta_j nu_j,
    P^+ = beta_0 P^- + (1 - beta_0) (I - K H) P^- + K (sum_j beta_j nu_j nu_j^T - nu nu^T) K^T,

and with one detection of probability 1 it is the Kalman update; the tests hold it to both.

The sums over each track's alternatives are vectorised over the tracks and all their
alternatives: a product with the tracks x alternatives matrix of their probabilities for a
small scan, segment sums over the coordinate form above ``DENSE_WEIGHTS_MAX`` entries. The
output covariances are symmetric.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from tracker.linalg import symmetrize

__all__ = ["mixture_moments"]

#: Up to this many tracks x alternatives the sums over each track's alternatives are one
#: product with the dense matrix of their probabilities (a few calls); above it, segment sums
#: over the coordinate form (``np.bincount``, memory linear in the alternatives).
DENSE_WEIGHTS_MAX = 1 << 16


def _segment_sum(idx: NDArray[np.intp], values: NDArray[np.float64], n: int) -> NDArray:
    """Sum of ``values (M, ...)`` per ``idx``, shape ``(n, ...)``."""
    tail = values.shape[1:]
    w = int(np.prod(tail)) if tail else 1
    flat = values.reshape(values.shape[0], w)
    bins = (idx[:, None] * w + np.arange(w)[None, :]).ravel()
    out = np.bincount(bins, weights=flat.ravel(), minlength=n * w)
    return out.reshape((n, *tail))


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
    not checked here (the caller's alternatives sum to 1 with beta_0)."""
    n_trk = x.shape[0]
    m = track.size
    if n_trk * m > DENSE_WEIGHTS_MAX:

        def per_track(values: NDArray[np.float64]) -> NDArray[np.float64]:
            weights = beta.reshape((m,) + (1,) * (values.ndim - 1))
            return _segment_sum(track, weights * values, n_trk)

    else:
        # the sums over each track's alternatives as products with the (tracks x alternatives)
        # matrix of their probabilities
        W = np.zeros((n_trk, m))
        W[track, np.arange(m)] = beta

        def per_track(values: NDArray[np.float64]) -> NDArray[np.float64]:
            tail = values.shape[1:]
            return (W @ values.reshape(m, math.prod(tail))).reshape((n_trk, *tail))

    x_new = beta_miss[:, None] * x + per_track(xj)
    d0 = x - x_new
    dj = xj - x_new[track]
    P_new = beta_miss[:, None, None] * (P + d0[:, :, None] @ d0[:, None, :])
    return x_new, symmetrize(P_new + per_track(Pj + dj[:, :, None] @ dj[:, None, :]))
