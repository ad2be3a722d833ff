"""Clusters that share a detection merge: the merged cluster's hypotheses are the K most
probable products of theirs (a product's log score is the sum of its factors', its rows their
union), best first."""

from __future__ import annotations

import numpy as np

from tracker.mht.hypotheses import Hypothesis


def merged_hypotheses(
    parts: list[list[Hypothesis]], max_hypotheses: int, next_node: int
) -> tuple[list[Hypothesis], int]:
    """The ``max_hypotheses`` most probable products of the hypotheses of the clusters
    ``parts`` (each best first), best first (ties in the order of the factors), and the next
    free path node: a product's path gets a new node id for every distinct tuple of its
    factors' ancestors at one depth (the shorter path padded with 0 at its old end)."""
    hyps = parts[0]
    for other in parts[1:]:
        pairs = sorted(
            (
                (a.log_score + b.log_score, i, j)
                for i, a in enumerate(hyps)
                for j, b in enumerate(other)
            ),
            key=lambda t: -t[0],
        )[:max_hypotheses]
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
                    intern[(x, y)] = next_node
                    next_node += 1
                path.append(intern[(x, y)])
            rows = np.sort(np.concatenate([a.rows, b.rows]))
            merged.append(Hypothesis(rows, score, tuple(path)))
        hyps = merged
    return hyps, next_node
