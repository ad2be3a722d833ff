"""Helpers that only tests use: reference forms of what the package computes another way."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tracker.association.assoll import assoll_entries
from tracker.association.pairs import ScanPairs
from tracker.association.strategy import AssociationParams
from tracker.errors import InputError
from tracker.filters.kalman import update
from tracker.filters.pda import mixture_moments
from tracker.mht.children import ScanCosts


def scan_costs(
    pairs: ScanPairs, params: AssociationParams, log_det: bool = True, dim_term: bool = True
) -> ScanCosts:
    """A scan's costs as the mht reads them (:class:`~tracker.mht.children.ScanCosts`): the
    association-LL entries of :func:`~tracker.association.assoll.assoll_entries` of the pool
    (dense ``hit (N_D, N_pool)``) with the gated pairs in coordinate form."""
    e = assoll_entries(pairs, params, log_det, dim_term)
    return ScanCosts(e.hit, e.false, e.new, e.miss, pair_track=pairs.track, pair_det=pairs.det)


# --------------------------------------------------------------------------------------------
# The PDA update of tracks from their detection alternatives (tracker.filters.pda's mixture,
# each alternative's Kalman update one batched call per measurement dimension)

#: Largest accepted |beta_0 + sum_j beta_j - 1| of a track.
BETA_SUM_TOL = 1e-9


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


def _check_probabilities(
    beta_miss: NDArray[np.float64], track: NDArray[np.intp], beta: NDArray[np.float64]
) -> None:
    """InputError unless every probability is finite and >= 0 and every track's sum to 1."""
    if np.any(beta_miss < 0.0) or np.any(beta < 0.0) or not np.isfinite(beta).all():
        raise InputError("the probabilities beta must be finite and >= 0", "beta")
    total = beta_miss + np.bincount(track, weights=beta, minlength=beta_miss.size)
    bad = np.flatnonzero(~(np.abs(total - 1.0) <= BETA_SUM_TOL))
    if bad.size:
        i = int(bad[0])
        raise InputError(
            f"the probabilities of track {i} sum to {total[i]!r}, not 1 (beta_0 + sum_j beta_j)",
            "beta",
        )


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
        x^+ and P^+ (symmetric) of the mixture (:mod:`tracker.filters.pda`); a track without
        alternatives and beta_0 = 1 keeps its prediction.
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
    _check_probabilities(b0, track, beta)
    # the Kalman posterior of every alternative, one batched update per dimension
    xs, Ps = [], []
    for g in groups:
        xj, Pj = update(x[g.track], P[g.track], g.dz, g.H, g.R)
        xs.append(xj)
        Ps.append(Pj)
    xj = np.concatenate(xs) if groups else np.zeros((0, dim))
    Pj = np.concatenate(Ps) if groups else np.zeros((0, dim, dim))
    return mixture_moments(x, P, b0, track, beta, xj, Pj)
