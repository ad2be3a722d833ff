"""The k most probable joint hypotheses of a small cluster by best-first search over its label
vectors: the ranking that the mht uses where a cluster has too many label vectors to enumerate
and few enough to rank faster than Murty's method does.

A joint hypothesis labels each detection j with one of its gated tracks, ``FALSE_TRACK`` or
``NEW_TRACK``, no track twice; its cost (-2 ln P, eq_joint_association_probability) is the sum of
its hit entries, its false and new entries, and ``miss`` per track without a detection. With the
miss cost finite that is ``N_T miss`` plus one term per detection: ``hit - miss`` for a hit (the
track is no longer missed), ``false`` or ``new`` otherwise.

The search (:func:`k_best_vectors`) labels the detections in order; a node is a prefix of labels
and its key the cost of the prefix plus, for every detection still to label, its cheapest term
regardless of the tracks taken. That bound never exceeds the cost of a completion, and a label
adds at least the term that the bound had for it, so the keys never decrease along a path:
complete vectors leave the priority queue (A*, Hart, Nilsson & Raphael 1968, on a tree) in order
of cost. Each vector is reached by one path only, so none comes twice. The search goes on until
the queue's least key exceeds the k-th least cost found by more than the rounding of the sums
can explain, so that the vectors it returns are the k of least cost as the caller computes it
(its own sum, to the bit), ties in enumeration order.

Where detections compete little for tracks (the bound is nearly the cost) the search pushes
about k x N_D nodes; where many compete it can push exponentially many. It stops after
``max_nodes`` pushes and returns None, and the caller ranks the cluster another way.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Sequence

import numpy as np

from tracker.association.assoll import AssoLLEntries
from tracker.association.strategy import FALSE_TRACK, NEW_TRACK

__all__ = ["BEST_FIRST_NODES_PER_HYPOTHESIS", "best_first_hypotheses", "k_best_vectors"]

#: Nodes the search may push per hypothesis wanted before it gives way to Murty's method, whose
#: work also grows with k. A push costs 1-2 microseconds, so where the search gives up it has
#: spent a quarter to a third of Murty's time on a cluster of 8 to 20 detections
#: (benchmarks/README.md, "bench_rank_small.py"). On the mht's clusters of the first hour of the
#: three-hour ADS-B set (6-8 detections and tracks, 9,000 to 1.4 million label vectors, k = 10)
#: it ranks 5,200 of 5,240 within this budget, 0.24 ms per cluster against Murty's 1.7.
BEST_FIRST_NODES_PER_HYPOTHESIS = 64

_EPS = float(np.finfo(np.float64).eps)


def k_best_vectors(
    terms: Sequence[Sequence[tuple[float, int]]],
    base: float,
    k: int,
    cost: Callable[[list[int]], float],
    max_nodes: int,
) -> list[tuple[float, list[int]]] | None:
    """The k label vectors of least ``cost``, ties in enumeration order, as ``(cost, choice)``
    with ``choice[j]`` the index of detection j's option in ``terms[j]``; None after
    ``max_nodes`` pushes.

    ``terms[j]``: detection j's options in enumeration order (the order of
    ``itertools.product``), each ``(term, track)``, ``track >= 0`` the track it takes (no track
    twice) or negative for none; every term finite. A vector's cost is ``base`` plus its terms;
    ``cost(choice)`` computes it as the caller defines it (its own order of summation), which
    decides the order of the result.
    """
    n_d = len(terms)
    # each detection's options cheapest first, with their enumeration index
    options = [sorted((t, i, track) for i, (t, track) in enumerate(opt)) for opt in terms]
    rest = [0.0] * (n_d + 1)  # the bound of the detections from each depth on
    scale = abs(base)
    for j in range(n_d - 1, -1, -1):
        rest[j] = rest[j + 1] + options[j][0][0]
        scale += max(abs(t) for t, _, _ in options[j])
    # keys and the caller's costs are sums of at most 2 N_D + 2 terms each bounded by scale:
    # they differ from the exact sum, and keys from monotone, by a few such roundings at most
    slack = 32.0 * (n_d + 2) * _EPS * scale
    # heap entries: (key, serial, prefix cost, depth, tracks taken as bits, choices as a linked
    # list from the last)
    heap: list[tuple[float, int, float, int, int, tuple | None]] = [
        (base + rest[0], 0, base, 0, 0, None)
    ]
    pushed = 1
    found: list[tuple[float, list[int]]] = []
    kth = math.inf  # the k-th least cost found
    while heap and heap[0][0] <= kth + slack:
        _, _, prefix, depth, taken, chosen = heapq.heappop(heap)
        if depth == n_d:
            choice = [0] * n_d
            for j in range(n_d - 1, -1, -1):
                assert chosen is not None
                choice[j], chosen = chosen
            found.append((cost(choice), choice))
            if len(found) >= k:
                kth = sorted(c for c, _ in found)[k - 1]
            continue
        after = rest[depth + 1]
        for t, i, track in options[depth]:
            if track >= 0:
                if taken >> track & 1:
                    continue
                bits = taken | 1 << track
            else:
                bits = taken
            g = prefix + t
            heapq.heappush(heap, (g + after, pushed, g, depth + 1, bits, (i, chosen)))
            pushed += 1
        if pushed > max_nodes:
            return None
    found.sort()  # by cost, then by choice: the enumeration order
    return found[:k]


def best_first_hypotheses(
    e: AssoLLEntries, k: int, max_nodes: int | None = None
) -> list[tuple[float, np.ndarray]] | None:
    """The k most probable joint hypotheses of ``e`` as ``(cost, labels)``, best first, with
    the costs of :func:`~tracker.association.assoll.joint_cost`: the list that
    :func:`~tracker.association.assoll.ranked_hypotheses` gives (hypotheses of equal cost may
    come in another order: here each detection's tracks in order, then false, then new).
    Empty when no hypothesis is possible; None when the miss cost is infinite (P_D = 1: every
    track must take a detection, which the search does not bound) or the search would push
    more than ``max_nodes`` nodes (default :data:`BEST_FIRST_NODES_PER_HYPOTHESIS` x k)."""
    miss = e.miss
    if not math.isfinite(miss):
        return None
    hit = e.hit.tolist()
    others = [(c, lab) for lab, c in ((FALSE_TRACK, e.false), (NEW_TRACK, e.new)) if c < math.inf]
    labels = [
        [t for t, c in enumerate(row) if c < math.inf] + [lab for _, lab in others] for row in hit
    ]
    if not all(labels):
        return []
    terms = [[(c - miss, t) for t, c in enumerate(row) if c < math.inf] + others for row in hit]

    def cost(choice: list[int]) -> float:
        return _joint_cost(hit, [labels[j][i] for j, i in enumerate(choice)], e)

    if max_nodes is None:
        max_nodes = BEST_FIRST_NODES_PER_HYPOTHESIS * k
    got = k_best_vectors(terms, e.n_tracks * miss, k, cost, max_nodes)
    if got is None:
        return None
    return [(c, np.array([labels[j][i] for j, i in enumerate(ch)], np.intp)) for c, ch in got]


def _joint_cost(hit: list[list[float]], labels: list[int], e: AssoLLEntries) -> float:
    """:func:`~tracker.association.assoll.joint_cost` of the label vector ``labels`` (``hit``:
    the rows of ``e.hit``), the same terms in the same order in plain Python: the same bits."""
    total = math.fsum([hit[j][t] for j, t in enumerate(labels) if t >= 0])
    n_hit = sum(1 for t in labels if t >= 0)
    n_false = labels.count(FALSE_TRACK)
    n_new = labels.count(NEW_TRACK)
    for count, c in ((n_false, e.false), (n_new, e.new), (e.n_tracks - n_hit, e.miss)):
        if count:
            total += count * c
    return total
