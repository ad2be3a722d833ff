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
take steps 2-3 together in one batch of array operations (:mod:`tracker.mht.batch`), which gives
what the one-component-at-a-time path gives, to the bit (tests/test_mht.py); both prune with
:class:`tracker.mht.pruning.Pruning`. A component's children come from :mod:`tracker.mht.sources`:
closed form for one detection, enumeration where each parent has few label vectors, the lazy
merge of :mod:`tracker.mht.children` otherwise. A component with more detections than
``max_cluster`` is not ranked: each parent gets its best child only
(:func:`tracker.mht.sources.best_only`), with a :class:`~tracker.errors.ClusterSizeWarning`.

After the tracks are updated and the lifecycle has run (:meth:`ClusterHypotheses.apply`,
:mod:`tracker.mht.split`):
deleted rows leave every hypothesis, hypotheses that became equal are merged (the more probable
kept), and clusters split:

* a row that every hypothesis of its cluster holds splits off as a cluster of its own (the
  hypotheses are then the product of that row and the rest, exactly);
* a cluster records *links*, the pairs of targets whose tracks gated one detection, with the
  scan; targets that no link of the last N scans joins (N of N-scan pruning, at least 1) form
  separate clusters. Their older associations are the same in every hypothesis, so no product
  of the groups' hypotheses uses a detection twice; each group keeps the distinct projections
  of the hypotheses, scored by the best hypothesis each comes from (max-marginal), so the best
  hypothesis and the log score are kept and the alternatives keep their order.

Tracks confirmed in this scan join as new clusters of one hypothesis.

Costs (-2 ln of the factors of eq_joint_association_probability, V_z = 1): d2_AssoLL for a hit,
-2 ln(1 - P_D) for a missed confirmed track, and -2 ln(beta_FD + beta_NT) for a detection that no
confirmed track explains: such a detection is a false detection or comes from a target not yet
confirmed, and the tentative tracks (:mod:`tracker.core`) decide which over several scans.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tracker.association.assoll import neg2_log, pair_costs
from tracker.association.pairs import ScanPairs
from tracker.association.plan import ScanPlan
from tracker.association.strategy import FALSE_TRACK, AssociationParams
from tracker.errors import ClusterSizeWarning
from tracker.lazy import connected_components, coo_matrix
from tracker.mht.batch import SimpleBatch, simple_children
from tracker.mht.children import ScanCosts, ScanInput
from tracker.mht.hypotheses import Cluster, Hypothesis, Links, ancestor, scan_links
from tracker.mht.options import MhtOptions
from tracker.mht.pruning import SKIP, STOP, Pruning
from tracker.mht.sources import (
    ChildSource,
    RankedChildren,
    all_missed,
    best_only,
    enumerated,
    one_detection,
)
from tracker.mht.split import settle

__all__ = ["Cluster", "ClusterHypotheses", "Hypothesis"]

Kept = tuple[list[Hypothesis], list[NDArray[np.intp]]]
"""A component's kept children: hypotheses over the old pool rows, and the detection of each
of their rows (-1: missed)."""


def _closed_form(
    parents: list[Hypothesis],
    dets: NDArray[np.intp],
    sel: NDArray[np.intp],
    s: ScanInput,
    k: int,
) -> ChildSource | None:
    """The children of a component of one detection in closed form, or of a few detections by
    enumeration; None when a parent has too many label vectors (then the lazy merge)."""
    if dets.size == 1:
        return one_detection(parents, sel, s)
    return enumerated(parents, dets, sel, s, k)


def _batched(
    one: NDArray[np.intp], quiet: NDArray[np.intp]
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """The simple slots made in one batch: those of one cluster and one detection (``one``) and
    the clusters with no detection in any gate (``quiet``): all of them."""
    return one, quiet


@dataclass(frozen=True)
class _Components:
    """The scan's graph of clusters and detections: per node its component (``cl_comp`` for
    the clusters, ``det_comp`` for the detections), per component its numbers of detections
    and clusters, and its one cluster and one detection (the last, where several)."""

    n_comp: int
    comp: NDArray[np.intp]
    cl_comp: NDArray[np.intp]
    det_comp: NDArray[np.intp]
    dets_in: NDArray[np.intp]
    clusters_in: NDArray[np.intp]
    comp_cluster: NDArray[np.intp]
    comp_det: NDArray[np.intp]

    @property
    def with_dets(self) -> NDArray[np.intp]:
        """The components with a detection in some gate, in order."""
        return np.unique(self.cl_comp[self.dets_in[self.cl_comp] > 0])

    @property
    def quiet(self) -> NDArray[np.intp]:
        """The clusters with no detection in any gate, in order."""
        return np.flatnonzero(self.dets_in[self.cl_comp] == 0)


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
        if not self.clusters:
            empty = np.zeros(0, np.intp)
            det_label = np.full(pairs.n_dets, FALSE_TRACK, np.intp)
            return ScanPlan(empty, empty, det_label, [], np.zeros(0, bool))
        costs = ScanCosts(
            hit=np.zeros((0, 0)),
            false=neg2_log(params.beta_fd + params.beta_nt),
            new=math.inf,
            miss=neg2_log(1.0 - params.p_d),
            pair_track=pairs.track,
            pair_det=pairs.det,
        )
        s = ScanInput(pairs, pair_costs(pairs, params.p_d, self.log_det, self.dim_term), costs, ids)
        comps = self._components(pairs)
        with_dets, quiet = comps.with_dets, comps.quiet
        # one slot per component with a detection in some gate (in component order), then one
        # per cluster with no detection in any gate (every track missed), in cluster order
        n_slots = with_dets.size + quiet.size
        one, q = _batched(
            np.flatnonzero((comps.clusters_in[with_dets] == 1) & (comps.dets_in[with_dets] == 1)),
            np.arange(quiet.size),
        )
        batch_slot = np.concatenate([one, with_dets.size + q])
        batch, self._next_node = simple_children(
            self.clusters,
            np.concatenate([comps.comp_cluster[with_dets[one]], quiet[q]]),
            np.concatenate([comps.comp_det[with_dets[one]], np.full(q.size, -1, np.intp)]),
            s,
            self.options,
            self._next_node,
            self._scan + 1,
        )
        if batch is None:
            return None
        in_batch = np.zeros(n_slots, bool)
        in_batch[batch_slot] = True
        got = self._other_slots(comps, np.flatnonzero(~in_batch), s)
        if got is None:
            return None
        general, links = got
        for slot, cl_links in zip(batch_slot.tolist(), batch.links, strict=True):
            links[slot] = cl_links
        return _scan_plan(batch, batch_slot, general, links, s)

    def _components(self, pairs: ScanPairs) -> _Components:
        n_c, n_d = len(self.clusters), pairs.n_dets
        row_cluster = np.full(pairs.n_tracks, -1, np.intp)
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
        comp_cluster = np.full(n_comp, -1, np.intp)
        comp_cluster[cl_comp] = np.arange(n_c)
        comp_det = np.full(n_comp, -1, np.intp)
        comp_det[det_comp] = np.arange(n_d)
        return _Components(
            n_comp,
            comp,
            cl_comp,
            det_comp,
            np.bincount(det_comp, minlength=n_comp),
            np.bincount(cl_comp, minlength=n_comp),
            comp_cluster,
            comp_det,
        )

    def _other_slots(
        self, comps: _Components, slots: NDArray[np.intp], s: ScanInput
    ) -> tuple[dict[int, Kept], list[Links | None]] | None:
        """The kept children and links of the ``slots`` outside the batch, one component at a
        time; None when one of them has no possible child."""
        n_c = len(self.clusters)
        with_dets, quiet = comps.with_dets, comps.quiet
        order = np.argsort(comps.comp, kind="stable")
        starts = np.searchsorted(comps.comp[order], np.arange(comps.n_comp + 1))
        pair_comp = comps.det_comp[s.pairs.det]
        pair_order = np.argsort(pair_comp, kind="stable")
        pair_starts = np.searchsorted(pair_comp[pair_order], np.arange(comps.n_comp + 1))
        general: dict[int, Kept] = {}
        links: list[Links | None] = [None] * (with_dets.size + quiet.size)
        for slot in slots.tolist():
            if slot < with_dets.size:
                k = int(with_dets[slot])
                members = order[starts[k] : starts[k + 1]]
                cls = members[members < n_c].tolist()
                dets = members[members >= n_c] - n_c
                sel = pair_order[pair_starts[k] : pair_starts[k + 1]]
                got = self._component(cls, dets, sel, s)
                links[slot] = scan_links(
                    [self.clusters[c].links for c in cls],
                    s.ids[s.pairs.track[sel]],
                    s.pairs.det[sel],
                    self._scan + 1,
                )
            else:
                c = int(quiet[slot - with_dets.size])
                no_dets = np.zeros(0, np.intp)
                got = self._component([c], no_dets, no_dets, s)
                links[slot] = self.clusters[c].links
            if got is None:
                return None
            general[slot] = got
        return general, links

    def _source(
        self,
        parents: list[Hypothesis],
        dets: NDArray[np.intp],
        sel: NDArray[np.intp],
        s: ScanInput,
    ) -> ChildSource:
        """Where the children of a component come from (module docstring)."""
        k = self.options.children_per_parent
        limit = self.options.max_cluster
        costs = s.costs
        if dets.size > limit and math.isfinite(costs.miss) and math.isfinite(costs.false):
            n_rows = sum(len(h.rows) for h in parents)
            warnings.warn(
                f"mht: a cluster of {dets.size} detections (and {len(parents)} hypotheses over"
                f" {n_rows} track rows) is larger than max_cluster = {limit}: each hypothesis"
                " keeps only its best child in this scan (no k-best ranking)",
                ClusterSizeWarning,
                stacklevel=6,
            )
            return best_only(parents, dets, sel, s)
        if dets.size == 0:
            return all_missed(parents, costs)
        source = _closed_form(parents, dets, sel, s, k)
        if source is None:
            source = RankedChildren.of(parents, dets, sel, s, k)
        return source

    def _component(
        self, cls: list[int], dets: NDArray[np.intp], sel: NDArray[np.intp], s: ScanInput
    ) -> Kept | None:
        """The kept children of the merged clusters ``cls`` that share the detections ``dets``
        (``sel``: their gated pairs), pruned as they come off their source."""
        parents = self._merged(cls)
        source = self._source(parents, dets, sel, s)
        pruning = Pruning(self.options)
        n = self.options.n_scan
        kept: list[tuple[float, Hypothesis, NDArray[np.intp]]] = []
        while not pruning.full:
            child = source.pop()
            if child is None:
                break
            score, p, _ = child
            parent = parents[p]
            verdict = pruning.offer(score, p, ancestor(parent.path, n))
            if verdict == STOP:
                break
            if verdict == SKIP:
                continue
            kept.append((score, parent, source.track_det(child, parent, dets)))  # type: ignore[arg-type]
            if pruning.wants_more(p):
                source.expand()
        if not kept:
            return None
        return self._keep(kept)

    def _keep(self, kept: list[tuple[float, Hypothesis, NDArray[np.intp]]]) -> Kept:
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
        plan's new pool), then split them (:func:`tracker.mht.split.settle`); ``n_new`` tracks
        confirmed in this scan join as clusters of their own."""
        self._scan += 1
        self.clusters, settled = settle(plan, alive, n_new, self.options.n_scan, self._scan)
        for log_score in settled:
            self._settled += log_score


def _scan_plan(
    batch: SimpleBatch,
    batch_slot: NDArray[np.intp],
    general: dict[int, Kept],
    links: list[Links | None],
    s: ScanInput,
) -> ScanPlan:
    """The plan of the scan: every slot's kept children (the batch's, then the others') over
    the new pool, one row per distinct (pool row, detection), and the best child's labels."""
    n_slots = len(links)
    ch_rows, ch_dets, ch_len = [batch.rows], [batch.dets], [batch.lengths]
    scores: list[float] = batch.scores
    paths: list[tuple[int, ...]] = batch.paths
    slot_first = np.zeros(n_slots + 1, np.intp)  # children of slot s, from the batch ...
    slot_count = np.zeros(n_slots, np.intp)
    slot_first[batch_slot] = batch.first
    slot_count[batch_slot] = batch.count
    n_child = len(batch.scores)
    for slot, (hyps, track_dets) in general.items():  # ... or after it
        slot_first[slot], slot_count[slot] = n_child, len(hyps)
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
    base = s.pairs.n_dets + 1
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
    det_label = np.full(s.pairs.n_dets, FALSE_TRACK, np.intp)
    det_label[det[hit_rows]] = hit_rows
    ends = np.cumsum(lengths).tolist()
    views = list(new_rows.reshape(-1, 1))  # one-element row arrays, made in one call
    per_child = [
        views[a] if b - a == 1 else new_rows[a:b]
        for a, b in zip([0, *ends[:-1]], ends, strict=True)
    ]
    new_clusters = []
    for slot in range(n_slots):
        a = int(slot_first[slot])
        b = a + int(slot_count[slot])
        new_clusters.append(
            Cluster(
                [Hypothesis(per_child[i], scores[i], paths[i]) for i in range(a, b)],
                links[slot],  # type: ignore[arg-type]
            )
        )
    src = src.astype(np.intp)
    return ScanPlan(src, det.astype(np.intp), det_label, new_clusters, best, s.ids[src])
