"""Generalized optimal sub-pattern assignment (GOSPA) metric between two finite point sets.

Reference: A. S. Rahmathullah, Á. F. García-Fernández and L. Svensson, "Generalized optimal
sub-pattern assignment metric", 20th International Conference on Information Fusion, 2017
(arXiv:1601.05585).

For ``c > 0``, ``1 <= p < inf`` and ``0 < alpha <= 2``, with ``d^(c)(x, y) = min(d(x, y), c)`` and
``|X| <= |Y|`` (swap the arguments otherwise), the paper's Definition 1 is::

    d_p^(c,alpha)(X, Y) = ( min_{pi in Pi_|Y|} sum_{i=1}^{|X|} d^(c)(x_i, y_pi(i))^p
                            + c^p / alpha * (|Y| - |X|) )^(1/p)

For ``alpha = 2`` the paper rewrites the minimum over permutations as a minimum over partial
assignments ``gamma``, i.e. sets of pairs ``(i, j)`` with each ``i`` and each ``j`` used at most
once and ``d(x_i, y_j) < c``::

    d_p^(c,2)(X, Y)^p = min_gamma [ sum_{(i,j) in gamma} d(x_i, y_j)^p
                                    + c^p / 2 * (|X| - |gamma| + |Y| - |gamma|) ]

which splits the cost into a localisation part (assigned pairs), a missed part (unassigned
truths) and a false part (unassigned estimates). A pair at distance ``>= c`` costs ``c^p`` in the
permutation form, exactly what leaving both points unassigned costs (``2 * c^p / 2``), so it is
counted as one missed and one false object, never as localisation.

Both forms are computed with one rectangular linear assignment
(:func:`scipy.optimize.linear_sum_assignment`) on the matrix of ``min(d, c)^p``.

The helpers prefixed with an underscore are shared with :mod:`tracker.metrics.ospa`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tracker.errors import InputError
from tracker.lazy import cdist, linear_sum_assignment

__all__ = ["GospaResult", "gospa", "gospa_assignment"]


class GospaResult(NamedTuple):
    """GOSPA value and its decomposition.

    ``total`` is the metric itself, ``d_p^(c,alpha)(X, Y)``. The three parts are p-th-power
    costs with ``localisation + missed + false == total ** p`` (up to rounding):

    * ``localisation``: sum of ``d(x_i, y_j)^p`` over the assigned pairs (all at distance ``< c``);
    * ``missed``: ``c^p / 2`` times the number of unassigned truths;
    * ``false``: ``c^p / 2`` times the number of unassigned estimates.

    The decomposition exists only for ``alpha = 2``; for any other ``alpha`` the three parts are
    ``nan``.
    """

    total: float
    localisation: float
    missed: float
    false: float


def _as_point_sets(
    truth: ArrayLike, estimates: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Validate and convert the two point sets to float arrays of shapes ``(n, d)``, ``(m, d)``.

    An empty set may be given as an array of shape ``(0, d)`` or as an empty sequence (shape
    ``(0,)``); the latter takes the dimension of the other set. Both sets must have the same
    point dimension when both are non-empty, and every coordinate must be finite.
    """
    arrays = []
    for name, value in (("truth", truth), ("estimates", estimates)):
        try:
            a = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InputError(f"cannot convert to a float array: {exc}", where=name) from None
        if a.ndim == 1 and a.size == 0:
            a = a.reshape(0, 0)
        if a.ndim != 2:
            raise InputError(
                f"expected a 2-D array of shape (number of points, dimension), got shape {a.shape}",
                where=name,
            )
        if not np.all(np.isfinite(a)):
            raise InputError("coordinates must be finite (no nan or inf)", where=name)
        arrays.append(a)
    X, Y = arrays
    n, m = X.shape[0], Y.shape[0]
    if n and m and X.shape[1] != Y.shape[1]:
        raise InputError(
            f"point dimensions differ: truth has {X.shape[1]}, estimates have {Y.shape[1]}",
            where="estimates",
        )
    # Give an empty set the other set's dimension so that distance matrices have shape (n, m).
    if n == 0:
        X = X.reshape(0, Y.shape[1])
    if m == 0:
        Y = Y.reshape(0, X.shape[1])
    return X, Y


def _check_cutoff_order(c: float, p: float) -> tuple[float, float]:
    """Validate the cut-off ``c > 0`` and the order ``1 <= p < inf``; return them as floats."""
    try:
        c = float(c)
        p = float(p)
    except (TypeError, ValueError) as exc:
        raise InputError(f"c and p must be real numbers: {exc}") from None
    if not (math.isfinite(c) and c > 0.0):
        raise InputError(f"cut-off c must be finite and > 0, got {c}", where="c")
    if not (math.isfinite(p) and p >= 1.0):
        raise InputError(f"order p must be finite and >= 1, got {p}", where="p")
    return c, p


def _distances(X: NDArray[np.float64], Y: NDArray[np.float64], metric: str) -> NDArray[np.float64]:
    """Matrix of base distances ``d(x_i, y_j)``, shape ``(n, m)``."""
    if X.shape[0] == 0 or Y.shape[0] == 0:
        return np.zeros((X.shape[0], Y.shape[0]))
    if metric == "euclidean":
        # scaled by the largest component so that squares neither underflow nor overflow
        diff = X[:, None, :] - Y[None, :, :]
        scale = np.max(np.abs(diff), axis=-1)
        safe = np.where(scale > 0, scale, 1.0)
        return scale * np.sqrt(np.sum((diff / safe[..., None]) ** 2, axis=-1))
    try:
        return cdist(X, Y, metric=metric)
    except ValueError as exc:
        raise InputError(f"unusable distance {metric!r}: {exc}", where="metric") from None


def _optimal_pairs(
    cost: NDArray[np.float64],
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Minimum-cost rectangular assignment: ``min(n, m)`` pairs ``(rows[k], cols[k])``."""
    if cost.size == 0:
        empty = np.zeros(0, dtype=np.intp)
        return empty, empty
    rows, cols = linear_sum_assignment(cost)
    return rows.astype(np.intp, copy=False), cols.astype(np.intp, copy=False)


def _solve(
    truth: ArrayLike, estimates: ArrayLike, c: float, p: float, metric: str
) -> tuple[int, int, float, float, NDArray[np.float64], NDArray[np.intp], NDArray[np.intp]]:
    """Shared core: validated sizes, ``c``, ``p``, base distances and the optimal pairing.

    The pairing minimises ``sum min(d, c)^p`` over all matchings of ``min(n, m)`` pairs, which is
    the minimum over permutations of Definition 1 (and of the OSPA definition).
    """
    X, Y = _as_point_sets(truth, estimates)
    c, p = _check_cutoff_order(c, p)
    D = _distances(X, Y, metric)
    rows, cols = _optimal_pairs(np.minimum(D, c) ** p)
    return X.shape[0], Y.shape[0], c, p, D, rows, cols


def gospa(
    truth: ArrayLike,
    estimates: ArrayLike,
    c: float,
    p: float = 2,
    alpha: float = 2,
    *,
    metric: str = "euclidean",
) -> GospaResult:
    """GOSPA distance between the truth set and the estimate set (Rahmathullah et al. 2017).

    Parameters
    ----------
    truth, estimates:
        Point sets of shapes ``(n, d)`` and ``(m, d)``; ``n`` or ``m`` may be 0.
    c:
        Cut-off distance, ``c > 0``. ``c^p / 2`` is the cost of one missed or one false object
        when ``alpha = 2``.
    p:
        Order, ``1 <= p < inf``.
    alpha:
        Cardinality-mismatch factor, ``0 < alpha <= 2``. Only ``alpha = 2`` admits the
        localisation / missed / false decomposition; for other values the parts of the result are
        ``nan`` and only ``total`` (Definition 1) is computed.
    metric:
        Base distance between points, any name accepted by
        :func:`scipy.spatial.distance.cdist` (default Euclidean). GOSPA is a metric when the base
        distance is one (e.g. ``"euclidean"``, ``"cityblock"``, ``"chebyshev"``).

    Returns
    -------
    GospaResult
        ``(total, localisation, missed, false)``; see :class:`GospaResult`.

    Notes
    -----
    With ``alpha = 2`` the value is the paper's assignment form::

        total^p = min_gamma sum_{(i,j) in gamma} d(x_i, y_j)^p + c^p/2 (n - |gamma| + m - |gamma|)

    over partial assignments ``gamma`` of pairs at distance ``< c``. For general ``alpha`` it is
    Definition 1: with ``n' = min(n, m)`` pairs matched optimally under ``min(d, c)^p``,
    ``total^p = sum min(d, c)^p + c^p / alpha * |n - m|``.

    Examples
    --------
    >>> r = gospa([[0, 0], [10, 0]], [[3, 0], [10, 1], [50, 50]], c=5, p=2)
    >>> r.localisation, r.missed, r.false
    (10.0, 0.0, 12.5)
    """
    try:
        alpha = float(alpha)
    except (TypeError, ValueError) as exc:
        raise InputError(f"alpha must be a real number: {exc}", where="alpha") from None
    if not (0.0 < alpha <= 2.0):
        raise InputError(f"alpha must be in (0, 2], got {alpha}", where="alpha")
    n, m, c, p, D, rows, cols = _solve(truth, estimates, c, p, metric)
    cp = c**p
    d_pairs = D[rows, cols]

    if alpha == 2.0:
        kept = d_pairs < c
        k = int(np.count_nonzero(kept))
        localisation = float(np.sum(d_pairs[kept] ** p))
        missed = 0.5 * cp * (n - k)
        false = 0.5 * cp * (m - k)
        total = (localisation + missed + false) ** (1.0 / p)
        return GospaResult(float(total), localisation, float(missed), float(false))

    cut_cost = float(np.sum(np.minimum(d_pairs, c) ** p))
    total = (cut_cost + cp / alpha * abs(n - m)) ** (1.0 / p)
    return GospaResult(float(total), math.nan, math.nan, math.nan)


def gospa_assignment(
    truth: ArrayLike,
    estimates: ArrayLike,
    c: float,
    p: float = 2,
    *,
    metric: str = "euclidean",
) -> NDArray[np.intp]:
    """Optimal GOSPA assignment (``alpha = 2``): the pairs ``(i, j)`` of truth ``i`` and estimate
    ``j`` in the minimising ``gamma`` of the assignment form.

    Returns an integer array of shape ``(k, 2)``, sorted by truth index, with every pair at
    distance ``< c``. Truths not listed are missed, estimates not listed are false. When several
    assignments reach the minimum, one of them is returned. Parameters as in :func:`gospa`.

    Examples
    --------
    >>> gospa_assignment([[0, 0], [10, 0]], [[3, 0], [10, 1], [50, 50]], c=5).tolist()
    [[0, 0], [1, 1]]
    """
    n, m, c, p, D, rows, cols = _solve(truth, estimates, c, p, metric)
    kept = D[rows, cols] < c
    pairs = np.stack([rows[kept], cols[kept]], axis=1).astype(np.intp, copy=False)
    return pairs[np.argsort(pairs[:, 0], kind="stable")]
