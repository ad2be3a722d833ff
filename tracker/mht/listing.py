"""The children of many components at once, by enumerating every parent's label vectors in
array operations: for each component the children, costs (to the bit) and order of
:func:`tracker.mht.sources.enumerated`, which lists them one parent at a time in Python.

Each detection of a component takes one of the parent's gated tracks (in the order of the
parent's rows) or is false; a label vector is a choice per detection, numbered in the order of
``itertools.product`` (the last detection fastest). Vectors that give a track two detections
are dropped; a parent keeps its k cheapest (ties in vector order); a component's children are
then its parents' in non-increasing log score (ties in parent, then rank, order). A component
whose parents have more than :data:`~tracker.mht.children.ENUMERATE_MAX` vectors is not
enumerated (the caller ranks it otherwise).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tracker.mht.children import ENUMERATE_MAX, ScanInput
from tracker.mht.runs import ranges, rank_in_run, sorted_unique, within
from tracker.mht.sources import Component
from tracker.mht.table import ClusterTable


def column_pairwise_sum(terms: NDArray[np.float64]) -> NDArray[np.float64]:
    """Per row of ``terms (V, n)``, the sum of its entries in the order of
    :func:`tracker.mht.sources.pairwise_sum` (numpy's pairwise summation): sequential below 8
    terms, eight running sums up to 128, halves above; the same floating-point operations,
    one column at a time."""
    n = terms.shape[1]
    if n < 8:
        res = np.zeros(terms.shape[0])
        for j in range(n):
            res = res + terms[:, j]
        return res
    if n <= 128:
        r = [terms[:, j].copy() for j in range(8)]
        m = n - n % 8
        for i in range(8, m, 8):
            for j in range(8):
                r[j] = r[j] + terms[:, i + j]
        res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
        for i in range(m, n):
            res = res + terms[:, i]
        return res
    half = n // 2
    half -= half % 8
    return column_pairwise_sum(terms[:, :half]) + column_pairwise_sum(terms[:, half:])


@dataclass(frozen=True)
class _Flat:
    """The batch's parents flattened: per parent its component, path, log score, number of
    rows, first row (in ``rows``), number of detections and first detection slot
    (``det_base``; a parent has one slot per detection of its component); the rows of all of
    them (``rows``) with each row's parent and column."""

    comp: NDArray[np.intp]
    paths: NDArray[np.int64]
    score: NDArray[np.float64]
    n_rows: NDArray[np.intp]
    row_start: NDArray[np.intp]
    n_dets: NDArray[np.intp]
    det_base: NDArray[np.intp]
    rows: NDArray[np.intp]
    row_parent: NDArray[np.intp]
    row_col: NDArray[np.intp]


def _flat(comps: list[Component], parents: ClusterTable) -> _Flat:
    """The parents of ``comps`` flattened (:class:`_Flat`; ``parents``: theirs in flat form,
    one cluster per component)."""
    n_rows = parents.lengths
    comp = parents.hyp_cluster()
    n_dets = np.array([c.dets.size for c in comps], np.intp)[comp]
    return _Flat(
        comp,
        parents.paths,
        parents.scores,
        n_rows,
        parents.r_first[:-1],
        n_dets,
        np.cumsum(n_dets) - n_dets,
        parents.rows,
        np.repeat(np.arange(n_rows.size), n_rows),
        within(n_rows),
    )


@dataclass(frozen=True)
class _Options:
    """Every parent's options per detection slot: ``n_gated`` gated columns (their entries
    from ``start`` in ``col`` and ``cost``, in column order), then false where it is
    possible (``n_opt`` in all)."""

    n_gated: NDArray[np.intp]
    n_opt: NDArray[np.intp]
    start: NDArray[np.intp]
    col: NDArray[np.intp]
    cost: NDArray[np.float64]


def _options(comps: list[Component], f: _Flat, s: ScanInput) -> _Options:
    """The gated columns of every parent and detection slot: a parent's row and a detection
    of its component with a finite pair cost."""
    det_local = np.full(s.pairs.n_dets, -1, np.intp)
    n_d = np.array([c.dets.size for c in comps], np.intp)
    det_local[np.concatenate([c.dets for c in comps])] = within(n_d)
    sel = np.concatenate([c.sel for c in comps]).astype(np.intp, copy=False)
    hit = s.hit[sel]
    sel, hit = sel[np.isfinite(hit)], hit[np.isfinite(hit)]
    p_row = s.pairs.track[sel]
    order = np.argsort(p_row, kind="stable")
    p_row, p_det, hit = p_row[order], det_local[s.pairs.det[sel][order]], hit[order]
    # every parent row's pairs
    first = np.searchsorted(p_row, f.rows, "left")
    count = np.searchsorted(p_row, f.rows, "right") - first
    e_src = np.repeat(np.arange(f.rows.size), count)
    e_pair = ranges(first, count)
    e_col = f.row_col[e_src]
    e_slot = f.det_base[f.row_parent[e_src]] + p_det[e_pair]
    order = np.lexsort((e_col, e_slot))
    e_slot = e_slot[order]
    n_slots = int(f.n_dets.sum())
    n_gated = np.bincount(e_slot, minlength=n_slots).astype(np.intp)
    false_ok = math.isfinite(s.costs.false)
    return _Options(
        n_gated,
        n_gated + int(false_ok),
        np.cumsum(n_gated) - n_gated,
        e_col[order],
        hit[e_pair][order],
    )


def _sizes(
    f: _Flat, opt: _Options, n_comps: int
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.bool_]]:
    """Per parent its number of label vectors (0 in a component not enumerated), per slot the
    vector-number stride of its detection, and per component whether it is enumerated: not
    when the product of the options of a parent's first detections exceeds
    ``ENUMERATE_MAX``."""
    n_par, width = f.n_rows.size, int(f.n_dets.max())
    par_of_slot = np.repeat(np.arange(n_par), f.n_dets)
    j_of_slot = np.arange(par_of_slot.size) - f.det_base[par_of_slot]
    grid = np.ones((n_par, width))
    grid[par_of_slot, j_of_slot] = np.minimum(opt.n_opt, ENUMERATE_MAX + 1)
    too_many = (np.cumprod(grid, axis=1) > ENUMERATE_MAX).any(axis=1)
    comp_ok = np.bincount(f.comp, weights=too_many, minlength=n_comps) == 0
    suffix = np.cumprod(grid[:, ::-1], axis=1)[:, ::-1]
    size = np.where(comp_ok[f.comp], suffix[:, 0], 0.0).astype(np.intp)
    stride = np.ones((n_par, width + 1))
    stride[:, :width] = suffix
    stride_of_slot = np.where(size[par_of_slot] > 0, stride[par_of_slot, j_of_slot + 1], 1.0)
    return size, stride_of_slot.astype(np.intp), comp_ok


@dataclass(frozen=True)
class _Vectors:
    """The label vectors of the parents with ``n`` detections: per vector its parent, number
    (``index``) and cost (+inf: a track taken twice or an impossible factor), and per vector
    and detection whether it hits and the column it hits."""

    parent: NDArray[np.intp]
    index: NDArray[np.intp]
    cost: NDArray[np.float64]
    hit: NDArray[np.bool_]
    col: NDArray[np.intp]


def _vectors(
    parents: NDArray[np.intp],
    n: int,
    size: NDArray[np.intp],
    stride: NDArray[np.intp],
    f: _Flat,
    opt: _Options,
    s: ScanInput,
) -> _Vectors:
    """Every label vector of the ``parents`` (each with ``n`` detections) and its cost -2 ln P:
    its hits, its false detections, its missed tracks, summed as
    :func:`tracker.mht.sources.enumerated` sums them."""
    sz = size[parents]
    parent = np.repeat(parents, sz)
    index = within(sz)
    slot = f.det_base[parent][:, None] + np.arange(n)
    digit = (index[:, None] // stride[slot]) % opt.n_opt[slot]
    hit = digit < opt.n_gated[slot]
    entry = np.where(hit, opt.start[slot] + digit, 0)
    if opt.col.size:
        col = np.where(hit, opt.col[entry], -1 - np.arange(n))
        hits = np.where(hit, opt.cost[entry], 0.0)
    else:
        col = np.broadcast_to(-1 - np.arange(n), hit.shape).copy()
        hits = np.zeros(hit.shape)
    falses = np.where(hit, 0.0, s.costs.false)
    cost = (column_pairwise_sum(hits) + column_pairwise_sum(falses)) + 0.0
    misses = f.n_rows[parent] - hit.sum(axis=1)
    with np.errstate(invalid="ignore"):
        cost = cost + np.where(misses > 0, misses * s.costs.miss, 0.0)
    twice = (np.diff(np.sort(col, axis=1), axis=1) == 0).any(axis=1)
    cost[twice] = math.inf
    return _Vectors(parent, index, cost, hit, col)


@dataclass(frozen=True)
class ListedBatch:
    """The children of the enumerated components, each component's best first.

    enumerated : per component, whether it was enumerated (the others have no children here).
    comp, parent, score : per child its component, its parent (an index over all the batch's
        parents, component after component) and its log score.
    """

    enumerated: NDArray[np.bool_]
    comp: NDArray[np.intp]
    parent: NDArray[np.intp]
    score: NDArray[np.float64]
    flat: _Flat
    groups: list[_Vectors]
    group: NDArray[np.intp]
    vector: NDArray[np.intp]
    dets: NDArray[np.intp]
    det_start: NDArray[np.intp]

    def track_dets(self, children: NDArray[np.intp]) -> NDArray[np.intp]:
        """The detection of every row of the ``children``'s parents (-1: missed), the
        children's rows concatenated in order."""
        length = self.flat.n_rows[self.parent[children]]
        offset = np.cumsum(length) - length
        out = np.full(int(length.sum()), -1, np.intp)
        for g, vec in enumerate(self.groups):
            mine = np.flatnonzero(self.group[children] == g)
            if not mine.size:
                continue
            v = self.vector[children[mine]]
            i, j = np.nonzero(vec.hit[v])
            first_det = self.det_start[self.comp[children[mine]]]
            out[offset[mine][i] + vec.col[v][i, j]] = self.dets[first_det[i] + j]
        return out


def listed_children(
    comps: list[Component], s: ScanInput, k: int, parents: ClusterTable | None = None
) -> ListedBatch:
    """The children of the components ``comps`` (each of more than one detection) whose
    parents have few enough label vectors, enumerated together, each parent's k best
    (module text); ``parents``: the components' parents in flat form (one cluster per
    component), if the caller has them."""
    if parents is None:
        parents = ClusterTable.of_hypotheses([list(c.parents) for c in comps], [{}] * len(comps))
    f = _flat(comps, parents)
    opt = _options(comps, f, s)
    size, stride, enumerated = _sizes(f, opt, len(comps))
    groups = [
        _vectors(np.flatnonzero((f.n_dets == n) & (size > 0)), n, size, stride, f, opt, s)
        for n in sorted_unique(f.n_dets[size > 0]).tolist()
    ]
    # every vector in parent order, then vector order (each parent's are in one group)
    n_vec = int(size.sum())
    at = np.concatenate([np.zeros(0, np.intp)] + [g.index for g in groups])
    at += (np.cumsum(size) - size)[
        np.concatenate([np.zeros(0, np.intp)] + [g.parent for g in groups])
    ]
    parent = np.empty(n_vec, np.intp)
    cost = np.empty(n_vec)
    group = np.empty(n_vec, np.intp)
    vector = np.empty(n_vec, np.intp)
    start = 0
    for gi, g in enumerate(groups):
        mine = at[start : start + g.parent.size]
        parent[mine], cost[mine], group[mine] = g.parent, g.cost, gi
        vector[mine] = np.arange(g.parent.size)
        start += g.parent.size
    # each parent's k cheapest possible vectors (ties in vector order), parent after parent
    order = np.flatnonzero(np.isfinite(cost))
    order = order[np.lexsort((cost[order], parent[order]))]
    order = order[rank_in_run(parent[order]) < k]
    score = f.score[parent[order]] - 0.5 * cost[order]
    possible = score > -math.inf  # impossible children (P_D 1, beta 0)
    order, score = order[possible], score[possible]
    comp = f.comp[parent[order]]
    best = np.lexsort((-score, comp))
    order, score, comp = order[best], score[best], comp[best]
    n_d = np.array([c.dets.size for c in comps], np.intp)
    return ListedBatch(
        enumerated,
        comp,
        parent[order],
        score,
        f,
        groups,
        group[order],
        vector[order],
        np.concatenate([c.dets for c in comps]).astype(np.intp, copy=False),
        np.cumsum(n_d) - n_d,
    )
