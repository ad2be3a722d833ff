"""A scan's gating graph for JPDA: the log factors of eq_joint_association_probability and the
clusters (connected components) that the joint distribution factorises over."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from tracker.association.graph import component_labels


def log_or_minus_inf(p: NDArray[np.float64]) -> NDArray[np.float64]:
    """ln p, ``-inf`` without a warning where p = 0."""
    with np.errstate(divide="ignore"):
        return np.log(p)


@dataclass(frozen=True, eq=False)
class ClusterGraph:
    """Tracks ``0 .. N_T-1`` and detections ``N_T .. N_T+N_D-1`` as nodes, the gated pairs of
    non-zero likelihood as edges.

    n_tracks, n_dets, n_clusters : the numbers of tracks, detections and clusters.
    track, det, log_a : per input pair, its track, detection and ln a_ij = ln P_D,i +
        ln N(z_j; h(x_i^-), S_ij); ``is_edge``: finite (a pair of non-zero likelihood).
    log_miss : per track, ln(1 - P_D,i); log_none : ln(beta_FD + beta_NT).
    et, ed, e_lab : per edge, its track, detection and cluster (:attr:`edge`: its input pair).
    t_lab, d_lab : the cluster of every track and every detection.
    nt_c, nd_c : per cluster, its numbers of tracks and detections.
    """

    n_tracks: int
    n_dets: int
    n_clusters: int
    track: NDArray[np.intp]
    det: NDArray[np.intp]
    log_a: NDArray[np.float64]
    is_edge: NDArray[np.bool_]
    log_miss: NDArray[np.float64]
    log_none: float
    et: NDArray[np.intp]
    ed: NDArray[np.intp]
    e_lab: NDArray[np.intp]
    t_lab: NDArray[np.intp]
    d_lab: NDArray[np.intp]
    nt_c: NDArray[np.intp]
    nd_c: NDArray[np.intp]

    @cached_property
    def edge(self) -> NDArray[np.intp]:
        """Per edge, its input pair."""
        return np.flatnonzero(self.is_edge)

    @property
    def node_cluster(self) -> NDArray[np.intp]:
        """The cluster of every node (tracks, then detections)."""
        return np.concatenate([self.t_lab, self.d_lab])

    @property
    def lone(self) -> NDArray[np.bool_]:
        """Per cluster: one isolated track or one isolated detection (no edge)."""
        return (self.nt_c == 0) | (self.nd_c == 0)

    @property
    def star(self) -> NDArray[np.bool_]:
        """Per cluster: one track with its detections or one detection with its tracks."""
        return ~self.lone & (np.minimum(self.nt_c, self.nd_c) == 1)

    @property
    def only_possible_stars(self) -> bool:
        """Every cluster a star or a lone node, every pair an edge and every hypothesis possible
        (P_D < 1, beta_FD + beta_NT > 0): the usual scan of a spread-out load."""
        return (
            math.isfinite(self.log_none)
            and self.et.size == self.track.size
            and bool(np.isfinite(self.log_miss).all())
            and not bool((np.minimum(self.nt_c, self.nd_c) > 1).any())
        )

    @property
    def node_factor(self) -> NDArray[np.float64]:
        """Per node, the log factor of its being left without a pair: ln(1 - P_D,i) for a
        track, ln(beta_FD + beta_NT) for a detection."""
        return np.concatenate([self.log_miss, np.full(self.n_dets, self.log_none)])


def cluster_graph(
    n_tracks: int,
    n_dets: int,
    track: NDArray[np.intp],
    det: NDArray[np.intp],
    log_lik: NDArray[np.float64],
    p_d: NDArray[np.float64],
    beta: float,
) -> ClusterGraph:
    """The graph of the pairs ``(track, det)`` of ln-likelihood ``log_lik``, with P_D per track
    and the factor ``beta = beta_FD + beta_NT`` of an unassigned detection."""
    log_miss = log_or_minus_inf(1.0 - p_d)
    log_none = math.log(beta) if beta > 0.0 else -math.inf
    log_a = log_lik + log_or_minus_inf(p_d[track])
    is_edge = np.isfinite(log_a)
    et, ed = track[is_edge], det[is_edge]
    lab = component_labels(n_tracks + n_dets, et, n_tracks + ed)
    n_clusters = int(lab.max()) + 1 if lab.size else 0
    t_lab, d_lab = lab[:n_tracks], lab[n_tracks:]
    return ClusterGraph(
        n_tracks=n_tracks,
        n_dets=n_dets,
        n_clusters=n_clusters,
        track=track,
        det=det,
        log_a=log_a,
        is_edge=is_edge,
        log_miss=log_miss,
        log_none=log_none,
        et=et,
        ed=ed,
        e_lab=t_lab[et],
        t_lab=t_lab,
        d_lab=d_lab,
        nt_c=np.bincount(t_lab, minlength=n_clusters),
        nd_c=np.bincount(d_lab, minlength=n_clusters),
    )
