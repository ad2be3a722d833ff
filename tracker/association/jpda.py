"""Joint probabilistic data association (JPDA): the marginal association probabilities of a scan.

The joint hypotheses and their probability are those of the paper's joint association
probability (eq_joint_association_probability; docs/strategies.md): a joint hypothesis theta
gives each track at most one detection and each detection at most one track, and

    P(theta) ∝ prod_{(i, j) in theta} P_D,i N(z_j; h(x_i^-), S_ij)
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
``scipy.sparse.csgraph.connected_components``), so the marginals are computed cluster by
cluster. Isolated tracks and isolated detections (no edge) are closed form. Every computation is
in the log domain; a probability of zero (P_D = 1 for a miss, beta_FD + beta_NT = 0 for an
unassigned detection, a gated-out pair) is ``-inf``.

Exact method (clusters with min(N_T, N_D) <= ``exact_max``)
----------------------------------------------------------
Forward-backward dynamic programming over the larger side of the cluster (the *rows*), with the
state the set (bitmask) of already-used members of the smaller side (the *columns*). With tracks
as rows and detections as columns, ``f_r(m)`` is the summed weight of every assignment of the
first ``r`` tracks that uses exactly the detections in ``m``:

    f_{r+1}(m) = f_r(m) (1 - P_D,r)  +  sum_{c in m} f_r(m \\ c) a_rc ,     f_0 = [m = 0],

and the backward pass ``g_r(m)`` sums the completions of rows ``r ..`` from state ``m``, with
``g_R(m) = prod_{c not in m} (beta_FD + beta_NT)``. Then, with ``Z = g_0(0)``,

    beta_rc = sum_{m not containing c} f_r(m) a_rc g_{r+1}(m + c) / Z,
    P(row r skipped)   = sum_m f_r(m) (1 - P_D,r) g_{r+1}(m) / Z,
    P(column c unused) = sum_{m not containing c} f_R(m) g_R(m) / Z.

When there are fewer tracks than detections the roles swap (detections are rows, whose skip
factor is beta_FD + beta_NT; tracks are columns, whose unused factor is 1 - P_D): only per-row
and per-column factors change. The state space is the 2^C subsets of the C = min(N_T, N_D)
columns, so a cluster costs O(R 2^C C) time and O(R 2^C) memory, R = max(N_T, N_D) — linear in
the larger side, against the up to sum_k C(R, k) C! / (C - k)! joint hypotheses of enumeration.
This is the same net as efficient hypothesis management (Maskell's EHM: the hypotheses of the
first r tracks merged by the detections they leave usable), keyed here by the full used set of
the smaller side, which keeps it a dense array that is vectorised over the 2^C states and over
all the clusters of the same C at once (a batch of clusters, padded to a common number of rows
with rows that are always skipped with factor 1). The loop in Python is over the rows of the
largest cluster of each batch, never over pairs. The default limit ``EXACT_MAX = 12``
(4096 states) keeps a cluster below about 10 ms per 10 rows; see benchmarks/bench_jpda.py.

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

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from tracker.association.murty import k_best_assignments
from tracker.association.pairs import ScanPairs
from tracker.association.strategy import AssociationParams
from tracker.errors import InputError

__all__ = [
    "EXACT_MAX",
    "K_BEST",
    "JpdaMarginals",
    "jpda_marginals",
    "jpda_marginals_from_pairs",
]

#: Largest min(N_T, N_D) of a cluster whose marginals are computed exactly (2^EXACT_MAX states).
EXACT_MAX = 12
#: Number of hypotheses behind the marginals of a cluster above the exact limit.
K_BEST = 200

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
    """

    pair: NDArray[np.float64]
    miss: NDArray[np.float64]
    none: NDArray[np.float64]
    track_cluster: NDArray[np.intp]
    det_cluster: NDArray[np.intp]
    log_norm: NDArray[np.float64]
    exact: NDArray[np.bool_]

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


def _probabilities(logp: NDArray[np.float64], log_norm: NDArray[np.float64]) -> NDArray:
    """exp(logp - log_norm), NaN where the normaliser is -inf (no possible hypothesis)."""
    with np.errstate(invalid="ignore"):
        out = np.exp(logp - log_norm)
    return np.where(np.isfinite(log_norm), out, np.nan)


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


def _exact_batch_log(
    a: NDArray[np.float64], skip: NDArray[np.float64], unused: NDArray[np.float64]
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Exact marginals of a batch of B clusters with R rows and C columns.

    ``a (B, R, C)``: log weight of row r taking column c (-inf: not possible); ``skip (B, R)``:
    log factor of a row left without a column; ``unused (B, C)``: log factor of a column no
    row takes. Returns ``(pair (B, R, C), skip (B, R), unused (B, C), log_z (B,))``: the
    marginal probabilities (NaN for a cluster without a possible hypothesis) and the log
    normaliser. Everything in the log domain.
    """
    n_b, n_r, n_c = a.shape
    flip, has = _mask_tables(n_c)
    n_m = flip.shape[0]
    f = np.empty((n_r + 1, n_b, n_m))
    f[0] = _NEG_INF
    f[0, :, 0] = 0.0
    for r in range(n_r):
        take = f[r][:, flip] + a[:, r, None, :]  # (B, M, C): m reached from m \ c
        take = np.where(has, take, _NEG_INF)
        f[r + 1] = np.logaddexp(f[r] + skip[:, r, None], _lse(take, -1))
    # g_R(m): the unused factor of every column outside m
    g_end = np.where(has[None, :, :], 0.0, unused[:, None, :]).sum(axis=-1)  # (B, M)
    g = np.empty((n_r + 1, n_b, n_m))
    g[n_r] = g_end
    for r in range(n_r - 1, -1, -1):
        take = g[r + 1][:, flip] + a[:, r, None, :]  # from m, row r takes c not in m
        take = np.where(has, _NEG_INF, take)
        g[r] = np.logaddexp(g[r + 1] + skip[:, r, None], _lse(take, -1))
    log_z = g[0][:, 0]
    log_pair = np.empty((n_b, n_r, n_c))
    log_skip = np.empty((n_b, n_r))
    for r in range(n_r):
        both = f[r][:, :, None] + g[r + 1][:, flip]  # (B, M, C): m without c, then m + c
        both = np.where(has, _NEG_INF, both)
        log_pair[:, r, :] = _lse(both, 1) + a[:, r, :]
        log_skip[:, r] = _lse(f[r] + g[r + 1], 1) + skip[:, r]
    end = np.where(has[None, :, :], _NEG_INF, (f[n_r] + g_end)[:, :, None])  # (B, M, C)
    log_unused = _lse(end, 1)
    return (
        _probabilities(log_pair, log_z[:, None, None]),
        _probabilities(log_skip, log_z[:, None]),
        _probabilities(log_unused, log_z[:, None]),
        log_z,
    )


def _exact_batch(
    a: NDArray[np.float64], skip: NDArray[np.float64], unused: NDArray[np.float64]
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """:func:`_exact_batch_log` in the linear domain, rescaled after every row.

    Every row's factors are divided by their largest (so they lie in [0, 1]) and every layer of
    the forward and backward passes by its largest state, the logarithms of the scales kept
    apart (as in the scaled forward-backward of hidden Markov models): the passes are sums of
    products without exp or log. A state below 1e-308 of its layer's largest underflows to 0,
    a change far below rounding; a cluster whose normaliser underflows entirely (only such
    states possible) is recomputed in the log domain. Returns probabilities, as
    :func:`_exact_batch_log`.
    """
    n_b, n_r, n_c = a.shape
    flip, has = _mask_tables(n_c)
    hasf = has.astype(float)
    nothasf = 1.0 - hasf
    n_m = flip.shape[0]
    row_max = np.maximum(a.max(axis=2, initial=_NEG_INF), skip)
    row_max = np.where(np.isfinite(row_max), row_max, 0.0)
    A = np.exp(a - row_max[:, :, None])
    Sk = np.exp(skip - row_max)
    lg_end = np.where(has[None, :, :], 0.0, unused[:, None, :]).sum(axis=-1)  # (B, M)
    end_max = lg_end.max(axis=1)
    end_max = np.where(np.isfinite(end_max), end_max, 0.0)
    g_end = np.exp(lg_end - end_max[:, None])

    def rescale(v: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        mx = v.max(axis=1)
        mx = np.where(mx > 0.0, mx, 1.0)
        return v / mx[:, None], np.log(mx)

    f = np.empty((n_r + 1, n_b, n_m))
    cf = np.zeros((n_r + 1, n_b))
    f[0] = 0.0
    f[0, :, 0] = 1.0
    for r in range(n_r):
        take = (f[r][:, flip] * (hasf[None, :, :] * A[:, r, None, :])).sum(axis=-1)
        f[r + 1], lc = rescale(f[r] * Sk[:, r, None] + take)
        cf[r + 1] = cf[r] + lc
    g = np.empty((n_r + 1, n_b, n_m))
    cg = np.zeros((n_r + 1, n_b))
    g[n_r], cg[n_r] = g_end, end_max
    for r in range(n_r - 1, -1, -1):
        take = (g[r + 1][:, flip] * (nothasf[None, :, :] * A[:, r, None, :])).sum(axis=-1)
        g[r], lc = rescale(g[r + 1] * Sk[:, r, None] + take)
        cg[r] = cg[r + 1] + lc
    z = g[0][:, 0]
    with np.errstate(divide="ignore"):
        log_z = np.log(z) + cg[0] + row_max.sum(axis=1)
    p_pair = np.empty((n_b, n_r, n_c))
    p_skip = np.empty((n_b, n_r))
    with np.errstate(divide="ignore", invalid="ignore"):
        for r in range(n_r):
            scale = np.exp(cf[r] + cg[r + 1] - cg[0]) / z  # (B,)
            both = np.einsum("bm,bmc->bc", f[r], g[r + 1][:, flip] * nothasf[None, :, :])
            p_pair[:, r, :] = both * A[:, r, :] * scale[:, None]
            p_skip[:, r] = np.einsum("bm,bm->b", f[r], g[r + 1]) * Sk[:, r] * scale
        scale = np.exp(cf[n_r] + end_max - cg[0]) / z
        p_unused = np.einsum("bm,mc->bc", f[n_r] * g_end, nothasf) * scale[:, None]
    low = ~(z > 0.0)
    if low.any():  # underflow (or no possible hypothesis): the log domain decides
        lp, ls, lu, lz = _exact_batch_log(a[low], skip[low], unused[low])
        p_pair[low], p_skip[low], p_unused[low], log_z[low] = lp, ls, lu, lz
    return p_pair, p_skip, p_unused, log_z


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
        Clusters with min(N_T, N_D) <= exact_max are exact (O(R 2^C C), see the module
        docstring); larger ones use the ``k`` best hypotheses. ``exact_max = 0`` sends every
        cluster that has a pair to the k best.
    k : int
        Number of hypotheses per approximated cluster.
    log_domain : bool
        Run the exact passes in the log domain (logsumexp) instead of the rescaled linear
        domain; slower, the same marginals to rounding (a cross-check).

    Returns
    -------
    JpdaMarginals
        ``pair`` aligned with the input pairs, ``miss`` per track, ``none`` per detection.
    """
    t, d, ll, pd = _validate(
        n_tracks, n_dets, track, det, log_lik, p_d, beta_fd, beta_nt, exact_max, k
    )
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
    graph = coo_matrix((np.ones(et.size), (et, n_tracks + ed)), shape=(n_nodes, n_nodes))
    n_clusters, lab = connected_components(graph, directed=False)
    lab = lab.astype(np.intp)
    t_lab, d_lab = lab[:n_tracks], lab[n_tracks:]
    nt_c = np.bincount(t_lab, minlength=n_clusters)
    nd_c = np.bincount(d_lab, minlength=n_clusters)
    # rank of every track / detection inside its cluster
    t_rank = _rank_in_group(t_lab, n_clusters)
    d_rank = _rank_in_group(d_lab, n_clusters)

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

    # clusters with edges: rows the larger side, columns the smaller
    tracks_are_rows = nt_c >= nd_c
    n_cols = np.where(tracks_are_rows, nd_c, nt_c)
    n_rows = np.where(tracks_are_rows, nt_c, nd_c)
    e_lab = t_lab[et]
    e_row = np.where(tracks_are_rows[e_lab], t_rank[et], d_rank[ed])
    e_col = np.where(tracks_are_rows[e_lab], d_rank[ed], t_rank[et])
    edge_idx = np.flatnonzero(edge)

    exact_c = ~lone & (n_cols <= exact_max)
    # batches: same number of columns, rows padded to the next power of two
    row_bucket = np.left_shift(1, np.ceil(np.log2(np.maximum(n_rows, 1))).astype(np.intp))
    key = n_cols * (1 << 20) + row_bucket
    for kv in np.unique(key[exact_c]).tolist():
        members = np.flatnonzero(exact_c & (key == kv))
        c_n = int(n_cols[members[0]])
        r_n = int(n_rows[members].max())
        slot = np.full(n_clusters, -1, np.intp)
        slot[members] = np.arange(members.size)
        b_n = members.size
        a = np.full((b_n, r_n, c_n), _NEG_INF)
        skip = np.zeros((b_n, r_n))  # padding rows: always skipped, factor 1
        unused = np.zeros((b_n, c_n))
        sel = slot[e_lab] >= 0
        a[slot[e_lab[sel]], e_row[sel], e_col[sel]] = log_a[edge_idx[sel]]
        # per-row and per-column factors: miss for tracks, none for detections
        tm = slot[t_lab] >= 0
        tb, tr = slot[t_lab[tm]], t_rank[tm]
        rows_t = tracks_are_rows[t_lab[tm]]
        skip[tb[rows_t], tr[rows_t]] = log_miss[tm][rows_t]
        unused[tb[~rows_t], tr[~rows_t]] = log_miss[tm][~rows_t]
        dm = slot[d_lab] >= 0
        db, dr = slot[d_lab[dm]], d_rank[dm]
        rows_d = ~tracks_are_rows[d_lab[dm]]
        skip[db[rows_d], dr[rows_d]] = log_none
        unused[db[~rows_d], dr[~rows_d]] = log_none
        pp, ps, pu, lz = (_exact_batch_log if log_domain else _exact_batch)(a, skip, unused)
        log_norm[members] = lz
        # read back
        pb = slot[e_lab[sel]]
        pair[edge_idx[sel]] = pp[pb, e_row[sel], e_col[sel]]
        t_idx = np.flatnonzero(tm)
        p_rows = ps[tb, np.minimum(tr, r_n - 1)]
        p_cols = pu[tb, np.minimum(tr, c_n - 1)]
        miss[t_idx] = np.where(rows_t, p_rows, p_cols)
        d_idx = np.flatnonzero(dm)
        p_rows = ps[db, np.minimum(dr, r_n - 1)]
        p_cols = pu[db, np.minimum(dr, c_n - 1)]
        none[d_idx] = np.where(rows_d, p_rows, p_cols)

    # clusters above the exact limit: the k best hypotheses, one cluster at a time
    for c in np.flatnonzero(~lone & ~exact_c).tolist():
        exact[c] = False
        tc = np.flatnonzero(t_lab == c)
        dc = np.flatnonzero(d_lab == c)
        sel = np.flatnonzero(e_lab == c)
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
    return JpdaMarginals(pair, miss, none, t_lab, d_lab, log_norm, exact)


def _rank_in_group(labels: NDArray[np.intp], n_groups: int) -> NDArray[np.intp]:
    """Position of every element among the elements of its group, in index order."""
    order = np.argsort(labels, kind="stable")
    counts = np.bincount(labels, minlength=n_groups)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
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
) -> JpdaMarginals:
    """:func:`jpda_marginals` of a scan's gated pairs with ``params``' densities.

    The pair terms are ln N(z_j; h(x_i^-), S_ij) = -(d2_Maha + ln|S| + n ln 2pi) / 2;
    ``p_d`` (per track) overrides ``params.p_d``.
    """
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
    )
