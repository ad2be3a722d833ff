"""The best child of each hypothesis of a cluster too large for the k-best ranking.

A cluster whose scan has more than ``max_cluster`` detections (the option of
:class:`~tracker.mht.options.MhtOptions`) is not ranked by Murty's method: its dense
matrices and the k best of every parent would grow with the square of its size (a scan of
5,000 detections against thousands of tracks whose gates overlap is one such cluster). Each
parent instead gets its one best child, the optimal assignment of its own gated pairs, found
by the sparse Jonker-Volgenant solver on the pairs in coordinate form: memory and work grow with
the gated pairs, not with their square or with K.

The assignment is the truncated association-LL form of :mod:`tracker.association.assoll`
(track entries d2_AssoLL - (-2 ln(1 - P_D)), an unassigned detection costs -2 ln(beta_FD +
beta_NT)), so it needs P_D < 1 and beta_FD + beta_NT > 0 (finite miss and false costs).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from tracker.lazy import csr_matrix, min_weight_full_bipartite_matching


def best_assignment(
    n_dets: int,
    n_tracks: int,
    det: NDArray[np.intp],
    track: NDArray[np.intp],
    cost: NDArray[np.float64],
    unassigned: NDArray[np.float64],
) -> NDArray[np.intp]:
    """The assignment that minimises the sum of its pairs' ``cost`` and of ``unassigned`` over
    the detections it leaves unassigned (as
    :func:`~tracker.association.sparse_assignment.assign_by_component`): per detection its
    track, or -1.

    ``det``, ``track``, ``cost`` (M,) are the allowed pairs (an infinite cost is not allowed),
    ``unassigned`` (N_D,) finite. A full matching of the detections to the tracks and one
    private column each (its unassigned cost) on a sparse N_D x (N_T + N_D) matrix; every entry
    is shifted by one constant to be positive (the solver drops zeros), which shifts every full
    matching by the same amount and so keeps the optimum.
    """
    out = np.full(n_dets, -1, np.intp)
    ok = np.isfinite(cost)
    det, track, cost = det[ok], track[ok], cost[ok]
    if n_dets == 0 or det.size == 0:
        return out
    lowest = min(float(cost.min()), float(unassigned.min()))
    shift = 1.0 - lowest + 1e-9 * max(abs(lowest), 1.0)
    rows = np.concatenate([det, np.arange(n_dets)])
    cols = np.concatenate([track, n_tracks + np.arange(n_dets)])
    vals = np.concatenate([cost, unassigned]) + shift
    graph = csr_matrix((vals, (rows, cols)), shape=(n_dets, n_tracks + n_dets))
    r, c = min_weight_full_bipartite_matching(graph)
    hit = c < n_tracks
    out[r[hit]] = c[hit]
    return out
