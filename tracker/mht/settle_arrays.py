"""The clusters of several targets (or of hypotheses of several rows) after the lifecycle,
settled with array operations: what :func:`tracker.mht.split._general` makes of each, for
every cluster of at most 63 distinct surviving rows that does not split into unlinked groups.

A hypothesis's surviving rows are a set of its cluster's rows, so with the cluster's rows
numbered 0, 1, ... (in row order) it is a bit set in one unsigned 64-bit integer: equal
hypotheses are equal integers (the first of each is kept: hypotheses are best first), the rows
that every distinct hypothesis holds are the AND of theirs, and a cluster whose distinct
hypotheses are left with no row is settled (the log score of its best goes to the settled
ones). The other clusters (more rows, or targets that no link of the last N scans joins) are
left to :func:`tracker.mht.split._general`.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tracker.arrays import take_rows
from tracker.mht.hypotheses import Links
from tracker.mht.runs import ranges, rank_in_run, run_starts
from tracker.mht.table import ClusterTable

#: The most distinct surviving rows of a cluster settled here (the bits of one uint64, less one).
MAX_ROWS = 63


@dataclass(frozen=True)
class SettledArrays:
    """The clusters that :func:`settled_arrays` settles.

    table, made : the clusters made (per general cluster in order: its common rows as
        clusters of their own, in row order, then its distinct hypotheses) and per cluster made
        the plan's cluster it comes from.
    settled_at, settled : the plan's clusters settled whole (no row left in any distinct
        hypothesis) and the log score of each (its best hypothesis's).
    left : the plan's clusters left to :func:`tracker.mht.split._general`, in order.
    """

    table: ClusterTable
    made: NDArray[np.intp]
    settled_at: NDArray[np.intp]
    settled: NDArray[np.float64]
    left: NDArray[np.intp]


def linked(ids: Iterable[int], links: Links) -> bool:
    """Whether the ``links`` between the targets ``ids`` join them all (one group; union-find
    over the targets in Python scalars)."""
    root = {t: t for t in ids}

    def find(a: int) -> int:
        while root[a] != a:
            root[a] = a = root[root[a]]
        return a

    groups = len(root)
    for a, b in links:
        if a in root and b in root:
            ra, rb = find(a), find(b)
            if ra != rb:
                root[max(ra, rb)] = min(ra, rb)
                groups -= 1
    return groups == 1


def settled_arrays(
    pc: ClusterTable,
    general: NDArray[np.intp],
    alive: NDArray[np.bool_],
    row_ids: NDArray[np.int64],
    oldest: int,
) -> SettledArrays:
    """The ``general`` clusters of the plan's ``pc`` (indices, in order) with the rows that
    survived the lifecycle (``alive`` over the plan's new pool; ``row_ids``: the track ids of
    the surviving rows), their links kept from the scans after ``oldest``, settled
    (:class:`SettledArrays`; module text)."""
    n_g = general.size
    if n_g == 0:
        none = np.zeros(0, np.intp)
        return SettledArrays(ClusterTable.empty(), none, none, np.zeros(0), none)
    new_index = np.cumsum(alive) - 1
    n_h = pc.n_hyp[general]
    hyp = ranges(pc.h_first[general], n_h)  # the general clusters' hypotheses
    h_cl = np.repeat(np.arange(n_g), n_h)  # the local cluster of each
    h_len = pc.lengths[hyp]
    entry_rows = pc.rows[ranges(pc.r_first[hyp], h_len)]
    entry_hyp = np.repeat(np.arange(hyp.size), h_len)
    ok = alive[entry_rows]
    e_row, e_hyp = new_index[entry_rows[ok]], entry_hyp[ok]  # surviving rows, in order
    e_cl = h_cl[e_hyp]
    # every cluster's distinct surviving rows, numbered in row order (a row has one cluster)
    u_row, e_u = np.unique(e_row, return_inverse=True)
    u_cl = np.zeros(u_row.size, np.intp)
    u_cl[e_u] = e_cl
    u_order = np.argsort(u_cl, kind="stable")  # by cluster, then row
    u_bit = np.zeros(u_row.size, np.intp)
    u_bit[u_order] = rank_in_run(u_cl[u_order])
    fits = np.bincount(u_cl, minlength=n_g) <= MAX_ROWS
    bit = np.left_shift(np.uint64(1), np.minimum(u_bit, MAX_ROWS).astype(np.uint64))
    bits = np.zeros(hyp.size, np.uint64)
    np.bitwise_or.at(bits, e_hyp, bit[e_u])
    # the first hypothesis of every distinct set of rows, per cluster
    order = np.lexsort((np.arange(hyp.size), bits, h_cl))
    o_cl, o_bits = h_cl[order], bits[order]
    new_set = np.r_[True, (o_cl[1:] != o_cl[:-1]) | (o_bits[1:] != o_bits[:-1])]
    distinct = np.sort(order[new_set])
    d_cl, d_bits = h_cl[distinct], bits[distinct]
    d_start = run_starts(d_cl)  # every cluster has a hypothesis
    common = np.bitwise_and.reduceat(d_bits, d_start)
    rest = d_bits & ~common[d_cl]
    empty = np.bitwise_or.reduceat(rest, d_start) == 0
    one = np.uint64(1)
    u_common = (common[u_cl] >> np.minimum(u_bit, MAX_ROWS).astype(np.uint64)) & one == one
    # the targets left in a cluster: one, or all joined by its links of the last N scans
    # (else it splits into groups: left to _general)
    main = fits & ~empty
    kept_links = [
        {k: v for k, v in pc.links[c].items() if v > oldest} if pc.links[c] else {}
        for c in general[main].tolist()
    ]
    split = np.zeros(n_g, bool)
    held = np.flatnonzero(main[u_cl] & ~u_common)
    t_ids, t_cl = row_ids[u_row[held]], u_cl[held]
    by = np.lexsort((t_ids, t_cl))
    t_ids, t_cl = t_ids[by], t_cl[by]
    first = np.ones(t_cl.size, bool)
    first[1:] = (t_cl[1:] != t_cl[:-1]) | (t_ids[1:] != t_ids[:-1])
    t_ids, t_cl = t_ids[first], t_cl[first]
    n_ids = np.bincount(t_cl, minlength=n_g)
    main_index = np.cumsum(main) - 1
    ends = np.cumsum(n_ids).tolist()
    id_list = t_ids.tolist()
    for c in np.flatnonzero(n_ids > 1).tolist():
        lk = kept_links[main_index[c]]
        if not lk or not linked(id_list[ends[c] - n_ids[c] : ends[c]], lk):
            split[c] = True
    fast = fits & ~split
    main &= ~split
    # the common rows of the fast clusters, each a cluster of its own, in row order
    c_sel = u_order[fast[u_cl[u_order]] & u_common[u_order]]
    n_common = c_sel.size
    ones = np.ones(n_common, np.intp)
    commons = ClusterTable(
        u_row[c_sel].astype(np.intp),
        ones,
        ones,
        np.zeros(n_common),
        np.zeros((n_common, 0), np.int64),
        [{} for _ in range(n_common)],
    )
    # the distinct hypotheses of the others, without their common rows
    d_main = distinct[main[d_cl]]
    is_d = np.zeros(hyp.size, bool)
    is_d[d_main] = True
    keep = is_d[e_hyp] & ~u_common[e_u]
    d_hyp = hyp[d_main]
    mains = ClusterTable(
        e_row[keep].astype(np.intp),
        np.bincount(e_hyp[keep], minlength=hyp.size)[d_main].astype(np.intp),
        np.bincount(h_cl[d_main], minlength=n_g)[main].astype(np.intp),
        pc.scores[d_hyp],
        take_rows(pc.paths, d_hyp),
        [lk for lk, m in zip(kept_links, (~split[fits & ~empty]).tolist(), strict=True) if m],
    )
    cl = np.concatenate([u_cl[c_sel], np.flatnonzero(main)])
    sub = np.concatenate([np.zeros(n_common, np.intp), np.ones(int(main.sum()), np.intp)])
    out = np.lexsort((sub, cl))
    settled_at = general[fast & empty]
    return SettledArrays(
        ClusterTable.joined([commons, mains]).take(out),
        general[cl[out]],
        settled_at,
        pc.scores[pc.h_first[settled_at]],
        general[~fast],
    )
