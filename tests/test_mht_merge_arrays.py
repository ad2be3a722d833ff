"""Many merges at once with array operations (tracker.mht.merge_arrays.merged_tables) equal
the merges one group after the other (tracker.mht.merge.merged_hypotheses): the same
hypotheses (rows, log scores to the bit, paths) in the same order and the same node numbers."""

from __future__ import annotations

import numpy as np
import pytest

import tracker.mht.merge_arrays as merge_arrays
from tracker.mht.hypotheses import Cluster, Hypothesis
from tracker.mht.merge import merged_hypotheses
from tracker.mht.merge_arrays import merged_tables
from tracker.mht.table import ClusterTable


def _random_table(rng, n_clusters: int, max_path: int) -> ClusterTable:
    """Clusters of disjoint rows with a few hypotheses each (best first; some equal scores),
    paths of 0 to ``max_path`` nodes."""
    clusters = []
    row = 0
    for _ in range(n_clusters):
        n_rows = int(rng.integers(1, 4))
        rows = np.arange(row, row + n_rows)
        row += n_rows
        n_hyp = int(rng.integers(1, 5))
        scores = np.sort(np.round(rng.normal(0, 2, n_hyp), 1))[::-1]
        hyps = []
        for s in scores.tolist():
            held = rows[rng.random(n_rows) < 0.7]
            depth = int(rng.integers(0, max_path + 1))
            path = tuple(int(v) for v in rng.integers(1, 9, depth))
            hyps.append(Hypothesis(held.astype(np.intp), s, path))
        clusters.append(Cluster(hyps))
    return ClusterTable.of(clusters)


@pytest.mark.parametrize("max_parts", [1, 3, 10])
@pytest.mark.parametrize("seed", range(40))
def test_merged_tables_equal_the_merges_one_after_the_other(seed, max_parts, monkeypatch):
    """Groups of 2 to 4 clusters, merged with array operations up to ``max_parts`` clusters
    (the larger groups one factor at a time by merged_hypotheses), in one call."""
    monkeypatch.setattr(merge_arrays, "MAX_PARTS", max_parts)
    rng = np.random.default_rng([seed, 27])
    table = _random_table(rng, 12, int(rng.integers(0, 4)))
    order = rng.permutation(12).tolist()
    groups, at = [], 0
    while at < 11:
        size = min(int(rng.integers(2, 5)), 12 - at)
        if size < 2:
            break
        groups.append(order[at : at + size])
        at += size
    k = int(rng.integers(1, 12))
    got, first, next_node = merged_tables(table, groups, k, 100)
    node = 100
    for g, group in enumerate(groups):
        assert first[g] == node
        want, node = merged_hypotheses([table.hypotheses(c) for c in group], k, node)
        mine = got.hypotheses(g)
        assert [(h.rows.tolist(), h.log_score, h.path) for h in mine] == [
            (h.rows.tolist(), h.log_score, h.path) for h in want
        ]
    assert next_node == node
