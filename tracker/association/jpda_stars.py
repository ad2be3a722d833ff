"""The JPDA marginals of stars in closed form, all of a scan's stars at once.

A star is a cluster of one track with its detections or of one detection with its tracks: its
joint hypotheses are "no pair" and one per edge e = (i, j). With the weights of
eq_joint_association_probability (:mod:`tracker.association.jpda`)

    w_0 = sum_i ln(1 - P_D,i) + N_D ln(beta_FD + beta_NT),
    w_e = ln a_ij + sum_{k != i} ln(1 - P_D,k) + (N_D - 1) ln(beta_FD + beta_NT),

Z = e^{w_0} + sum_e e^{w_e}, beta_ij = e^{w_e} / Z, and the star's centre has probability
e^{w_0} / Z of taking no pair; every leaf is left without a pair with probability 1 - beta of its
one edge. The sums are shifted by the star's largest weight against overflow.

The weights come in one of two forms (:class:`StarWeights`):

* relative to the "no pair" hypothesis, when every hypothesis is possible (P_D < 1,
  beta_FD + beta_NT > 0): w_e - w_0 = r_e = ln a_ij - ln(1 - P_D,i) - ln(beta_FD + beta_NT),
  the same for both kinds of star, so beta_ij = e^{r_e} / (1 + sum e^r) and
  ln Z = w_0 + ln(1 + sum e^r); this is the scan of stars and lone nodes only
  (:func:`possible_star_marginals`);
* absolute, where a zero factor (P_D = 1, beta_FD + beta_NT = 0) makes some weights ``-inf``:
  beta_ij = exp(w_e - ln Z) (:func:`star_marginals`, the stars of a scan with wider clusters).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tracker.association.jpda_graph import ClusterGraph
from tracker.association.jpda_result import JpdaMarginals, MarginalArrays

_NEG_INF = -np.inf


@dataclass(frozen=True, eq=False)
class StarWeights:
    """The log weights of the joint hypotheses of a set of stars.

    et, ed, e_lab : the stars' edges: track, detection, cluster.
    edge : per edge, the log weight of the hypothesis of that pair alone, less ``ref``.
    no_pair : per cluster, the log weight of "no pair", less ``ref``.
    ref : per cluster (or 0.0), the reference the weights are taken against.
    det_takes_no_pair : per cluster, whether its detections' probability of no track is that of
        "no pair" (the centre; otherwise 1 - beta of their one edge).
    relative : the weights are relative to "no pair" (every one finite), and the probabilities
        are e^{w - top} / sum e^{w - top}; otherwise exp(w - ln Z).
    """

    et: NDArray[np.intp]
    ed: NDArray[np.intp]
    e_lab: NDArray[np.intp]
    edge: NDArray[np.float64]
    no_pair: NDArray[np.float64]
    ref: NDArray[np.float64] | float
    det_takes_no_pair: NDArray[np.bool_]
    relative: bool


def relative_weights(g: ClusterGraph) -> StarWeights:
    """Every cluster's weights relative to its "no pair" hypothesis (every edge of the graph;
    needs every hypothesis possible, :attr:`ClusterGraph.only_possible_stars`)."""
    n_c = g.n_clusters
    r = g.log_a - g.log_miss[g.track] - g.log_none
    w0 = np.bincount(g.t_lab, weights=g.log_miss, minlength=n_c) + g.nd_c * g.log_none
    return StarWeights(g.et, g.ed, g.e_lab, r, np.zeros(n_c), w0, g.nd_c == 1, True)


def absolute_weights(g: ClusterGraph, star: NDArray[np.bool_]) -> StarWeights:
    """The weights of the clusters ``star`` (P_D = 1 and beta_FD + beta_NT = 0 allowed)."""
    n_c = star.size
    es = np.flatnonzero(star[g.e_lab])
    et, ed, e_lab, log_a_e = g.et[es], g.ed[es], g.e_lab[es], g.log_a[g.edge[es]]
    log_miss, nd_c, log_none = g.log_miss, g.nd_c, g.log_none
    fin = np.isfinite(log_miss)
    miss_sum = np.bincount(g.t_lab, weights=np.where(fin, log_miss, 0.0), minlength=n_c)
    miss_zero = np.bincount(g.t_lab, weights=~fin, minlength=n_c)  # tracks with P_D = 1
    with np.errstate(invalid="ignore"):
        w0 = np.where(miss_zero > 0, _NEG_INF, miss_sum) + nd_c * log_none
        others_zero = miss_zero[e_lab] - ~fin[et] > 0
        others = np.where(
            others_zero, _NEG_INF, miss_sum[e_lab] - np.where(fin[et], log_miss[et], 0.0)
        )
        rest = np.where(nd_c[e_lab] > 1, (nd_c[e_lab] - 1) * log_none, 0.0)
    w = log_a_e + others + rest
    return StarWeights(et, ed, e_lab, w, w0, 0.0, g.nt_c != 1, False)


def star_probabilities(
    g: ClusterGraph, sw: StarWeights
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The closed form of the module docstring for the stars of ``sw``: ``(pair, miss, none,
    log_z)``, per edge of ``sw``, per track, per detection and per cluster of ``g`` (NaN and
    ``-inf`` for a cluster whose every hypothesis has weight zero; the entries of clusters that
    are not among the stars mean nothing)."""
    n_c = g.n_clusters
    top = sw.no_pair.copy()
    np.maximum.at(top, sw.e_lab, sw.edge)
    if not sw.relative:  # a cluster whose every weight is -inf
        top = np.where(np.isfinite(top), top, 0.0)
    ex = np.exp(sw.edge - top[sw.e_lab])
    base = np.exp(sw.no_pair - top)
    total = base + np.bincount(sw.e_lab, weights=ex, minlength=n_c)
    with np.errstate(divide="ignore", invalid="ignore"):  # no possible hypothesis: -inf, NaN
        log_z = sw.ref + top + np.log(total)
        if sw.relative:
            pair = ex / total[sw.e_lab]
            p0 = base / total
        else:
            pair = np.exp(sw.edge - log_z[sw.e_lab])
            p0 = np.exp(sw.no_pair - log_z)
    used_t = np.bincount(sw.et, weights=pair, minlength=g.n_tracks)
    used_d = np.bincount(sw.ed, weights=pair, minlength=g.n_dets)
    miss = np.where(g.nt_c[g.t_lab] == 1, p0[g.t_lab], np.clip(1.0 - used_t, 0.0, 1.0))
    none = np.where(sw.det_takes_no_pair[g.d_lab], p0[g.d_lab], np.clip(1.0 - used_d, 0.0, 1.0))
    return pair, miss, none, log_z


def possible_star_marginals(g: ClusterGraph) -> JpdaMarginals:
    """The marginals of a scan of stars and lone nodes with every hypothesis possible
    (:attr:`ClusterGraph.only_possible_stars`); a lone node's cluster has the one hypothesis
    "no pair"."""
    pair, miss, none, log_z = star_probabilities(g, relative_weights(g))
    return JpdaMarginals(
        pair,
        miss,
        none,
        g.t_lab,
        g.d_lab,
        log_z,
        np.ones(g.n_clusters, bool),
        np.where(g.lone, 0, 1),
    )


def star_marginals(g: ClusterGraph, star: NDArray[np.bool_], out: MarginalArrays) -> None:
    """The marginals of the clusters ``star``, written into ``out``."""
    pair, miss, none, log_z = star_probabilities(g, absolute_weights(g, star))
    out.pair[g.edge[star[g.e_lab]]] = pair
    ts = star[g.t_lab]
    ds = star[g.d_lab]
    out.miss[ts] = miss[ts]
    out.none[ds] = none[ds]
    out.log_norm[star] = log_z[star]
