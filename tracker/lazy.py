"""The scipy functions the package calls, imported on their first call rather than at
``import tracker``: scipy.optimize, scipy.sparse and scipy.spatial are imported on their first
call, so that a ``tracker --help`` or a library user who only builds a Tracker does not pay for
them (import times: benchmarks/README.md, "Import time and small graphs").

Each name here is a thin function with the signature of the scipy function it stands for; the
scipy module is imported once, on the first call (``functools.cache``), and every later call
costs one dictionary lookup.
"""

from __future__ import annotations

import functools
import importlib
from typing import Any


@functools.cache
def _attr(module: str, name: str) -> Any:
    return getattr(importlib.import_module(module), name)


def linear_sum_assignment(cost: Any, maximize: bool = False) -> Any:
    """scipy.optimize.linear_sum_assignment."""
    return _attr("scipy.optimize", "linear_sum_assignment")(cost, maximize)


def cdist(a: Any, b: Any, *args: Any, **kwargs: Any) -> Any:
    """scipy.spatial.distance.cdist."""
    return _attr("scipy.spatial.distance", "cdist")(a, b, *args, **kwargs)


def coo_matrix(*args: Any, **kwargs: Any) -> Any:
    """scipy.sparse.coo_matrix."""
    return _attr("scipy.sparse", "coo_matrix")(*args, **kwargs)


def connected_components(*args: Any, **kwargs: Any) -> Any:
    """scipy.sparse.csgraph.connected_components."""
    return _attr("scipy.sparse.csgraph", "connected_components")(*args, **kwargs)


def reverse_cuthill_mckee(*args: Any, **kwargs: Any) -> Any:
    """scipy.sparse.csgraph.reverse_cuthill_mckee."""
    return _attr("scipy.sparse.csgraph", "reverse_cuthill_mckee")(*args, **kwargs)


def gammaincinv(a: Any, y: Any) -> Any:
    """scipy.special.gammaincinv."""
    return _attr("scipy.special", "gammaincinv")(a, y)


def cKDTree(data: Any, *args: Any, **kwargs: Any) -> Any:  # noqa: N802 (scipy's name)
    """scipy.spatial.cKDTree."""
    return _attr("scipy.spatial", "cKDTree")(data, *args, **kwargs)


def csr_matrix(*args: Any, **kwargs: Any) -> Any:
    """scipy.sparse.csr_matrix."""
    return _attr("scipy.sparse", "csr_matrix")(*args, **kwargs)


def min_weight_full_bipartite_matching(biadjacency: Any, maximize: bool = False) -> Any:
    """scipy.sparse.csgraph.min_weight_full_bipartite_matching (sparse Jonker-Volgenant)."""
    return _attr("scipy.sparse.csgraph", "min_weight_full_bipartite_matching")(
        biadjacency, maximize
    )
