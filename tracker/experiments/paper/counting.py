"""Correct assignments: how many tracks the optimal assignment gives their own measurement.

The N x N matrix of a distance goes to an exact solver of the linear assignment problem (the
paper uses Munkres' algorithm; every exact solver returns the same optimum).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from tracker.association.batch_assignment import (
    assign_batch,
    count_diagonal_assignments,
    resolve_solver,
)


def count_correct(mat: NDArray[np.float64], n: int, solver: str = "auto") -> int:
    """Correct assignments of the leading n x n problems of ``mat (B, N, N)``: the number of
    rows assigned their own column, summed over the B problems.

    ``solver`` "jv": the compiled batch solver (:mod:`tracker.association.batch_assignment`),
    one call for the whole batch; "scipy": ``linear_sum_assignment`` per problem, each
    column-reduced first (c_ij - min_i c_ij: the optimal assignment is the same and scipy's
    search is shorter; benchmarks/README.md, "bench_paper.py"); "auto": jv if numba is
    installed. Every solver returns the optimal assignment, so the counts are the same.
    """
    if resolve_solver(solver) == "jv":
        return count_diagonal_assignments(mat, n, solver="jv")
    sub = mat[:, :n, :n]
    red = sub - sub.min(axis=1, keepdims=True)
    return count_diagonal_assignments(red, n, solver="scipy")


def assign(mat: NDArray[np.float64], n: int, solver: str = "auto") -> NDArray[np.int64]:
    """The optimal assignments of the leading n x n problems of ``mat (B, N, N)``: ``cols (B,
    n)``, row i of problem b takes column ``cols[b, i]``. The same solver calls as
    :func:`count_correct` (the scipy path on the column-reduced matrices), so that
    ``count_nonzero(cols == arange(n))`` is its count, also where costs tie."""
    if resolve_solver(solver) == "jv":
        return assign_batch(mat, n, solver="jv")
    sub = mat[:, :n, :n]
    red = sub - sub.min(axis=1, keepdims=True)
    return assign_batch(red, n, solver="scipy")
