"""The clusters after the lifecycle (:meth:`tracker.mht.clusters.ClusterHypotheses.apply`):
deleted rows leave every hypothesis, hypotheses that became equal merge (the more probable
kept), and clusters split: a row that every hypothesis holds becomes a cluster of its own, and
targets that no link of the last N scans joins become separate clusters."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from tracker.arrays import take_rows
from tracker.association.graph import component_labels
from tracker.association.plan import ScanPlan
from tracker.mht.hypotheses import Cluster, Hypothesis, Links
from tracker.mht.runs import sorted_unique
from tracker.mht.settle_arrays import linked, settled_arrays
from tracker.mht.table import ClusterTable, path_tuples


@dataclass(frozen=True)
class _Survivors:
    """The plan's hypotheses flattened (their log ``scores`` and ``paths``; per cluster
    ``n_hyp``, first ``h_first``), their rows' new indices (``new_rows``, -1: deleted; per
    hypothesis from ``r_first``), the single surviving row of a one-row hypothesis
    (``single``, -1: none), per cluster the first hypothesis of every distinct surviving row
    (``distinct``, ``n_distinct``) and whether it is of one target (``one_target``)."""

    scores: list[float]
    paths: NDArray[np.int64]
    n_hyp: list[int]
    h_first: list[int]
    r_first: list[int]
    new_rows: list[int]
    single: NDArray[np.intp]
    distinct: NDArray[np.intp]
    n_distinct: NDArray[np.intp]
    one_target: NDArray[np.bool_]


def one_target_clusters(
    n_clusters: int, h_cluster: NDArray, h_len: NDArray, rows: NDArray, ids: NDArray
) -> NDArray[np.bool_]:
    """Per cluster: one target whose hypotheses hold at most one row each (nearly all of a
    sparse scan), settled or kept from one array operation."""
    id_min = np.full(n_clusters, np.iinfo(np.int64).max, np.int64)
    id_max = np.full(n_clusters, np.iinfo(np.int64).min, np.int64)
    r_cluster = np.repeat(h_cluster, h_len)
    np.minimum.at(id_min, r_cluster, ids[rows])
    np.maximum.at(id_max, r_cluster, ids[rows])
    long = np.zeros(n_clusters, bool)
    long[h_cluster[h_len > 1]] = True
    return ~long & (id_min == id_max)


def _survivors(pc: ClusterTable, ids: NDArray[np.int64], alive: NDArray[np.bool_]) -> _Survivors:
    """The survivors of the plan's clusters ``pc`` (``ids``: the track ids of the new pool)."""
    new_index = np.cumsum(alive) - 1
    n_alive = int(alive.sum())
    n_c = len(pc)
    h_len = pc.lengths
    h_cluster = pc.hyp_cluster()
    rows = pc.rows
    one_target = np.asarray(one_target_clusters(n_c, h_cluster, h_len, rows, ids), bool)
    single = np.full(h_len.size, -1, np.intp)
    one = h_len == 1
    last = rows[pc.r_first[1:][one] - 1]
    got = alive[last]
    single[np.flatnonzero(one)[got]] = new_index[last[got]]
    # the first hypothesis of every distinct surviving row, per cluster (the more probable:
    # hypotheses are best first), in hypothesis order
    key = h_cluster * (n_alive + 2) + single + 1
    _, first_of = np.unique(key, return_index=True)
    distinct = np.sort(first_of)
    return _Survivors(
        pc.scores.tolist(),
        pc.paths,
        pc.n_hyp.tolist(),
        pc.h_first.tolist(),
        pc.r_first.tolist(),
        [],
        single,
        distinct,
        np.bincount(h_cluster[distinct], minlength=n_c),
        one_target,
    )


def _one_target(sv: _Survivors, links: list[Links], oldest: int) -> tuple[ClusterTable, NDArray]:
    """The clusters of the one-target clusters: per cluster (in order) whose hypotheses all
    hold the same surviving row or none (settled), its row as a cluster of its own if it has
    one; per cluster with several distinct hypotheses, them (rows: the surviving row or none)
    with its links of the last N scans. Returns them and, per cluster made, its cluster."""
    n_d = sv.n_distinct
    d_cluster = np.repeat(np.arange(n_d.size), n_d)
    one_d = sv.one_target[d_cluster]
    several = one_d & (n_d[d_cluster] > 1)
    lone = one_d & (n_d[d_cluster] == 1)
    sel = several | (lone & (sv.single[sv.distinct] >= 0))
    index, is_lone, h_cl = sv.distinct[sel], lone[sel], d_cluster[sel]
    single = sv.single[index]
    has_row = single >= 0
    scores = np.where(is_lone, 0.0, np.asarray(sv.scores, np.float64)[index])
    out_paths = np.where(is_lone[:, None], -1, take_rows(sv.paths, index))
    made = sorted_unique(h_cl)
    n_hyp = np.bincount(h_cl, minlength=n_d.size)[made]
    out_links = [
        {} if n == 1 or not links[c] else {k: v for k, v in links[c].items() if v > oldest}
        for c, n in zip(made.tolist(), n_d[made].tolist(), strict=True)
    ]
    table = ClusterTable(
        single[has_row], has_row.astype(np.intp), n_hyp, scores, out_paths, out_links
    )
    return table, made


def _settled_one_target(sv: _Survivors) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
    """The one-target clusters that are settled (every hypothesis holds the same surviving row
    or none) and the log score of each (its best hypothesis's)."""
    lone = np.flatnonzero(sv.one_target & (sv.n_distinct == 1))
    d_first = np.cumsum(sv.n_distinct) - sv.n_distinct
    return lone, np.asarray(sv.scores, np.float64)[sv.distinct[d_first[lone]]]


#: Whether a row's new index marks a surviving row (>= 0; -1: deleted).
_SURVIVED = (-1).__lt__


def _general(
    sv: _Survivors,
    c: int,
    links: Links,
    oldest: int,
    row_ids: NDArray[np.int64],
    settled: list[float],
) -> list[Cluster]:
    """Cluster ``c``'s surviving hypotheses, distinct, with its common rows split off and its
    unlinked groups split apart."""
    by_rows: dict[tuple[int, ...], int] = {}
    new_rows, r_first = sv.new_rows, sv.r_first
    for i in range(sv.h_first[c], sv.h_first[c] + sv.n_hyp[c]):
        kept_rows = tuple(filter(_SURVIVED, new_rows[r_first[i] : r_first[i + 1]]))
        if kept_rows not in by_rows:  # hypotheses are best first: keep the more probable
            by_rows[kept_rows] = i
    # rows held by every hypothesis are independent of the rest: clusters of their own
    held = [set(r) for r in by_rows]
    common = sorted(held[0].intersection(*held[1:]))
    in_common = set(common)
    out = [Cluster([Hypothesis(np.array([r]), 0.0, ())]) for r in common]
    scores = sv.scores
    h0 = sv.h_first[c]
    paths = path_tuples(sv.paths[h0 : h0 + sv.n_hyp[c]])
    hyps = [
        Hypothesis(
            np.array([x for x in r if x not in in_common], np.intp), scores[i], paths[i - h0]
        )
        if common
        else Hypothesis(np.array(r, np.intp), scores[i], paths[i - h0])
        for r, i in by_rows.items()
    ]
    if all(len(h.rows) == 0 for h in hyps):
        settled.append(hyps[0].log_score)
        return out
    kept_links = {k: v for k, v in links.items() if v > oldest}
    return out + split_unlinked(hyps, row_ids, kept_links, settled)


def settle(
    plan: ScanPlan, alive: NDArray[np.bool_], n_new: int, n_scan: int, scan: int
) -> tuple[ClusterTable, list[float]]:
    """The plan's clusters with the rows that survived the lifecycle (``alive`` over the plan's
    new pool), split; ``n_new`` tracks confirmed in this scan follow the surviving rows and
    join as clusters of their own. Returns the clusters and the log scores of the clusters
    that dissolved into single tracks, in order."""
    n_alive = int(alive.sum())
    row_ids = plan.ids[alive]
    oldest = scan - max(n_scan, 1)
    pc = ClusterTable.of(plan.clusters)
    sv = _survivors(pc, plan.ids, alive)
    # one target: settled when every hypothesis holds the same row or none (its one row, if
    # any, a cluster of its own), else its distinct hypotheses; the others by _general
    one, one_made = _one_target(sv, pc.links, oldest)
    lone, lone_scores = _settled_one_target(sv)
    # the others with array operations, where they fit (tracker.mht.settle_arrays)
    arr = settled_arrays(pc, np.flatnonzero(~sv.one_target), alive, row_ids, oldest)
    if arr.left.size:
        new_index = np.cumsum(alive) - 1
        rows = pc.rows
        sv = replace(sv, new_rows=np.where(alive[rows], new_index[rows], -1).tolist())
    general: list[Cluster] = []
    general_made: list[int] = []
    settled: list[float] = []
    settled_at: list[int] = []
    for c in arr.left.tolist():
        n_settled = len(settled)
        got = _general(sv, c, pc.links[c], oldest, row_ids, settled)
        general.extend(got)
        general_made.extend([c] * len(got))
        settled_at.extend([c] * (len(settled) - n_settled))
    new = np.arange(n_alive, n_alive + n_new, dtype=np.intp)
    ones = np.ones(n_new, np.intp)
    tables = [
        one,
        arr.table,
        ClusterTable.of(general),
        ClusterTable(
            new, ones, ones, np.zeros(n_new), np.zeros((n_new, 0), np.int64), [{} for _ in new]
        ),
    ]
    made = np.concatenate(
        [
            one_made,
            arr.made,
            np.array(general_made, np.intp),
            np.full(n_new, len(pc), np.intp),
        ]
    )
    clusters = ClusterTable.joined(tables).take(np.argsort(made, kind="stable"))
    at = np.concatenate([lone, arr.settled_at, np.array(settled_at, np.intp)])
    values = np.concatenate([lone_scores, arr.settled, np.array(settled, np.float64)])
    return clusters, values[np.argsort(at, kind="stable")].tolist()


def split_unlinked(
    hyps: list[Hypothesis], row_ids: NDArray[np.int64], links: Links, settled: list[float]
) -> list[Cluster]:
    """The cluster ``hyps`` split into the groups of targets that no link of the last N
    scans joins (N of N-scan pruning, at least 1).

    Older associations are the same in every hypothesis (N-scan pruning), so two such groups
    share no detection in any hypothesis that their products could use twice. Each group
    keeps the distinct projections of the hypotheses onto its tracks, each scored by the
    best hypothesis it comes from (max-marginal, relative to the best): the best hypothesis
    of every group is the projection of the best one, and the log score is kept (the best's
    goes to ``settled``).
    """
    held = set(row_ids[np.concatenate([h.rows for h in hyps])].tolist())
    if len(held) <= 1 or linked(held, links):
        return [Cluster(hyps, links)]
    ids = np.array(sorted(held), np.int64)
    index = {int(t): i for i, t in enumerate(ids.tolist())}
    u = [index[a] for a, b in links if a in index and b in index]
    v = [index[b] for a, b in links if a in index and b in index]
    group = component_labels(ids.size, np.array(u, np.intp), np.array(v, np.intp))
    n_groups = int(group.max()) + 1
    if n_groups == 1:
        return [Cluster(hyps, links)]
    best = hyps[0].log_score
    settled.append(best)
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
