"""Hypotheses of the confirmed tracks, managed per cluster (Reid; Cox & Hingorani).

A *cluster* is a set of confirmed targets whose tracks have shared a detection; it holds its own
ranked hypotheses, each a set of rows of the tracker's pool of distinct tracks (one row per
target and history: the same birth and the same detections since) and a log score. Independent
clusters never compete for one budget: the K of ``max_hypotheses`` applies per cluster, and a
cluster of one target with one detection in its gate costs what a single assignment costs.

One scan (:meth:`ClusterHypotheses.plan`):

1. The gated pairs of the pool rows and the scan's detections form a graph between clusters and
   detections; its connected components (``scipy.sparse.csgraph.connected_components``) say
   which clusters a detection joins. Clusters that share a detection merge: the merged cluster's
   hypotheses are the K most probable products of theirs.
2. Each component's parents (its cluster's hypotheses) spawn their children in order of
   probability (:mod:`tracker.mht.children`: the sub-clusters of the parent's own gating graph,
   the k best options of each, a lazy best-first merge of their products), pruned while they
   are taken off one queue: at most K per cluster, at most ``children`` per parent, none less
   probable than ``ratio`` times the best, and N-scan pruning (a child whose ancestor N scans
   back is not the best child's is dropped, so associations older than N scans are those of
   the best hypothesis).
3. A cluster without a detection in any gate has one child per hypothesis: every track missed.

The clusters alone in their component with at most one detection, nearly all of a sparse scan,
take steps 2-3 together in one batch of array operations (``_batch``), and a component of a few
detections enumerates its children in plain Python (:class:`_FewDetections`); both give what
the one-component-at-a-time path gives, to the bit (tests/test_mht.py). A component with more
detections than ``max_cluster`` is not ranked: each parent gets its best child only
(:class:`_BestOnly`, :func:`tracker.association.sparse_assignment.sparse_best_assignment`), with a
:class:`~tracker.errors.ClusterSizeWarning`.

After the tracks are updated and the lifecycle has run (:meth:`ClusterHypotheses.apply`):
deleted rows leave every hypothesis, hypotheses that became equal are merged (the more probable
kept), and clusters split:

* a row that every hypothesis of its cluster holds splits off as a cluster of its own (the
  hypotheses are then the product of that row and the rest, exactly);
* a cluster records *links*, the pairs of targets whose tracks gated one detection, with the
  scan; targets that no link of the last N scans joins (N of N-scan pruning, at least 1) form
  separate clusters. Their older associations are the same in every hypothesis, so no product
  of the groups' hypotheses uses a detection twice; each group keeps the distinct projections
  of the hypotheses, scored by the best hypothesis each comes from (max-marginal), so the best
  hypothesis and the log score are kept and the alternatives are ranked as before.

Tracks confirmed in this scan join as new clusters of one hypothesis.

Costs (-2 ln of the factors of eq_joint_association_probability, V_z = 1): d2_AssoLL for a hit,
-2 ln(1 - P_D) for a missed confirmed track, and -2 ln(beta_FD + beta_NT) for a detection that no
confirmed track explains: such a detection is a false detection or comes from a target not yet
confirmed, and the tentative tracks (:mod:`tracker.engine`) decide which over several scans.
"""

from __future__ import annotations

import itertools
import math
import warnings
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from tracker.association.assoll import AssoLLEntries, neg2_log, pair_costs
from tracker.association.graph import component_labels
from tracker.association.pairs import ScanPairs
from tracker.association.plan import ScanPlan
from tracker.association.sparse_assignment import sparse_best_assignment
from tracker.association.strategy import FALSE_TRACK, AssociationParams
from tracker.errors import ClusterSizeWarning
from tracker.lazy import connected_components, coo_matrix
from tracker.mht.children import (
    ENUMERATE_MAX,
    ChildQueue,
    FactoredChildren,
    ScanCosts,
    enumerated_hypotheses,
    factor_children,
)
from tracker.mht.options import MhtOptions


class Hypothesis(NamedTuple):
    """One hypothesis of a cluster: its pool rows (sorted), its log score (the sum over scans of
    ln P of its association events), and the node ids of its last N ancestors (``path[-1]`` is
    itself) for N-scan pruning. (A named tuple: tens of thousands are made per scan at scale.)"""

    rows: NDArray[np.intp]
    log_score: float
    path: tuple[int, ...]


@dataclass
class Cluster:
    """Ranked hypotheses (best first) over one set of targets.

    ``links`` maps a pair of track ids (smaller first) to the last scan in which some
    hypothesis's tracks of both gated one detection: what holds the cluster together.
    """

    hypotheses: list[Hypothesis]
    links: dict[tuple[int, int], int] = field(default_factory=dict)

    @property
    def rows(self) -> NDArray[np.intp]:
        """Every pool row that some hypothesis holds."""
        return np.unique(np.concatenate([h.rows for h in self.hypotheses]))


#: Small components enumerate their children directly (one detection in closed form, a few by
#: :func:`~tracker.mht.children.enumerated_hypotheses`); False sends every component through
#: the general ranking, which gives the same children (kept for the test that shows it).
ENUMERATE_SMALL = True

#: Clusters alone in their component with at most one detection (nearly every cluster of a
#: sparse scan) get their children in one batch of array operations (``_batch``); False sends
#: each through ``_component`` one at a time, which gives the same children (kept for the test
#: that shows it).
BATCH_SIMPLE = True

#: Components of fewer than eight detections enumerate their children in plain Python
#: (:class:`_FewDetections`), with the costs and order of :class:`_Enumerated` (False: that
#: one, kept for the test that shows it).
ENUMERATE_PYTHON = True

Child = tuple[float, int, tuple[NDArray[np.intp], NDArray[np.intp]]]
"""A child: (log score, parent index, (pool rows hit, local indices of their detections))."""


@dataclass(frozen=True)
class _Batch:
    """The kept children of a batch of simple clusters, best first per cluster.

    rows, dets : the old pool rows of every child (its parent's, in order) and the detection
        each takes (-1: missed), concatenated; lengths the rows per child.
    scores, paths : per child. first, count : per cluster, its first child and how many.
    links : per cluster.
    """

    rows: NDArray[np.intp]
    dets: NDArray[np.intp]
    lengths: NDArray[np.intp]
    scores: list[float]
    paths: list[tuple[int, ...]]
    first: NDArray[np.intp]
    count: NDArray[np.intp]
    links: list[dict[tuple[int, int], int]]


class _Children:
    """Children of a component's parents, in non-increasing log score."""

    #: Children give the detection of each of the parent's rows (``direct``), or the rows hit
    #: and the local indices of their detections.
    direct = False

    def pop(self) -> Child | None: ...

    def expand(self) -> None:
        """The child last popped is kept: make its successors available."""


def _misses(count: int, costs: ScanCosts) -> float:
    """The log-score change of ``count`` missed tracks (0 for none, also when P_D = 1)."""
    return 0.5 * costs.miss * count if count else 0.0


class _Listed(_Children):
    """Children enumerated in full, then handed out best first."""

    def __init__(self, out: list[Child]) -> None:
        out = [c for c in out if c[0] > -math.inf]  # impossible children (P_D = 1, beta = 0)
        out.sort(key=lambda c: -c[0])
        self._children = iter(out)

    def pop(self) -> Child | None:
        return next(self._children, None)


class _AllMissed(_Listed):
    """The one child of each parent of a cluster with no detection in any gate: every track
    missed."""

    def __init__(self, parents: list[Hypothesis], costs: ScanCosts) -> None:
        none = np.zeros(0, np.intp)
        out = [
            (h.log_score - _misses(len(h.rows), costs), p, (none, none))
            for p, h in enumerate(parents)
        ]
        out = [c for c in out if c[0] > -math.inf]
        out.sort(key=lambda c: -c[0])
        self._children = iter(out)

    def pop(self) -> Child | None:
        return next(self._children, None)


class _OneDetection(_Listed):
    """Every child of a component with one detection, enumerated in closed form: the detection
    hits one of the parent's tracks in its gate (the parent's other tracks missed), or no
    confirmed track explains it (all missed)."""

    def __init__(
        self,
        parents: list[Hypothesis],
        pair_row: NDArray[np.intp],
        pair_hit: NDArray[np.float64],
        costs: ScanCosts,
    ) -> None:
        out: list[Child] = []
        none = np.zeros(0, np.intp)
        zero = np.zeros(1, np.intp)
        gated = list(zip(pair_row.tolist(), pair_hit.tolist(), strict=True))
        for p, h in enumerate(parents):
            n_rows = len(h.rows)
            out.append((h.log_score - _misses(n_rows, costs) - 0.5 * costs.false, p, (none, none)))
            held = set(h.rows.tolist())
            for r, c in gated:
                if r in held:  # a hit replaces one miss: d2_AssoLL instead of -2 ln(1 - P_D)
                    score = h.log_score - _misses(n_rows - 1, costs) - 0.5 * c
                    out.append((score, p, (np.array([r]), zero)))
        super().__init__(out)


class _Enumerated(_Listed):
    """Every parent's k best children by enumerating its joint hypotheses
    (:func:`~tracker.mht.children.enumerated_hypotheses`), merged in one sorted list; for
    components whose parents each have few."""

    @classmethod
    def of(
        cls,
        parents: list[Hypothesis],
        dets: NDArray[np.intp],
        sel: NDArray[np.intp],
        pairs: ScanPairs,
        hit: NDArray[np.float64],
        costs: ScanCosts,
        k: int,
    ) -> _Enumerated | None:
        """None when a parent has too many hypotheses to enumerate."""
        local_det = {d: i for i, d in enumerate(dets.tolist())}
        pair_row, pair_det, pair_hit = pairs.track[sel], pairs.det[sel], hit[sel]
        out: list[Child] = []
        for p, h in enumerate(parents):
            mine = np.isin(pair_row, h.rows)
            m = np.full((dets.size, len(h.rows)), np.inf)
            cols = np.searchsorted(h.rows, pair_row[mine])
            m[[local_det[d] for d in pair_det[mine].tolist()], cols] = pair_hit[mine]
            ranked = enumerated_hypotheses(AssoLLEntries(m, costs.false, costs.new, costs.miss), k)
            if ranked is None:
                return None
            for cost, labels in ranked:
                hit_dets = np.flatnonzero(labels >= 0)
                rows = h.rows[labels[hit_dets]]
                order = np.argsort(rows)
                out.append((h.log_score - 0.5 * cost, p, (rows[order], hit_dets[order])))
        return cls(out)


class _FewDetections(_Listed):
    """The children of :class:`_Enumerated` for a component of a few detections (fewer than
    eight, where numpy's sums are sequential: the same costs to the bit), enumerated in plain
    Python, which is faster than array operations at that size. Each child gives the
    detection of each of its parent's rows directly (``direct``)."""

    direct = True

    @classmethod
    def of(
        cls,
        parents: list[Hypothesis],
        dets: NDArray[np.intp],
        sel: NDArray[np.intp],
        pairs: ScanPairs,
        hit: NDArray[np.float64],
        costs: ScanCosts,
        k: int,
    ) -> _FewDetections | None:
        """None when a parent has too many hypotheses to enumerate (as :class:`_Enumerated`)."""
        det_list = dets.tolist()
        local_det = {d: i for i, d in enumerate(det_list)}
        by_row: dict[int, list[tuple[int, float]]] = {}
        for r, d, c in zip(
            pairs.track[sel].tolist(), pairs.det[sel].tolist(), hit[sel].tolist(), strict=True
        ):
            if math.isfinite(c):
                by_row.setdefault(r, []).append((local_det[d], c))
        n_d = len(det_list)
        false = costs.false
        false_ok = math.isfinite(false)
        false_sum = [0.0] * (n_d + 1)  # the sum of n false terms, added one by one as numpy does
        for i in range(n_d):
            false_sum[i + 1] = false_sum[i] + false
        miss = costs.miss
        out: list[Child] = []
        for p, h in enumerate(parents):
            rows = h.rows.tolist()
            n_t = len(rows)
            entry: list[dict[int, float]] = [{} for _ in range(n_d)]
            for col, r in enumerate(rows):
                for j, c in by_row.get(r, ()):
                    entry[j][col] = c
            # each detection's options in enumeration order: its gated columns, then false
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
            ranked: list[tuple[float, tuple[tuple[int, float], ...]]] = []
            for labels in itertools.product(*options):
                cost = 0.0
                used = 0  # the columns hit, as bits: a column hit twice is no hypothesis
                n_hit = 0
                for lab, c in labels:
                    if lab >= 0:
                        if used >> lab & 1:
                            break
                        used |= 1 << lab
                        n_hit += 1
                        cost += c
                else:
                    cost = cost + false_sum[n_d - n_hit] + 0.0
                    misses = n_t - n_hit
                    cost = cost + (misses * miss if misses > 0 else 0.0)
                    if math.isfinite(cost):
                        ranked.append((cost, labels))
            ranked.sort(key=lambda t: t[0])
            for cost, labels in ranked[:k]:
                td = [-1] * n_t
                for j, (lab, _) in enumerate(labels):
                    if lab >= 0:
                        td[lab] = det_list[j]
                out.append((h.log_score - 0.5 * cost, p, td))  # type: ignore[arg-type]
        return cls(out)


class _BestOnly(_Listed):
    """One child per parent for a cluster too large for the k-best ranking (more detections
    than ``max_cluster``): the parent's best assignment of the scan
    (:func:`~tracker.association.sparse_assignment.sparse_best_assignment` on its gated pairs,
    in coordinate form)."""

    direct = True

    def __init__(
        self,
        parents: list[Hypothesis],
        dets: NDArray[np.intp],
        sel: NDArray[np.intp],
        pairs: ScanPairs,
        hit: NDArray[np.float64],
        costs: ScanCosts,
    ) -> None:
        pair_row, pair_det, pair_hit = pairs.track[sel], pairs.det[sel], hit[sel]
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
            out.append((h.log_score - 0.5 * cost, p, td))  # type: ignore[arg-type]
        super().__init__(out)


class _Ranked(_Children):
    """Children of a component with several detections: the parents' factored children
    (:func:`tracker.mht.children.factor_children`) merged lazily in one queue."""

    def __init__(
        self,
        parents: list[Hypothesis],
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


class ClusterHypotheses:
    """Per-cluster hypotheses of the confirmed tracks (the ``mht`` strategy, K > 1)."""

    def __init__(self, options: MhtOptions, log_det: bool = True, dim_term: bool = True) -> None:
        self.options = options
        self.log_det, self.dim_term = log_det, dim_term
        self.clusters: list[Cluster] = []
        self._next_node = 1
        self._settled = 0.0  # log score of clusters that have dissolved into single tracks
        self._scan = 0  # scans applied

    # -- inspection -------------------------------------------------------------------------
    @property
    def log_score(self) -> float:
        """ln P of the best joint hypothesis of the confirmed tracks, summed over the scans."""
        return self._settled + math.fsum(c.hypotheses[0].log_score for c in self.clusters)

    def best_rows(self, n_pool: int = 0) -> NDArray[np.intp]:
        """The pool rows of every cluster's best hypothesis (``n_pool`` is not needed)."""
        if not self.clusters:
            return np.zeros(0, np.intp)
        return np.concatenate([c.hypotheses[0].rows for c in self.clusters])

    # -- one scan ---------------------------------------------------------------------------
    def plan(
        self, pairs: ScanPairs, params: AssociationParams, ids: NDArray[np.int64]
    ) -> ScanPlan | None:
        """The children of every cluster for the gated ``pairs`` of the pool and the scan;
        ``ids`` are the track ids of the pool rows.

        Returns None when some cluster has no possible child (P_D = 1 and a track without a
        detection of its own in its gate, or beta_FD = beta_NT = 0 and a detection that its
        cluster cannot explain).
        """
        n_pool, n_d = pairs.n_tracks, pairs.n_dets
        det_label = np.full(n_d, FALSE_TRACK, np.intp)
        if not self.clusters:
            empty = np.zeros(0, np.intp)
            return ScanPlan(empty, empty, det_label, [], np.zeros(0, bool))
        costs = ScanCosts(
            hit=np.zeros((0, 0)),
            false=neg2_log(params.beta_fd + params.beta_nt),
            new=math.inf,
            miss=neg2_log(1.0 - params.p_d),
            pair_track=pairs.track,
            pair_det=pairs.det,
        )
        hit = pair_costs(pairs, params.p_d, self.log_det, self.dim_term)
        n_c = len(self.clusters)
        row_cluster = np.full(n_pool, -1, np.intp)
        flat = [h for cl in self.clusters for h in cl.hypotheses]
        n_hyp = [len(cl.hypotheses) for cl in self.clusters]
        h_len = [h.rows.size for h in flat]
        row_cluster[np.concatenate([h.rows for h in flat])] = np.repeat(
            np.repeat(np.arange(n_c), n_hyp), h_len
        )
        pc = row_cluster[pairs.track]
        graph = coo_matrix((np.ones(pairs.size), (pc, n_c + pairs.det)), shape=(n_c + n_d,) * 2)
        n_comp, comp = connected_components(graph, directed=False)
        cl_comp, det_comp = comp[:n_c], comp[n_c:]
        dets_in = np.bincount(det_comp, minlength=n_comp)
        clusters_in = np.bincount(cl_comp, minlength=n_comp)

        # one slot per component with a detection in some gate (in component order), then one
        # per cluster with no detection in any gate (every track missed), in cluster order
        with_dets = np.unique(cl_comp[dets_in[cl_comp] > 0])
        quiet = np.flatnonzero(dets_in[cl_comp] == 0)
        n_slots = with_dets.size + quiet.size
        comp_cluster = np.full(n_comp, -1, np.intp)
        comp_cluster[cl_comp] = np.arange(n_c)
        comp_det = np.full(n_comp, -1, np.intp)
        comp_det[det_comp] = np.arange(n_d)
        # the simple slots, in one batch: one cluster and at most one detection
        one = np.zeros(0, np.intp)
        if BATCH_SIMPLE and ENUMERATE_SMALL:
            one = np.flatnonzero((clusters_in[with_dets] == 1) & (dets_in[with_dets] == 1))
        q = np.arange(quiet.size if BATCH_SIMPLE else 0)
        batch_slot = np.concatenate([one, with_dets.size + q])
        batch = self._batch(
            np.concatenate([comp_cluster[with_dets[one]], quiet[q]]),
            np.concatenate([comp_det[with_dets[one]], np.full(q.size, -1, np.intp)]),
            pairs,
            hit,
            costs,
            ids,
        )
        if batch is None:
            return None

        # the other slots, one component at a time
        in_batch = np.zeros(n_slots, bool)
        in_batch[batch_slot] = True
        order = np.argsort(comp, kind="stable")
        starts = np.searchsorted(comp[order], np.arange(n_comp + 1))
        pair_comp = det_comp[pairs.det]
        pair_order = np.argsort(pair_comp, kind="stable")
        pair_starts = np.searchsorted(pair_comp[pair_order], np.arange(n_comp + 1))
        general: dict[int, tuple[list[Hypothesis], list[NDArray[np.intp]]]] = {}
        links: list[dict[tuple[int, int], int] | None] = [None] * n_slots
        for s in np.flatnonzero(~in_batch).tolist():
            if s < with_dets.size:
                k = int(with_dets[s])
                members = order[starts[k] : starts[k + 1]]
                cls = members[members < n_c].tolist()
                dets = members[members >= n_c] - n_c
                sel = pair_order[pair_starts[k] : pair_starts[k + 1]]
                got = self._component(cls, dets, sel, pairs, hit, costs)
                links[s] = self._links(cls, ids[pairs.track[sel]], pairs.det[sel])
            else:
                c = int(quiet[s - with_dets.size])
                no_dets = np.zeros(0, np.intp)
                got = self._component([c], no_dets, no_dets, pairs, hit, costs)
                links[s] = self.clusters[c].links
            if got is None:
                return None
            general[s] = got
        for s, cl_links in zip(batch_slot.tolist(), batch.links, strict=True):
            links[s] = cl_links

        # every kept child as (old pool rows, their detections), the batch's first
        ch_rows = [batch.rows]
        ch_dets = [batch.dets]
        ch_len = [batch.lengths]
        scores: list[float] = batch.scores
        paths: list[tuple[int, ...]] = batch.paths
        slot_first = np.zeros(n_slots + 1, np.intp)  # children of slot s, from the batch ...
        slot_count = np.zeros(n_slots, np.intp)
        slot_first[batch_slot] = batch.first
        slot_count[batch_slot] = batch.count
        n_child = len(batch.scores)
        for s, (hyps, track_dets) in general.items():  # ... or after it
            slot_first[s], slot_count[s] = n_child, len(hyps)
            n_child += len(hyps)
            for h, td in zip(hyps, track_dets, strict=True):
                ch_rows.append(h.rows)
                ch_dets.append(td)
                scores.append(h.log_score)
                paths.append(h.path)
            ch_len.append(np.array([len(h.rows) for h in hyps], np.intp))
        rows_flat = np.concatenate(ch_rows).astype(np.intp, copy=False)
        dets_flat = np.concatenate(ch_dets).astype(np.intp, copy=False)
        lengths = np.concatenate(ch_len).astype(np.intp, copy=False)

        # the new pool: one row per distinct (pool row, detection)
        base = n_d + 1
        child_keys = rows_flat * base + dets_flat + 1
        keys = np.unique(child_keys)
        src, det = keys // base, keys % base - 1
        new_rows = np.searchsorted(keys, child_keys)  # sorted per child, as its old rows are
        # the best child of every slot
        best_child = np.zeros(n_child, bool)
        best_child[slot_first[:n_slots]] = True
        best_rows = new_rows[np.repeat(best_child, lengths)]
        best = np.zeros(len(keys), bool)
        best[best_rows] = True
        hit_rows = best_rows[det[best_rows] >= 0]
        det_label[det[hit_rows]] = hit_rows
        ends = np.cumsum(lengths).tolist()
        views = list(new_rows.reshape(-1, 1))  # one-element row arrays, made in one call
        per_child = [
            views[a] if b - a == 1 else new_rows[a:b]
            for a, b in zip([0, *ends[:-1]], ends, strict=True)
        ]
        new_clusters = []
        for s in range(n_slots):
            a = int(slot_first[s])
            b = a + int(slot_count[s])
            new_clusters.append(
                Cluster(
                    [Hypothesis(per_child[i], scores[i], paths[i]) for i in range(a, b)],
                    links[s],  # type: ignore[arg-type]
                )
            )
        src = src.astype(np.intp)
        return ScanPlan(src, det.astype(np.intp), det_label, new_clusters, best, ids[src])

    def _batch(
        self,
        slot_cl: NDArray[np.intp],
        slot_det: NDArray[np.intp],
        pairs: ScanPairs,
        hit: NDArray[np.float64],
        costs: ScanCosts,
        ids: NDArray[np.int64],
    ) -> _Batch | None:
        """The kept children of the clusters ``slot_cl`` that are alone in their component with
        at most one detection (``slot_det``, -1: none), all at once: what ``_component`` gives
        for each of them (the children of :class:`_OneDetection` and :class:`_AllMissed`, the
        same pruning), with array operations over every hypothesis instead of one component at
        a time. None when one of them has no possible child."""
        m = slot_cl.size
        n = self.options.n_scan
        none = np.zeros(0, np.intp)
        if m == 0:
            return _Batch(none, none, none, [], [], none, none, [])
        flat = [h for c in slot_cl.tolist() for h in self.clusters[c].hypotheses]
        n_h = np.array([len(self.clusters[c].hypotheses) for c in slot_cl.tolist()], np.intp)
        h_score = np.array([h.log_score for h in flat], np.float64)
        h_len = np.array([h.rows.size for h in flat], np.intp)
        rows = np.concatenate([h.rows for h in flat]).astype(np.intp, copy=False)
        h_start = np.cumsum(h_len) - h_len
        h_slot = np.repeat(np.arange(m), n_h)
        h_anc = np.array([h.path[-n] if n and len(h.path) >= n else -1 for h in flat], np.int64)
        # the pair of each row with its component's detection (one at most: one detection)
        det_slot = np.full(pairs.n_dets, -1, np.intp)
        has_det = slot_det >= 0
        det_slot[slot_det[has_det]] = np.flatnonzero(has_det)
        pair_slot = det_slot[pairs.det]
        mine = np.flatnonzero(pair_slot >= 0)
        row_pair = np.full(pairs.n_tracks, -1, np.intp)
        row_pair[pairs.track[mine]] = mine

        # every child: a parent's tracks all missed (and the detection false or new), or the
        # detection hits one of the parent's tracks in its gate (the others missed)
        half_miss = 0.5 * costs.miss
        with np.errstate(invalid="ignore"):
            misses = np.where(h_len > 0, half_miss * h_len, 0.0)
            false = np.where(has_det[h_slot], 0.5 * costs.false, 0.0)
        miss_score = (h_score - misses) - false
        e_h = np.repeat(np.arange(len(flat)), h_len)
        e_pair = row_pair[rows]
        got = e_pair >= 0
        e_h, e_pair = e_h[got], e_pair[got]
        e_len = h_len[e_h] - 1
        with np.errstate(invalid="ignore"):
            e_misses = np.where(e_len > 0, half_miss * e_len, 0.0)
        hit_score = (h_score[e_h] - e_misses) - 0.5 * hit[e_pair]
        c_h = np.concatenate([np.arange(len(flat)), e_h])
        c_pair = np.concatenate([np.full(len(flat), -1, np.intp), e_pair])
        c_score = np.concatenate([miss_score, hit_score])
        possible = np.flatnonzero(c_score > -math.inf)  # impossible children (P_D 1, beta 0)
        c_h, c_pair, c_score = c_h[possible], c_pair[possible], c_score[possible]
        c_slot = h_slot[c_h]
        # best first per slot; ties in the order the children are listed (parent, miss, pairs)
        order = np.lexsort((c_pair, c_h, -c_score, c_slot))
        c_h, c_pair, c_score, c_slot = c_h[order], c_pair[order], c_score[order], c_slot[order]
        if np.unique(c_slot).size < m:
            return None
        # the pruning of _component: the best child; then every child no less probable than
        # ratio times the best, of a parent with the best's ancestor N scans back, at most
        # ``children`` per parent and K per cluster (one when N = 0)
        first = np.flatnonzero(np.r_[True, c_slot[1:] != c_slot[:-1]])
        group = np.cumsum(np.r_[True, c_slot[1:] != c_slot[:-1]]) - 1
        keep = c_score >= (c_score[first] + self.options.log_ratio)[group]
        keep &= h_anc[c_h] == h_anc[c_h[first]][group]
        by_parent = np.lexsort((np.arange(c_h.size), c_h))
        parent_first = np.r_[True, c_h[by_parent][1:] != c_h[by_parent][:-1]]
        rank = np.empty(c_h.size, np.intp)
        run = np.arange(c_h.size) - np.maximum.accumulate(
            np.where(parent_first, np.arange(c_h.size), 0)
        )
        rank[by_parent] = run
        keep &= rank < self.options.children_per_parent
        cap = self.options.max_hypotheses if n else 1
        kept_before = np.cumsum(keep) - keep
        keep &= kept_before - (kept_before[first])[group] < cap
        keep[first] = True
        k_h, k_pair, k_score, k_slot = c_h[keep], c_pair[keep], c_score[keep], c_slot[keep]

        # the kept children's rows (their parents') and the detection of each (-1: missed)
        lengths = h_len[k_h]
        ends = np.cumsum(lengths)
        idx = np.repeat(h_start[k_h] - (ends - lengths), lengths) + np.arange(int(ends[-1]))
        c_rows = rows[idx]
        hit_row = np.full(n_kept := k_h.size, -1, np.intp)
        hit_det = np.full(n_kept, -1, np.intp)
        hits = np.flatnonzero(k_pair >= 0)
        hit_row[hits], hit_det[hits] = pairs.track[k_pair[hits]], pairs.det[k_pair[hits]]
        c_dets = np.where(c_rows == np.repeat(hit_row, lengths), np.repeat(hit_det, lengths), -1)
        if n:
            nodes = range(self._next_node, self._next_node + n_kept)
            paths = [
                (flat[h].path + (node,))[-n:] for h, node in zip(k_h.tolist(), nodes, strict=True)
            ]
        else:
            paths = [()] * n_kept
        self._next_node += n_kept

        # links: the cluster's, and those of this scan when its detection gates several targets
        several = np.zeros(m, bool)
        if mine.size:
            pair_ids, slot_of = ids[pairs.track[mine]], pair_slot[mine]
            last_id = np.full(m, -1, np.int64)
            last_id[slot_of] = pair_ids
            several[slot_of[pair_ids != last_id[slot_of]]] = True
        links: list[dict[tuple[int, int], int]] = []
        for j, c in enumerate(slot_cl.tolist()):
            cl_links = self.clusters[c].links
            if not has_det[j]:
                links.append(cl_links)
            elif several[j]:
                sel = mine[slot_of == j]
                links.append(self._links([c], ids[pairs.track[sel]], pairs.det[sel]))
            else:
                links.append(dict(cl_links))
        return _Batch(
            c_rows,
            c_dets.astype(np.intp),
            lengths,
            k_score.tolist(),
            paths,
            np.searchsorted(k_slot, np.arange(m)),
            np.bincount(k_slot, minlength=m),
            links,
        )

    def _links(
        self, cls: list[int], pair_ids: NDArray[np.int64], pair_dets: NDArray[np.intp]
    ) -> dict[tuple[int, int], int]:
        """The links of the merged clusters ``cls``, with those of this scan: the ids whose
        tracks gate one detection (``pair_ids``, ``pair_dets``: the component's pairs)."""
        out: dict[tuple[int, int], int] = {}
        for c in cls:
            out.update(self.clusters[c].links)
        ids = pair_ids.tolist()
        if len(set(ids)) > 1:
            by_det: dict[int, set[int]] = {}
            for d, i in zip(pair_dets.tolist(), ids, strict=True):
                by_det.setdefault(d, set()).add(i)
            for held in by_det.values():
                srt = sorted(held)
                for a, b in zip(srt, srt[1:], strict=False):
                    out[(a, b)] = self._scan + 1  # this scan (counted in apply)
        return out

    def _component(
        self,
        cls: list[int],
        dets: NDArray[np.intp],
        sel: NDArray[np.intp],
        pairs: ScanPairs,
        hit: NDArray[np.float64],
        costs: ScanCosts,
    ) -> tuple[list[Hypothesis], list[NDArray[np.intp]]] | None:
        """The kept children of the merged clusters ``cls`` that share the detections ``dets``
        (``sel``: their gated pairs). Returns the children (as hypotheses over the old pool
        rows, with their scores and paths) and the detection of each of their rows."""
        parents = self._merged(cls)
        k = self.options.children_per_parent
        source: _Children | None = None
        limit = self.options.max_cluster
        if dets.size > limit and math.isfinite(costs.miss) and math.isfinite(costs.false):
            n_rows = sum(len(h.rows) for h in parents)
            warnings.warn(
                f"mht: a cluster of {dets.size} detections (and {len(parents)} hypotheses over"
                f" {n_rows} track rows) is larger than max_cluster = {limit}: each hypothesis"
                " keeps only its best child in this scan (no k-best ranking)",
                ClusterSizeWarning,
                stacklevel=4,
            )
            source = _BestOnly(parents, dets, sel, pairs, hit, costs)
        elif dets.size == 0:
            source = _AllMissed(parents, costs)
        elif dets.size == 1 and ENUMERATE_SMALL:
            source = _OneDetection(parents, pairs.track[sel], hit[sel], costs)
        elif ENUMERATE_SMALL:
            if ENUMERATE_PYTHON and dets.size < 8 and costs.new == math.inf:
                source = _FewDetections.of(parents, dets, sel, pairs, hit, costs, k)
            else:
                source = _Enumerated.of(parents, dets, sel, pairs, hit, costs, k)
        if source is None:
            rows = np.unique(np.concatenate([h.rows for h in parents]))
            local_row = np.full(pairs.n_tracks, -1, np.intp)
            local_row[rows] = np.arange(rows.size)
            local_det = np.full(pairs.n_dets, -1, np.intp)
            local_det[dets] = np.arange(dets.size)
            sel = sel[local_row[pairs.track[sel]] >= 0]  # rows of merged products not kept
            pt, pd = local_row[pairs.track[sel]], local_det[pairs.det[sel]]
            h_local = np.full((dets.size, rows.size), np.inf)
            h_local[pd, pt] = hit[sel]
            local = ScanCosts(h_local, costs.false, costs.new, costs.miss, pt, pd)
            source = _Ranked(parents, local, local_row, rows, k)
        kept: list[tuple[float, Hypothesis, NDArray[np.intp]]] = []
        n = self.options.n_scan
        count = np.zeros(len(parents), np.intp)
        best_ancestor: int | None = None
        floor = -math.inf
        while len(kept) < self.options.max_hypotheses:
            child = source.pop()
            if child is None:
                break
            score, p, hit_row = child
            if count[p] >= k:
                continue
            parent = parents[p]
            ancestor = parent.path[-n] if n and len(parent.path) >= n else None
            if not kept:
                best_ancestor = ancestor
                floor = score + self.options.log_ratio
            elif score < floor:
                break
            elif ancestor != best_ancestor:
                continue  # N-scan pruning: its association N scans back is not the best's
            # the detection of each of the parent's rows (-1: missed)
            track_det: NDArray[np.intp]
            if source.direct:
                track_det = hit_row  # type: ignore[assignment]
            else:
                track_det = np.full(len(parent.rows), -1, np.intp)
                track_det[np.searchsorted(parent.rows, hit_row[0])] = dets[hit_row[1]]
            kept.append((score, parent, track_det))
            count[p] += 1
            if n == 0:
                break
            if count[p] < k:
                source.expand()
        if not kept:
            return None
        return self._keep(kept)

    def _keep(
        self, kept: list[tuple[float, Hypothesis, NDArray[np.intp]]]
    ) -> tuple[list[Hypothesis], list[NDArray[np.intp]]]:
        """Children as new hypotheses (scores, new path nodes) and their rows' detections."""
        n = self.options.n_scan
        hyps, track_dets = [], []
        for score, parent, td in kept:
            path = (parent.path + (self._next_node,))[-n:] if n else ()
            self._next_node += 1
            hyps.append(Hypothesis(parent.rows, score, path))
            track_dets.append(td)
        return hyps, track_dets

    def _merged(self, cls: list[int]) -> list[Hypothesis]:
        """The K most probable hypotheses of the union of the clusters ``cls`` (their products),
        best first; merged paths get new node ids, one per distinct tuple of ancestors."""
        hyps = self.clusters[cls[0]].hypotheses
        K = self.options.max_hypotheses
        for c in cls[1:]:
            other = self.clusters[c].hypotheses
            pairs = sorted(
                (
                    (a.log_score + b.log_score, i, j)
                    for i, a in enumerate(hyps)
                    for j, b in enumerate(other)
                ),
                key=lambda t: -t[0],
            )[:K]
            intern: dict[tuple[int, int], int] = {}
            merged = []
            for score, i, j in pairs:
                a, b = hyps[i], other[j]
                depth = max(len(a.path), len(b.path))
                pa = (0,) * (depth - len(a.path)) + a.path
                pb = (0,) * (depth - len(b.path)) + b.path
                path = []
                for x, y in zip(pa, pb, strict=True):
                    if (x, y) not in intern:
                        intern[(x, y)] = self._next_node
                        self._next_node += 1
                    path.append(intern[(x, y)])
                rows = np.sort(np.concatenate([a.rows, b.rows]))
                merged.append(Hypothesis(rows, score, tuple(path)))
            hyps = merged
        return hyps

    # -- after the lifecycle ----------------------------------------------------------------
    def apply(self, plan: ScanPlan, alive: NDArray[np.bool_], n_new: int) -> None:
        """Take the plan's clusters with the rows that survived the lifecycle (``alive`` over the
        plan's new pool), then split them as the module docstring says; ``n_new`` tracks
        confirmed in this scan follow the surviving rows and join as clusters of their own."""
        new_index = np.cumsum(alive) - 1
        n_alive = int(alive.sum())
        row_ids = plan.ids[alive]
        self._scan += 1
        oldest = self._scan - max(self.options.n_scan, 1)
        # clusters of one target whose hypotheses hold at most one row each (nearly all of a
        # sparse scan): their surviving row per hypothesis (-1: none) from one array operation
        n_hyp = [len(cl.hypotheses) for cl in plan.clusters]
        flat = [h for cl in plan.clusters for h in cl.hypotheses]
        h_len = np.array([h.rows.size for h in flat], np.intp)
        h_cluster = np.repeat(np.arange(len(plan.clusters)), n_hyp)
        rows = np.concatenate([h.rows for h in flat]) if flat else np.zeros(0, np.intp)
        r_cluster = np.repeat(h_cluster, h_len)
        id_min = np.full(len(plan.clusters), np.iinfo(np.int64).max, np.int64)
        id_max = np.full(len(plan.clusters), np.iinfo(np.int64).min, np.int64)
        np.minimum.at(id_min, r_cluster, plan.ids[rows])
        np.maximum.at(id_max, r_cluster, plan.ids[rows])
        long = np.zeros(len(plan.clusters), bool)
        long[h_cluster[h_len > 1]] = True
        one_target = (~long & (id_min == id_max)).tolist() if BATCH_SIMPLE else []
        single = np.full(len(flat), -1, np.intp)
        one = h_len == 1
        got = alive[rows[np.cumsum(h_len)[one] - 1]]
        single[np.flatnonzero(one)[got]] = new_index[rows[np.cumsum(h_len)[one] - 1][got]]
        # the first hypothesis of every distinct surviving row, per cluster (the more
        # probable: hypotheses are best first), in hypothesis order
        key = h_cluster * (n_alive + 2) + single + 1
        _, first_of = np.unique(key, return_index=True)
        distinct = np.sort(first_of)
        n_distinct = np.bincount(h_cluster[distinct], minlength=len(plan.clusters)).tolist()
        distinct_list = distinct.tolist()
        single_rows = single.tolist()
        new_rows = np.where(alive[rows], new_index[rows], -1).tolist()
        r_first = [0, *np.cumsum(h_len).tolist()]
        h_first = [0, *np.cumsum(n_hyp).tolist()]
        empty = np.zeros(0, np.intp)
        views = list(single.reshape(-1, 1))  # one-element row arrays, made in one call
        clusters: list[Cluster] = []
        d0 = 0
        for c, cl in enumerate(plan.clusters):
            d, d0 = d0, d0 + n_distinct[c]
            if c < len(one_target) and one_target[c]:
                if n_distinct[c] == 1:  # one row in every hypothesis (or none): settled
                    i = distinct_list[d]
                    r = single_rows[i]
                    if r >= 0:
                        clusters.append(Cluster([Hypothesis(np.array([r]), 0.0, ())]))
                    self._settled += flat[i].log_score
                    continue
                hyps = []
                for i in distinct_list[d:d0]:
                    h = flat[i]
                    hyps.append(
                        Hypothesis(views[i] if single_rows[i] >= 0 else empty, h.log_score, h.path)
                    )
                links = {k: v for k, v in cl.links.items() if v > oldest} if cl.links else {}
                clusters.append(Cluster(hyps, links))
                continue
            # the surviving rows of each hypothesis (sorted, as new_index is increasing), as
            # tuples of the rows' new indices from one array operation
            by_rows: dict[tuple[int, ...], Hypothesis] = {}
            for i in range(h_first[c], h_first[c] + n_hyp[c]):
                kept_rows = tuple(x for x in new_rows[r_first[i] : r_first[i + 1]] if x >= 0)
                if kept_rows not in by_rows:  # hypotheses are best first: keep the more probable
                    by_rows[kept_rows] = flat[i]
            # rows held by every hypothesis are independent of the rest: clusters of their own
            held = [set(r) for r in by_rows]
            common = sorted(held[0].intersection(*held[1:]))
            if common:
                clusters.extend(Cluster([Hypothesis(np.array([r]), 0.0, ())]) for r in common)
            hyps = [
                Hypothesis(
                    np.array([x for x in r if x not in common], np.intp), h.log_score, h.path
                )
                if common
                else Hypothesis(np.array(r, np.intp), h.log_score, h.path)
                for r, h in by_rows.items()
            ]
            if all(len(h.rows) == 0 for h in hyps):
                self._settled += hyps[0].log_score
                continue
            links = {k: v for k, v in cl.links.items() if v > oldest}
            clusters.extend(self._split(hyps, row_ids, links))
        clusters.extend(
            Cluster([Hypothesis(np.array([n_alive + i]), 0.0, ())]) for i in range(n_new)
        )
        self.clusters = clusters

    def _split(
        self,
        hyps: list[Hypothesis],
        row_ids: NDArray[np.int64],
        links: dict[tuple[int, int], int],
    ) -> list[Cluster]:
        """The cluster ``hyps`` split into the groups of targets that no link of the last N
        scans joins (N of N-scan pruning, at least 1).

        Older associations are the same in every hypothesis (N-scan pruning), so two such groups
        share no detection in any hypothesis that their products could use twice. Each group
        keeps the distinct projections of the hypotheses onto its tracks, each scored by the
        best hypothesis it comes from (max-marginal, relative to the best): the best hypothesis
        of every group is the projection of the best one, and the log score is kept.
        """
        ids = np.unique(row_ids[np.concatenate([h.rows for h in hyps])])
        if ids.size <= 1:
            return [Cluster(hyps, links)]
        index = {int(t): i for i, t in enumerate(ids.tolist())}
        u = [index[a] for a, b in links if a in index and b in index]
        v = [index[b] for a, b in links if a in index and b in index]
        group = component_labels(ids.size, np.array(u, np.intp), np.array(v, np.intp))
        n_groups = int(group.max()) + 1
        if n_groups == 1:
            return [Cluster(hyps, links)]
        best = hyps[0].log_score
        self._settled += best
        out = []
        # the group of every row of every hypothesis, once
        row_group = [group[np.searchsorted(ids, row_ids[h.rows])] for h in hyps]
        for g in range(n_groups):
            members = ids[group == g]
            proj: dict[bytes, Hypothesis] = {}
            for h, h_group in zip(hyps, row_group, strict=True):
                rows = h.rows[h_group == g]
                key = rows.tobytes()
                if key not in proj:
                    proj[key] = Hypothesis(rows, h.log_score - best, h.path)
            kept = list(proj.values())
            if all(len(h.rows) == 0 for h in kept):
                continue
            mine = set(members.tolist())
            out.append(Cluster(kept, {k: t for k, t in links.items() if k[0] in mine}))
        return out
