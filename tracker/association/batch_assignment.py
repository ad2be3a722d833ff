"""Optimal assignment for batches of dense square cost matrices.

The Monte-Carlo study of the paper solves millions of small square problems (N tracks, N
measurements, P_D = 1, no gate). ``scipy.optimize.linear_sum_assignment`` is called once per
problem and runs a shortest augmenting path search from every row. This module solves a whole
batch in one compiled call (numba) with the Jonker-Volgenant method, whose initialisation
leaves only part of the rows to augment:

1. column reduction: v_j = min_i c_ij, each column is given to the row of its minimum when
   that row is still free, and reduction transfer lowers v of a row's only column by the
   row's second-smallest reduced cost;
2. augmentation: from every remaining free row, Dijkstra's shortest path over the reduced
   costs c_ij - v_j - u_i (u_i implicit: the reduced cost of row i's column) to a free
   column, dual update of the scanned columns, and augmentation along the path.

The result is an optimal assignment; costs of equal value apart, it is the assignment any
exact solver returns. Costs must be finite (at most ``MAX_ABS_COST`` in magnitude); an
impossible pair has no place in a dense problem. On the paper's matrices at N = 10, 30 and 50,
its time per problem against ``linear_sum_assignment``'s: benchmarks/README.md, "bench_paper.py".

numba is an optional dependency (the ``fast`` extra). Without it, :func:`assign_batch`
falls back to ``linear_sum_assignment`` problem by problem, with the same results.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from tracker.errors import InputError
from tracker.lazy import linear_sum_assignment

try:
    from numba import njit

    HAVE_NUMBA = True
except ImportError:
    HAVE_NUMBA = False

#: Largest cost magnitude accepted: differences of costs and duals then stay finite for any
#: practical n (a float64 overflows at 1.8e308).
MAX_ABS_COST = 1e300

#: Solvers :func:`assign_batch` knows: "auto" is "jv" when numba is installed, else "scipy".
SOLVERS = ("auto", "jv", "scipy")


def resolve_solver(solver: str, where: str = "solver") -> str:
    """The solver that ``solver`` names ("jv" or "scipy"), or an InputError at ``where``."""
    if not isinstance(solver, str) or solver not in SOLVERS:
        raise InputError(f"unknown solver {solver!r}; known: {', '.join(SOLVERS)}", where=where)
    if solver == "auto":
        return "jv" if HAVE_NUMBA else "scipy"
    if solver == "jv" and not HAVE_NUMBA:
        raise InputError("the jv solver needs numba: pip install 'tracker[fast]'", where=where)
    return solver


def _column_reduction(c, n, x, y, v, free):
    """Initial duals and partial assignment; returns the number of free rows in ``free``.

    Returns -1 if a cost is not finite or exceeds MAX_ABS_COST in magnitude (x * 0 is NaN
    exactly for x = +-inf or NaN; the checks ride on the scan for the column minima).
    """
    for i in range(n):
        x[i] = -1
    finite = 0.0
    largest = 0.0
    for j in range(n):
        v[j] = c[0, j]
        y[j] = 0
        finite += c[0, j] * 0.0
        largest = max(largest, abs(c[0, j]))
    for i in range(1, n):  # row-major scan for the column minima
        for j in range(n):
            finite += c[i, j] * 0.0
            largest = max(largest, abs(c[i, j]))
            if c[i, j] < v[j]:
                v[j] = c[i, j]
                y[j] = i
    if finite != 0.0 or largest > MAX_ABS_COST:
        return -1
    for j in range(n - 1, -1, -1):
        i1 = y[j]
        if x[i1] == -1:
            x[i1] = j
        else:
            if x[i1] >= 0:
                x[i1] = -2 - x[i1]  # the row is the minimum of several columns
            y[j] = -1
    n_free = 0
    for i in range(n):
        if x[i] == -1:
            free[n_free] = i
            n_free += 1
        elif x[i] < -1:
            x[i] = -2 - x[i]
        else:  # reduction transfer
            j1 = x[i]
            mu = np.inf
            for j in range(n):
                if j != j1:
                    h = c[i, j] - v[j]
                    if h < mu:
                        mu = h
            v[j1] -= mu
    return n_free


def _augment(c, n, x, y, v, dist, penalty, pred, scanned, scan_dist, free, n_free):
    """Shortest augmenting paths from the free rows (dense Dijkstra).

    ``dist`` holds the tentative distance of unscanned columns and +inf for scanned ones;
    ``penalty`` is 0 for unscanned and +inf for scanned columns, so that the relaxation
    loop over a row needs no test of the scanned set (a scanned column's t is +inf).
    """
    inf = np.inf
    for f in range(n_free):
        root = free[f]
        for j in range(n):
            dist[j] = c[root, j] - v[j]
            pred[j] = root
            penalty[j] = 0.0
        n_scanned = 0
        while True:
            lowest = inf
            for j in range(n):
                lowest = min(lowest, dist[j])
            j_min = 0
            while j_min < n - 1 and dist[j_min] != lowest:
                j_min += 1
            if y[j_min] < 0:
                break
            scanned[n_scanned] = j_min
            scan_dist[n_scanned] = lowest
            n_scanned += 1
            penalty[j_min] = inf
            dist[j_min] = inf
            i = y[j_min]
            u_i = c[i, j_min] - v[j_min] - lowest
            for j in range(n):
                t = c[i, j] - v[j] - u_i + penalty[j]
                if t < dist[j]:
                    dist[j] = t
                    pred[j] = i
        for k in range(n_scanned):
            v[scanned[k]] += scan_dist[k] - lowest
        j = j_min
        while True:
            i = pred[j]
            y[j] = i
            j_next = x[i]
            x[i] = j
            j = j_next
            if i == root:
                break


def _solve_batch(costs, n, out):
    """Column of every row of the leading n x n block of each ``costs[b]``, into ``out``.

    Returns -1, or the index of the first problem with a cost that is not finite.
    """
    x = np.empty(n, dtype=np.int64)
    y = np.empty(n, dtype=np.int64)
    v = np.empty(n)
    dist = np.empty(n)
    penalty = np.empty(n)
    scan_dist = np.empty(n)
    pred = np.empty(n, dtype=np.int64)
    scanned = np.empty(n, dtype=np.int64)
    free = np.empty(n, dtype=np.int64)
    for b in range(costs.shape[0]):
        c = costs[b]
        n_free = _column_reduction(c, n, x, y, v, free)
        if n_free < 0:
            return b
        _augment(c, n, x, y, v, dist, penalty, pred, scanned, scan_dist, free, n_free)
        for i in range(n):
            out[b, i] = x[i]
    return -1


def _count_diagonal(costs, n):
    """Rows assigned their own column, summed over the batch (or -1 - b, see _solve_batch)."""
    out = np.empty((costs.shape[0], n), dtype=np.int64)
    bad = _solve_batch(costs, n, out)
    if bad >= 0:
        return -1 - bad
    count = 0
    for b in range(costs.shape[0]):
        for i in range(n):
            if out[b, i] == i:
                count += 1
    return count


if HAVE_NUMBA:
    _jit = njit(cache=True, nogil=True)
    _column_reduction = _jit(_column_reduction)
    _augment = _jit(_augment)
    _solve_batch = _jit(_solve_batch)
    _count_diagonal = _jit(_count_diagonal)


def _check(costs: NDArray[Any], n: int | None) -> tuple[NDArray[np.float64], int]:
    a = np.asarray(costs, dtype=np.float64)
    if a.ndim != 3 or a.shape[1] != a.shape[2]:
        raise InputError(f"costs must have shape (B, N, N), got {a.shape}", where="costs")
    size = a.shape[1] if n is None else int(n)
    if not 0 <= size <= a.shape[1]:
        raise InputError(f"n must be in [0, {a.shape[1]}], got {size}", where="n")
    if not a.flags.c_contiguous:
        a = np.ascontiguousarray(a)
    return a, size


def _bad_cost(a: NDArray[np.float64], size: int, b: int | None = None) -> InputError | None:
    """The error for the first cost that is not finite or too large (in problem ``b``, or any)."""
    block = a[:, :size, :size] if b is None else a[b : b + 1, :size, :size]
    with np.errstate(invalid="ignore"):
        bad = np.argwhere(~(np.abs(block) <= MAX_ABS_COST))
    if len(bad) == 0:
        return None
    k, i, j = (int(t) for t in bad[0])
    k += 0 if b is None else b
    return InputError(
        f"cost [{k}, {i}, {j}] = {a[k, i, j]} is not finite or exceeds {MAX_ABS_COST:g} in "
        "magnitude",
        where="costs",
    )


def _kernel_error(a: NDArray[np.float64], size: int, b: int) -> InputError:
    """The error for problem ``b``, in which the compiled kernel found a bad cost."""
    err = _bad_cost(a, size, b)
    assert err is not None, "the kernel and _bad_cost disagree"
    return err


def assign_batch(
    costs: NDArray[np.float64], n: int | None = None, solver: str = "auto"
) -> NDArray[np.int64]:
    """Minimum-cost assignment of every problem of a batch.

    ``costs (B, N, N)``: B square problems with finite costs (|c| <= MAX_ABS_COST);
    ``n``: solve the leading n x n block of each (default N). Returns ``cols (B, n)``: row i
    of problem b takes column ``cols[b, i]``. ``solver``: "jv" (compiled Jonker-Volgenant,
    needs numba), "scipy" (``linear_sum_assignment`` per problem) or "auto".
    """
    a, size = _check(costs, n)
    out = np.empty((a.shape[0], size), dtype=np.int64)
    if size == 0:
        return out
    if resolve_solver(solver) == "jv":
        bad = _solve_batch(a, size, out)
        if bad >= 0:
            raise _kernel_error(a, size, bad)
    else:
        err = _bad_cost(a, size)
        if err is not None:
            raise err
        for b in range(a.shape[0]):
            out[b] = linear_sum_assignment(a[b, :size, :size])[1]
    return out


def count_diagonal_assignments(
    costs: NDArray[np.float64], n: int | None = None, solver: str = "auto"
) -> int:
    """How many rows of the batch's optimal assignments take their own column (i -> i).

    Same arguments as :func:`assign_batch`; the correct-assignment count of the paper's
    experiment, where measurement i belongs to track i.
    """
    a, size = _check(costs, n)
    if size == 0 or a.shape[0] == 0:
        return 0
    if resolve_solver(solver) == "jv":
        count = int(_count_diagonal(a, size))
        if count < 0:
            raise _kernel_error(a, size, -1 - count)
        return count
    cols = assign_batch(a, size, "scipy")
    return int(np.count_nonzero(cols == np.arange(size)))
