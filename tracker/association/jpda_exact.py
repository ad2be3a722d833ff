"""The exact JPDA marginals of a scan's clusters: the clusters of one width are one batch of the
net (:func:`tracker.association.jpda_net.exact_net`), their rows padded to a common number with
rows that are always skipped with factor 1, and the marginals are read back per pair, track and
detection."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tracker.association.jpda_graph import ClusterGraph
from tracker.association.jpda_net import exact_net
from tracker.association.jpda_result import MarginalArrays
from tracker.association.jpda_slots import SlotLayout

_NEG_INF = -math.inf


@dataclass(frozen=True, eq=False)
class _Batch:
    """The clusters ``members`` of one batch: their edges (``in_batch`` of the graph's, ``eb``
    the cluster's position in the batch) and their nodes (``nb`` the position; ``rn`` the rows
    and ``cn`` the columns, ``is_row`` which of ``nodes`` are rows)."""

    members: NDArray[np.intp]
    in_batch: NDArray[np.bool_]
    eb: NDArray[np.intp]
    nodes: NDArray[np.intp]
    nb: NDArray[np.intp]
    is_row: NDArray[np.bool_]
    rn: NDArray[np.intp]
    cn: NDArray[np.intp]

    @classmethod
    def of(
        cls, g: ClusterGraph, lay: SlotLayout, node_cluster: NDArray, members: NDArray
    ) -> _Batch:
        pos = np.full(g.n_clusters, -1, np.intp)
        pos[members] = np.arange(members.size)
        in_batch = pos[g.e_lab] >= 0
        eb = pos[g.e_lab[in_batch]]
        nodes = np.flatnonzero(pos[node_cluster] >= 0)
        is_row = lay.is_row[nodes]
        rn, cn = nodes[is_row], nodes[~is_row]
        return cls(members, in_batch, eb, nodes, pos[node_cluster[nodes]], is_row, rn, cn)


def _net_input(
    g: ClusterGraph, lay: SlotLayout, b: _Batch, node_factor: NDArray[np.float64]
) -> tuple[NDArray, NDArray, NDArray]:
    """The batch's ``a``, ``skip`` and ``close`` of :func:`exact_net`."""
    w_n = int(lay.width[b.members[0]])
    r_n = int(lay.n_rows[b.members].max())
    b_n = b.members.size
    a = np.full((b_n, r_n, w_n), _NEG_INF)
    skip = np.zeros((b_n, r_n))  # padding rows: always skipped, factor 1
    close = np.full((b_n, r_n, w_n), np.nan)
    a[b.eb, lay.e_row[b.in_batch], lay.e_slot[b.in_batch]] = g.log_a[g.edge[b.in_batch]]
    skip[b.nb[b.is_row], lay.rank[b.rn]] = node_factor[b.rn]
    close[b.nb[~b.is_row], lay.col_last[b.cn], lay.slot[b.cn]] = node_factor[b.cn]
    return a, skip, close


def _read_back(
    g: ClusterGraph,
    lay: SlotLayout,
    b: _Batch,
    node_factor: NDArray[np.float64],
    net: tuple[NDArray, NDArray, NDArray],
    out: MarginalArrays,
) -> None:
    """The pairs and the skipped rows from the net; an unused column is the rest of its
    probability (NaN in a cluster without a possible hypothesis)."""
    pp, ps, lz = net
    out.log_norm[b.members] = lz
    p_edge = pp[b.eb, lay.e_row[b.in_batch], lay.e_slot[b.in_batch]]
    out.pair[g.edge[b.in_batch]] = p_edge
    n_t = g.n_tracks
    n_nodes = n_t + g.n_dets
    p_node = np.empty(n_nodes)
    p_node[b.rn] = ps[b.nb[b.is_row], lay.rank[b.rn]]
    used = np.bincount(lay.e_col[b.in_batch], weights=p_edge, minlength=n_nodes)
    cn = b.cn
    p_node[cn] = np.where(np.isfinite(node_factor[cn]), np.clip(1.0 - used[cn], 0.0, 1.0), 0.0)
    p_node[cn[~np.isfinite(lz[b.nb[~b.is_row]])]] = np.nan
    t_nodes = b.nodes[b.nodes < n_t]
    d_nodes = b.nodes[b.nodes >= n_t]
    out.miss[t_nodes] = p_node[t_nodes]
    out.none[d_nodes - n_t] = p_node[d_nodes]


def exact_marginals(
    g: ClusterGraph,
    lay: SlotLayout,
    clusters: NDArray[np.bool_],
    log_domain: bool,
    out: MarginalArrays,
) -> None:
    """The exact marginals of ``clusters`` (per cluster, whether it is one), written into
    ``out``. A batch is the clusters of one width whose rows pad to the same power of two."""
    row_bucket = np.left_shift(1, np.ceil(np.log2(np.maximum(lay.n_rows, 1))).astype(np.intp))
    key = lay.width * (1 << 20) + row_bucket
    node_cluster = g.node_cluster
    node_factor = g.node_factor
    for kv in np.unique(key[clusters]).tolist():
        b = _Batch.of(g, lay, node_cluster, np.flatnonzero(clusters & (key == kv)))
        net = exact_net(*_net_input(g, lay, b, node_factor), log_domain)
        _read_back(g, lay, b, node_factor, net, out)
