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

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from tracker.association.assoll import AssoLLEntries, neg2_log, pair_costs
from tracker.association.graph import component_labels
from tracker.association.pairs import ScanPairs
from tracker.association.plan import ScanPlan
from tracker.association.strategy import FALSE_TRACK, AssociationParams
from tracker.lazy import connected_components, coo_matrix
from tracker.mht.children import (
    ChildQueue,
    FactoredChildren,
    ScanCosts,
    enumerated_hypotheses,
    factor_children,
)
from tracker.mht.options import MhtOptions


@dataclass(frozen=True)
class Hypothesis:
    """One hypothesis of a cluster: its pool rows (sorted), its log score (the sum over scans of
    ln P of its association events), and the node ids of its last N ancestors (``path[-1]`` is
    itself) for N-scan pruning."""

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

Child = tuple[float, int, tuple[NDArray[np.intp], NDArray[np.intp]]]
"""A child: (log score, parent index, (pool rows hit, local indices of their detections))."""


class _Children:
    """Children of a component's parents, in non-increasing log score."""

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
        for c, cl in enumerate(self.clusters):
            row_cluster[cl.rows] = c
        pc = row_cluster[pairs.track]
        graph = coo_matrix((np.ones(pairs.size), (pc, n_c + pairs.det)), shape=(n_c + n_d,) * 2)
        _, comp = connected_components(graph, directed=False)
        cl_comp, det_comp = comp[:n_c], comp[n_c:]

        children: list[tuple[list[Hypothesis], list[NDArray[np.intp]]]] = []
        links: list[dict[tuple[int, int], int]] = []
        # clusters with a detection in some gate: their components, one at a time
        order = np.argsort(comp, kind="stable")
        starts = np.searchsorted(comp[order], np.arange(comp.max() + 2 if comp.size else 1))
        pair_comp = det_comp[pairs.det]
        pair_order = np.argsort(pair_comp, kind="stable")
        pair_starts = np.searchsorted(pair_comp[pair_order], np.arange(int(comp.max()) + 2))
        for k in np.unique(cl_comp[np.isin(cl_comp, det_comp)]).tolist():
            members = order[starts[k] : starts[k + 1]]
            cls = members[members < n_c].tolist()
            dets = members[members >= n_c] - n_c
            sel = pair_order[pair_starts[k] : pair_starts[k + 1]]
            got = self._component(cls, dets, sel, pairs, hit, costs)
            if got is None:
                return None
            children.append(got)
            links.append(self._links(cls, ids[pairs.track[sel]], pairs.det[sel]))
        # clusters with no detection in any gate: every track missed
        quiet = np.flatnonzero(~np.isin(cl_comp, det_comp)).tolist()
        no_dets = np.zeros(0, np.intp)
        for c in quiet:
            got = self._component([c], no_dets, no_dets, pairs, hit, costs)
            if got is None:
                return None
            children.append(got)
            links.append(self.clusters[c].links)

        # the new pool: one row per distinct (pool row, detection)
        base = n_d + 1
        keys_per_child = []
        for hyps, track_dets in children:
            for h, td in zip(hyps, track_dets, strict=True):
                keys_per_child.append(h.rows * base + td + 1)
        keys = np.unique(np.concatenate(keys_per_child)) if keys_per_child else np.zeros(0, np.intp)
        src, det = keys // base, keys % base - 1
        new_clusters = []
        child_keys = iter(keys_per_child)
        for (hyps, _), cl_links in zip(children, links, strict=True):
            out = []
            for h in hyps:
                rows = np.searchsorted(keys, next(child_keys))
                out.append(Hypothesis(np.sort(rows), h.log_score, h.path))
            new_clusters.append(Cluster(out, cl_links))
        best = np.zeros(len(keys), bool)
        for cl in new_clusters:
            rows = cl.hypotheses[0].rows
            best[rows] = True
            hit_rows = rows[det[rows] >= 0]
            det_label[det[hit_rows]] = hit_rows
        src = src.astype(np.intp)
        return ScanPlan(src, det.astype(np.intp), det_label, new_clusters, best, ids[src])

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
        if dets.size == 0:
            source = _AllMissed(parents, costs)
        elif dets.size == 1 and ENUMERATE_SMALL:
            source = _OneDetection(parents, pairs.track[sel], hit[sel], costs)
        elif ENUMERATE_SMALL:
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
        clusters: list[Cluster] = []
        for cl in plan.clusters:
            seen: dict[bytes, Hypothesis] = {}
            for h in cl.hypotheses:
                rows = new_index[h.rows[alive[h.rows]]]
                key = rows.tobytes()
                if key not in seen:  # the hypotheses are best first: keep the more probable
                    seen[key] = Hypothesis(rows, h.log_score, h.path)
            hyps = list(seen.values())
            # rows held by every hypothesis are independent of the rest: clusters of their own
            all_rows = np.concatenate([h.rows for h in hyps])
            uniq, counts = np.unique(all_rows, return_counts=True)
            common = uniq[counts == len(hyps)]
            if common.size:
                clusters.extend(Cluster([Hypothesis(np.array([r]), 0.0, ())]) for r in common)
                hyps = [Hypothesis(np.setdiff1d(h.rows, common), h.log_score, h.path) for h in hyps]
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
        for g in range(n_groups):
            members = ids[group == g]
            proj: dict[bytes, Hypothesis] = {}
            for h in hyps:
                rows = h.rows[np.isin(row_ids[h.rows], members)]
                key = rows.tobytes()
                if key not in proj:
                    proj[key] = Hypothesis(rows, h.log_score - best, h.path)
            kept = list(proj.values())
            if all(len(h.rows) == 0 for h in kept):
                continue
            mine = set(members.tolist())
            out.append(Cluster(kept, {k: t for k, t in links.items() if k[0] in mine}))
        return out
