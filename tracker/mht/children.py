"""The children of a global hypothesis in one scan: independent clusters and their k best.

A hypothesis's truncated association matrix (tracker.association.assoll) falls apart into
independent clusters: the connected components of the gating graph between its tracks and the
scan's detections (:func:`tracker.association.graph.component_labels`). A joint hypothesis of
the scan is one option per cluster, and its cost (-2 ln P, eq_joint_association_probability) is
the sum of the clusters' costs plus ``-2 ln(1 - P_D)`` per track with no detection in its gate. So
:func:`factor_children` ranks the options of every cluster on its own -- the small clusters of one
detection in closed form, vectorised, the others by enumeration, by best-first search
(:func:`tracker.association.best_first.best_first_hypotheses`) or by Murty's method on their
own truncated matrix (:func:`tracker.association.assoll.ranked_hypotheses`) -- and
:class:`ChildQueue` enumerates the products in order of probability, lazily and across all
parent hypotheses at once. The work
grows with the size of the clusters, not with the number of targets.

Labels of a child are per detection: the pool row of the track it updates, ``FALSE_TRACK`` or
``NEW_TRACK`` (tracker.association.strategy).
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from tracker.association.assoll import AssoLLEntries, ranked_hypotheses
from tracker.association.best_first import best_first_hypotheses
from tracker.association.graph import component_labels
from tracker.association.pairs import ScanPairs
from tracker.association.strategy import FALSE_TRACK, NEW_TRACK


@dataclass(frozen=True)
class ScanCosts(AssoLLEntries):
    """The costs of one scan, shared by every hypothesis (V_z = 1): the association-LL entries
    (``hit (N_D, N_pool)``, ``false``, ``new``, ``miss``; see
    :class:`~tracker.association.assoll.AssoLLEntries`) with the gated pairs in coordinate form
    (``pair_track``, ``pair_det``)."""

    pair_track: NDArray[np.intp] = field(default_factory=lambda: np.zeros(0, np.intp))
    pair_det: NDArray[np.intp] = field(default_factory=lambda: np.zeros(0, np.intp))

    @property
    def n_pool(self) -> int:
        """The number of pool rows (the track columns)."""
        return self.n_tracks


@dataclass(frozen=True)
class ScanInput:
    """What the children of one scan are made from: the gated ``pairs`` of the pool and the
    scan, every pair's track entry ``hit`` (d2_AssoLL), the scan's ``costs`` and the track
    ``ids`` of the pool rows."""

    pairs: ScanPairs
    hit: NDArray[np.float64]
    costs: ScanCosts
    ids: NDArray[np.int64]


#: A cluster with at most this many joint hypotheses (before the one-track-one-detection rule)
#: is ranked by enumerating them all in Python (:func:`tracker.mht.sources.enumerated`), which is
#: faster than Murty's method at that size.
ENUMERATE_MAX = 256

#: The same bound for :func:`enumerated_hypotheses`, which enumerates with numpy arrays: faster
#: than Murty's method up to a few thousand label vectors at the mht's default k = 10 (2,430
#: vectors: 0.9 ms against 1.6 ms; 7,776: 2.0 against 1.5; benchmarks/bench_rank_small.py).
ENUMERATE_ARRAYS_MAX = 2048


def enumerated_hypotheses(e: AssoLLEntries, k: int) -> list | None:
    """The k most probable joint hypotheses of a small cluster by enumeration, as
    :func:`~tracker.association.assoll.ranked_hypotheses` gives them (``(cost, labels)``, best
    first, cost -2 ln P of eq_joint_association_probability); None when the cluster has more
    than :data:`ENUMERATE_ARRAYS_MAX` candidate label vectors.

    Each detection takes one of its gated tracks, ``FALSE_TRACK`` or ``NEW_TRACK`` (where that
    factor is possible); vectors that give a track two detections are dropped; every track
    without a detection adds the miss cost.
    """
    n_d, n_t = e.n_dets, e.n_tracks
    options = []
    size = 1
    for j in range(n_d):
        opt = np.flatnonzero(np.isfinite(e.hit[j])).tolist()
        opt += [lab for lab, c in ((FALSE_TRACK, e.false), (NEW_TRACK, e.new)) if math.isfinite(c)]
        options.append(opt)
        size *= len(opt)
        if size > ENUMERATE_ARRAYS_MAX:
            return None
    if size == 0:
        return []
    grids = np.meshgrid(*[np.array(o, np.intp) for o in options], indexing="ij")
    labels = np.stack([g.ravel() for g in grids], axis=1)  # (H, n_d)
    hit = labels >= 0
    tracks = np.where(hit, labels, n_t + np.arange(n_d))  # distinct dummies for non-hits
    tracks.sort(axis=1)
    ok = (np.diff(tracks, axis=1) != 0).all(axis=1)
    labels, hit = labels[ok], hit[ok]
    n_hit = hit.sum(axis=1)
    cols = np.where(hit, labels, 0)
    rows = np.broadcast_to(np.arange(n_d), labels.shape)
    hits = e.hit[rows, cols] if n_t else np.zeros(labels.shape)
    cost = np.where(hit, hits, 0.0).sum(axis=1)
    with np.errstate(invalid="ignore"):
        cost = cost + np.where(labels == FALSE_TRACK, e.false, 0.0).sum(axis=1)
        cost = cost + np.where(labels == NEW_TRACK, e.new, 0.0).sum(axis=1)
        misses = n_t - n_hit
        cost = cost + np.where(misses > 0, misses * e.miss, 0.0)
    finite = np.isfinite(cost)
    labels, cost = labels[finite], cost[finite]
    order = np.argsort(cost, kind="stable")[:k]
    return [(float(cost[i]), labels[i].copy()) for i in order.tolist()]


@dataclass(frozen=True)
class FactoredChildren:
    """All children of one hypothesis, as a best child and per-cluster alternatives.

    base_labels : (N_D,) labels of the best child; base_cost its cost -2 ln P.
    deltas : (C, W) for the C clusters with alternatives, sorted by their second entry: the
        extra cost of each option over the cluster's best (0 first, +inf padding).
    n_options : (C,) options per cluster.
    cluster : (C,) index into ``single_det`` (< S) or ``S + g`` for the general cluster g.
    single_det : (S,) the detection of each one-detection cluster; single_labels (S, 3) its
        options' labels, best first.
    general_dets, general_labels : per general cluster its detections and (k, m) option labels.
    """

    base_labels: NDArray[np.intp]
    base_cost: float
    deltas: NDArray[np.float64]
    n_options: NDArray[np.intp]
    cluster: NDArray[np.intp]
    single_det: NDArray[np.intp]
    single_labels: NDArray[np.intp]
    general_dets: list[NDArray[np.intp]]
    general_labels: list[NDArray[np.intp]]

    def labels(self, mods: list[tuple[int, int]]) -> NDArray[np.intp]:
        """Labels of the child that takes option ``i`` of cluster ``c`` for each (c, i)."""
        out = self.base_labels.copy()
        n_single = len(self.single_det)
        for c, i in mods:
            g = int(self.cluster[c])
            if g < n_single:
                out[self.single_det[g]] = self.single_labels[g, i]
            else:
                out[self.general_dets[g - n_single]] = self.general_labels[g - n_single][i]
        return out


Ranked = list[tuple[float, NDArray[np.intp]]]


@dataclass(frozen=True)
class _Gating:
    """A hypothesis's gating graph with the scan's detections: its pairs (``pt``, ``pd``), its
    gated tracks, the cluster of every detection and gated track, and per cluster its numbers
    of tracks and detections."""

    pt: NDArray[np.intp]
    pd: NDArray[np.intp]
    gated_tracks: NDArray[np.intp]
    det_lab: NDArray[np.intp]
    trk_lab: NDArray[np.intp]
    n_trk: NDArray[np.intp]
    n_det: NDArray[np.intp]


def _gating(costs: ScanCosts, rows: NDArray[np.intp]) -> _Gating:
    n_d, n_pool = costs.n_dets, costs.n_pool
    member = np.zeros(n_pool, bool)
    member[rows] = True
    sel = member[costs.pair_track]
    pt, pd = costs.pair_track[sel], costs.pair_det[sel]
    gated_tracks = np.unique(pt)
    lab = component_labels(n_pool + n_d, pt, n_pool + pd)
    det_lab = lab[n_pool:]
    trk_lab = lab[gated_tracks]
    n_comp = int(lab.max()) + 1 if lab.size else 0
    return _Gating(
        pt,
        pd,
        gated_tracks,
        det_lab,
        trk_lab,
        np.bincount(trk_lab, minlength=n_comp),
        np.bincount(det_lab, minlength=n_comp),
    )


def _single_options(
    costs: ScanCosts, g: _Gating
) -> tuple[NDArray[np.intp], NDArray[np.float64], NDArray[np.intp]] | None:
    """The clusters of one detection and at most one track: their detections and their options
    hit / false / new in closed form, costs and labels best first; None when one has no
    possible option."""
    n_d = costs.n_dets
    single = (g.n_det[g.det_lab] == 1) & (g.n_trk[g.det_lab] <= 1)
    sj = np.flatnonzero(single)
    track_of = np.full(n_d, -1, np.intp)
    one = single[g.pd]
    track_of[g.pd[one]] = g.pt[one]
    st = track_of[sj]
    has = st >= 0
    opt_cost = np.empty((len(sj), 3))
    opt_cost[:, 0] = np.inf
    opt_cost[has, 0] = costs.hit[sj[has], st[has]]
    with np.errstate(invalid="ignore"):
        miss = np.where(has, costs.miss, 0.0)
    opt_cost[:, 1] = costs.false + miss
    opt_cost[:, 2] = costs.new + miss
    opt_lab = np.empty((len(sj), 3), np.intp)
    opt_lab[:, 0], opt_lab[:, 1], opt_lab[:, 2] = st, FALSE_TRACK, NEW_TRACK
    order = np.argsort(opt_cost, axis=1, kind="stable")
    opt_cost = np.take_along_axis(opt_cost, order, axis=1)
    opt_lab = np.take_along_axis(opt_lab, order, axis=1)
    if len(sj) and not np.isfinite(opt_cost[:, 0]).all():
        return None
    return sj, opt_cost, opt_lab


def _general_options(
    costs: ScanCosts, g: _Gating, k: int, cache: dict[bytes, Ranked] | None
) -> tuple[list[NDArray[np.intp]], list[NDArray[np.intp]], list[NDArray[np.float64]]] | None:
    """The other clusters: per cluster its detections, and its k best options as labels and
    costs: enumerated up to :data:`ENUMERATE_ARRAYS_MAX` label vectors, else by best-first search
    (:func:`~tracker.association.best_first.best_first_hypotheses`) within its budget of nodes,
    else by Murty's method on its own truncated matrix (all three the same hypotheses); None
    when one has no possible option."""
    general = np.flatnonzero((g.n_det >= 1) & ~((g.n_det == 1) & (g.n_trk <= 1)))
    g_dets: list[NDArray[np.intp]] = []
    g_labels: list[NDArray[np.intp]] = []
    g_costs: list[NDArray[np.float64]] = []
    if not general.size:
        return g_dets, g_labels, g_costs
    det_order = np.argsort(g.det_lab, kind="stable")
    det_start = np.searchsorted(g.det_lab[det_order], general)
    trk_order = np.argsort(g.trk_lab, kind="stable")
    trk_start = np.searchsorted(g.trk_lab[trk_order], general)
    for c, d0, t0 in zip(general.tolist(), det_start.tolist(), trk_start.tolist(), strict=True):
        dets = det_order[d0 : d0 + int(g.n_det[c])]
        tracks = g.gated_tracks[trk_order[t0 : t0 + int(g.n_trk[c])]]
        key = tracks.tobytes() + b"|" + dets.tobytes()
        ranked = cache.get(key) if cache is not None else None
        if ranked is None:
            e = AssoLLEntries(costs.hit[np.ix_(dets, tracks)], costs.false, costs.new, costs.miss)
            ranked = enumerated_hypotheses(e, k)
            if ranked is None:
                ranked = best_first_hypotheses(e, k)
            if ranked is None:
                ranked = ranked_hypotheses(e, k)
            if cache is not None:
                cache[key] = ranked
        if not ranked:
            return None
        local = np.stack([lab_ for _, lab_ in ranked])
        g_dets.append(dets)
        g_labels.append(np.where(local >= 0, tracks[np.maximum(local, 0)], local))
        g_costs.append(np.array([c_ for c_, _ in ranked]))
    return g_dets, g_labels, g_costs


def factor_children(
    costs: ScanCosts,
    rows: NDArray[np.intp],
    k: int,
    cache: dict[bytes, Ranked] | None = None,
) -> FactoredChildren | None:
    """The children of the hypothesis whose tracks are the pool ``rows``, clustered.

    ``k`` bounds the options ranked per cluster (a hypothesis never needs more children than
    that). ``cache`` (per scan) shares the ranking of a general cluster between hypotheses that
    hold the same tracks. Returns None when every child is impossible (P_D = 1 with a track
    outside every gate, or a detection that can be neither false nor new).
    """
    g = _gating(costs, rows)
    n_isolated = len(rows) - len(g.gated_tracks)
    base_cost = n_isolated * costs.miss if n_isolated else 0.0
    if not math.isfinite(base_cost):
        return None
    single = _single_options(costs, g)
    if single is None:
        return None
    sj, opt_cost, opt_lab = single
    base_labels = np.full(costs.n_dets, FALSE_TRACK, np.intp)
    base_labels[sj] = opt_lab[:, 0]
    base_cost += math.fsum(opt_cost[:, 0].tolist())
    general = _general_options(costs, g, k, cache)
    if general is None:
        return None
    g_dets, g_labels, g_costs = general
    for dets, labels, cost in zip(g_dets, g_labels, g_costs, strict=True):
        base_labels[dets] = labels[0]
        base_cost += float(cost[0])
    g_deltas = [cost - cost[0] for cost in g_costs]
    # clusters that have alternatives, sorted by the extra cost of their second option
    n_opt_single = np.isfinite(opt_cost).sum(axis=1)
    width = max([3] + [len(d) for d in g_deltas])
    deltas = np.full((len(sj) + len(g_deltas), width), np.inf)
    deltas[: len(sj), :3] = opt_cost - opt_cost[:, :1]
    for i, d in enumerate(g_deltas):
        deltas[len(sj) + i, : len(d)] = d
    n_options = np.concatenate([n_opt_single, [len(d) for d in g_deltas]]).astype(np.intp)
    alt = np.flatnonzero(n_options >= 2)
    alt = alt[np.argsort(deltas[alt, 1], kind="stable")]
    return FactoredChildren(
        base_labels=base_labels,
        base_cost=base_cost,
        deltas=deltas[alt],
        n_options=n_options[alt],
        cluster=alt.astype(np.intp),
        single_det=sj.astype(np.intp),
        single_labels=opt_lab,
        general_dets=g_dets,
        general_labels=g_labels,
    )


@dataclass(frozen=True)
class Child:
    """A child popped from :class:`ChildQueue`: its log score, its parent and its choices."""

    log_score: float
    parent: int
    c: int
    i: int
    prefix: tuple | None
    delta: float

    def mods(self) -> list[tuple[int, int]]:
        """The child's choices as (cluster, option index) pairs: its own and its prefix's."""
        out = [] if self.c < 0 else [(self.c, self.i)]
        p = self.prefix
        while p is not None:
            out.append((p[0], p[1]))
            p = p[2]
        return out


class ChildQueue:
    """Children of all parents in non-increasing log score, generated lazily.

    A child's log score is its parent's plus -1/2 its cost. Per parent the clusters' option lists
    are merged best-first (the k smallest sums of sorted lists): from the state "cluster c at
    option i, clusters before c fixed by ``prefix``, those after c at their best" the successors
    are (c, i+1); (c+1, 1) with (c, i) fixed; and, when i = 1, (c+1, 1) with c back at its best.
    With the clusters sorted by their first extra cost, each product is generated exactly once and
    no successor is better than its state, so the heap yields the children in order; each pop
    pushes at most three states.
    """

    def __init__(self, parents: list[FactoredChildren | None], log_scores: list[float]) -> None:
        self.parents = parents
        self.log_scores = log_scores
        self._heap: list[tuple[float, int, Child]] = []
        self._serial = 0
        for p, f in enumerate(parents):
            if f is not None and math.isfinite(f.base_cost):
                self._push(Child(log_scores[p] - 0.5 * f.base_cost, p, -1, 0, None, 0.0))

    def _push(self, child: Child) -> None:
        heapq.heappush(self._heap, (-child.log_score, self._serial, child))
        self._serial += 1

    def pop(self) -> Child | None:
        """The next best child of all parents, or None when every parent is exhausted."""
        return heapq.heappop(self._heap)[2] if self._heap else None

    def expand(self, ch: Child) -> None:
        """Push the successors of ``ch`` (call it for the children that are kept)."""
        f = self.parents[ch.parent]
        assert f is not None
        D, n_opt = f.deltas, f.n_options
        n_c = len(n_opt)
        base = self.log_scores[ch.parent] - 0.5 * f.base_cost

        def make(c: int, i: int, prefix: tuple | None, delta: float) -> Child:
            return Child(base - 0.5 * delta, ch.parent, c, i, prefix, delta)

        if ch.c < 0:
            if n_c:
                self._push(make(0, 1, None, float(D[0, 1])))
            return
        c, i = ch.c, ch.i
        if i + 1 < n_opt[c]:
            self._push(make(c, i + 1, ch.prefix, ch.delta + float(D[c, i + 1] - D[c, i])))
        if c + 1 < n_c:
            d_next = float(D[c + 1, 1])
            self._push(make(c + 1, 1, (c, i, ch.prefix), ch.delta + d_next))
            if i == 1:
                self._push(make(c + 1, 1, ch.prefix, ch.delta - float(D[c, 1]) + d_next))
