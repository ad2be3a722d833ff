"""Hypotheses of the confirmed tracks, managed per cluster (Reid; Cox & Hingorani).

A *cluster* is a set of confirmed targets whose tracks have shared a detection; it holds its own
ranked hypotheses, each a set of rows of the tracker's pool of distinct tracks (one row per
target and history: the same birth and the same detections since) and a log score. Independent
clusters never compete for one budget: the K of ``max_hypotheses`` applies per cluster, and a
cluster of one target with one detection in its gate costs what a single assignment costs.
Between scans the clusters are kept in flat form (:class:`~tracker.mht.table.ClusterTable`:
a few arrays, whatever the number of hypotheses); :attr:`ClusterHypotheses.clusters` is a
sequence view of them that makes a :class:`~tracker.mht.hypotheses.Cluster` when asked for.

One scan (:meth:`ClusterHypotheses.plan`):

1. The gated pairs of the pool rows and the scan's detections form a graph between clusters and
   detections (:mod:`tracker.mht.scan_graph`); its connected components say which clusters a
   detection joins. Clusters that share a detection merge: the merged cluster's hypotheses are
   the K most probable products of theirs (:mod:`tracker.mht.merge`).
2. Each component's parents (its cluster's hypotheses) spawn their children in order of
   probability, pruned while they are taken off one queue (:class:`tracker.mht.pruning.Pruning`):
   at most K per cluster, at most ``children`` per parent, none less probable than ``ratio``
   times the best, and N-scan pruning (a child whose ancestor N scans back is not the best
   child's is dropped, so associations older than N scans are those of the best hypothesis).
3. A cluster without a detection in any gate has one child per hypothesis: every track missed.

The components of at most one detection, nearly all of a sparse scan, take steps 2-3 together in
one batch of array operations (:mod:`tracker.mht.batch`: every track missed, or the detection
hits one track). The children of the larger components come by enumeration where each parent
has few label vectors, for all such components together in array operations
(:mod:`tracker.mht.listing`, pruned together by :func:`tracker.mht.pruning.kept_in_order`),
and from :mod:`tracker.mht.sources` otherwise: the lazy merge of
:mod:`tracker.mht.children`. A component with more detections than ``max_cluster`` is
not ranked: each parent gets its best child only (:func:`tracker.mht.sources.best_only`), with a
:class:`~tracker.errors.ClusterSizeWarning`. The plan of the scan, over a new pool of one row per
distinct (pool row, detection), is made from every component's kept children
(:mod:`tracker.mht.scan_plan`).

After the tracks are updated and the lifecycle has run (:meth:`ClusterHypotheses.apply`,
:mod:`tracker.mht.split`): deleted rows leave every hypothesis, hypotheses that became equal are
merged (the more probable kept), and clusters split:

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
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from tracker.arrays import take_rows
from tracker.association.assoll import neg2_log, pair_costs
from tracker.association.pairs import ScanPairs
from tracker.association.plan import ScanPlan
from tracker.association.strategy import FALSE_TRACK, AssociationParams
from tracker.errors import ClusterSizeWarning, NoHypothesisError
from tracker.mht.batch import SimpleSlots, simple_children
from tracker.mht.children import ScanCosts, ScanInput
from tracker.mht.hypotheses import (
    Cluster,
    Hypothesis,
    Links,
    ancestor,
    links_with,
    scan_link_keys,
)
from tracker.mht.kept import ComponentChildren, numbered
from tracker.mht.listing import ListedBatch, listed_children
from tracker.mht.merge_arrays import merged_tables
from tracker.mht.options import MhtOptions
from tracker.mht.pruning import SKIP, STOP, Pruning, kept_in_order
from tracker.mht.runs import ranges, sorted_unique
from tracker.mht.scan_graph import Grouped, ScanGraph, scan_graph
from tracker.mht.scan_plan import KeptChildren, scan_plan
from tracker.mht.sources import ChildSource, Component, RankedChildren, best_only
from tracker.mht.split import settle
from tracker.mht.table import ClusterTable, ClusterView, ancestors, path_array

__all__ = ["Cluster", "ClusterHypotheses", "Hypothesis"]


def _closed_form(
    comps: list[Component], s: ScanInput, k: int, parents: ClusterTable
) -> ListedBatch | None:
    """The children of the components ``comps`` (``parents``: theirs in flat form) with few
    label vectors per parent, listed in full (enumerated together,
    :func:`tracker.mht.listing.listed_children`; the others by the lazy merge); None for
    none."""
    return listed_children(comps, s, k, parents) if comps else None


def _batched(
    one: NDArray[np.intp], quiet: NDArray[np.intp]
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """The slots whose children the batch makes: those of the components of one detection
    (``one``) and of the clusters with no detection in any gate (``quiet``): all of them."""
    return one, quiet


def _empty_plan(n_dets: int) -> ScanPlan:
    """The plan of a scan without confirmed tracks: every detection unexplained."""
    empty = np.zeros(0, np.intp)
    return ScanPlan(empty, empty, np.full(n_dets, FALSE_TRACK, np.intp), [], np.zeros(0, bool))


def _no_hypothesis(pairs: ScanPairs, params: AssociationParams) -> NoHypothesisError:
    """The error of a scan in which some cluster has no possible child."""
    return NoHypothesisError(
        params.p_d >= 1.0,
        pairs.n_tracks,
        pairs.n_dets,
        "the confirmed tracks ({n} distinct tracks in all)",
    )


class ClusterHypotheses:
    """Per-cluster hypotheses of the confirmed tracks (the ``mht`` strategy, K > 1)."""

    def __init__(self, options: MhtOptions, log_det: bool = True, dim_term: bool = True) -> None:
        self.options = options
        self.log_det, self.dim_term = log_det, dim_term
        self._table = ClusterTable.empty()  # the clusters, in flat form
        self._next_node = 1
        self._settled = 0.0  # log score of clusters that have dissolved into single tracks
        self._scan = 0  # scans applied

    # -- inspection -------------------------------------------------------------------------
    @property
    def clusters(self) -> ClusterTable:
        """The clusters (a sequence of :class:`~tracker.mht.hypotheses.Cluster`, each made
        when asked for, from the flat form that is kept between scans)."""
        return self._table

    @clusters.setter
    def clusters(self, clusters: Sequence[Cluster]) -> None:
        self._table = ClusterTable.of(clusters)

    @property
    def log_score(self) -> float:
        """ln P of the best joint hypothesis of the confirmed tracks, summed over the scans."""
        return self._settled + math.fsum(self._table.scores[self._table.best].tolist())

    def best_rows(self, n_pool: int = 0) -> NDArray[np.intp]:
        """The pool rows of every cluster's best hypothesis (``n_pool`` is not needed)."""
        return self._table.best_rows()

    # -- one scan ---------------------------------------------------------------------------
    def plan(self, pairs: ScanPairs, params: AssociationParams, ids: NDArray[np.int64]) -> ScanPlan:
        """The children of every cluster for the gated ``pairs`` of the pool and the scan;
        ``ids`` are the track ids of the pool rows.

        Raises NoHypothesisError when some cluster has no possible child (P_D = 1 and a track
        without a detection of its own in its gate, or beta_FD = beta_NT = 0 and a detection
        that its cluster cannot explain).
        """
        if not len(self._table):
            return _empty_plan(pairs.n_dets)
        s = self._scan_input(pairs, params, ids)
        graph = scan_graph(self._table, pairs)
        members = graph.members()
        with_dets, quiet = graph.with_dets, graph.quiet
        # one slot per component with a detection in some gate (in component order), then one
        # per cluster with no detection in any gate (every track missed), in cluster order
        n_slots = with_dets.size + quiet.size
        one, q = _batched(np.flatnonzero(graph.dets_in[with_dets] == 1), np.arange(quiet.size))
        batch_slot = np.concatenate([one, with_dets.size + q])
        slots = self._simple_slots(graph, members, with_dets[one], quiet[q])
        got = simple_children(slots, s, self.options, self._next_node, self._scan + 1)
        if got is None:
            raise _no_hypothesis(pairs, params)
        batch, batch_links = got
        self._next_node += len(batch.scores)
        in_batch = np.zeros(n_slots, bool)
        in_batch[batch_slot] = True
        others = self._other_slots(graph, members, np.flatnonzero(~in_batch), s)
        if others is None:
            raise _no_hypothesis(pairs, params)
        other, other_slot, links = others
        for slot, cl_links in zip(batch_slot.tolist(), batch_links, strict=True):
            links[slot] = cl_links
        return scan_plan(batch, batch_slot, other, other_slot, links, s)

    def _scan_input(
        self, pairs: ScanPairs, params: AssociationParams, ids: NDArray[np.int64]
    ) -> ScanInput:
        """The scan's costs (-2 ln of the factors of eq_joint_association_probability): a
        detection that no confirmed track explains costs ``false``, none is new; with
        detection scores each pair's cost takes its detection's
        :meth:`~tracker.association.pairs.ScanPairs.unassigned_shift`."""
        costs = ScanCosts(
            hit=np.zeros((0, 0)),
            false=neg2_log(params.beta_fd + params.beta_nt),
            new=math.inf,
            miss=neg2_log(1.0 - params.p_d),
            pair_track=pairs.track,
            pair_det=pairs.det,
        )
        hit = pair_costs(pairs, params.p_d, self.log_det, self.dim_term)
        shift = pairs.unassigned_shift(params.beta_fd, params.beta_nt)
        if shift is not None:  # each detection's own density (tracker.lifecycle.confidence)
            hit = hit + shift[pairs.det]
        return ScanInput(pairs, hit, costs, ids)

    def _simple_slots(
        self, graph: ScanGraph, members: Grouped, comps: NDArray[np.intp], quiet: NDArray[np.intp]
    ) -> SimpleSlots:
        """The batch's slots: the components ``comps`` of one detection (their clusters
        merged), then the clusters ``quiet``."""
        table = self._table
        n_c = len(table)
        # per slot the cluster it takes (merged clusters: n_c + the merge's number)
        source = np.concatenate([graph.comp_cluster[comps], quiet]).astype(np.intp)
        merged: list[list[int]] = []
        cl_links = table.links
        links: list[tuple[Links, ...]] = [
            (lk,) for lk in map(cl_links.__getitem__, source.tolist())
        ]
        for i in np.flatnonzero(source < 0).tolist():
            nodes = members.of(int(comps[i]))
            cls = nodes[nodes < graph.n_clusters].tolist()
            source[i] = n_c + len(merged)
            merged.append(cls)
            links[i] = tuple(cl_links[c] for c in cls)
        if merged:
            extra, _, self._next_node = merged_tables(
                table, merged, self.options.max_hypotheses, self._next_node
            )
            table = ClusterTable.joined([table, extra])
        det = np.concatenate([graph.comp_det[comps], np.full(quiet.size, -1, np.intp)])
        return SimpleSlots(table.take(source), links, det)

    def _other_slots(
        self, graph: ScanGraph, members: Grouped, slots: NDArray[np.intp], s: ScanInput
    ) -> tuple[KeptChildren, NDArray[np.intp], list[Links | None]] | None:
        """The kept children of the ``slots`` outside the batch (slot ``i`` of them:
        ``slots[i]``) and every slot's links (theirs set); None when one of them has no
        possible child. Their merges are made first, slot by slot, their children then
        numbered as if each slot's followed its merges (:func:`tracker.mht.kept.numbered`)."""
        n_c = graph.n_clusters
        with_dets, quiet = graph.with_dets, graph.quiet
        n_w = with_dets.size
        pairs_by_comp = Grouped.by(graph.det_comp[s.pairs.det], graph.dets_in.size)
        p_order, p_start = pairs_by_comp.order, pairs_by_comp.starts.tolist()
        p_ids, p_dets = s.ids[s.pairs.track[p_order]], s.pairs.det[p_order]
        # a component's nodes: its clusters, then its detections (members are in node order)
        n_cl = np.bincount(graph.cluster_comp, minlength=graph.dets_in.size).tolist()
        nodes, start = members.order.tolist(), members.starts.tolist()
        det_nodes = members.order - n_c
        links: list[Links | None] = [None] * (n_w + quiet.size)
        cl_links = self._table.links
        # per slot the cluster whose hypotheses are its parents (merged: n_c + its number)
        source: list[int] = []
        merged: list[list[int]] = []
        merged_slot: list[int] = []
        dets_sel: list[tuple[NDArray[np.intp], NDArray[np.intp]]] = []
        no_dets = np.zeros(0, np.intp)
        # the keys that every slot's detections add to its links, for all slots at once
        comp_of = graph.det_comp[p_dets]  # of every pair, in component order
        need = np.zeros(graph.dets_in.size, bool)
        need[with_dets[slots[slots < n_w]]] = True
        sub = np.flatnonzero(need[comp_of])
        keys, k_start = scan_link_keys(comp_of[sub], p_ids[sub], p_dets[sub], need.size)
        next_scan = self._scan + 1
        for i, slot in enumerate(slots.tolist()):
            if slot < n_w:
                k = int(with_dets[slot])
                a, m, b = start[k], start[k] + n_cl[k], start[k + 1]
                cls = nodes[a:m]
                pa, pb = p_start[k], p_start[k + 1]
                if len(cls) == 1:
                    source.append(cls[0])
                else:
                    source.append(n_c + len(merged))
                    merged.append(cls)
                    merged_slot.append(i)
                dets_sel.append((det_nodes[m:b], p_order[pa:pb]))
                links[slot] = links_with(
                    [cl_links[c] for c in cls], keys[k_start[k] : k_start[k + 1]], next_scan
                )
            else:
                c = int(quiet[slot - with_dets.size])
                source.append(c)
                dets_sel.append((no_dets, no_dets))
                links[slot] = cl_links[c]
        # the merges, in slot order: the nodes each slot's took (none for one cluster)
        table = self._table
        took = np.zeros(slots.size, np.intp)
        node0 = self._next_node
        if merged:
            extra, first, self._next_node = merged_tables(
                table, merged, self.options.max_hypotheses, node0
            )
            took[merged_slot] = np.diff(np.r_[first, self._next_node])
            table = ClusterTable.joined([table, extra])
        merge_first = (node0 + np.r_[0, np.cumsum(took)]).tolist()
        parents = table.take(np.array(source, np.intp))
        comps = [Component(ClusterView(parents, i), d, sel) for i, (d, sel) in enumerate(dets_sel)]
        children = self._children(comps, s, parents)
        if children is None:
            return None
        kept, self._next_node = numbered(children, merge_first, self.options.n_scan)
        return kept, slots, links

    def _children(
        self, comps: list[Component], s: ScanInput, parents: ClusterTable
    ) -> ComponentChildren | None:
        """The kept children of the components ``comps`` (``parents``: their parents in flat
        form, one cluster per component): those enumerated together (:func:`_closed_form`)
        pruned together (:func:`~tracker.mht.pruning.kept_in_order`), the others one at a
        time from their sources; None when one has no possible child."""
        if not comps:
            return ComponentChildren.none()
        k = self.options.children_per_parent
        costs = s.costs
        capped = math.isfinite(costs.miss) and math.isfinite(costs.false)
        big = [capped and c.dets.size > self.options.max_cluster for c in comps]
        small = [i for i, b in enumerate(big) if not b]
        listed = _closed_form(
            [comps[i] for i in small], s, k, parents.take(np.array(small, np.intp))
        )
        parts = []
        alone = [i for i, b in enumerate(big) if b]
        if listed is not None:
            parts.append(self._listed_kept(listed, small))
            alone += [i for i, e in zip(small, listed.enumerated.tolist(), strict=True) if not e]
        else:
            alone += small
        for i in sorted(alone):
            got = self._component(comps[i], self._source(comps[i], s, big[i]), i)
            if got is None:
                return None
            parts.append(got)
        joined = ComponentChildren.joined(parts)
        if sorted_unique(joined.comp).size < len(comps):
            return None
        return joined

    def _listed_kept(self, listed: ListedBatch, index: list[int]) -> ComponentChildren:
        """The kept children of the enumerated components (``index``: their numbers)."""
        n = self.options.n_scan
        paths = listed.flat.paths
        anc = ancestors(paths, n)
        keep = kept_in_order(
            listed.comp, listed.parent, listed.score, anc[listed.parent], self.options
        )
        par = listed.parent[keep]
        lengths = listed.flat.n_rows[par]
        idx = ranges(listed.flat.row_start[par], lengths)
        return ComponentChildren(
            np.array(index, np.intp)[listed.comp[keep]],
            take_rows(paths, par),
            listed.score[keep],
            lengths,
            listed.flat.rows[idx],
            listed.track_dets(keep),
        )

    def _source(self, comp: Component, s: ScanInput, big: bool) -> ChildSource:
        """Where the children of a component that is not enumerated come from (module
        docstring): its parents' best only when it is ``big`` (more detections than
        ``max_cluster``), else the lazy merge."""
        if big:
            limit = self.options.max_cluster
            n_rows = sum(len(h.rows) for h in comp.parents)
            warnings.warn(
                f"mht: a cluster of {comp.dets.size} detections (and {len(comp.parents)}"
                f" hypotheses over {n_rows} track rows) is larger than max_cluster = {limit}:"
                " each hypothesis keeps only its best child in this scan (no k-best ranking)",
                ClusterSizeWarning,
                stacklevel=6,
            )
            return best_only(comp, s)
        return RankedChildren.of(comp, s, self.options.children_per_parent)

    def _component(self, comp: Component, source: ChildSource, i: int) -> ComponentChildren | None:
        """The kept children of the component ``comp`` (number ``i``), pruned as they come off
        its ``source``; None when it has none."""
        parents, dets = list(comp.parents), comp.dets
        pruning = Pruning(self.options)
        n = self.options.n_scan
        scores: list[float] = []
        kept: list[Hypothesis] = []
        track_dets: list[NDArray[np.intp]] = []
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
            scores.append(score)
            kept.append(parent)
            track_dets.append(np.asarray(source.track_det(child, parent, dets), np.intp))
            if pruning.wants_more(p):
                source.expand()
        if not kept:
            return None
        lengths = np.array([h.rows.size for h in kept], np.intp)
        return ComponentChildren(
            np.full(len(kept), i, np.intp),
            path_array([h.path for h in kept]),
            np.array(scores, np.float64),
            lengths,
            np.concatenate([h.rows for h in kept]).astype(np.intp, copy=False),
            np.concatenate(track_dets),
        )

    # -- after the lifecycle ----------------------------------------------------------------
    def apply(self, plan: ScanPlan, alive: NDArray[np.bool_], n_new: int) -> None:
        """Take the plan's clusters with the rows that survived the lifecycle (``alive`` over the
        plan's new pool), then split them (:func:`tracker.mht.split.settle`); ``n_new`` tracks
        confirmed in this scan join as clusters of their own."""
        self._scan += 1
        self._table, settled = settle(plan, alive, n_new, self.options.n_scan, self._scan)
        for log_score in settled:
            self._settled += log_score
