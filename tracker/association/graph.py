"""Connected components of small and large undirected graphs (the gating graphs of a scan)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from tracker.lazy import connected_components, coo_matrix

#: Below this many edges the components are found by union-find in Python, faster than building
#: a sparse graph for scipy.
SMALL_GRAPH_EDGES = 32


def component_labels(n: int, u: NDArray[np.intp], v: NDArray[np.intp]) -> NDArray[np.intp]:
    """Connected-component labels (0, 1, ... in order of first node) of the undirected graph on
    ``n`` nodes with edges ``(u[e], v[e])``."""
    if len(u) >= SMALL_GRAPH_EDGES:
        graph = coo_matrix((np.ones(len(u)), (u, v)), shape=(n, n))
        return connected_components(graph, directed=False)[1].astype(np.intp)
    parent = list(range(n))

    def root(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for a, b in zip(u.tolist(), v.tolist(), strict=True):
        ra, rb = root(a), root(b)
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    # every root is its component's smallest node (the smaller root wins each union), so the
    # components in order of first node are the roots in increasing order
    roots = np.array([root(a) for a in range(n)], np.intp)
    return (np.cumsum(roots == np.arange(n)) - 1)[roots]
