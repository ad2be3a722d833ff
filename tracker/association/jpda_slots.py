"""The layout of a scan's clusters for the exact JPDA net (:mod:`tracker.association.jpda_net`):
which side of each cluster are the rows, the order of the rows, and the columns' slots.

The net runs over the *rows* of a cluster, its state being the set of already-used *columns*
that later rows can still take. A column that has left the state (its last row is past) frees
its bit for a later column: the columns are given *slots*, two columns whose runs of rows
overlap never sharing one (greedy colouring of the interval graph), with the rows in reverse
Cuthill-McKee order of the gating graph so that every column's run is short. The width W is the
number of slots: the largest number of columns in use at once, W <= min(N_T, N_D). A cluster of
up to ``SLOTS_FROM`` columns takes its larger side as rows and one slot per column
(W = min(N_T, N_D)); a wider one takes whichever of its two sides as columns gives fewer slots,
then fewer rows.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tracker.association.jpda_graph import ClusterGraph
from tracker.lazy import coo_matrix, reverse_cuthill_mckee

#: Clusters with more columns than this share slots between columns (above it the width, the
#: largest number of columns in use at once, is usually smaller than the number of columns).
SLOTS_FROM = 6


def rank_in_group(labels: NDArray[np.intp], n_groups: int) -> NDArray[np.intp]:
    """Position of every element among the elements of its group, in index order."""
    order = np.argsort(labels, kind="stable")
    counts = np.bincount(labels, minlength=n_groups)
    starts = np.cumsum(counts) - counts
    rank = np.empty(labels.size, np.intp)
    rank[order] = np.arange(labels.size) - np.repeat(starts, counts)
    return rank


def interval_slots(first: NDArray[np.intp], last: NDArray[np.intp]) -> tuple[NDArray, int]:
    """Slots for columns used by rows ``first[c] .. last[c]``: two columns whose row ranges
    overlap get different slots, with as few slots as the largest overlap (greedy colouring of
    an interval graph in order of the first row)."""
    n = first.size
    slots = np.empty(n, np.intp)
    busy: list[tuple[int, int]] = []  # (last row, slot) of the occupied slots
    free: list[int] = []
    n_slots = 0
    for c in np.lexsort((last, first)).tolist():
        while busy and busy[0][0] < first[c]:
            heapq.heappush(free, heapq.heappop(busy)[1])
        if free:
            w = heapq.heappop(free)
        else:
            w, n_slots = n_slots, n_slots + 1
        slots[c] = w
        heapq.heappush(busy, (int(last[c]), w))
    return slots, n_slots


@dataclass(frozen=True, eq=False)
class SlotLayout:
    """Every cluster's rows and column slots.

    t_rank, d_rank : per track / detection, its index among its cluster's.
    width : per cluster, its number of slots W (0 for a lone node); n_rows : its rows.
    is_row : per node (tracks, then detections), whether it is a row of its cluster.
    rank : per node, a row's position in its cluster's row order, a column's index.
    slot : per node, a column's slot (-1 for a row); col_last : a column's last row.
    e_row, e_slot, e_col : per edge, its row's position, its column's slot and node.
    """

    t_rank: NDArray[np.intp]
    d_rank: NDArray[np.intp]
    width: NDArray[np.intp]
    n_rows: NDArray[np.intp]
    is_row: NDArray[np.bool_]
    rank: NDArray[np.intp]
    slot: NDArray[np.intp]
    col_last: NDArray[np.intp]
    e_row: NDArray[np.intp]
    e_slot: NDArray[np.intp]
    e_col: NDArray[np.intp]


def _row_order(g: ClusterGraph, index_rank: NDArray[np.intp]) -> NDArray[np.intp]:
    """Every node's position, per cluster and side, in reverse Cuthill-McKee order of the
    gating graph (a narrow band: a column is used by a short run of consecutive rows); the
    index order when no cluster shares slots, since the row order matters for slots only."""
    rcm_rank = index_rank.copy()
    if np.any(np.minimum(g.nt_c, g.nd_c) > SLOTS_FROM):
        n_t, n_nodes = g.n_tracks, g.n_tracks + g.n_dets
        graph = coo_matrix((np.ones(g.et.size), (g.et, n_t + g.ed)), shape=(n_nodes, n_nodes))
        perm = reverse_cuthill_mckee(graph.tocsr() + graph.T.tocsr(), symmetric_mode=True)
        node_cluster = g.node_cluster
        for side in (perm[perm < n_t], perm[perm >= n_t]):
            rcm_rank[side] = rank_in_group(node_cluster[side], g.n_clusters)
    return rcm_rank


def _fewest_slots(
    g: ClusterGraph, c: int, rcm_rank: NDArray[np.intp]
) -> tuple[int, bool, NDArray[np.intp], NDArray[np.intp]]:
    """Of cluster ``c``'s two orientations, the one with fewer slots, then fewer rows:
    ``(n_slots, tracks_are_rows, column nodes, their slots)``."""
    sel = np.flatnonzero(g.e_lab == c)
    best: tuple | None = None
    for rows_t in (True, False):
        t_nodes, d_nodes = g.et[sel], g.n_tracks + g.ed[sel]
        row_nodes, col_nodes = (t_nodes, d_nodes) if rows_t else (d_nodes, t_nodes)
        cols, inv = np.unique(col_nodes, return_inverse=True)
        first = np.full(cols.size, np.iinfo(np.intp).max)
        last = np.full(cols.size, -1)
        np.minimum.at(first, inv, rcm_rank[row_nodes])
        np.maximum.at(last, inv, rcm_rank[row_nodes])
        slots, n_slots = interval_slots(first, last)
        cand = (n_slots, int(g.nt_c[c] if rows_t else g.nd_c[c]), rows_t, cols, slots)
        if best is None or cand[:2] < best[:2]:
            best = cand
    assert best is not None
    return best[0], best[2], best[3], best[4]


def slot_layout(g: ClusterGraph) -> SlotLayout:
    """The rows and slots of every cluster of ``g`` (module docstring)."""
    t_rank = rank_in_group(g.t_lab, g.n_clusters)
    d_rank = rank_in_group(g.d_lab, g.n_clusters)
    index_rank = np.concatenate([t_rank, d_rank])
    rcm_rank = _row_order(g, index_rank)
    tracks_are_rows = g.nt_c >= g.nd_c
    slot = index_rank.copy()  # of the column nodes
    width = np.minimum(g.nt_c, g.nd_c)
    for c in np.flatnonzero(~g.lone & (width > SLOTS_FROM)).tolist():
        width[c], tracks_are_rows[c], cols, slot[cols] = _fewest_slots(g, c, rcm_rank)
    is_row = np.concatenate([tracks_are_rows[g.t_lab], ~tracks_are_rows[g.d_lab]])
    rank = np.where(is_row, rcm_rank, index_rank)
    slot = np.where(is_row, -1, slot)
    e_rows_t = tracks_are_rows[g.e_lab]
    e_row = rank[np.where(e_rows_t, g.et, g.n_tracks + g.ed)]
    e_col = np.where(e_rows_t, g.n_tracks + g.ed, g.et)
    col_last = np.full(g.n_tracks + g.n_dets, -1)
    np.maximum.at(col_last, e_col, e_row)
    return SlotLayout(
        t_rank=t_rank,
        d_rank=d_rank,
        width=width,
        n_rows=np.where(tracks_are_rows, g.nt_c, g.nd_c),
        is_row=is_row,
        rank=rank,
        slot=slot,
        col_last=col_last,
        e_row=e_row,
        e_slot=slot[e_col],
        e_col=e_col,
    )
