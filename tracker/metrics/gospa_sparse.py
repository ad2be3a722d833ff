"""GOSPA (alpha = 2) of large point sets from the connected components of the close pairs.

In the assignment form of GOSPA with ``alpha = 2`` (:mod:`tracker.metrics.gospa`)::

    total^p = min_gamma sum_{(i,j) in gamma} d(x_i, y_j)^p + c^p / 2 (n - |gamma| + m - |gamma|)

only pairs at distance ``< c`` can be in ``gamma`` (a pair at ``d >= c`` costs no less than
leaving both points unassigned). The graph whose edges are those pairs falls apart into
connected components, and ``gamma`` is the union of the components' optimal assignments: the
minimum is the sum of the components' minima, plus ``c^p / 2`` for every point with no
neighbour closer than ``c``. So :func:`gospa_sparse` finds the close pairs with k-d trees
(scipy ``cKDTree.sparse_distance_matrix``), decides the components of one pair in closed form
(the pair is assigned: ``d^p < c^p``), vectorised, and solves each larger component
(:func:`tracker.components.edge_groups`) as one small dense problem
(:func:`scipy.optimize.linear_sum_assignment`). Memory and work grow with the
points and their close pairs, not with ``n x m``: at 10,000 targets and tracks the dense matrix
would have 10^8 entries, the close pairs are about 10^4. The result is that of
:func:`~tracker.metrics.gospa.gospa` (tests/test_metrics_gospa.py compares them).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from tracker.components import edge_groups
from tracker.lazy import cKDTree, connected_components, coo_matrix, linear_sum_assignment
from tracker.metrics.gospa import GospaResult, _as_point_sets, _check_cutoff_order

__all__ = ["gospa_sparse"]


def gospa_sparse(truth: ArrayLike, estimates: ArrayLike, c: float, p: float = 2) -> GospaResult:
    """GOSPA with ``alpha = 2`` and the Euclidean distance, with its localisation, missed and
    false parts, for point sets of any size (see the module's text); arguments and result as
    :func:`~tracker.metrics.gospa.gospa`."""
    X, Y = _as_point_sets(truth, estimates)
    c, p = _check_cutoff_order(c, p)
    n, m = X.shape[0], Y.shape[0]
    cp = c**p
    if n == 0 or m == 0:  # every point missed or false
        total = (0.5 * cp * (n + m)) ** (1.0 / p)
        return GospaResult(float(total), 0.0, 0.5 * cp * n, 0.5 * cp * m)
    close = cKDTree(X).sparse_distance_matrix(cKDTree(Y), c, output_type="ndarray")
    i = close["i"].astype(np.intp)
    j = close["j"].astype(np.intp)
    d = close["v"].astype(np.float64)
    keep = d < c
    i, j, d = i[keep], j[keep], d[keep]
    assigned = 0
    localisation = 0.0
    if i.size:
        graph = coo_matrix((np.ones(i.size), (i, n + j)), shape=(n + m, n + m))
        labels = connected_components(graph, directed=False)[1]
        comp = labels[i]
        edges = np.bincount(comp, minlength=int(labels.max()) + 1)
        single = edges[comp] == 1  # one truth, one estimate: assigned (d^p < c^p)
        parts = [d[single] ** p]
        assigned += int(np.count_nonzero(single))
        for group in edge_groups(comp, np.flatnonzero(~single), i, j):
            # min(d, c)^p; a pair not listed is at least c away: it costs c^p, as leaving both
            # unassigned does, and is never counted as localisation
            mat = np.full((group.left.size, group.right.size), cp)
            mat[group.left_of, group.right_of] = d[group.edges] ** p
            rows, cols = linear_sum_assignment(mat)
            got = mat[rows, cols] < cp
            parts.append(mat[rows, cols][got])
            assigned += int(np.count_nonzero(got))
        localisation = float(np.sum(np.concatenate(parts)))
    missed = 0.5 * cp * (n - assigned)
    false = 0.5 * cp * (m - assigned)
    total = (localisation + missed + false) ** (1.0 / p)
    return GospaResult(float(total), localisation, float(missed), float(false))
