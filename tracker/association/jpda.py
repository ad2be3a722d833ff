"""Joint probabilistic data association (JPDA): the marginal association probabilities of a scan.

The joint hypotheses and their probability are those of the paper's joint association
probability (eq_joint_association_probability; docs/strategies.md): a joint hypothesis theta
gives each track at most one detection and each detection at most one track, and

    P(theta) = 1/c prod_{(i, j) in theta} P_D,i N(z_j; h(x_i^-), S_ij)
                 x prod_{i missed} (1 - P_D,i)
                 x prod_{j unassigned} (beta_FD + beta_NT)

(an unassigned detection is false or the first detection of a new target; both alternatives are
summed, as the mht does with ln(beta_FD + beta_NT); V_z = 1 unit). JPDA needs the marginals of
this distribution, not its best member:

* ``beta_ij`` = P(detection j belongs to track i), for every gated pair (the ``pair`` array,
  aligned with the input pairs);
* ``beta_i0`` = P(track i is missed) (``miss``, per track);
* P(detection j belongs to no track) (``none``, per detection).

For every track ``miss[i] + sum_j pair[i, j] = 1`` and for every detection
``none[j] + sum_i pair[i, j] = 1``.

Clusters
--------
The distribution factorises over the connected components of the gating graph (tracks and
detections as nodes, gated pairs of non-zero likelihood as edges;
:func:`tracker.association.graph.component_labels`), so the marginals are computed cluster by
cluster. Isolated tracks and isolated detections (no edge) are closed form, and so are stars
(one track with its detections, or one detection with its tracks: the hypotheses are "no pair"
and one per edge), all of a scan at once. A probability of
zero (P_D = 1 for a miss, beta_FD + beta_NT = 0 for an unassigned detection, a gated-out pair) is
a log weight of ``-inf``.

Exact method (clusters of width W <= ``exact_max``)
---------------------------------------------------
Forward-backward over the larger side of the cluster (the *rows*), the state being the set of
already-used members of the smaller side (the *columns*) that later rows can still take: the net
of efficient hypothesis management (Maskell's EHM), in which the partial hypotheses of the first
r rows are merged when they leave the same columns usable.
With tracks as rows and detections as columns, ``a_rc = P_D,r N(z_c; h(x_r^-), S_rc)``, and the
forward weight ``f_r(m)`` sums every assignment of the first r tracks whose used, still-open
detections are ``m``:

    f'_r(m) = f_r(m) (1 - P_D,r) + sum_{c in m} f_r(m - c) a_rc          (row r: miss or take c)
    f_{r+1}(m) = f'_r(m) (beta_FD + beta_NT) + f'_r(m + c)  for m not containing c
                                                    (c's last row was r: c leaves the state)

with ``f_0 = [m = {}]``; the backward pass ``g`` is the transpose of the same steps, and with
``Z = g_0({})`` and ``gp_r`` the backward weight between the two steps of row r,

    beta_rc          = sum_{m not containing c} f_r(m) a_rc gp_r(m + c) / Z,
    P(row r skipped) = sum_m f_r(m) (1 - P_D,r) gp_r(m) / Z,
    P(column c unused) = 1 - sum_r beta_rc.

When there are fewer tracks than detections the roles swap (detections are rows with the skip
factor beta_FD + beta_NT; tracks are columns with the unused factor 1 - P_D,i). A column that
has left the state frees its bit for a later column: the columns are given *slots*, two columns
whose runs of rows overlap never sharing one (greedy colouring of the interval graph, with the
rows in reverse Cuthill-McKee order of the gating graph so that every column's run is short).
The width W is the number of slots: the largest number of columns in use at once, W <= min(N_T,
N_D), and W = min(N_T, N_D) for clusters of up to ``SLOTS_FROM`` columns (one slot each); a
wider cluster takes whichever of its two sides as columns gives fewer slots. A cluster with R
rows costs O(R 2^W W) time and O(R 2^W) memory: linear in the length of a chain
of targets (as in formation), against the up to sum_k C(R, k) C! / (C - k)! joint hypotheses
of enumeration.

The states are a dense array over the 2^W masks, vectorised over the masks and over every
cluster of the same W at once (a batch, padded to a common number of rows with rows that are
always skipped with factor 1); the loop in Python is over the rows of each batch, never over
pairs. The passes run in the linear domain, rescaled after every row (the scaled forward-backward
of hidden Markov models), and fall back to the log domain (logsumexp) for a cluster whose
normaliser underflows; ``log_domain=True`` runs them in the log domain throughout. The default
limit ``EXACT_MAX = 12`` (4096 states per row) keeps a cluster of width 12 and 16 rows at
30 to 70 ms (benchmarks/bench_jpda.py), about the time of its 200 best hypotheses.

Approximate method (larger clusters)
------------------------------------
The k most probable joint hypotheses of the cluster by Murty's method
(:func:`tracker.association.murty.k_best_assignments`) on its truncated matrix (rows the
detections; track columns -2 (ln a_ij - ln(1 - P_D,i)), one diagonal block -2 ln(beta_FD +
beta_NT); tracks with P_D = 1 are forced covered by the coverage shift of
:mod:`tracker.association.assoll`), and the marginals of that truncated distribution,
renormalised. The truncated distribution is within total variation ``1 - W_k / Z`` of the exact
one (``W_k`` the summed weight of the k hypotheses), which bounds the error of every marginal
and cannot grow with k; the error itself need not decrease monotonically. It is zero once k
reaches the number of hypotheses. ``k`` (default ``K_BEST = 200``) is an option.
"""

from __future__ import annotations

import heapq
import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tracker.association.graph import component_labels
from tracker.association.murty import k_best_assignments
from tracker.association.pairs import ScanPairs
from tracker.association.sparse_assignment import sparse_best_assignment
from tracker.association.strategy import AssociationParams
from tracker.errors import ClusterSizeWarning, InputError
from tracker.lazy import coo_matrix, reverse_cuthill_mckee

__all__ = [
    "EXACT_MAX",
    "K_BEST",
    "MAX_CLUSTER",
    "JpdaMarginals",
    "jpda_marginals",
    "jpda_marginals_from_pairs",
]

#: Largest width (column slots) of a cluster whose marginals are computed exactly (2^EXACT_MAX
#: states per row).
EXACT_MAX = 12
#: Number of hypotheses behind the marginals of a cluster above the exact limit.
K_BEST = 200
#: Most detections of a cluster whose marginals come from its k best hypotheses; a larger one
#: takes its best hypothesis alone (bounded memory and work on a dense scan).
MAX_CLUSTER = 100
#: Clusters with more columns than this share slots between columns (above it the width, the
#: largest number of columns in use at once, is usually smaller than the number of columns).
SLOTS_FROM = 6

_NEG_INF = -math.inf


@dataclass(frozen=True)
class JpdaMarginals:
    """Marginal association probabilities of a scan, in coordinate form.

    pair : float array (M,)
        beta_ij = P(detection ``det[e]`` belongs to track ``track[e]``) for input pair ``e``.
    miss : float array (N_T,)
        beta_i0 = P(track i is missed).
    none : float array (N_D,)
        P(detection j belongs to no track): false or a new target.
    track_cluster, det_cluster : int arrays (N_T,), (N_D,)
        The cluster (connected component of the gating graph) of every track and detection.
    log_norm : float array (n_clusters,)
        ln of the summed weight of the cluster's joint hypotheses that the marginals come from
        (all of them for an exact cluster, the k best otherwise), with the unnormalised weight
        of eq_joint_association_probability given in the module docstring (V_z = 1). ``-inf``
        marks a cluster without any possible hypothesis; its marginals are NaN.
    exact : bool array (n_clusters,)
        Whether the cluster's marginals are exact (False: from the k best hypotheses).
    width : int array (n_clusters,)
        The size of the cluster for the exact method: its number of column slots W (the
        largest number of columns in use at once; 0 for a cluster without a pair). The exact
        method costs O(R 2^W W); clusters with W > ``exact_max`` use the k best.
    """

    pair: NDArray[np.float64]
    miss: NDArray[np.float64]
    none: NDArray[np.float64]
    track_cluster: NDArray[np.intp]
    det_cluster: NDArray[np.intp]
    log_norm: NDArray[np.float64]
    exact: NDArray[np.bool_]
    width: NDArray[np.intp]

    @property
    def possible(self) -> NDArray[np.bool_]:
        """Per cluster: whether it has a joint hypothesis of non-zero probability."""
        return np.isfinite(self.log_norm)

    def check_possible(self) -> None:
        """Raise :class:`~tracker.errors.InputError` if a cluster has no possible hypothesis."""
        bad = np.flatnonzero(~self.possible)
        if bad.size:
            c = int(bad[0])
            n_t = int(np.count_nonzero(self.track_cluster == c))
            n_d = int(np.count_nonzero(self.det_cluster == c))
            raise InputError(
                f"a cluster of {n_t} tracks and {n_d} detections has no joint hypothesis of "
                "non-zero probability (p_d = 1 needs a detection for every track; "
                "beta_fd + beta_nt = 0 needs a track for every detection)",
                "tracker.p_d",
            )


def _lse(x: NDArray[np.float64], axis: int) -> NDArray[np.float64]:
    """log(sum(exp(x))) along ``axis``; ``-inf`` where every term is ``-inf``."""
    mx = np.max(x, axis=axis, keepdims=True)
    mx = np.where(np.isfinite(mx), mx, 0.0)
    with np.errstate(divide="ignore"):
        out = np.log(np.sum(np.exp(x - mx), axis=axis, keepdims=True)) + mx
    return np.squeeze(out, axis=axis)


def _log(p: NDArray[np.float64]) -> NDArray[np.float64]:
    with np.errstate(divide="ignore"):
        return np.log(p)


# --------------------------------------------------------------------------------------------
# exact: forward-backward over the rows, bitmask over the columns, a batch of clusters at once


_MASKS: dict[int, tuple[NDArray[np.intp], NDArray[np.bool_]]] = {}


def _mask_tables(n_cols: int) -> tuple[NDArray[np.intp], NDArray[np.bool_]]:
    """``flip[m, c] = m xor 2^c`` and ``has[m, c] = bit c of m`` for the 2^n_cols masks."""
    tables = _MASKS.get(n_cols)
    if tables is None:
        masks = np.arange(1 << n_cols, dtype=np.intp)
        bit = np.left_shift(1, np.arange(n_cols, dtype=np.intp))
        flip = masks[:, None] ^ bit[None, :]
        has = (masks[:, None] & bit[None, :]) != 0
        tables = (flip, has)
        _MASKS[n_cols] = tables
    return tables


def _exact_net(
    a: NDArray[np.float64],
    skip: NDArray[np.float64],
    close: NDArray[np.float64],
    log_domain: bool = False,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Exact marginals of a batch of B clusters with R rows and W column slots.

    ``a (B, R, W)``: log weight of row r taking the column that holds slot w at row r (-inf: not
    possible); ``skip (B, R)``: log factor of row r left without a column; ``close (B, R, W)``:
    log unused factor of the column that leaves slot w after row r (its last row), NaN where
    no column leaves. A state is the set of occupied slots that are used; a column leaving its
    slot is summed out of the state (used, or unused with its factor), which frees the slot
    for a later column. Returns ``(pair (B, R, W), skip (B, R), log_z (B,))``: the marginal
    probabilities of row r taking slot w's column and of row r being skipped (NaN for a cluster
    without a possible hypothesis), and the log normaliser.

    ``log_domain=False`` runs the passes in the linear domain, every row's factors divided by
    their largest and every layer by its largest state, the logarithms of the scales kept apart
    (the scaled forward-backward of hidden Markov models): sums of products, no exp or log in
    the loop. A state below 1e-308 of its layer's largest underflows to 0, far below rounding;
    a cluster whose normaliser underflows entirely is recomputed in the log domain
    (``log_domain=True``: logsumexp throughout).
    """
    n_b, n_r, n_w = a.shape
    flip, has = _mask_tables(n_w)
    n_m = flip.shape[0]
    closing = ~np.isnan(close)
    slots_closing = [np.flatnonzero(closing[:, r, :].any(axis=0)).tolist() for r in range(n_r)]
    row_max = np.maximum(a.max(axis=2, initial=_NEG_INF), skip)
    row_max = np.where(np.isfinite(row_max), row_max, 0.0)
    la = a - row_max[:, :, None]
    lsk = skip - row_max
    lu = np.where(closing, close, _NEG_INF)
    if log_domain:
        zero, one = _NEG_INF, 0.0
        A, S, U = la, lsk, lu
        mul: Callable[..., NDArray[np.float64]] = np.add
        add: Callable[..., NDArray[np.float64]] = np.logaddexp
        total = _lse
        to_log: Callable[[NDArray[np.float64]], NDArray[np.float64]] = _identity

        def rescale(v: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
            mx = v.max(axis=1)
            mx = np.where(np.isfinite(mx), mx, 0.0)
            return v - mx[:, None], mx

    else:
        zero, one = 0.0, 1.0
        A, S, U = np.exp(la), np.exp(lsk), np.exp(lu)
        mul, add, total, to_log = np.multiply, np.add, _sum, _log

        def rescale(v: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
            mx = v.max(axis=1)
            mx = np.where(mx > 0.0, mx, 1.0)
            return v / mx[:, None], np.log(mx)

    with np.errstate(invalid="ignore"):
        # forward: f[r] before row r; take or skip, then sum out the columns that leave
        f = np.empty((n_r + 1, n_b, n_m))
        cf = np.zeros((n_r + 1, n_b))
        f[0] = zero
        f[0, :, 0] = one
        for r in range(n_r):
            take = total(mul(f[r][:, flip], np.where(has, A[:, r, None, :], zero)), -1)
            v = add(mul(f[r], S[:, r, None]), take)
            for w in slots_closing[r]:
                merged = add(mul(v, U[:, r, w, None]), v[:, flip[:, w]])
                v = np.where(closing[:, r, w, None], np.where(has[:, w], zero, merged), v)
            f[r + 1], lc = rescale(v)
            cf[r + 1] = cf[r] + lc
        # backward: gp[r] between row r's take-or-skip and its columns' leaving
        g = np.full((n_b, n_m), zero)
        g[:, 0] = one
        cg = np.zeros(n_b)
        gp = np.empty((n_r, n_b, n_m))
        cgp = np.empty((n_r, n_b))
        for r in range(n_r - 1, -1, -1):
            h = g
            for w in slots_closing[r]:
                spread = np.where(has[:, w], h[:, flip[:, w]], mul(h, U[:, r, w, None]))
                h = np.where(closing[:, r, w, None], spread, h)
            gp[r], lc = rescale(h)
            cgp[r] = cg + lc
            take = total(mul(gp[r][:, flip], np.where(has, zero, A[:, r, None, :])), -1)
            g, lc = rescale(add(mul(gp[r], S[:, r, None]), take))
            cg = cgp[r] + lc
        log_z0 = to_log(g[:, 0])
        log_z = log_z0 + cg + row_max.sum(axis=1)
        ok = np.isfinite(log_z)
        p_pair = np.empty((n_b, n_r, n_w))
        p_skip = np.empty((n_b, n_r))
        for r in range(n_r):
            shift = np.where(ok, cf[r] + cgp[r] - cg - log_z0, 0.0)
            both = total(mul(f[r][:, :, None], np.where(has, zero, gp[r][:, flip])), 1)
            p_pair[:, r, :] = np.exp(to_log(mul(both, A[:, r, :])) + shift[:, None])
            p_skip[:, r] = np.exp(to_log(mul(total(mul(f[r], gp[r]), 1), S[:, r])) + shift)
    p_pair[~ok] = np.nan
    p_skip[~ok] = np.nan
    if not log_domain and not ok.all():  # underflow, or no possible hypothesis: log domain
        low = ~ok
        p_pair[low], p_skip[low], log_z[low] = _exact_net(a[low], skip[low], close[low], True)
    return p_pair, p_skip, log_z


def _identity(x: NDArray[np.float64]) -> NDArray[np.float64]:
    return x


def _sum(x: NDArray[np.float64], axis: int) -> NDArray[np.float64]:
    return np.sum(x, axis=axis)


def _interval_slots(first: NDArray[np.intp], last: NDArray[np.intp]) -> tuple[NDArray, int]:
    """Slots for columns used by rows ``first[c] .. last[c]``: two columns whose row ranges
    overlap get different slots, with as few slots as the largest overlap (greedy colouring of
    an interval graph in order of the first row)."""
    n = first.size
    slots = np.empty(n, np.intp)
    busy: list[tuple[int, int]] = []  # (last row, slot) of the occupied slots
    free: list[int] = []
    n_slots = 0
    for c in np.lexsort((last, first)).tolist():
        while busy and busy[0][0] < first[c]:
            heapq.heappush(free, heapq.heappop(busy)[1])
        if free:
            w = heapq.heappop(free)
        else:
            w, n_slots = n_slots, n_slots + 1
        slots[c] = w
        heapq.heappush(busy, (int(last[c]), w))
    return slots, n_slots


# --------------------------------------------------------------------------------------------
# approximate: the k best hypotheses of one cluster (Murty on its truncated matrix)


def _kbest_cluster(
    a: NDArray[np.float64], miss: NDArray[np.float64], none: float, k: int
) -> tuple[NDArray, NDArray, NDArray, float]:
    """Marginals of one cluster from its k best hypotheses.

    ``a (T, D)`` log weight of track t taking detection d, ``miss (T,)`` log miss factors,
    ``none`` the log factor of an unassigned detection. Returns ``(pair (T, D), miss (T,),
    none (D,), log_w)``: renormalised marginals over the k best and ln of their summed weight.
    """
    n_t, n_d = a.shape
    must = ~np.isfinite(miss)  # P_D = 1: the track must be covered
    hit = -2.0 * (a - np.where(must, 0.0, miss)[:, None]).T  # (D, T), +inf where impossible
    if must.any():
        # the coverage shift of assoll: larger than the cost difference of any two assignments
        rows = np.concatenate([hit, np.full((n_d, 1), -2.0 * none)], axis=1)
        finite = np.isfinite(rows)
        hi = np.where(finite, rows, -np.inf).max(axis=1)
        lo = np.where(finite, rows, np.inf).min(axis=1)
        ok = np.isfinite(hi)
        hit[:, must] -= 1.0 + float(np.sum(hi[ok] - lo[ok]))
    cost = np.full((n_d, n_t + n_d), np.inf)
    cost[:, :n_t] = hit
    diag = np.arange(n_d)
    cost[diag, n_t + diag] = -2.0 * none
    ranked = k_best_assignments(cost, k)
    nan = float("nan")
    if not ranked:
        return np.full((n_t, n_d), nan), np.full(n_t, nan), np.full(n_d, nan), _NEG_INF
    cols = np.stack([c for _, c in ranked])  # (K, D)
    assigned = cols < n_t
    # exact log weight of each hypothesis (never from the shifted costs)
    with np.errstate(invalid="ignore"):
        lw_hit = np.where(assigned, a[np.where(assigned, cols, 0), diag[None, :]], 0.0).sum(axis=1)
    lw_none = (
        (~assigned).sum(axis=1) * none
        if math.isfinite(none)
        else np.where((~assigned).any(axis=1), _NEG_INF, 0.0)
    )
    covered = np.zeros((len(ranked), n_t), bool)
    h_idx, d_idx = np.nonzero(assigned)
    covered[h_idx, cols[h_idx, d_idx]] = True
    lw_miss = np.where(covered, 0.0, miss[None, :]).sum(axis=1)
    logw = lw_hit + lw_none + lw_miss
    keep = np.isfinite(logw)
    cols, assigned, covered, logw = cols[keep], assigned[keep], covered[keep], logw[keep]
    if not keep.any():
        return np.full((n_t, n_d), nan), np.full(n_t, nan), np.full(n_d, nan), _NEG_INF
    log_w = float(_lse(logw, 0))
    w = np.exp(logw - log_w)
    pair = np.zeros((n_t, n_d))
    h_idx, d_idx = np.nonzero(assigned)
    np.add.at(pair, (cols[h_idx, d_idx], d_idx), w[h_idx])
    p_miss = (w[:, None] * ~covered).sum(axis=0)
    p_none = (w[:, None] * ~assigned).sum(axis=0)
    return pair, p_miss, p_none, log_w


# --------------------------------------------------------------------------------------------


def _validate(
    n_tracks: int,
    n_dets: int,
    track: ArrayLike,
    det: ArrayLike,
    log_lik: ArrayLike,
    p_d: ArrayLike,
    beta_fd: float,
    beta_nt: float,
    exact_max: int,
    k: int,
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64], NDArray[np.float64]]:
    for key, v, lo in (("n_tracks", n_tracks, 0), ("n_dets", n_dets, 0), ("k", k, 1)):
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < lo:
            raise InputError(f"{key} must be an integer >= {lo}, got {v!r}", key)
    if isinstance(exact_max, bool) or not isinstance(exact_max, int | np.integer):
        raise InputError(f"exact_max must be an integer, got {exact_max!r}", "exact_max")
    if not 0 <= exact_max <= 20:
        raise InputError(f"exact_max must be in 0 .. 20, got {exact_max}", "exact_max")
    t = np.asarray(track, dtype=np.intp).ravel()
    d = np.asarray(det, dtype=np.intp).ravel()
    ll = np.asarray(log_lik, dtype=float).ravel()
    if not t.size == d.size == ll.size:
        raise InputError(
            f"track, det and log_lik must have one entry per pair, got {t.size}, {d.size}, "
            f"{ll.size}",
            "pairs",
        )
    if t.size and (t.min() < 0 or t.max() >= n_tracks or d.min() < 0 or d.max() >= n_dets):
        raise InputError("a pair's track or detection index is out of range", "pairs")
    if np.isnan(ll).any() or np.isposinf(ll).any():
        raise InputError("log_lik must be finite or -inf (an impossible pair)", "log_lik")
    if t.size and np.unique(t * n_dets + d).size != t.size:
        raise InputError("a (track, detection) pair appears twice", "pairs")
    pd = np.broadcast_to(np.asarray(p_d, dtype=float), (n_tracks,)).copy()
    if not np.all((pd >= 0.0) & (pd <= 1.0)):
        raise InputError("p_d must be in [0, 1]", "tracker.p_d")
    for name, val in (("beta_fd", beta_fd), ("beta_nt", beta_nt)):
        if not (math.isfinite(val) and val >= 0.0):
            raise InputError(f"{name} must be finite and >= 0, got {val}", f"tracker.{name}")
    return t, d, ll, pd


def jpda_marginals(
    n_tracks: int,
    n_dets: int,
    track: ArrayLike,
    det: ArrayLike,
    log_lik: ArrayLike,
    p_d: ArrayLike,
    beta_fd: float,
    beta_nt: float,
    *,
    exact_max: int = EXACT_MAX,
    k: int = K_BEST,
    log_domain: bool = False,
    max_cluster: int = MAX_CLUSTER,
) -> JpdaMarginals:
    """The JPDA marginals of a scan (eq_joint_association_probability; module docstring).

    Parameters
    ----------
    n_tracks, n_dets : int
        Numbers of tracks and detections of the scan.
    track, det : int arrays (M,)
        The gated pairs, each (track, detection) at most once.
    log_lik : float array (M,)
        ln N(z_j; h(x_i^-), S_ij) of each pair (V_z = 1 unit, e.g.
        ``-0.5 * ScanPairs.neg_log_likelihood2()``); ``-inf`` for an impossible pair.
    p_d : float or float array (N_T,)
        Detection probability of every track, in [0, 1].
    beta_fd, beta_nt : float
        False-detection and new-target densities; an unassigned detection has the factor
        beta_fd + beta_nt.
    exact_max : int
        Clusters of width W <= exact_max are exact (O(R 2^W W), see the module docstring and
        :attr:`JpdaMarginals.width`); wider ones use the ``k`` best hypotheses.
        ``exact_max = 0`` sends every cluster that has a pair to the k best.
    k : int
        Number of hypotheses per approximated cluster.
    log_domain : bool
        Run the exact passes in the log domain (logsumexp) instead of the rescaled linear
        domain; slower, the same marginals to rounding (a cross-check).
    max_cluster : int
        A cluster above the exact limit with more than ``max_cluster`` detections takes the
        marginals of its best hypothesis alone (0 or 1; from the sparse assignment on its pairs)
        with a :class:`~tracker.errors.ClusterSizeWarning`, so that a dense scan stays in bounded
        memory; with P_D = 1 or beta_FD + beta_NT = 0 it keeps the k best.

    Returns
    -------
    JpdaMarginals
        ``pair`` aligned with the input pairs, ``miss`` per track, ``none`` per detection.
    """
    t, d, ll, pd = _validate(
        n_tracks, n_dets, track, det, log_lik, p_d, beta_fd, beta_nt, exact_max, k
    )
    if isinstance(max_cluster, bool) or not isinstance(max_cluster, int | np.integer):
        raise InputError(f"max_cluster must be an integer, got {max_cluster!r}", "max_cluster")
    if max_cluster < 1:
        raise InputError(f"max_cluster must be >= 1, got {max_cluster}", "max_cluster")
    return _marginals(
        n_tracks, n_dets, t, d, ll, pd, beta_fd, beta_nt, exact_max, k, log_domain, max_cluster
    )


def _marginals(
    n_tracks: int,
    n_dets: int,
    t: NDArray[np.intp],
    d: NDArray[np.intp],
    ll: NDArray[np.float64],
    pd: NDArray[np.float64],
    beta_fd: float,
    beta_nt: float,
    exact_max: int,
    k: int,
    log_domain: bool,
    max_cluster: int = MAX_CLUSTER,
) -> JpdaMarginals:
    """:func:`jpda_marginals` of arguments already checked (``pd`` one entry per track)."""
    n_pairs = t.size
    log_miss = _log(1.0 - pd)  # (N_T,)
    beta = beta_fd + beta_nt
    log_none = math.log(beta) if beta > 0.0 else _NEG_INF
    with np.errstate(divide="ignore"):
        log_a = ll + _log(pd[t])  # (M,)
    edge = np.isfinite(log_a)
    et, ed = t[edge], d[edge]

    # clusters: connected components of tracks 0..N_T-1 and detections N_T..N_T+N_D-1
    n_nodes = n_tracks + n_dets
    lab = component_labels(n_nodes, et, n_tracks + ed)
    n_clusters = int(lab.max()) + 1 if lab.size else 0
    t_lab, d_lab = lab[:n_tracks], lab[n_tracks:]
    nt_c = np.bincount(t_lab, minlength=n_clusters)
    nd_c = np.bincount(d_lab, minlength=n_clusters)
    if (
        exact_max >= 1
        and math.isfinite(log_none)
        and et.size == n_pairs
        and bool(np.isfinite(log_miss).all())
        and not bool((np.minimum(nt_c, nd_c) > 1).any())
    ):  # stars and lone nodes only, every hypothesis possible: the common scan
        return _possible_stars(
            t, d, t_lab, d_lab, nt_c, nd_c, log_a, log_miss, log_none, n_tracks, n_dets
        )

    pair = np.zeros(n_pairs)
    miss = np.empty(n_tracks)
    none = np.empty(n_dets)
    log_norm = np.empty(n_clusters)
    exact = np.ones(n_clusters, bool)

    # clusters without an edge: one isolated track or one isolated detection
    lone = (nt_c == 0) | (nd_c == 0)
    lone_t = lone[t_lab]
    lone_d = lone[d_lab]
    miss[lone_t] = np.where(np.isfinite(log_miss[lone_t]), 1.0, np.nan)
    none[lone_d] = 1.0 if math.isfinite(log_none) else np.nan
    log_norm[t_lab[lone_t]] = log_miss[lone_t]
    log_norm[d_lab[lone_d]] = log_none

    # stars (one track or one detection with edges, width 1): closed form, all at once
    edge_idx = np.flatnonzero(edge)
    star = ~lone & (np.minimum(nt_c, nd_c) == 1) & (exact_max >= 1)
    if star.any():
        _star_clusters(
            star,
            nt_c,
            nd_c,
            t_lab,
            d_lab,
            et,
            ed,
            edge_idx,
            log_a[edge_idx],
            log_miss,
            log_none,
            pair,
            miss,
            none,
            log_norm,
        )

    general = bool((~lone & ~star).any())
    if general:
        # rank of every track / detection inside its cluster
        t_rank = _rank_in_group(t_lab, n_clusters)
        d_rank = _rank_in_group(d_lab, n_clusters)
        # clusters with edges. Rows in reverse Cuthill-McKee order of the gating graph (a narrow
        # band: a column is used by a short run of consecutive rows), columns in slots shared by
        # columns whose runs of rows do not overlap. Up to SLOTS_FROM columns: rows the larger
        # side, one slot per column; wider clusters: the orientation with fewer slots.
        node_lab = lab
        index_rank = np.concatenate([t_rank, d_rank])
        rcm_rank = index_rank.copy()
        if np.any(np.minimum(nt_c, nd_c) > SLOTS_FROM):  # the row order matters for slots only
            graph = coo_matrix((np.ones(et.size), (et, n_tracks + ed)), shape=(n_nodes, n_nodes))
            perm = reverse_cuthill_mckee(graph.tocsr() + graph.T.tocsr(), symmetric_mode=True)
            for side in (perm[perm < n_tracks], perm[perm >= n_tracks]):
                rcm_rank[side] = _rank_in_group(node_lab[side], n_clusters)
        tracks_are_rows = nt_c >= nd_c
        e_lab = t_lab[et]
        slot = index_rank.copy()  # of the column nodes
        width = np.minimum(nt_c, nd_c)
        for c in np.flatnonzero(~lone & (width > SLOTS_FROM)).tolist():
            sel = np.flatnonzero(e_lab == c)
            best: tuple | None = None
            for rows_t in (True, False):
                t_nodes, d_nodes = et[sel], n_tracks + ed[sel]
                row_nodes, col_nodes = (t_nodes, d_nodes) if rows_t else (d_nodes, t_nodes)
                cols, inv = np.unique(col_nodes, return_inverse=True)
                first = np.full(cols.size, np.iinfo(np.intp).max)
                last = np.full(cols.size, -1)
                np.minimum.at(first, inv, rcm_rank[row_nodes])
                np.maximum.at(last, inv, rcm_rank[row_nodes])
                slots, n_slots = _interval_slots(first, last)
                cand = (n_slots, int(nt_c[c] if rows_t else nd_c[c]), rows_t, cols, slots)
                if best is None or cand[:2] < best[:2]:
                    best = cand
            assert best is not None
            width[c], _, tracks_are_rows[c], cols, slot[cols] = best
        n_rows = np.where(tracks_are_rows, nt_c, nd_c)
        is_row = np.concatenate([tracks_are_rows[t_lab], ~tracks_are_rows[d_lab]])
        rank = np.where(is_row, rcm_rank, index_rank)
        slot = np.where(is_row, -1, slot)
        node_factor = np.concatenate([log_miss, np.full(n_dets, log_none)])
        e_rows_t = tracks_are_rows[e_lab]
        e_row_node = np.where(e_rows_t, et, n_tracks + ed)
        e_col_node = np.where(e_rows_t, n_tracks + ed, et)
        e_row = rank[e_row_node]

        col_last = np.full(n_nodes, -1)
        np.maximum.at(col_last, e_col_node, e_row)
        e_slot = slot[e_col_node]

        exact_c = ~lone & (width <= exact_max)
        # batches: same number of slots, rows padded to the next power of two
        row_bucket = np.left_shift(1, np.ceil(np.log2(np.maximum(n_rows, 1))).astype(np.intp))
        key = width * (1 << 20) + row_bucket
        batched = exact_c & ~star
        for kv in np.unique(key[batched]).tolist():
            members = np.flatnonzero(batched & (key == kv))
            w_n = int(width[members[0]])
            r_n = int(n_rows[members].max())
            pos = np.full(n_clusters, -1, np.intp)
            pos[members] = np.arange(members.size)
            b_n = members.size
            a = np.full((b_n, r_n, w_n), _NEG_INF)
            skip = np.zeros((b_n, r_n))  # padding rows: always skipped, factor 1
            close = np.full((b_n, r_n, w_n), np.nan)
            in_batch = pos[e_lab] >= 0
            eb = pos[e_lab[in_batch]]
            a[eb, e_row[in_batch], e_slot[in_batch]] = log_a[edge_idx[in_batch]]
            nodes = np.flatnonzero(pos[node_lab] >= 0)
            nb = pos[node_lab[nodes]]
            row_nodes = is_row[nodes]
            rn, cn = nodes[row_nodes], nodes[~row_nodes]
            skip[nb[row_nodes], rank[rn]] = node_factor[rn]
            close[nb[~row_nodes], col_last[cn], slot[cn]] = node_factor[cn]
            pp, ps, lz = _exact_net(a, skip, close, log_domain)
            log_norm[members] = lz
            # read back: pairs, skipped rows; an unused column is the rest of its probability
            p_edge = pp[eb, e_row[in_batch], e_slot[in_batch]]
            pair[edge_idx[in_batch]] = p_edge
            p_node = np.empty(n_nodes)
            p_node[rn] = ps[nb[row_nodes], rank[rn]]
            used = np.bincount(e_col_node[in_batch], weights=p_edge, minlength=n_nodes)
            p_node[cn] = np.where(
                np.isfinite(node_factor[cn]), np.clip(1.0 - used[cn], 0.0, 1.0), 0.0
            )
            p_node[cn[~np.isfinite(lz[nb[~row_nodes]])]] = np.nan
            t_nodes = nodes[nodes < n_tracks]
            d_nodes = nodes[nodes >= n_tracks]
            miss[t_nodes] = p_node[t_nodes]
            none[d_nodes - n_tracks] = p_node[d_nodes]

        # clusters above the exact limit: the k best hypotheses, one cluster at a time
        for c in np.flatnonzero(~lone & ~exact_c).tolist():
            exact[c] = False
            tc = np.flatnonzero(t_lab == c)
            dc = np.flatnonzero(d_lab == c)
            sel = np.flatnonzero(e_lab == c)
            if (
                dc.size > max_cluster
                and math.isfinite(log_none)
                and np.isfinite(log_miss[tc]).all()
            ):
                log_norm[c] = _best_only_cluster(
                    t_rank[et[sel]],
                    d_rank[ed[sel]],
                    log_a[edge_idx[sel]],
                    log_miss[tc],
                    log_none,
                    edge_idx[sel],
                    tc,
                    dc,
                    pair,
                    miss,
                    none,
                    max_cluster,
                )
                continue
            a = np.full((tc.size, dc.size), _NEG_INF)
            a[t_rank[et[sel]], d_rank[ed[sel]]] = log_a[edge_idx[sel]]
            p_pair, p_miss, p_none, lw = _kbest_cluster(a, log_miss[tc], log_none, k)
            pair[edge_idx[sel]] = p_pair[t_rank[et[sel]], d_rank[ed[sel]]]
            miss[tc] = p_miss
            none[dc] = p_none
            log_norm[c] = lw

    # pairs of an impossible cluster carry NaN like the rest of it
    bad = ~np.isfinite(log_norm)
    if bad.any() and n_pairs:
        pair[bad[t_lab[t]]] = np.nan
    width = np.where(lone, 0, width) if general else np.where(lone, 0, 1)
    return JpdaMarginals(pair, miss, none, t_lab, d_lab, log_norm, exact, width)


def _possible_stars(
    t: NDArray[np.intp],
    d: NDArray[np.intp],
    t_lab: NDArray[np.intp],
    d_lab: NDArray[np.intp],
    nt_c: NDArray[np.intp],
    nd_c: NDArray[np.intp],
    log_a: NDArray[np.float64],
    log_miss: NDArray[np.float64],
    log_none: float,
    n_tracks: int,
    n_dets: int,
) -> JpdaMarginals:
    """The marginals of a scan whose clusters are all stars or lone nodes, with P_D < 1 and
    beta_FD + beta_NT > 0 (every hypothesis possible): :func:`_star_clusters`' closed form
    relative to each cluster's "no pair" hypothesis.

    Hypothesis e (the pair e alone) has weight w_e = w_0 + r_e against "no pair"'s w_0, with
    r_e = ln a_ij - ln(1 - P_D,i) - ln(beta_FD + beta_NT); so beta_ij = e^{r_e} / (1 + sum e^r),
    the centre's "no pair" 1 / (1 + sum e^r), a leaf's 1 - beta of its edge, and
    ln Z = w_0 + ln(1 + sum e^r), each sum over the cluster's edges (shifted by their largest
    r, at least 0, against overflow).
    """
    n_c = nt_c.size
    e_lab = t_lab[t]
    r = log_a - log_miss[t] - log_none
    top = np.zeros(n_c)
    np.maximum.at(top, e_lab, r)
    ex = np.exp(r - top[e_lab])
    base = np.exp(-top)
    total = base + np.bincount(e_lab, weights=ex, minlength=n_c)
    pair = ex / total[e_lab]
    p0 = base / total
    w0 = np.bincount(t_lab, weights=log_miss, minlength=n_c) + nd_c * log_none
    used_t = np.bincount(t, weights=pair, minlength=n_tracks)
    used_d = np.bincount(d, weights=pair, minlength=n_dets)
    miss = np.where(nt_c[t_lab] == 1, p0[t_lab], np.clip(1.0 - used_t, 0.0, 1.0))
    none = np.where(nd_c[d_lab] == 1, p0[d_lab], np.clip(1.0 - used_d, 0.0, 1.0))
    lone = (nt_c == 0) | (nd_c == 0)
    return JpdaMarginals(
        pair,
        miss,
        none,
        t_lab,
        d_lab,
        w0 + top + np.log(total),
        np.ones(n_c, bool),
        np.where(lone, 0, 1),
    )


def _star_clusters(
    star: NDArray[np.bool_],
    nt_c: NDArray[np.intp],
    nd_c: NDArray[np.intp],
    t_lab: NDArray[np.intp],
    d_lab: NDArray[np.intp],
    et: NDArray[np.intp],
    ed: NDArray[np.intp],
    edge_idx: NDArray[np.intp],
    log_a_e: NDArray[np.float64],
    log_miss: NDArray[np.float64],
    log_none: float,
    pair: NDArray[np.float64],
    miss: NDArray[np.float64],
    none: NDArray[np.float64],
    log_norm: NDArray[np.float64],
) -> None:
    """Marginals of the clusters ``star`` (one track, or one detection, with edges), in place.

    A star's joint hypotheses are "no pair" and one per edge e = (i, j), so with the weights of
    the module docstring

        w_0 = sum_i ln(1 - P_D,i) + N_D ln(beta_FD + beta_NT),
        w_e = ln a_ij + sum_{k != i} ln(1 - P_D,k) + (N_D - 1) ln(beta_FD + beta_NT),

    beta_ij = exp(w_e - ln Z), ln Z = logsumexp(w_0, w_e ...); the star's centre has
    probability exp(w_0 - ln Z) of no pair, every leaf 1 - beta of its one edge.
    """
    n_c = star.size
    e_lab = t_lab[et]
    es = np.flatnonzero(star[e_lab])
    et, ed, e_lab, log_a_e, edge_idx = et[es], ed[es], e_lab[es], log_a_e[es], edge_idx[es]
    fin = np.isfinite(log_miss)
    miss_sum = np.bincount(t_lab, weights=np.where(fin, log_miss, 0.0), minlength=n_c)
    miss_zero = np.bincount(t_lab, weights=~fin, minlength=n_c)  # tracks with P_D = 1
    with np.errstate(invalid="ignore"):
        w0 = np.where(miss_zero > 0, _NEG_INF, miss_sum) + nd_c * log_none
        others_zero = miss_zero[e_lab] - ~fin[et] > 0
        others = np.where(
            others_zero, _NEG_INF, miss_sum[e_lab] - np.where(fin[et], log_miss[et], 0.0)
        )
        rest = np.where(nd_c[e_lab] > 1, (nd_c[e_lab] - 1) * log_none, 0.0)
    w = log_a_e + others + rest
    top = w0.copy()
    np.maximum.at(top, e_lab, w)
    top = np.where(np.isfinite(top), top, 0.0)
    total = np.exp(w0 - top) + np.bincount(e_lab, weights=np.exp(w - top[e_lab]), minlength=n_c)
    with np.errstate(divide="ignore"):
        lz = np.log(total) + top
    ok = np.isfinite(lz)
    with np.errstate(invalid="ignore"):  # -inf - -inf in an impossible cluster: NaN as wanted
        p_e = np.where(ok[e_lab], np.exp(w - lz[e_lab]), np.nan)
        p0 = np.where(ok, np.exp(w0 - lz), np.nan)
    pair[edge_idx] = p_e
    used_t = np.bincount(et, weights=p_e, minlength=t_lab.size)
    used_d = np.bincount(ed, weights=p_e, minlength=d_lab.size)
    ts = np.flatnonzero(star[t_lab])
    ds = np.flatnonzero(star[d_lab])
    ct, cd = t_lab[ts], d_lab[ds]
    one_t = nt_c == 1
    rest_t = np.minimum(np.maximum(1.0 - used_t[ts], 0.0), 1.0)  # a leaf: 1 - its one edge
    rest_d = np.minimum(np.maximum(1.0 - used_d[ds], 0.0), 1.0)
    miss[ts] = np.where(ok[ct], np.where(one_t[ct], p0[ct], rest_t), np.nan)
    none[ds] = np.where(ok[cd], np.where(one_t[cd], rest_d, p0[cd]), np.nan)
    log_norm[star] = lz[star]


def _best_only_cluster(
    t_loc: NDArray[np.intp],
    d_loc: NDArray[np.intp],
    log_a_e: NDArray[np.float64],
    log_miss_c: NDArray[np.float64],
    log_none: float,
    pair_idx: NDArray[np.intp],
    tc: NDArray[np.intp],
    dc: NDArray[np.intp],
    pair: NDArray[np.float64],
    miss: NDArray[np.float64],
    none: NDArray[np.float64],
    max_cluster: int,
) -> float:
    """Marginals of a cluster of more than ``max_cluster`` detections from its best hypothesis
    alone (probability 1), found by the sparse assignment on its pairs in coordinate form (no
    dense matrix, no k best), in place; returns that hypothesis's log weight. Warns with
    :class:`~tracker.errors.ClusterSizeWarning`. Needs P_D < 1 and beta_FD + beta_NT > 0."""
    n_t, n_d = tc.size, dc.size
    cost = -2.0 * (log_a_e - log_miss_c[t_loc])  # the truncated matrix's track entries
    lab = sparse_best_assignment(n_d, n_t, d_loc, t_loc, cost, np.full(n_d, -2.0 * log_none))
    taken = lab[d_loc] == t_loc
    pair[pair_idx] = taken.astype(float)
    covered = np.zeros(n_t, bool)
    covered[lab[lab >= 0]] = True
    miss[tc] = (~covered).astype(float)
    none[dc] = (lab < 0).astype(float)
    warnings.warn(
        f"jpda: a cluster of {n_d} detections and {n_t} tracks is larger than max_cluster = "
        f"{max_cluster}: its marginals are those of its best hypothesis alone in this scan "
        "(no k-best ranking)",
        ClusterSizeWarning,
        stacklevel=5,
    )
    return float(
        np.sum(log_a_e[taken]) + np.sum(log_miss_c[~covered]) + np.count_nonzero(lab < 0) * log_none
    )


def _rank_in_group(labels: NDArray[np.intp], n_groups: int) -> NDArray[np.intp]:
    """Position of every element among the elements of its group, in index order."""
    order = np.argsort(labels, kind="stable")
    counts = np.bincount(labels, minlength=n_groups)
    starts = np.cumsum(counts) - counts
    rank = np.empty(labels.size, np.intp)
    rank[order] = np.arange(labels.size) - np.repeat(starts, counts)
    return rank


def jpda_marginals_from_pairs(
    pairs: ScanPairs,
    params: AssociationParams,
    p_d: ArrayLike | None = None,
    *,
    exact_max: int = EXACT_MAX,
    k: int = K_BEST,
    log_domain: bool = False,
    max_cluster: int = MAX_CLUSTER,
) -> JpdaMarginals:
    """:func:`jpda_marginals` of a scan's gated pairs with ``params``' densities.

    The pair terms are ln N(z_j; h(x_i^-), S_ij) = -(d2_Maha + ln|S| + n ln 2pi) / 2;
    ``p_d`` (per track) overrides ``params.p_d``.
    """
    checked = all(isinstance(v, int) for v in (exact_max, k, max_cluster))
    if p_d is not None or not checked:
        return jpda_marginals(
            pairs.n_tracks,
            pairs.n_dets,
            pairs.track,
            pairs.det,
            -0.5 * pairs.neg_log_likelihood2(),
            params.p_d if p_d is None else p_d,
            params.beta_fd,
            params.beta_nt,
            exact_max=exact_max,
            k=k,
            log_domain=log_domain,
            max_cluster=max_cluster,
        )
    # the pairs are distinct and in range, and params are checked: nothing left to validate
    if not (0 <= exact_max <= 20 and k >= 1 and max_cluster >= 1):
        raise InputError(
            f"exact_max must be in 0 .. 20, k and max_cluster >= 1, got {exact_max}, {k}, "
            f"{max_cluster}",
            "k",
        )
    return _marginals(
        pairs.n_tracks,
        pairs.n_dets,
        pairs.track,
        pairs.det,
        -0.5 * pairs.neg_log_likelihood2(),
        np.full(pairs.n_tracks, float(params.p_d)),
        params.beta_fd,
        params.beta_nt,
        exact_max,
        k,
        log_domain,
        max_cluster,
    )
