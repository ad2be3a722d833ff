"""The best assignment of a scan, solved per connected component of its gating graph.

The single-hypothesis strategies minimise, over assignments that give each detection at most one
track and each track at most one detection,

    sum over assigned pairs of cost(j, i) + sum over unassigned detections of unassigned(j)

(an unassigned track costs 0: the miss cost is already subtracted from the pair costs where it
matters, as in the truncated association-LL matrix). Pairs outside the gate are forbidden, so
the problem falls apart into the connected components of the graph whose edges are the gated
pairs, and the optimum is the union of the components' optima. A star (a component of one
detection or of one track) is decided in closed form (its pair that saves most against leaving
its detection unassigned, if one saves), vectorised over all of them; each wider component
(:func:`tracker.components.edge_groups`) is one small dense problem
(scipy.optimize.linear_sum_assignment), and a component of more than
``DENSE_COMPONENT_MAX`` detections a sparse one (scipy's min_weight_full_bipartite_matching on
its pairs). No N_D x N_T array is formed: at 10,000 targets the scan's dense matrix would have
2 x 10^8 entries, its components have a few each.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from tracker.association.graph import component_labels
from tracker.components import EdgeGroup, edge_group, edge_groups
from tracker.lazy import (
    csr_matrix,
    linear_sum_assignment,
    min_weight_full_bipartite_matching,
)

#: Components with more detections than this are solved by the sparse solver
#: (:func:`sparse_best_assignment`) instead of a dense nd x (nt + nd) matrix: a scan of 5,000
#: detections against 5,000 tracks whose gates overlap is one component of 25 million entries.
DENSE_COMPONENT_MAX = 200

#: Up to this many allowed pairs (fewer than :data:`DENSE_COMPONENT_MAX`), the components' optima
#: are found with a loop in Python scalars (:func:`_few_pairs_optimum`): numpy's cost per call,
#: not the work, decides the time of a scan of a few tracks and detections.
FEW_PAIRS = 32


def assign_by_component(
    n_dets: int,
    n_tracks: int,
    det: NDArray[np.intp],
    track: NDArray[np.intp],
    cost: NDArray[np.float64],
    unassigned: NDArray[np.float64],
) -> tuple[NDArray[np.intp], float]:
    """The optimal assignment: for each detection its track, or -1 (unassigned), and its cost.

    ``det``, ``track``, ``cost`` (M,) are the allowed pairs (an infinite cost is not allowed);
    ``unassigned`` (N_D,) the finite cost of leaving each detection unassigned.
    """
    out, edge = assigned_pairs_by_component(n_dets, n_tracks, det, track, cost, unassigned)
    hit = edge >= 0
    total = float(np.sum(cost[edge[hit]])) + float(np.sum(unassigned[~hit]))
    return out, total


def assigned_pairs_by_component(
    n_dets: int,
    n_tracks: int,
    det: NDArray[np.intp],
    track: NDArray[np.intp],
    cost: NDArray[np.float64],
    unassigned: NDArray[np.float64],
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """:func:`assign_by_component`'s optimum as (track of each detection or -1, the index in
    ``det``/``track``/``cost`` of each detection's assigned pair or -1)."""
    if cost.size <= FEW_PAIRS:
        return _few_pairs_assigned(n_dets, n_tracks, det, track, cost, unassigned)
    out = np.full(n_dets, -1, np.intp)
    edge_of = np.full(n_dets, -1, np.intp)
    finite = np.isfinite(cost)
    if finite.all():
        ok = np.arange(cost.size)
    else:
        ok = finite.nonzero()[0]
        det, track, cost = det[ok], track[ok], cost[ok]
    if ok.size == 0:
        return out, edge_of
    optimum = _few_pairs_optimum if ok.size <= FEW_PAIRS else _components_optimum
    take = optimum(n_dets, n_tracks, det, track, cost, unassigned)
    out[det[take]] = track[take]
    edge_of[det[take]] = ok[take]
    return out, edge_of


def _components_optimum(
    n_dets: int,
    n_tracks: int,
    det: NDArray[np.intp],
    track: NDArray[np.intp],
    cost: NDArray[np.float64],
    unassigned: NDArray[np.float64],
) -> NDArray[np.intp]:
    """The pairs of the optimum (indices into ``det``, ``track``, ``cost``, every pair
    allowed), component by component: the stars at once, the wider components one problem
    each."""
    labels = component_labels(n_dets + n_tracks, det, n_dets + track)
    comp = labels[det]
    n_comp = int(labels.max()) + 1
    # a star (one detection, or one track, with its pairs; one pair is the smallest): its
    # assignments are "no pair" and each pair alone, so the optimum is the pair that saves most
    # against leaving its detection unassigned, if any saves
    width = np.minimum(
        np.bincount(labels[:n_dets], minlength=n_comp),
        np.bincount(labels[n_dets:], minlength=n_comp),
    )
    star = width[comp] == 1
    picked = [star_optimum(comp, cost - unassigned[det], n_comp, star)]
    # wider components: one small dense problem each, a sparse one above DENSE_COMPONENT_MAX
    for group in edge_groups(comp, (~star).nonzero()[0], det, track):
        if group.left.size > DENSE_COMPONENT_MAX:
            picked.append(_sparse_component_optimum(group, cost, unassigned))
        else:
            picked.append(_dense_component_optimum(group, cost, unassigned))
    return np.concatenate(picked)


def _few_pairs_optimum(
    n_dets: int,
    n_tracks: int,
    det: NDArray[np.intp],
    track: NDArray[np.intp],
    cost: NDArray[np.float64],
    unassigned: NDArray[np.float64],
) -> NDArray[np.intp]:
    """:func:`_components_optimum` of at most :data:`FEW_PAIRS` pairs, with its loop over the
    components in Python scalars: the same components, a star's pair the same (the first of
    least gain, if below 0) and every wider component the same dense problem, so the same
    pairs; a scan's handful of pairs costs less this way than in the numpy calls over all
    components."""
    gain = (cost - unassigned[det]).tolist()
    dets, tracks = det.tolist(), track.tolist()
    if len(set(dets)) == len(dets) and len(set(tracks)) == len(tracks):
        # no detection or track in two pairs: every pair is a component of its own, a star
        # whose optimum is the pair if it saves against its detection left unassigned
        return np.array([e for e, g in enumerate(gain) if g < 0.0], np.intp)
    picked: list[int] = []
    for edges in _pair_components(n_dets, dets, tracks):
        if len({dets[e] for e in edges}) == 1 or len({tracks[e] for e in edges}) == 1:
            best, take = 0.0, -1  # a star (star_optimum)
            for e in edges:
                if gain[e] < best:
                    best, take = gain[e], e
            if take >= 0:
                picked.append(take)
        else:
            group = edge_group(np.array(edges, np.intp), det, track)
            picked.extend(_dense_component_optimum(group, cost, unassigned).tolist())
    return np.array(picked, np.intp)


def _few_pairs_assigned(
    n_dets: int,
    n_tracks: int,
    det: NDArray[np.intp],
    track: NDArray[np.intp],
    cost: NDArray[np.float64],
    unassigned: NDArray[np.float64],
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """:func:`assigned_pairs_by_component` of at most :data:`FEW_PAIRS` pairs
    (:func:`few_pairs_assignment` as arrays)."""
    out, edge_of = few_pairs_assignment(n_dets, n_tracks, det, track, cost, unassigned)
    return np.array(out, np.intp), np.array(edge_of, np.intp)


def few_pairs_assignment(
    n_dets: int,
    n_tracks: int,
    det: NDArray[np.intp],
    track: NDArray[np.intp],
    cost: NDArray[np.float64],
    unassigned: NDArray[np.float64],
) -> tuple[list[int], list[int]]:
    """:func:`assigned_pairs_by_component` of at most :data:`FEW_PAIRS` pairs, as Python lists
    (each detection's track or -1, and its pair's index or -1): the same allowed pairs (finite
    cost) and the same optimum (:func:`_few_pairs_optimum`), the bookkeeping in Python scalars
    rather than numpy calls on a handful of entries."""
    out, edge_of = [-1] * n_dets, [-1] * n_dets
    ok = [e for e, c in enumerate(cost.tolist()) if math.isfinite(c)]
    if ok:
        if len(ok) < cost.size:
            det, track, cost = det[ok], track[ok], cost[ok]
        dets, tracks = det.tolist(), track.tolist()
        for e in _few_pairs_optimum(n_dets, n_tracks, det, track, cost, unassigned).tolist():
            out[dets[e]], edge_of[dets[e]] = tracks[e], ok[e]
    return out, edge_of


def _pair_components(n_dets: int, dets: list[int], tracks: list[int]) -> list[list[int]]:
    """The pairs (indices into ``dets``, ``tracks``) of every connected component of the graph
    of these pairs (detection j is node j, track i node n_dets + i), each component's in pair
    order and the components in the order of their first pair: the grouping of
    :func:`component_labels` (whose numbers do not matter here), by union-find over the pairs'
    own nodes in Python scalars."""
    parent: dict[int, int] = {}

    def root(node: int) -> int:
        up = parent.get(node, node)
        while up != node:
            parent[node] = node = parent.get(up, up)
            up = parent.get(node, node)
        return node

    for j, i in zip(dets, tracks, strict=True):
        a, b = root(j), root(n_dets + i)
        if a != b:
            parent[b] = a
    members: dict[int, list[int]] = {}
    for e, j in enumerate(dets):
        members.setdefault(root(j), []).append(e)
    return list(members.values())


def _dense_component_optimum(
    group: EdgeGroup, cost: NDArray[np.float64], unassigned: NDArray[np.float64]
) -> NDArray[np.intp]:
    """The pairs (indices into ``cost``) of the optimum of one component, from one dense
    nd x (nt + nd) problem: its pairs, and one private column per detection (unassigned)."""
    nd, nt = group.left.size, group.right.size
    mat = np.full((nd, nt + nd), np.inf)
    mat[group.left_of, group.right_of] = cost[group.edges]
    mat[np.arange(nd), nt + np.arange(nd)] = unassigned[group.left]
    which = np.full((nd, nt), -1, np.intp)
    which[group.left_of, group.right_of] = group.edges
    rows, cols = linear_sum_assignment(mat)
    hit = cols < nt
    return which[rows[hit], cols[hit]]


def _sparse_component_optimum(
    group: EdgeGroup, cost: NDArray[np.float64], unassigned: NDArray[np.float64]
) -> NDArray[np.intp]:
    """The pairs (indices into ``cost``) of the optimum of one component from
    :func:`sparse_best_assignment`: no nd x (nt + nd) matrix."""
    nd, nt = group.left.size, group.right.size
    d_loc, t_loc = group.left_of.astype(np.intp), group.right_of.astype(np.intp)
    lab = sparse_best_assignment(nd, nt, d_loc, t_loc, cost[group.edges], unassigned[group.left])
    rows = (lab >= 0).nonzero()[0]
    # the pair of each assigned (row, column): sorted keys of the group's pairs
    keys = d_loc * nt + t_loc
    by_key = np.argsort(keys)
    return group.edges[by_key[np.searchsorted(keys[by_key], rows * nt + lab[rows])]]


def star_optimum(
    comp: NDArray[np.intp],
    gain: NDArray[np.float64],
    n_comp: int,
    among: NDArray[np.bool_] | None = None,
) -> NDArray[np.intp]:
    """The optimum of components that are stars (one detection, or one track, with its pairs):
    per component, the index of its pair of least ``gain`` (the pair's cost minus its
    detection's unassigned cost) if that is below 0, the first pair on a tie; none otherwise.
    ``comp (M,)`` is every pair's component; ``among`` restricts to those pairs (all of them by
    default). A star's assignments are "no pair" and each pair alone, which is why."""
    best = np.zeros(n_comp)
    if among is None:
        np.minimum.at(best, comp, gain)
        take = ((gain < 0.0) & (gain == best[comp])).nonzero()[0]
    else:
        np.minimum.at(best, comp[among], gain[among])
        take = (among & (gain < 0.0) & (gain == best[comp])).nonzero()[0]
    if take.size > 1 and np.bincount(comp[take]).max() > 1:  # a tie: the component's first pair
        take = take[np.unique(comp[take], return_index=True)[1]]
    return take


def sparse_best_assignment(
    n_dets: int,
    n_tracks: int,
    det: NDArray[np.intp],
    track: NDArray[np.intp],
    cost: NDArray[np.float64],
    unassigned: NDArray[np.float64],
) -> NDArray[np.intp]:
    """The assignment that minimises the sum of its pairs' ``cost`` and of ``unassigned`` over
    the detections it leaves unassigned (as :func:`assign_by_component`): per detection its
    track, or -1, from the sparse Jonker-Volgenant solver on the pairs in coordinate form (for a
    component too large for a dense matrix, and the mht's clusters beyond ``max_cluster``).

    ``det``, ``track``, ``cost`` (M,) are the allowed pairs (an infinite cost is not allowed),
    ``unassigned`` (N_D,) finite. A full matching of the detections to the tracks and one
    private column each (its unassigned cost) on a sparse N_D x (N_T + N_D) matrix; every entry
    is shifted by one constant to be positive (the solver drops zeros), which shifts every full
    matching by the same amount and so keeps the optimum.
    """
    out = np.full(n_dets, -1, np.intp)
    ok = np.isfinite(cost)
    det, track, cost = det[ok], track[ok], cost[ok]
    if n_dets == 0 or det.size == 0:
        return out
    lowest = min(float(cost.min()), float(unassigned.min()))
    shift = 1.0 - lowest + 1e-9 * max(abs(lowest), 1.0)
    rows = np.concatenate([det, np.arange(n_dets)])
    cols = np.concatenate([track, n_tracks + np.arange(n_dets)])
    vals = np.concatenate([cost, unassigned]) + shift
    graph = csr_matrix((vals, (rows, cols)), shape=(n_dets, n_tracks + n_dets))
    r, c = min_weight_full_bipartite_matching(graph)
    hit = c < n_tracks
    out[r[hit]] = c[hit]
    return out
