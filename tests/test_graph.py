"""Connected components of gating graphs (tracker.association.graph), against a breadth-first
search written here, on both paths (union-find below SMALL_GRAPH_SIZE nodes + 2 x edges, scipy
above); their edges grouped by component (tracker.components)."""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest

import tracker.association.graph as graph_mod
from tracker.association.graph import component_labels


def bfs_labels(n: int, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Labels 0, 1, ... in order of each component's first node, by breadth-first search."""
    nbrs: list[list[int]] = [[] for _ in range(n)]
    for a, b in zip(u.tolist(), v.tolist(), strict=True):
        nbrs[a].append(b)
        nbrs[b].append(a)
    lab = np.full(n, -1)
    nxt = 0
    for start in range(n):
        if lab[start] >= 0:
            continue
        lab[start] = nxt
        queue = deque([start])
        while queue:
            a = queue.popleft()
            for b in nbrs[a]:
                if lab[b] < 0:
                    lab[b] = nxt
                    queue.append(b)
        nxt += 1
    return lab


@pytest.mark.parametrize("seed", range(30))
def test_components_equal_breadth_first_search(seed, monkeypatch):
    rng = np.random.default_rng([seed, 77])
    n = int(rng.integers(1, 60))
    m = int(rng.integers(0, 120))
    if seed % 2:  # the scipy path on these small graphs; union-find otherwise
        monkeypatch.setattr(graph_mod, "SMALL_GRAPH_SIZE", 0)
    u = rng.integers(0, n, m).astype(np.intp)
    v = rng.integers(0, n, m).astype(np.intp)
    got = component_labels(n, u, v)
    assert got.dtype == np.intp
    np.testing.assert_array_equal(got, bfs_labels(n, u, v))


def test_both_paths_on_a_graph_above_the_size_limit(monkeypatch):
    """A sparse random graph of 3,000 nodes (scipy's path by default) labelled alike by the
    union-find and the breadth-first search."""
    rng = np.random.default_rng(3)
    n, m = 3000, 1400
    u = rng.integers(0, n, m).astype(np.intp)
    v = rng.integers(0, n, m).astype(np.intp)
    assert n + 2 * m >= graph_mod.SMALL_GRAPH_SIZE
    ref = bfs_labels(n, u, v)
    np.testing.assert_array_equal(component_labels(n, u, v), ref)
    monkeypatch.setattr(graph_mod, "SMALL_GRAPH_SIZE", 10**9)
    np.testing.assert_array_equal(component_labels(n, u, v), ref)


def test_stars_and_isolated_nodes_by_hand():
    # nodes 0..6: 0-3 and 0-4 (a star on 0), 2-5, 1 and 6 alone
    u = np.array([3, 0, 5], np.intp)
    v = np.array([0, 4, 2], np.intp)
    np.testing.assert_array_equal(component_labels(7, u, v), [0, 1, 2, 0, 0, 2, 3])


@pytest.mark.parametrize("seed", range(10))
def test_edge_groups_hold_each_components_edges_with_local_nodes(seed):
    """tracker.components.edge_groups on a random bipartite graph: one group per component
    with edges among the chosen ones, in component order, holding exactly those edges in their
    order, with the component's distinct left and right nodes and each edge's local indices."""
    from tracker.components import edge_groups

    rng = np.random.default_rng([seed, 5])
    n_left, n_right, m = (
        int(rng.integers(1, 30)),
        int(rng.integers(1, 30)),
        int(rng.integers(0, 60)),
    )
    u = rng.integers(0, n_left, m).astype(np.intp)
    v = rng.integers(0, n_right, m).astype(np.intp)
    comp = bfs_labels(n_left + n_right, u, n_left + v)[u]
    among = np.flatnonzero(rng.random(m) < 0.7)
    groups = list(edge_groups(comp, among, u, v))
    wanted = sorted(set(comp[among].tolist()))
    assert [int(comp[g.edges[0]]) for g in groups] == wanted
    for g in groups:
        mine = [e for e in among.tolist() if comp[e] == comp[g.edges[0]]]
        assert g.edges.tolist() == mine
        assert g.left.tolist() == sorted(set(u[mine].tolist()))
        assert g.right.tolist() == sorted(set(v[mine].tolist()))
        np.testing.assert_array_equal(g.left[g.left_of], u[mine])
        np.testing.assert_array_equal(g.right[g.right_of], v[mine])
    assert list(edge_groups(comp, among[:0], u, v)) == []
