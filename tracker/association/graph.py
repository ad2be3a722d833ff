"""Connected components of small and large undirected graphs (the gating graphs of a scan)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from tracker.lazy import connected_components, coo_matrix

#: Below this size (nodes + 2 x edges) the components are found by union-find in Python: building
#: a sparse graph for scipy costs about 120 us whatever the size, the union-find about 0.07 us per
#: node and 0.1 us per edge (equal at about 1,500 nodes and 600 edges).
SMALL_GRAPH_SIZE = 2500


def component_labels(n: int, u: NDArray[np.intp], v: NDArray[np.intp]) -> NDArray[np.intp]:
    """Connected-component labels (0, 1, ... in order of first node) of the undirected graph on
    ``n`` nodes with edges ``(u[e], v[e])``."""
    if n + 2 * len(u) >= SMALL_GRAPH_SIZE:
        graph = coo_matrix((np.ones(len(u)), (u, v)), shape=(n, n))
        return connected_components(graph, directed=False)[1].astype(np.intp)
    # union-find with path halving; the smaller root wins each union, so parent[a] <= a and
    # every root is its component's smallest node
    parent = list(range(n))
    for a, b in zip(u.tolist(), v.tolist(), strict=True):
        while parent[a] != a:
            parent[a] = a = parent[parent[a]]
        while parent[b] != b:
            parent[b] = b = parent[parent[b]]
        if a < b:
            parent[b] = a
        elif b < a:
            parent[a] = b
    # increasing order: parent[a] < a already points at its root, and a root is met (as its
    # own first node) before the rest of its component, so the labels follow the first nodes
    label: dict[int, int] = {}
    for a in range(n):
        parent[a] = root = parent[parent[a]]
        label.setdefault(root, len(label))
    return np.array([label[root] for root in parent], np.intp)
