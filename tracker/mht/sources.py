"""The children of a component's parents, handed out best first, from each kind of component
of more than one detection: few enough label vectors to enumerate, more detections than
``max_cluster`` (each parent's best assignment), and the rest
(:func:`tracker.mht.children.factor_children` merged lazily). The components of at most one
detection take their children in one batch (:mod:`tracker.mht.batch`)."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from tracker.association.sparse_assignment import sparse_best_assignment
from tracker.association.strategy import FALSE_TRACK
from tracker.mht.children import (
    ENUMERATE_MAX,
    ChildQueue,
    FactoredChildren,
    ScanCosts,
    ScanInput,
    factor_children,
)
from tracker.mht.hypotheses import Hypothesis

Child = tuple[float, int, object]
"""A child: (log score, parent index, its detections: the detection of each of the parent's
rows (-1: missed) from a :class:`ListedChildren`, (pool rows hit, local indices of their
detections) from a :class:`RankedChildren`)."""


class Component(NamedTuple):
    """One component of the scan: the hypotheses of its (merged) clusters, best first
    (``parents``), its detections (sorted) and the indices of its gated pairs (``sel``)."""

    parents: Sequence[Hypothesis]
    dets: NDArray[np.intp]
    sel: NDArray[np.intp]


class ChildSource:
    """Children of a component's parents, in non-increasing log score."""

    def pop(self) -> Child | None: ...

    def expand(self) -> None:
        """The child last popped is kept: make its successors available."""

    def track_det(self, child: Child, parent: Hypothesis, dets: NDArray[np.intp]) -> object:
        """The detection of each of the parent's rows (-1: missed); ``dets`` are the
        component's."""
        return child[2]


class ListedChildren(ChildSource):
    """Children listed in full, then handed out best first (impossible ones left out)."""

    def __init__(self, out: list[Child]) -> None:
        out = [c for c in out if c[0] > -math.inf]  # impossible children (P_D = 1, beta = 0)
        out.sort(key=lambda c: -c[0])
        self._children = iter(out)

    def pop(self) -> Child | None:
        return next(self._children, None)


def pairwise_sum(terms: list[float]) -> float:
    """The sum of ``terms`` in the order of numpy's pairwise summation (``np.sum`` of a
    contiguous float64 row): sequential below 8 terms, eight running sums up to 128, halves
    above; so the costs equal those of
    :func:`~tracker.mht.children.enumerated_hypotheses` to the bit."""
    n = len(terms)
    if n < 8:
        res = 0.0
        for x in terms:
            res += x
        return res
    if n <= 128:
        r = terms[:8]
        m = n - n % 8
        for i in range(8, m, 8):
            for j in range(8):
                r[j] += terms[i + j]
        res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
        for i in range(m, n):
            res += terms[i]
        return res
    half = n // 2
    half -= half % 8
    return pairwise_sum(terms[:half]) + pairwise_sum(terms[half:])


def _label_cost(labels: tuple, n_t: int, false: float, miss: float) -> float:
    """-2 ln P of a label vector ((column or FALSE_TRACK, hit cost) per detection): its hits,
    its false detections, its missed tracks; +inf when it gives a column two detections."""
    used = 0  # the columns hit, as bits
    for lab, _ in labels:
        if lab >= 0:
            if used >> lab & 1:
                return math.inf
            used |= 1 << lab
    hits = [c if lab >= 0 else 0.0 for lab, c in labels]
    falses = [false if lab == FALSE_TRACK else 0.0 for lab, _ in labels]
    n_hit = used.bit_count()
    cost = pairwise_sum(hits) + pairwise_sum(falses) + 0.0
    misses = n_t - n_hit
    return cost + (misses * miss if misses > 0 else 0.0)


def _parent_options(
    rows: list[int], by_row: dict[int, list[tuple[int, float]]], n_d: int, false_ok: bool
) -> list[list[tuple[int, float]]] | None:
    """Each detection's options in enumeration order: its gated columns of the parent, then
    false; None when they make more than ``ENUMERATE_MAX`` label vectors."""
    entry: list[dict[int, float]] = [{} for _ in range(n_d)]
    for col, r in enumerate(rows):
        for j, c in by_row.get(r, ()):
            entry[j][col] = c
    options: list[list[tuple[int, float]]] = []
    size = 1
    for j in range(n_d):
        opt = sorted(entry[j].items())
        if false_ok:
            opt.append((FALSE_TRACK, 0.0))
        options.append(opt)
        size *= len(opt)
        if size > ENUMERATE_MAX:
            return None
    return options


def enumerated(comp: Component, s: ScanInput, k: int) -> ListedChildren | None:
    """Every parent's k best children by enumerating its label vectors (each detection takes
    one of the parent's gated tracks or is false; a track taken twice is no hypothesis), the
    costs and order of :func:`~tracker.mht.children.enumerated_hypotheses`; None when a parent
    has more than ``ENUMERATE_MAX`` of them. The scan costs of the mht have no new-track
    alternative (a detection that no confirmed track explains costs ``false``). The tracker
    enumerates many components at once (:func:`tracker.mht.listing.listed_children`, the same
    children); this one component at a time is its reference."""
    parents, dets, sel = comp
    costs = s.costs
    det_list = dets.tolist()
    local_det = {d: i for i, d in enumerate(det_list)}
    by_row: dict[int, list[tuple[int, float]]] = {}
    for r, d, c in zip(
        s.pairs.track[sel].tolist(), s.pairs.det[sel].tolist(), s.hit[sel].tolist(), strict=True
    ):
        if math.isfinite(c):
            by_row.setdefault(r, []).append((local_det[d], c))
    n_d = len(det_list)
    false_ok = math.isfinite(costs.false)
    out: list[Child] = []
    for p, h in enumerate(parents):
        rows = h.rows.tolist()
        options = _parent_options(rows, by_row, n_d, false_ok)
        if options is None:
            return None
        ranked = []
        for labels in itertools.product(*options):
            cost = _label_cost(labels, len(rows), costs.false, costs.miss)
            if math.isfinite(cost):
                ranked.append((cost, labels))
        ranked.sort(key=lambda t: t[0])
        for cost, labels in ranked[:k]:
            td = [-1] * len(rows)
            for j, (lab, _) in enumerate(labels):
                if lab >= 0:
                    td[lab] = det_list[j]
            out.append((h.log_score - 0.5 * cost, p, td))
    return ListedChildren(out)


def best_only(comp: Component, s: ScanInput) -> ListedChildren:
    """One child per parent for a cluster too large for the k-best ranking (more detections
    than ``max_cluster``): the parent's best assignment of the scan
    (:func:`~tracker.association.sparse_assignment.sparse_best_assignment` on its gated pairs,
    in coordinate form)."""
    parents, dets, sel = comp
    costs = s.costs
    pair_row, pair_det, pair_hit = s.pairs.track[sel], s.pairs.det[sel], s.hit[sel]
    local_det = np.searchsorted(dets, pair_det)  # dets are sorted
    out: list[Child] = []
    for p, h in enumerate(parents):
        mine = np.flatnonzero(np.isin(pair_row, h.rows))
        col = np.searchsorted(h.rows, pair_row[mine])
        det_track = sparse_best_assignment(
            dets.size,
            len(h.rows),
            local_det[mine],
            col,
            pair_hit[mine] - costs.miss,
            np.full(dets.size, costs.false),
        )
        assigned = np.flatnonzero(det_track >= 0)
        # the child's cost -2 ln P: its hits, its unexplained detections, its missed tracks
        order = np.lexsort((col, local_det[mine]))
        keys = local_det[mine][order] * max(len(h.rows), 1) + col[order]
        want = assigned * max(len(h.rows), 1) + det_track[assigned]
        hits = pair_hit[mine][order][np.searchsorted(keys, want)]
        cost = (
            math.fsum(hits.tolist())
            + (dets.size - assigned.size) * costs.false
            + (len(h.rows) - assigned.size) * costs.miss
        )
        td = np.full(len(h.rows), -1, np.intp)
        td[det_track[assigned]] = dets[assigned]
        out.append((h.log_score - 0.5 * cost, p, td))
    return ListedChildren(out)


class RankedChildren(ChildSource):
    """Children of a component with several detections: the parents' factored children
    (:func:`tracker.mht.children.factor_children`) merged lazily in one queue."""

    def __init__(
        self,
        parents: Sequence[Hypothesis],
        local: ScanCosts,
        local_row: NDArray[np.intp],
        rows: NDArray[np.intp],
        k: int,
    ) -> None:
        cache: dict = {}
        self.factored: list[FactoredChildren | None] = [
            factor_children(local, local_row[h.rows], k, cache) for h in parents
        ]
        self.queue = ChildQueue(self.factored, [h.log_score for h in parents])
        self.rows = rows
        self._last: object = None

    @classmethod
    def of(cls, comp: Component, s: ScanInput, k: int) -> RankedChildren:
        """The component's costs over its own rows and detections (local indices)."""
        parents, dets, sel = comp
        parents = list(parents)
        pairs, costs = s.pairs, s.costs
        rows = np.unique(np.concatenate([h.rows for h in parents]))
        local_row = np.full(pairs.n_tracks, -1, np.intp)
        local_row[rows] = np.arange(rows.size)
        local_det = np.full(pairs.n_dets, -1, np.intp)
        local_det[dets] = np.arange(dets.size)
        sel = sel[local_row[pairs.track[sel]] >= 0]  # rows of merged products not kept
        pt, pd = local_row[pairs.track[sel]], local_det[pairs.det[sel]]
        h_local = np.full((dets.size, rows.size), np.inf)
        h_local[pd, pt] = s.hit[sel]
        local = ScanCosts(h_local, costs.false, costs.new, costs.miss, pt, pd)
        return cls(parents, local, local_row, rows, k)

    def pop(self) -> Child | None:
        child = self.queue.pop()
        self._last = child
        if child is None:
            return None
        f = self.factored[child.parent]
        assert f is not None
        labels = f.labels(child.mods())  # per local detection: local row or FALSE_TRACK
        hit_dets = np.flatnonzero(labels >= 0)
        hit_rows = self.rows[labels[hit_dets]]
        order = np.argsort(hit_rows)
        return child.log_score, child.parent, (hit_rows[order], hit_dets[order])

    def expand(self) -> None:
        self.queue.expand(self._last)  # type: ignore[arg-type]

    def track_det(self, child: Child, parent: Hypothesis, dets: NDArray[np.intp]) -> object:
        hit: tuple[NDArray[np.intp], NDArray[np.intp]] = child[2]  # type: ignore[assignment]
        hit_rows, hit_dets = hit
        out = np.full(len(parent.rows), -1, np.intp)
        out[np.searchsorted(parent.rows, hit_rows)] = dets[hit_dets]
        return out
