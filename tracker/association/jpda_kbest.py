"""The JPDA marginals of clusters above the exact limit, one cluster at a time.

The k most probable joint hypotheses of the cluster by Murty's method
(:func:`tracker.association.murty.k_best_assignments`) on its truncated matrix (rows the
detections; track columns -2 (ln a_ij - ln(1 - P_D,i)), one diagonal block -2 ln(beta_FD +
beta_NT); tracks with P_D = 1 are forced covered by the coverage shift of
:mod:`tracker.association.assoll`), and the marginals of that truncated distribution,
renormalised. The truncated distribution is within total variation ``1 - W_k / Z`` of the exact
one (``W_k`` the summed weight of the k hypotheses), which bounds the error of every marginal
and cannot grow with k; the error itself need not decrease monotonically. It is zero once k
reaches the number of hypotheses.

A cluster of more than ``max_cluster`` detections with every hypothesis possible takes the
marginals of its best hypothesis alone (0 or 1), found by the sparse assignment on its pairs
(no dense matrix, no k best), with a :class:`~tracker.errors.ClusterSizeWarning`.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tracker.association.jpda_graph import ClusterGraph
from tracker.association.jpda_net import log_sum_exp
from tracker.association.jpda_result import MarginalArrays
from tracker.association.jpda_slots import SlotLayout
from tracker.association.murty import k_best_assignments
from tracker.association.sparse_assignment import sparse_best_assignment
from tracker.errors import ClusterSizeWarning

_NEG_INF = -math.inf

#: The frame the warning names: the caller of the jpda strategy's plan (the engine's scan), seven
#: frames up through jpda_marginals_from_pairs.
_WARNING_STACKLEVEL = 7


@dataclass(frozen=True, eq=False)
class OneCluster:
    """One cluster in local indices: its ``tracks`` and ``dets`` (indices of the scan), per edge
    its local track ``t_loc`` and detection ``d_loc``, its ``log_a`` and its input ``pair``;
    ``log_miss`` per local track and ``log_none``."""

    tracks: NDArray[np.intp]
    dets: NDArray[np.intp]
    t_loc: NDArray[np.intp]
    d_loc: NDArray[np.intp]
    log_a: NDArray[np.float64]
    pair: NDArray[np.intp]
    log_miss: NDArray[np.float64]
    log_none: float

    @classmethod
    def of(cls, g: ClusterGraph, lay: SlotLayout, c: int) -> OneCluster:
        tc = np.flatnonzero(g.t_lab == c)
        sel = np.flatnonzero(g.e_lab == c)
        return cls(
            tracks=tc,
            dets=np.flatnonzero(g.d_lab == c),
            t_loc=lay.t_rank[g.et[sel]],
            d_loc=lay.d_rank[g.ed[sel]],
            log_a=g.log_a[g.edge[sel]],
            pair=g.edge[sel],
            log_miss=g.log_miss[tc],
            log_none=g.log_none,
        )


def _truncated_costs(a: NDArray[np.float64], miss: NDArray[np.float64], none: float) -> NDArray:
    """The truncated matrix (D, T + D) of ``a (T, D)``, the coverage shift on the columns of
    the tracks with P_D = 1 (larger than the cost difference of any two assignments)."""
    n_t, n_d = a.shape
    must = ~np.isfinite(miss)  # P_D = 1: the track must be covered
    hit = -2.0 * (a - np.where(must, 0.0, miss)[:, None]).T  # (D, T), +inf where impossible
    if must.any():
        rows = np.concatenate([hit, np.full((n_d, 1), -2.0 * none)], axis=1)
        finite = np.isfinite(rows)
        hi = np.where(finite, rows, -np.inf).max(axis=1)
        lo = np.where(finite, rows, np.inf).min(axis=1)
        ok = np.isfinite(hi)
        hit[:, must] -= 1.0 + float(np.sum(hi[ok] - lo[ok]))
    cost = np.full((n_d, n_t + n_d), np.inf)
    cost[:, :n_t] = hit
    diag = np.arange(n_d)
    cost[diag, n_t + diag] = -2.0 * none
    return cost


def _hypothesis_log_weights(
    cols: NDArray[np.intp], a: NDArray[np.float64], miss: NDArray[np.float64], none: float
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """The exact log weight of each hypothesis (``cols (K, D)``: each detection's column of the
    truncated matrix), never from the shifted costs, and which tracks each covers."""
    n_t, n_d = a.shape
    assigned = cols < n_t
    diag = np.arange(n_d)
    with np.errstate(invalid="ignore"):
        lw_hit = np.where(assigned, a[np.where(assigned, cols, 0), diag[None, :]], 0.0).sum(axis=1)
    lw_none = (
        (~assigned).sum(axis=1) * none
        if math.isfinite(none)
        else np.where((~assigned).any(axis=1), _NEG_INF, 0.0)
    )
    covered = np.zeros((cols.shape[0], n_t), bool)
    h_idx, d_idx = np.nonzero(assigned)
    covered[h_idx, cols[h_idx, d_idx]] = True
    lw_miss = np.where(covered, 0.0, miss[None, :]).sum(axis=1)
    return lw_hit + lw_none + lw_miss, covered


def kbest_cluster(
    a: NDArray[np.float64], miss: NDArray[np.float64], none: float, k: int
) -> tuple[NDArray, NDArray, NDArray, float]:
    """Marginals of one cluster from its k best hypotheses.

    ``a (T, D)`` log weight of track t taking detection d, ``miss (T,)`` log miss factors,
    ``none`` the log factor of an unassigned detection. Returns ``(pair (T, D), miss (T,),
    none (D,), log_w)``: renormalised marginals over the k best and ln of their summed weight.
    """
    n_t, n_d = a.shape
    nan = float("nan")
    impossible = np.full((n_t, n_d), nan), np.full(n_t, nan), np.full(n_d, nan), _NEG_INF
    ranked = k_best_assignments(_truncated_costs(a, miss, none), k)
    if not ranked:
        return impossible
    cols = np.stack([c for _, c in ranked])  # (K, D)
    logw, covered = _hypothesis_log_weights(cols, a, miss, none)
    keep = np.isfinite(logw)
    if not keep.any():
        return impossible
    cols, covered, logw = cols[keep], covered[keep], logw[keep]
    assigned = cols < n_t
    log_w = float(log_sum_exp(logw, 0))
    w = np.exp(logw - log_w)
    pair = np.zeros((n_t, n_d))
    h_idx, d_idx = np.nonzero(assigned)
    np.add.at(pair, (cols[h_idx, d_idx], d_idx), w[h_idx])
    p_miss = (w[:, None] * ~covered).sum(axis=0)
    p_none = (w[:, None] * ~assigned).sum(axis=0)
    return pair, p_miss, p_none, log_w


def _kbest_marginals(cl: OneCluster, k: int, out: MarginalArrays) -> float:
    """:func:`kbest_cluster` of ``cl``, written into ``out``; returns ln of the k best's
    summed weight."""
    a = np.full((cl.tracks.size, cl.dets.size), _NEG_INF)
    a[cl.t_loc, cl.d_loc] = cl.log_a
    p_pair, p_miss, p_none, log_w = kbest_cluster(a, cl.log_miss, cl.log_none, k)
    out.pair[cl.pair] = p_pair[cl.t_loc, cl.d_loc]
    out.miss[cl.tracks] = p_miss
    out.none[cl.dets] = p_none
    return log_w


def _best_only_marginals(cl: OneCluster, max_cluster: int, out: MarginalArrays) -> float:
    """The marginals of ``cl``'s best hypothesis alone (probability 1), from the sparse
    assignment on its pairs, written into ``out``; returns that hypothesis's log weight. Needs
    P_D < 1 and beta_FD + beta_NT > 0."""
    n_t, n_d = cl.tracks.size, cl.dets.size
    cost = -2.0 * (cl.log_a - cl.log_miss[cl.t_loc])  # the truncated matrix's track entries
    unassigned = np.full(n_d, -2.0 * cl.log_none)
    lab = sparse_best_assignment(n_d, n_t, cl.d_loc, cl.t_loc, cost, unassigned)
    taken = lab[cl.d_loc] == cl.t_loc
    out.pair[cl.pair] = taken.astype(float)
    covered = np.zeros(n_t, bool)
    covered[lab[lab >= 0]] = True
    out.miss[cl.tracks] = (~covered).astype(float)
    out.none[cl.dets] = (lab < 0).astype(float)
    warnings.warn(
        f"jpda: a cluster of {n_d} detections and {n_t} tracks is larger than max_cluster = "
        f"{max_cluster}: its marginals are those of its best hypothesis alone in this scan "
        "(no k-best ranking)",
        ClusterSizeWarning,
        stacklevel=_WARNING_STACKLEVEL,
    )
    return float(
        np.sum(cl.log_a[taken])
        + np.sum(cl.log_miss[~covered])
        + np.count_nonzero(lab < 0) * cl.log_none
    )


def approximate_marginals(
    g: ClusterGraph,
    lay: SlotLayout,
    clusters: NDArray[np.bool_],
    k: int,
    max_cluster: int,
    out: MarginalArrays,
) -> None:
    """The marginals of ``clusters`` (per cluster, whether it is one) from their ``k`` best
    hypotheses, or their best alone above ``max_cluster`` detections, written into ``out``
    (``exact`` False)."""
    for c in np.flatnonzero(clusters).tolist():
        out.exact[c] = False
        cl = OneCluster.of(g, lay, c)
        possible = math.isfinite(cl.log_none) and bool(np.isfinite(cl.log_miss).all())
        if cl.dets.size > max_cluster and possible:
            out.log_norm[c] = _best_only_marginals(cl, max_cluster, out)
        else:
            out.log_norm[c] = _kbest_marginals(cl, k, out)
