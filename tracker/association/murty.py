"""Ranked (k-best) assignments: Murty's method with the Miller-Stone-Cox optimisations.

:func:`k_best_assignments` returns the ``k`` cheapest complete assignments of a rectangular cost
matrix (``n_rows <= n_cols``, every row to a distinct column, ``+inf`` entries forbidden) in
non-decreasing cost order. For a truncated association matrix (detections x tracks, false-track
and new-track columns) these are the best global hypotheses.

Method
------
Murty (1968), "An algorithm for ranking all the assignments in order of increasing cost"
(Operations Research 16(3)), partitions the solution space of a subproblem around its optimal
assignment ``(r_1, c_1), ..., (r_f, c_f)``: child ``t`` keeps ``(r_1, c_1) ... (r_{t-1}, c_{t-1})``
fixed and forbids ``(r_t, c_t)``. The children are disjoint and, with the parent's solution, cover
the parent's solution space, so repeatedly taking the cheapest open subproblem off a priority
queue ranks all assignments, each exactly once.

Miller, Stone & Cox (1997), "Optimizing Murty's ranked assignment method" (IEEE Trans. Aerospace
and Electronic Systems 33(3)), make this fast; the three optimisations are used as follows.

1. *Inherit the parent's solution.* A child keeps the parent's assignment on its fixed rows, so
   it is a smaller assignment problem: the free rows against the columns not taken by a fixed
   row, with the parent's forbidden entries plus one more. Each subproblem keeps its cut-down
   cost matrix and its children's matrices are cut out of it.
2. *Lazy evaluation with lower bounds.* With dual variables ``u, v`` of the parent's optimum,
   every reduced cost ``c_ij - u_i - v_j`` is non-negative, zero on the assignment, and a child's
   cost is the parent's plus the reduced costs of the child's assignment. Row ``r_t`` must leave
   ``c_t`` and ``c_t`` must be taken by another free row (or be left unused), which costs at least
   the cheapest alternative in that row plus the cheapest alternative in that column. Children
   enter the priority queue keyed by this bound and are solved only when they reach its top;
   most never do. A child whose row or column has no alternative is infeasible and dropped
   without being solved.
3. *Partition in an optimised order.* The rows are partitioned in decreasing order of their
   bound, so the children that are likely to be needed (small bound) are the ones with the most
   rows fixed: the smallest subproblems, with the tightest bounds. (On 50 x 50 uniform matrices
   this needs about half the solves of the natural order and under 40 % of those of the increasing
   order.)

Subproblems are solved by :func:`scipy.optimize.linear_sum_assignment`. Duals are needed only
for the subproblems that get partitioned (one per returned assignment but the last), and are
recovered from the optimal assignment as shortest-path distances in its residual graph: a
vectorised label-correcting (Bellman-Ford) pass, warm-started from the parent's column duals,
which are nearly right. Solving each child instead by one shortest augmenting path from the
parent's duals (the classical Miller-Stone-Cox step) gives the duals of every solved child, but in
numpy it costs more than the compiled solver plus duals for the partitioned nodes only; on 50 x 50
matrices about 3 of 4 solved children are never partitioned.

Rectangular matrices are treated as square ones padded with ``n_cols - n_rows`` zero-cost dummy
rows. The dummy rows are identical, so they are represented by a single dual value ``ud``: the
dummy reduced cost of column ``j`` is ``-ud - v_j``, which is zero on the unused columns.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tracker.errors import InputError
from tracker.lazy import linear_sum_assignment

__all__ = ["k_best_assignments"]

_INF = math.inf


@dataclass(slots=True, eq=False)
class _Node:
    """A solved subproblem.

    ``sub`` is the cost matrix cut down to the free rows ``rows`` and the available columns
    ``cols`` (global indices), with the subproblem's forbidden entries set to ``+inf``;
    ``sig[a]`` is the optimal column of local row ``a`` as a local index and ``col4row`` the full
    assignment (fixed rows included). The column duals ``v``, the warm start of the children's,
    are filled in when the node is partitioned; until then ``parent`` and ``cols_in_parent``
    locate the parent's, its own warm start.
    """

    cost: float
    sub: NDArray[np.float64]
    rows: NDArray[np.intp]
    cols: NDArray[np.intp]
    sig: NDArray[np.intp]
    col4row: NDArray[np.intp]
    parent: _Node | None
    cols_in_parent: NDArray[np.intp] | None
    v: NDArray[np.float64] | None = None


def _validate(cost: ArrayLike, k: int) -> NDArray[np.float64]:
    """The cost matrix as a fresh float array, after checking it and ``k``."""
    if isinstance(k, bool) or not isinstance(k, int | np.integer):
        raise InputError(f"k must be an integer, got {k!r}", "k")
    if k < 1:
        raise InputError(f"k must be >= 1, got {k}", "k")
    try:
        c = np.array(cost, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"cost matrix must be numeric: {exc}", "cost") from None
    if c.ndim != 2:
        raise InputError(f"cost matrix must be 2-D, got shape {c.shape}", "cost")
    if c.shape[0] > c.shape[1]:
        raise InputError(
            f"cost matrix must have no more rows than columns, got shape {c.shape}", "cost"
        )
    for bad, name in ((np.isnan(c), "NaN"), (np.isneginf(c), "-inf")):
        if bad.any():
            i, j = np.argwhere(bad)[0]
            raise InputError(
                f"cost matrix contains {name} (first at row {i}, column {j}); entries must be "
                "finite or +inf (forbidden)",
                "cost",
            )
    return c


def _exact_cost(c: NDArray[np.float64], col4row: NDArray[np.intp]) -> float:
    """Correctly rounded sum of the assigned entries (equal multisets give equal sums)."""
    return math.fsum(c[np.arange(c.shape[0]), col4row].tolist())


def _solve(sub: NDArray[np.float64]) -> NDArray[np.intp] | None:
    """Optimal column (local index) of each row of ``sub``, or ``None`` if infeasible."""
    try:
        _, sig = linear_sum_assignment(sub)
    except ValueError:  # "cost matrix is infeasible"
        return None
    return np.asarray(sig, dtype=np.intp)


def _duals(
    sub: NDArray[np.float64], sig: NDArray[np.intp], d0: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """Dual variables ``(u, v, ud)`` certifying that ``sig`` is optimal for ``sub``.

    The column potentials ``v`` are shortest-path distances in the residual graph of the
    assignment: moving row ``i`` from its column to column ``j`` costs ``c_ij - c_i,sig(i)``, and a
    dummy row moves from an unused column to any column for free. Every column starts at its
    warm-start label ``d0`` (the parent's duals, or zeros), which only fixes the normalisation.
    As the assignment is optimal there is no negative cycle and at most ``f + 2`` rounds of
    relaxation are needed. Then ``u_i = c_i,sig(i) - v_sig(i)``, all reduced costs
    ``c_ij - u_i - v_j`` are >= 0 and the dummy reduced costs ``-ud - v_j`` are >= 0, with
    equality on the assignment and on the unused columns.
    """
    f, a = sub.shape
    assigned = sub[np.arange(f), sig]
    is_unused = np.ones(a, dtype=bool)
    is_unused[sig] = False
    unused = is_unused.nonzero()[0]
    d = d0.copy()
    if unused.size:
        np.minimum(d, d[unused].min(), out=d)
    for _ in range(f + 2):
        cand = (sub + (d[sig] - assigned)[:, None]).min(axis=0)
        if not (cand < d).any():
            break
        np.minimum(d, cand, out=d)
        if unused.size:
            np.minimum(d, d[unused].min(), out=d)
    ud = -float(d[unused].min()) if unused.size else 0.0
    return assigned - d[sig], d, ud


_TRIANGLES: dict[int, tuple[NDArray[np.bool_], NDArray[np.bool_]]] = {}


def _triangles(f: int) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Strictly upper and strictly lower triangular masks of an ``f x f`` matrix (cached)."""
    masks = _TRIANGLES.get(f)
    if masks is None:
        upper = np.triu(np.ones((f, f), dtype=bool), 1)
        masks = (upper, upper.T.copy())
        if f <= 512:
            _TRIANGLES[f] = masks
    return masks


def _partition(
    node: _Node, tol: float
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.intp], NDArray[np.float64]]:
    """Murty's partition of a solved node, in the Miller-Stone-Cox order.

    Returns ``(order, fixed_at, ts, bounds)``: child ``t`` fixes the local rows ``order[:t]`` and
    forbids local row ``order[t]`` its current column, so it keeps the local columns ``j`` with
    ``fixed_at[j] > t``; ``bounds`` are lower bounds of the costs of the children ``ts``.
    Children that are infeasible by the bound are left out.
    """
    sub, sig = node.sub, node.sig
    f, a = sub.shape
    if node.parent is None:
        d0 = np.zeros(a)
    else:
        assert node.parent.v is not None and node.cols_in_parent is not None
        d0 = node.parent.v[node.cols_in_parent]
        node.parent = node.cols_in_parent = None  # no longer needed: let the ancestors go
    u, v, ud = _duals(sub, sig, d0)
    node.v = v
    is_unused = np.ones(a, dtype=bool)
    is_unused[sig] = False
    unused = is_unused.nonzero()[0]
    # Reduced costs with the columns in the order of the rows that hold them, then the unused.
    red = sub[:, np.concatenate([sig, unused])]
    red -= u[:, None]
    red -= np.concatenate([v[sig], v[unused]])
    np.maximum(red, 0.0, out=red)  # clear rounding noise; reduced costs are >= 0
    diag = np.arange(f)
    red[diag, diag] = _INF  # each child forbids its row the row's own column
    # The released column may also be left to a dummy row (rectangular matrices only).
    dummy = np.maximum(-ud - v[sig], 0.0) if unused.size else np.full(f, _INF)
    # Order: decreasing bound of the children if no row were fixed.
    loose = red.min(axis=1) + np.minimum(red[:, :f].min(axis=0), dummy)
    order = np.argsort(-loose, kind="stable")
    perm = red[order]
    square = perm[:, order]
    upper, lower = _triangles(f)
    # Child t: its row may move to a column of a row after it (not yet fixed) or to an unused
    # column; its column may be taken by a row after it or by a dummy row.
    row_term = np.where(upper, square, _INF).min(axis=1)
    if unused.size:
        np.minimum(row_term, perm[:, f:].min(axis=1), out=row_term)
    col_term = np.minimum(np.where(lower, square, _INF).min(axis=0), dummy[order])
    bound = node.cost + row_term + col_term - tol
    ts = (bound < _INF).nonzero()[0]
    # fixed_at[j]: the first child in which local column j is taken by a fixed row.
    fixed_at = np.full(a, f, dtype=np.intp)
    fixed_at[sig[order]] = np.arange(1, f + 1)
    return order, fixed_at, ts, bound[ts]


# An unsolved child in the queue: (parent, order, fixed_at, t), see _partition.
_Child = tuple[_Node, NDArray[np.intp], NDArray[np.intp], int]


def _solve_child(
    c: NDArray[np.float64],
    parent: _Node,
    order: NDArray[np.intp],
    fixed_at: NDArray[np.intp],
    t: int,
) -> _Node | None:
    """Solve child ``t`` of ``parent`` (see :func:`_partition`), or ``None`` if infeasible."""
    sig = parent.sig
    cols_local = (fixed_at > t).nonzero()[0]
    rows_local = order[t:]
    sub = parent.sub[rows_local][:, cols_local]
    # Local row 0 is the partitioned row; forbid it its column in the parent's solution.
    sub[0, np.searchsorted(cols_local, sig[order[t]])] = _INF
    child_sig = _solve(sub)
    if child_sig is None:
        return None
    rows = parent.rows[rows_local]
    cols = parent.cols[cols_local]
    col4row = parent.col4row.copy()
    col4row[rows] = cols[child_sig]
    return _Node(_exact_cost(c, col4row), sub, rows, cols, child_sig, col4row, parent, cols_local)


def k_best_assignments(cost: ArrayLike, k: int) -> list[tuple[float, NDArray[np.intp]]]:
    """The ``k`` lowest-cost complete assignments of a rectangular cost matrix.

    Parameters
    ----------
    cost:
        Matrix of shape ``(n_rows, n_cols)`` with ``n_rows <= n_cols``; entries are finite or
        ``+inf`` (forbidden).
    k:
        Number of assignments wanted, ``>= 1``.

    Returns
    -------
    list of ``(cost, cols)``
        In non-decreasing order of cost; ``cols[i]`` is the column of row ``i`` (an integer
        array of shape ``(n_rows,)``) and ``cost`` the sum of the assigned entries. Every
        assignment uses distinct columns and no forbidden entry, and appears once. Fewer than
        ``k`` entries are returned when fewer assignments exist (none for an infeasible matrix);
        ``n_rows == 0`` gives the single empty assignment of cost 0.

    Raises
    ------
    tracker.errors.InputError
        (a ``ValueError``) for a matrix that is not 2-D, has more rows than columns or contains
        NaN or ``-inf``, and for ``k < 1``.

    Notes
    -----
    Murty (1968) with the optimisations of Miller, Stone & Cox (1997); see the module docstring.
    Assignments of equal cost come in an unspecified order.
    """
    c = _validate(cost, k)
    n, m = c.shape
    if n == 0:
        return [(0.0, np.zeros(0, dtype=np.intp))]
    sig = _solve(c)
    if sig is None:
        return []
    root = _Node(_exact_cost(c, sig), c, np.arange(n), np.arange(m), sig, sig.copy(), None, None)
    results = _ranked(c, root, k)
    # Rounding in the solver could in principle swap two assignments whose costs agree to the
    # last bits; a final stable sort keeps the promised order.
    results.sort(key=lambda item: item[0])
    return results


def _bound_slack(c: NDArray[np.float64]) -> float:
    """Slack subtracted from the lower bounds so that rounding in the duals never lets a bound
    exceed the exact cost (which would break the ordering); it only makes the bounds a little
    looser."""
    finite = np.abs(c[np.isfinite(c)])
    scale = float(finite.max()) if finite.size else 0.0
    return float(64.0 * np.finfo(np.float64).eps * (c.shape[0] + 1) * (scale + 1.0))


def _ranked(c: NDArray[np.float64], root: _Node, k: int) -> list[tuple[float, NDArray[np.intp]]]:
    """The ``k`` best assignments of ``c`` (fewer if fewer exist) from its solved ``root``, in
    the order they leave the priority queue."""
    tol = _bound_slack(c)
    results: list[tuple[float, NDArray[np.intp]]] = []
    # Heap entries: (key, kind, serial, payload). kind 0 is a solved node keyed by its exact
    # cost, kind 1 an unsolved child keyed by its lower bound; on equal keys solved nodes win.
    heap: list[tuple[float, int, int, _Node | _Child]] = [(root.cost, 0, 0, root)]
    serial = 1
    while heap:
        payload = heapq.heappop(heap)[3]
        if isinstance(payload, _Node):
            node = payload
            results.append((node.cost, node.col4row))
            if len(results) == k:
                break
            order, fixed_at, ts, bounds = _partition(node, tol)
            for t, bound in zip(ts.tolist(), bounds.tolist(), strict=True):
                heapq.heappush(heap, (bound, 1, serial, (node, order, fixed_at, t)))
                serial += 1
        else:
            parent, order, fixed_at, t = payload
            child = _solve_child(c, parent, order, fixed_at, t)
            if child is not None:
                heapq.heappush(heap, (child.cost, 0, serial, child))
                serial += 1
    return results
