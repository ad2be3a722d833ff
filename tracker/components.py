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
    sorted_comp = comp[order]
    bounds = [0, *(np.flatnonzero(sorted_comp[1:] != sorted_comp[:-1]) + 1).tolist(), order.size]
    for start, stop in zip(bounds[:-1], bounds[1:], strict=True):
        yield edge_group(order[start:stop], u, v)


def edge_group(edges: NDArray[np.intp], u: NDArray[np.intp], v: NDArray[np.intp]) -> EdgeGroup:
    """The :class:`EdgeGroup` of the edges ``edges`` (indices into ``u``, ``v``, in edge order;
    one component's)."""
    left, left_of = unique_inverse(u[edges])
    right, right_of = unique_inverse(v[edges])
    return EdgeGroup(edges, left, left_of, right, right_of)


def unique_inverse(a: NDArray[np.intp]) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """The sorted distinct values of the 1-D integer array ``a`` and the index of each entry
    among them: ``np.unique(a, return_inverse=True)``, without its general machinery, which
    costs several times more than these few calls on the few nodes of a component."""
    values = np.sort(a)
    first = np.ones(values.size, bool)
    np.not_equal(values[1:], values[:-1], out=first[1:])
    distinct = values[first]
    return distinct, np.searchsorted(distinct, a)
