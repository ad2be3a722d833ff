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
``none[j] + sum_i pair[i, j] = 1``. A probability of zero (P_D = 1 for a miss,
beta_FD + beta_NT = 0 for an unassigned detection, a gated-out pair) is a log weight of ``-inf``.

Clusters
--------
The distribution factorises over the connected components of the gating graph (tracks and
detections as nodes, gated pairs of non-zero likelihood as edges;
:mod:`tracker.association.jpda_graph`), so the marginals are computed cluster by cluster, each
kind of cluster by one method, all clusters of a kind at once:

* an isolated track or detection (no edge) has the one hypothesis "no pair";
* a star (one track with its detections, or one detection with its tracks) is closed form
  (:mod:`tracker.association.jpda_stars`);
* a cluster of width W <= ``exact_max`` (W the number of column slots,
  :mod:`tracker.association.jpda_slots`) is exact: forward-backward over its rows, the net of
  efficient hypothesis management (:mod:`tracker.association.jpda_net`), in batches of clusters
  of one width (:mod:`tracker.association.jpda_exact`), at O(R 2^W W) for R rows. The default
  limit ``EXACT_MAX = 12`` is 4096 states per row (timings: benchmarks/README.md,
  bench_jpda.py);
* a wider cluster takes the marginals of its ``k`` best hypotheses (default ``K_BEST = 200``),
  renormalised, and one of more than ``max_cluster`` detections those of its best alone
  (:mod:`tracker.association.jpda_kbest`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tracker.association.jpda_graph import ClusterGraph, cluster_graph
from tracker.association.jpda_result import JpdaMarginals, MarginalArrays
from tracker.association.jpda_stars import possible_star_marginals, star_marginals
from tracker.association.pairs import ScanPairs
from tracker.association.strategy import AssociationParams
from tracker.errors import InputError

__all__ = [
    "EXACT_MAX",
    "EXACT_MAX_LIMIT",
    "K_BEST",
    "MAX_CLUSTER",
    "JpdaLimits",
    "JpdaMarginals",
    "jpda_marginals",
    "jpda_marginals_from_pairs",
]

#: Largest width (column slots) of a cluster whose marginals are computed exactly (2^EXACT_MAX
#: states per row).
EXACT_MAX = 12
#: The largest ``exact_max`` accepted (2^20 states per row).
EXACT_MAX_LIMIT = 20
#: Number of hypotheses behind the marginals of a cluster above the exact limit.
K_BEST = 200
#: Most detections of a cluster whose marginals come from its k best hypotheses; a larger one
#: takes its best hypothesis alone (bounded memory and work on a dense scan).
MAX_CLUSTER = 100


@dataclass(frozen=True)
class JpdaLimits:
    """Which method a cluster takes (see :func:`jpda_marginals` for each field)."""

    exact_max: int = EXACT_MAX
    k: int = K_BEST
    log_domain: bool = False
    max_cluster: int = MAX_CLUSTER

    def __post_init__(self) -> None:
        e, k, m = self.exact_max, self.k, self.max_cluster
        if type(e) is int and type(k) is int and type(m) is int:  # the usual call: ints
            if 0 <= e <= EXACT_MAX_LIMIT and k >= 1 and m >= 1:
                return
        for key, low in (("exact_max", 0), ("k", 1), ("max_cluster", 1)):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < low:
                raise InputError(f"{key} must be an integer >= {low}, got {v!r}", key)
        if self.exact_max > EXACT_MAX_LIMIT:
            raise InputError(
                f"exact_max must be in 0 .. {EXACT_MAX_LIMIT}, got {self.exact_max}", "exact_max"
            )


def _checked_pairs(
    n_tracks: int,
    n_dets: int,
    track: ArrayLike,
    det: ArrayLike,
    log_lik: ArrayLike,
    p_d: ArrayLike,
    beta_fd: float,
    beta_nt: float,
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64], NDArray[np.float64]]:
    """``(track, det, log_lik, p_d per track)`` as arrays, or an InputError naming the bad
    argument."""
    for key, v in (("n_tracks", n_tracks), ("n_dets", n_dets)):
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 0:
            raise InputError(f"{key} must be an integer >= 0, got {v!r}", key)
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
        raise InputError("p_d must be in [0, 1]", "p_d")
    for name, val in (("beta_fd", beta_fd), ("beta_nt", beta_nt)):
        if not (math.isfinite(val) and val >= 0.0):
            raise InputError(f"{name} must be finite and >= 0, got {val}", name)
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
        Clusters of width W <= exact_max (at most ``EXACT_MAX_LIMIT``) are exact
        (O(R 2^W W), see :attr:`JpdaMarginals.width`); wider ones use the ``k`` best
        hypotheses. ``exact_max = 0`` sends every cluster that has a pair to the k best.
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
    limits = JpdaLimits(exact_max, k, log_domain, max_cluster)
    t, d, ll, pd = _checked_pairs(n_tracks, n_dets, track, det, log_lik, p_d, beta_fd, beta_nt)
    return _marginals(cluster_graph(n_tracks, n_dets, t, d, ll, pd, beta_fd + beta_nt), limits)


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

    The pair terms are ln N(z_j; h(x_i^-), S_ij) = -(d2_Maha + ln|S| + n ln 2pi) / 2, less
    ln(lambda_j / lambda) where detection scores give detection j its own unassigned density
    (:meth:`ScanPairs.unassigned_shift`); ``p_d`` (per track) overrides ``params.p_d``.
    """
    limits = JpdaLimits(exact_max, k, log_domain, max_cluster)
    n_t, n_d = pairs.n_tracks, pairs.n_dets
    t, d, ll = pairs.track, pairs.det, -0.5 * pairs.neg_log_likelihood2()
    shift = pairs.unassigned_shift(params.beta_fd, params.beta_nt)
    if shift is not None:  # each detection's own beta_FD (tracker.lifecycle.confidence)
        ll = ll - 0.5 * shift[d]
    if p_d is None:  # the pairs are distinct and in range, and params are checked
        pd = np.full(n_t, float(params.p_d))
    else:
        t, d, ll, pd = _checked_pairs(n_t, n_d, t, d, ll, p_d, params.beta_fd, params.beta_nt)
    return _marginals(
        cluster_graph(n_t, n_d, t, d, ll, pd, params.beta_fd + params.beta_nt), limits
    )


def _lone_marginals(g: ClusterGraph, lone: NDArray[np.bool_], out: MarginalArrays) -> None:
    """The clusters ``lone`` (an isolated track or detection): its one hypothesis, no pair."""
    lone_t = lone[g.t_lab]
    lone_d = lone[g.d_lab]
    out.miss[lone_t] = np.where(np.isfinite(g.log_miss[lone_t]), 1.0, np.nan)
    out.none[lone_d] = 1.0 if math.isfinite(g.log_none) else np.nan
    out.log_norm[g.t_lab[lone_t]] = g.log_miss[lone_t]
    out.log_norm[g.d_lab[lone_d]] = g.log_none


def _wide_marginals(
    g: ClusterGraph, wide: NDArray[np.bool_], limits: JpdaLimits, out: MarginalArrays
) -> NDArray[np.intp]:
    """The marginals of the clusters ``wide`` (neither lone nor stars), exact up to
    ``exact_max`` slots, else from the k best, written into ``out``; returns every cluster's
    width. The exact net and the k best are imported by the first scan that needs them, so
    that ``import tracker`` does not load them."""
    from tracker.association.jpda_exact import exact_marginals
    from tracker.association.jpda_kbest import approximate_marginals
    from tracker.association.jpda_slots import slot_layout

    lay = slot_layout(g)
    exact = lay.width <= limits.exact_max
    exact_marginals(g, lay, wide & exact, limits.log_domain, out)
    approximate_marginals(g, lay, wide & ~exact, limits.k, limits.max_cluster, out)
    return lay.width


def _marginals(g: ClusterGraph, limits: JpdaLimits) -> JpdaMarginals:
    """The marginals of the clusters of ``g``, each kind by its method (module docstring)."""
    if limits.exact_max >= 1 and g.only_possible_stars:
        return possible_star_marginals(g)
    out = MarginalArrays.empty(g.track.size, g.n_tracks, g.n_dets, g.n_clusters)
    lone = g.lone
    _lone_marginals(g, lone, out)
    star = g.star & (limits.exact_max >= 1)
    if star.any():
        star_marginals(g, star, out)
    wide = ~lone & ~star
    if wide.any():
        width = np.where(lone, 0, _wide_marginals(g, wide, limits, out))
    else:
        width = np.where(lone, 0, 1)
    # pairs of an impossible cluster carry NaN like the rest of it
    bad = ~np.isfinite(out.log_norm)
    if bad.any() and g.track.size:
        out.pair[bad[g.t_lab[g.track]]] = np.nan
    return JpdaMarginals(
        out.pair, out.miss, out.none, g.t_lab, g.d_lab, out.log_norm, out.exact, width
    )
