"""Many merges of clusters at once, with array operations: for every group of clusters of a
table, what :func:`tracker.mht.merge.merged_hypotheses` makes of their hypotheses (the K most
probable products, best first, ties in the order of the factors; a product's rows the union of
its factors', its log score their sum; its path a new node for every distinct tuple of its
factors' ancestors at one depth, the shorter path padded with 0 at its old end), the same
hypotheses and the same node numbers, as if the groups were merged one after the other.

A group of more than two clusters is merged one factor at a time, as there: the products of
the first two, then those with the third, ... (a group of more than :data:`MAX_PARTS`
clusters by :func:`~tracker.mht.merge.merged_hypotheses` itself). Within a level the nodes
are numbered per group from 1 in the order they are first met (products best first, each path
from its old end); the nodes of a group's earlier levels are used up and never appear in its
last level's paths, so every group's final nodes are moved up at the end by the nodes that
the groups before it and its own earlier levels took.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tracker.arrays import take_rows
from tracker.mht.merge import merged_hypotheses
from tracker.mht.runs import ranges, rank_in_run, within
from tracker.mht.table import ClusterTable, widened


@dataclass(frozen=True)
class _Level:
    """The hypotheses of every group at one level: per hypothesis its group, log score and
    path (right-aligned, ``(n, W)``, -1 where it has no ancestor), and its rows (``rows``,
    ``lengths``)."""

    group: NDArray[np.intp]
    score: NDArray[np.float64]
    path: NDArray[np.int64]
    rows: NDArray[np.intp]
    lengths: NDArray[np.intp]


def _hypotheses(table: ClusterTable, clusters: NDArray[np.intp], width: int) -> _Level:
    """The hypotheses of ``clusters`` of the ``table`` (group ``g``: ``clusters[g]``)."""
    hyps = ranges(table.h_first[clusters], table.n_hyp[clusters])
    lengths = table.lengths[hyps]
    return _Level(
        np.repeat(np.arange(clusters.size), table.n_hyp[clusters]),
        table.scores[hyps],
        widened(take_rows(table.paths, hyps), width),
        table.rows[ranges(table.r_first[hyps], lengths)],
        lengths,
    )


def _products(cur: _Level, other: _Level, n_groups: int, k: int) -> tuple[_Level, NDArray[np.intp]]:
    """The ``k`` most probable products of ``cur`` and ``other`` per group (both per group in
    order, best first), best first (ties in the order of the factors), their paths numbered per
    group from 1; and the number of nodes each group took."""
    n_a = np.bincount(cur.group, minlength=n_groups)
    n_b = np.bincount(other.group, minlength=n_groups)
    a_first, b_first = np.cumsum(n_a) - n_a, np.cumsum(n_b) - n_b
    n_prod = n_a * n_b
    group = np.repeat(np.arange(n_groups), n_prod)
    t = within(n_prod)  # i-major: the order of the factors
    nb = n_b[group]
    ia, jb = a_first[group] + t // nb, b_first[group] + t % nb
    score = cur.score[ia] + other.score[jb]
    order = np.lexsort((t, -score, group))
    order = order[rank_in_run(group[order]) < k]
    group, ia, jb, score = group[order], ia[order], jb[order], score[order]
    # paths: a node per distinct (x, y) at one depth of a group, in the order first met
    pa, pb = cur.path[ia], other.path[jb]
    present = (pa >= 0) | (pb >= 0)
    x, y = np.maximum(pa, 0)[present], np.maximum(pb, 0)[present]
    g = np.broadcast_to(group[:, None], pa.shape)[present]
    span = int(max(x.max(initial=0), y.max(initial=0))) + 1
    key = (g * span + x) * span + y
    if n_groups * span * span >= 2**62:  # keys that would not fit: numbered by rows
        _, first, inverse = np.unique(
            np.stack([g, x, y], axis=1), axis=0, return_index=True, return_inverse=True
        )
        inverse = inverse.ravel()
    else:
        _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    u_group = g[first]
    by_first = np.lexsort((first, u_group))
    local = np.empty(first.size, np.int64)
    local[by_first] = rank_in_run(u_group[by_first]) + 1
    path = np.full(pa.shape, -1, np.int64)
    path[present] = local[inverse]
    # rows: the union of the factors' (disjoint), sorted
    la, lb = cur.lengths[ia], other.lengths[jb]
    ra = cur.rows[ranges((np.cumsum(cur.lengths) - cur.lengths)[ia], la)]
    rb = other.rows[ranges((np.cumsum(other.lengths) - other.lengths)[jb], lb)]
    prod = np.concatenate([np.repeat(np.arange(ia.size), la), np.repeat(np.arange(ia.size), lb)])
    rows = np.concatenate([ra, rb])
    rows = rows[np.lexsort((rows, prod))].astype(np.intp, copy=False)
    return (
        _Level(group, score, path, rows, la + lb),
        np.bincount(u_group, minlength=n_groups),
    )


#: Groups of more clusters than this are merged one after the other by
#: :func:`tracker.mht.merge.merged_hypotheses` (a level of array operations per factor would
#: copy every group's hypotheses once per factor: slower for the clusters of thousands that
#: a dense scan merges).
MAX_PARTS = 3


def merged_tables(
    table: ClusterTable, groups: list[list[int]], max_hypotheses: int, next_node: int
) -> tuple[ClusterTable, NDArray[np.intp], int]:
    """The merges of the ``groups`` of clusters of ``table`` (each of at least two), one
    cluster per group (links empty), as :func:`tracker.mht.merge.merged_hypotheses` makes them
    one group after the other from ``next_node``; per group the first node its merge took, and
    the next free node."""
    n_g = len(groups)
    few = [g for g, gr in enumerate(groups) if len(gr) <= MAX_PARTS]
    many = [g for g, gr in enumerate(groups) if len(gr) > MAX_PARTS]
    # every group's merge numbered from node 1 (its nodes' offset comes last)
    total = np.zeros(n_g, np.intp)
    tables = []
    if few:
        merged, total[few] = _merged_few(table, [groups[g] for g in few], max_hypotheses)
        tables.append(merged)
    hyps = []
    for g in many:
        got, end = merged_hypotheses([table.hypotheses(c) for c in groups[g]], max_hypotheses, 1)
        hyps.append(got)
        total[g] = end - 1
    if many:
        tables.append(ClusterTable.of_hypotheses(hyps, [{} for _ in many]))
    out = ClusterTable.joined(tables).take(np.argsort(np.array(few + many, np.intp)))
    first = next_node + np.cumsum(total) - total
    shift = (first - 1)[out.hyp_cluster()]
    paths = np.where(out.paths >= 0, out.paths + shift[:, None], -1)
    out = ClusterTable(out.rows, out.lengths, out.n_hyp, out.scores, paths, out.links)
    return out, first.astype(np.intp), next_node + int(total.sum())


def _merged_few(
    table: ClusterTable, groups: list[list[int]], max_hypotheses: int
) -> tuple[ClusterTable, NDArray[np.intp]]:
    """The merges of the ``groups`` by array operations, one level per factor, each group's
    nodes numbered from 1, and the number of nodes each took."""
    n_g = len(groups)
    n_parts = np.array([len(gr) for gr in groups], np.intp)
    width = max(1, table.paths.shape[1])
    cur = _hypotheses(table, np.array([gr[0] for gr in groups], np.intp), width)
    taken = np.zeros(n_g, np.intp)  # nodes taken by each group's levels before its last
    last = np.zeros(n_g, np.intp)  # nodes taken by each group's last level so far
    for level in range(1, int(n_parts.max())):
        active = np.flatnonzero(n_parts > level)
        index = np.full(n_g, -1, np.intp)
        index[active] = np.arange(active.size)
        mine = index[cur.group] >= 0
        sub = _Level(
            index[cur.group[mine]],
            cur.score[mine],
            cur.path[mine],
            cur.rows[ranges((np.cumsum(cur.lengths) - cur.lengths)[mine], cur.lengths[mine])],
            cur.lengths[mine],
        )
        parts = np.array([groups[g][level] for g in active.tolist()], np.intp)
        got, n_nodes = _products(sub, _hypotheses(table, parts, width), active.size, max_hypotheses)
        taken[active] += last[active]
        last[active] = n_nodes
        cur = _join(
            cur, ~mine, _Level(active[got.group], got.score, got.path, got.rows, got.lengths)
        )
    offset = taken[cur.group]
    paths = np.where(cur.path >= 0, cur.path + offset[:, None], -1)
    out = ClusterTable(
        cur.rows,
        cur.lengths,
        np.bincount(cur.group, minlength=n_g).astype(np.intp),
        cur.score,
        paths,
        [{} for _ in range(n_g)],
    )
    return out, taken + last


def _join(cur: _Level, keep: NDArray[np.bool_], new: _Level) -> _Level:
    """The hypotheses ``cur[keep]`` and ``new`` together, ordered by group (stable: the kept
    ones of a group, or its new ones)."""
    starts = np.cumsum(cur.lengths) - cur.lengths
    rows_kept = cur.rows[ranges(starts[keep], cur.lengths[keep])]
    group = np.concatenate([cur.group[keep], new.group])
    order = np.argsort(group, kind="stable")
    lengths = np.concatenate([cur.lengths[keep], new.lengths])
    rows = np.concatenate([rows_kept, new.rows])
    r_start = np.cumsum(lengths) - lengths
    return _Level(
        group[order],
        np.concatenate([cur.score[keep], new.score])[order],
        np.concatenate([cur.path[keep], new.path])[order],
        rows[ranges(r_start[order], lengths[order])].astype(np.intp, copy=False),
        lengths[order],
    )
