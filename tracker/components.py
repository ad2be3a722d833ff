"""The edges of a bipartite graph grouped by connected component, each group with its own
local numbering of nodes: the loop of the per-component solvers (the best assignment of a scan,
:mod:`tracker.association.sparse_assignment`; GOSPA of large point sets,
:mod:`tracker.metrics.gospa_sparse`), which solve one small dense problem per group.

This module imports nothing from the package (the bottom layers, docs/architecture.md).
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray


class EdgeGroup(NamedTuple):
    """One component's edges: their indices ``edges`` (in edge order), the component's distinct
    left and right nodes (``left``, ``right``, sorted), and each edge's left and right node as
    an index into those (``left_of``, ``right_of``)."""

    edges: NDArray[np.intp]
    left: NDArray[np.intp]
    left_of: NDArray[np.intp]
    right: NDArray[np.intp]
    right_of: NDArray[np.intp]


def edge_groups(
    comp: NDArray[np.intp], among: NDArray[np.intp], u: NDArray[np.intp], v: NDArray[np.intp]
) -> Iterator[EdgeGroup]:
    """The edges ``among`` (indices into ``comp``, ``u``, ``v``) grouped by their component
    ``comp``, in increasing component order; edge ``e`` joins left node ``u[e]`` to right node
    ``v[e]``."""
    if among.size == 0:
        return
    order = among[np.argsort(comp[among], kind="stable")]
    bounds = np.flatnonzero(np.diff(comp[order])) + 1
    for group in np.split(order, bounds):
        left, left_of = np.unique(u[group], return_inverse=True)
        right, right_of = np.unique(v[group], return_inverse=True)
        yield EdgeGroup(group, left, left_of, right, right_of)
