"""Pair quantities of a scan: every (track, detection) innovation, gated, in sparse form.

docs/architecture.md, "One scan", step 3: for track i and detection j, dz_ij = z_j - h_j(x_i^-) and
S_ij = H_j P_i^- H_j^T + R_j, with H_j the Jacobian of detection j's own model at x_i^-. The pairs
are computed group by group (detections that share a measurement model, hence a dimension), each
group vectorised, with one unrolled Cholesky of every S_ij inside a conservative trace bound. The
candidates of that bound are every track x detection for a small group or a nonlinear model,
and, for a linear model above TREE_MIN_PAIRS, the pairs found by k-d trees of the predicted
measurements and of the detections (the same pairs, in the same order).

The result keeps only the pairs inside the chi-square gate, as coordinate arrays (track, det,
d2_Maha, ln|S|, n): association strategies build their cost matrices from it, and its size grows
with the number of gated pairs, not with N_T x N_D.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from tracker.association.distances import gate_threshold
from tracker.filters.gaussian import ExtendedKalmanFilter, Filter
from tracker.filters.measurement import LinearMeasurement
from tracker.lazy import cdist, cKDTree
from tracker.linalg import LOG_2PI, cholesky_lower, log_det_from_cholesky, solve_lower
from tracker.scan import Scan


@functools.lru_cache(maxsize=64)
def gate_table(gate_probability: float, max_dim: int = 8) -> NDArray[np.float64]:
    """chi2.ppf(gate_probability, n) for n = 0 .. max_dim (index n), computed once per P_G."""
    out = np.full(max_dim + 1, np.inf)
    out[1:] = gate_threshold(gate_probability, np.arange(1, max_dim + 1))
    out.flags.writeable = False
    return out


def _gate(gate_probability: float, n: int) -> float:
    """chi2.ppf(gate_probability, n), from :func:`gate_table` for n <= 8."""
    return float(gate_table(gate_probability)[n] if n <= 8 else gate_threshold(gate_probability, n))


@dataclass(frozen=True)
class ScanPairs:
    """Gated (track, detection) pairs of one scan.

    Attributes
    ----------
    n_tracks, n_dets : int
    track, det : int arrays (M,)
        Indices of the gated pairs.
    d2_maha : float array (M,)
        dz^T S^-1 dz of each pair.
    log_det_s : float array (M,)
        ln|S| of each pair (S in the measurement's units, V_z = 1 unit).
    dim : int array (M,)
        Measurement dimension n of each pair.
    det_dim : int array (N_D,)
        Measurement dimension of every detection.
    white : float array (M, n_max) or None
        The whitened innovation y = L^-1 dz of each pair (its first ``dim`` entries; zero after).
    chol : float array (M, n_max, n_max) or None
        The lower Cholesky factor L of S = H P^- H^T + R of each pair (its leading ``dim`` x
        ``dim`` block; the identity after). The gate computed both once; the update of a track
        with its detection reuses them (:func:`tracker.filters.kalman.update_factored`), so S and
        its factor are formed once per pair and scan. None when the pairs were built without
        them (then the update factors S itself).
    """

    n_tracks: int
    n_dets: int
    track: NDArray[np.intp]
    det: NDArray[np.intp]
    d2_maha: NDArray[np.float64]
    log_det_s: NDArray[np.float64]
    dim: NDArray[np.intp]
    det_dim: NDArray[np.intp]
    white: NDArray[np.float64] | None = None
    chol: NDArray[np.float64] | None = None

    @property
    def size(self) -> int:
        """The number of gated pairs M."""
        return int(self.track.shape[0])

    def neg_log_likelihood2(self) -> NDArray[np.float64]:
        """-2 ln N(z_j; h(x_i^-), S_ij) per pair = d2_Maha + ln|S| + n ln 2pi."""
        return self.d2_maha + self.log_det_s + self.dim * LOG_2PI

    def select(self, tracks: NDArray[np.intp], dets: NDArray[np.intp]) -> ScanPairs:
        """The pairs between the tracks ``tracks`` and the detections ``dets`` (index arrays),
        renumbered: track ``tracks[a]`` becomes ``a`` and detection ``dets[b]`` becomes ``b``."""
        tracks, dets = np.asarray(tracks, np.intp), np.asarray(dets, np.intp)
        t_new = np.full(self.n_tracks, -1, np.intp)
        t_new[tracks] = np.arange(tracks.size)
        d_new = np.full(self.n_dets, -1, np.intp)
        d_new[dets] = np.arange(dets.size)
        keep = np.flatnonzero((t_new[self.track] >= 0) & (d_new[self.det] >= 0))
        return self._taken(
            keep,
            int(tracks.size),
            int(dets.size),
            t_new[self.track[keep]],
            d_new[self.det[keep]],
            self.det_dim[dets],
        )

    def head(self, n_tracks: int) -> ScanPairs:
        """The pairs of the tracks ``0 .. n_tracks - 1`` with every detection (``select`` of
        those tracks and all detections, whose numbers stay as they are)."""
        if n_tracks == self.n_tracks:
            return self
        keep = np.flatnonzero(self.track < n_tracks)
        return self._taken(
            keep, n_tracks, self.n_dets, self.track[keep], self.det[keep], self.det_dim
        )

    def _taken(
        self,
        keep: NDArray[np.intp],
        n_tracks: int,
        n_dets: int,
        track: NDArray[np.intp],
        det: NDArray[np.intp],
        det_dim: NDArray[np.intp],
    ) -> ScanPairs:
        """The pairs ``keep`` (indices) with the track and detection numbers ``track``, ``det``
        of the subset's ``n_tracks`` tracks and ``n_dets`` detections (dimensions ``det_dim``)."""
        return ScanPairs(
            n_tracks,
            n_dets,
            track,
            det,
            self.d2_maha[keep],
            self.log_det_s[keep],
            self.dim[keep],
            det_dim,
            None if self.white is None else self.white[keep],
            None if self.chol is None else self.chol[keep],
        )

    def outside_gates(self, tracks: NDArray[np.intp], dets: NDArray[np.intp]) -> NDArray[np.intp]:
        """The detections of ``dets`` that form no pair with any track of ``tracks``, in order
        (the detections of ``select(tracks, dets)`` left out)."""
        near = np.zeros(self.n_dets + 1, bool)  # the last entry: a pair of another track
        of_tracks = np.zeros(self.n_tracks, bool)
        of_tracks[tracks] = True
        near[np.where(of_tracks[self.track], self.det, self.n_dets)] = True
        return dets[~near[dets]]

    def gated(self, gate_probability: float) -> ScanPairs:
        """The pairs with d2_Maha <= chi2.ppf(gate_probability, n) (a narrower gate than the
        one they were formed with)."""
        keep = np.flatnonzero(self.d2_maha <= gate_table(gate_probability)[self.dim])
        if keep.size == self.size:
            return self
        return self._taken(
            keep, self.n_tracks, self.n_dets, self.track[keep], self.det[keep], self.det_dim
        )

    def index(self, track: NDArray[np.intp], det: NDArray[np.intp]) -> NDArray[np.intp]:
        """The index of the pair (``track[a]``, ``det[a]``) for every a, -1 where that pair is not
        among these pairs (binary search on the sorted keys track * N_D + det)."""
        track, det = np.asarray(track, np.intp), np.asarray(det, np.intp)
        want = track * self.n_dets + det
        if self.size == 0:
            return np.full(want.shape, -1, np.intp)
        keys = self.track * self.n_dets + self.det
        if bool(np.all(keys[1:] > keys[:-1])):  # in key order already (one model's pairs)
            found = np.minimum(np.searchsorted(keys, want), self.size - 1)
        else:
            order = np.argsort(keys, kind="stable")
            found = order[np.minimum(np.searchsorted(keys[order], want), self.size - 1)]
        return np.where(keys[found] == want, found, -1).astype(np.intp)

    def dense(self, values: NDArray[np.float64], fill: float = np.inf) -> NDArray[np.float64]:
        """Scatter per-pair ``values`` into an (N_T, N_D) matrix, ``fill`` elsewhere."""
        out = np.full((self.n_tracks, self.n_dets), fill)
        out[self.track, self.det] = values
        return out


#: How the candidate pairs of a group are formed before the exact gate: ``"auto"`` (a k-d tree
#: for a linear model above :data:`TREE_MIN_PAIRS` track x detection pairs, all pairs below),
#: ``"all-pairs"`` (the trace bound over every track x detection) or ``"tree"`` (a k-d tree
#: whenever the model allows it). Every choice gives the same pairs with the same values.
Candidates = Literal["auto", "all-pairs", "tree"]

#: Track x detection pairs of a group from which the k-d tree forms the candidates (measured with
#: benchmarks/bench_scale.py --crossover: below, the all-pairs trace bound is as fast or faster).
TREE_MIN_PAIRS = 10_000

#: Relative widening of the k-d tree's search radius: the tree's distance is not computed as
#: the trace bound's |dz|^2, and the tree must return every pair the bound keeps (the bound
#: itself is applied to the tree's candidates, so the widening changes no result).
_RADIUS_SLACK = 1e-6


def _all_pairs_candidates(
    model, z: NDArray, z_pred: NDArray, tr_t: NDArray, tr_d: NDArray, threshold: float
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64]]:
    """The trace bound of :func:`_group_pairs` over every track x detection: (track, det, dz)."""
    if isinstance(model, LinearMeasurement) and np.isfinite(threshold):
        # dz = z - H x: |dz|^2 of every pair in one call (a numpy broadcast over the short last
        # axis n costs one inner loop per pair); dz only for the candidates
        dist2 = cdist(z_pred, z, "sqeuclidean")
        ti, mj = np.nonzero(dist2 <= threshold * (tr_t[:, None] + tr_d[None, :]))
        return ti, mj, z[mj] - z_pred[ti]
    dz_all = model.residual(z[None, :, :], z_pred[:, None, :])  # (N_T, m, n)
    if not np.isfinite(threshold):
        ti, mj = (a.ravel() for a in np.indices(dz_all.shape[:2]))
        return ti, mj, dz_all[ti, mj]
    bound = threshold * (tr_t[:, None] + tr_d[None, :])
    ti, mj = np.nonzero(np.einsum("tmn,tmn->tm", dz_all, dz_all) <= bound)
    return ti, mj, dz_all[ti, mj]


def _bands(radius: NDArray[np.float64]) -> list[NDArray[np.intp]]:
    """The indices of ``radius`` (finite, >= 0) in bands of radii within a factor 2, each band
    in increasing index order."""
    ref = max(float(radius.min()), np.finfo(float).tiny)
    band = np.floor(np.log2(np.maximum(radius / ref, 1.0))).astype(np.intp)
    order = np.argsort(band, kind="stable")
    return np.split(order, np.flatnonzero(np.diff(band[order])) + 1)


def _tree_candidates(
    model, z: NDArray, z_pred: NDArray, tr_t: NDArray, tr_d: NDArray, threshold: float
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64]]:
    """The pairs of :func:`_all_pairs_candidates`, in the same order, found with k-d trees.

    For a model with dz = z - H x (a plain difference in measurement space), the trace bound
    |dz|^2 <= threshold * (tr(H P_i H^T) + tr(R_j)) keeps a pair only if h(x_i) and z_j are
    within sqrt(threshold * (max_a tr(H P_a H^T) + max_b tr(R_b))) of each other, a over the
    tracks of a set holding i and b over the detections of a set holding j. The tracks are put
    in bands of sqrt(threshold * (tr(H P_i H^T) + min_j tr(R_j))) within a factor 2, and the
    detections in bands of sqrt(threshold * tr(R_j)) (so that a few very uncertain tracks or
    detections do not widen the search of the others); every (track band, detection band) is one
    search of the two bands' k-d trees at that radius (slightly widened), and the trace bound is
    applied to what they return. Tracks with a non-finite h(x) or a non-finite or negative
    tr(H P H^T) (a broken covariance) take the all-pairs bound.
    """
    s_t, s_d = threshold * tr_t, threshold * tr_d
    finite = np.isfinite(s_t) & (s_t >= 0.0) & np.all(np.isfinite(z_pred), axis=1)
    ok = np.flatnonzero(finite)
    parts_t: list[NDArray[np.intp]] = []
    parts_d: list[NDArray[np.intp]] = []
    if ok.size:
        det_bands = [
            (cKDTree(z[dets]), dets, float(s_d[dets].max())) for dets in _bands(np.sqrt(s_d))
        ]
        for members in _bands(np.sqrt(s_t[ok] + s_d.min())):
            rows = ok[members]
            tree, s_max = cKDTree(z_pred[rows]), float(s_t[rows].max())
            for det_tree, dets, sd_max in det_bands:
                found = tree.sparse_distance_matrix(
                    det_tree,
                    np.sqrt(s_max + sd_max) * (1.0 + _RADIUS_SLACK),
                    output_type="ndarray",
                )
                parts_t.append(rows[found["i"]])
                parts_d.append(dets[found["j"]])
    bad = np.flatnonzero(~finite)
    if bad.size:
        bi, bj, _ = _all_pairs_candidates(model, z, z_pred[bad], tr_t[bad], tr_d, threshold)
        parts_t.append(bad[bi])
        parts_d.append(bj)
    ti = np.concatenate(parts_t) if parts_t else np.zeros(0, np.intp)
    mj = np.concatenate(parts_d) if parts_d else np.zeros(0, np.intp)
    dz = model.residual(z[mj], z_pred[ti])
    keep = np.einsum("kn,kn->k", dz, dz) <= threshold * (tr_t[ti] + tr_d[mj])
    ti, mj, dz = ti[keep], mj[keep], dz[keep]
    order = np.argsort(ti * z.shape[0] + mj)  # the row-major order of the all-pairs bound
    return ti[order], mj[order], dz[order]


def _tree_applies(model, threshold: float) -> bool:
    """The k-d tree needs dz = z - h(x) in a Euclidean measurement space (a linear model) and a
    finite, positive gate."""
    return isinstance(model, LinearMeasurement) and np.isfinite(threshold) and threshold > 0.0


def _group_pairs(
    z_pred: NDArray[np.float64],
    HPHt: NDArray[np.float64],
    model,
    z: NDArray[np.float64],
    R: NDArray[np.float64],
    threshold: float,
    candidates: Candidates = "auto",
) -> tuple[
    NDArray[np.intp], NDArray[np.intp], NDArray[np.float64], NDArray[np.float64], NDArray, NDArray
]:
    """Gated pairs of one detection group: (track, det-in-group, d2_Maha, ln|S|, y, L), with
    L the Cholesky factor of S and y = L^-1 dz the whitened innovation.

    ``z_pred (N_T, n)`` and ``HPHt (N_T, n, n)`` are the tracks' predicted measurements and
    their covariance without R (the filter's projection, :meth:`Filter.project
    <tracker.filters.gaussian.Filter.project>`: h(x^-) and H P^- H^T for the Kalman filter).
    A conservative pre-gate removes most pairs before any factorisation: for S = H P H^T + R,
    d2 = dz^T S^-1 dz >= |dz|^2 / lambda_max(S) >= |dz|^2 / (tr(H P H^T) + tr(R)), so a pair with
    |dz|^2 > threshold * (tr(H P H^T) + tr(R)) cannot be inside the gate. The exact d2 (Cholesky
    of S, one triangular solve) is then computed for the remaining candidates only. The
    candidates come from every track x detection, or, for a linear model, from k-d trees
    (:func:`_tree_candidates`, the same pairs in the same order), whose cost grows with the
    tracks, the detections and the candidates instead of their product.
    """
    tr_t = np.einsum("...ii->...", HPHt)
    tr_d = np.einsum("...ii->...", R)
    use_tree = (
        candidates != "all-pairs"
        and _tree_applies(model, threshold)
        and (candidates == "tree" or z_pred.shape[0] * z.shape[0] >= TREE_MIN_PAIRS)
        and z_pred.shape[0] > 0
        and z.shape[0] > 0
    )
    find = _tree_candidates if use_tree else _all_pairs_candidates
    ti, mj, dz = find(model, z, z_pred, tr_t, tr_d, threshold)
    S = HPHt[ti] + R[mj]
    L = cholesky_lower(S)
    y = solve_lower(L, dz)
    d2 = np.sum(y * y, axis=-1)
    logdet = log_det_from_cholesky(L)
    inside = d2 <= threshold  # nan (S not PD, degenerate track) compares False: dropped
    if inside.all():
        return ti, mj, d2, logdet, y, L
    keep = np.flatnonzero(inside)
    return ti[keep], mj[keep], d2[keep], logdet[keep], y[keep], L[keep]


#: The filter of :func:`scan_pairs` when none is given: the Kalman filter (h(x^-), H P^- H^T).
_KALMAN = ExtendedKalmanFilter()


def scan_pairs(
    x: NDArray[np.float64],
    P: NDArray[np.float64],
    scan: Scan,
    gate_probability: float,
    candidates: Candidates = "auto",
    filter: Filter = _KALMAN,
) -> ScanPairs:
    """All gated pairs of a scan: d2_Maha <= chi2.ppf(gate_probability, n).

    ``x (N_T, d)`` and ``P (N_T, d, d)`` are the predicted tracks, projected into each
    measurement model's space by ``filter`` (:meth:`~tracker.filters.gaussian.Filter.project`).
    Vectorised over the tracks and the detections of each measurement-model group.
    ``candidates`` chooses how the pairs are found before the exact gate (:data:`Candidates`;
    the result does not depend on it).
    """
    n_tracks = int(x.shape[0])
    if len(scan.groups) == 1:  # one model: nothing to join
        g = scan.groups[0]
        n = g.model.dim
        z_pred, HPHt = filter.project(g.model, x, P)
        ti, mj, d2, logdet, y, L = _group_pairs(
            z_pred, HPHt, g.model, g.z, g.R, _gate(gate_probability, n), candidates
        )
        return ScanPairs(
            n_tracks,
            scan.size,
            ti.astype(np.intp, copy=False),
            g.index[mj].astype(np.intp, copy=False),
            d2,
            logdet,
            np.full(ti.shape, n, dtype=np.intp),
            np.full(scan.size, n, dtype=np.intp),
            y,
            L,
        )
    n_max = max((g.model.dim for g in scan.groups), default=1)
    tracks, dets, d2s, logdets, dims, whites, chols = [], [], [], [], [], [], []
    for g in scan.groups:
        n = g.model.dim
        z_pred, HPHt = filter.project(g.model, x, P)
        ti, mj, d2, logdet, y, L = _group_pairs(
            z_pred, HPHt, g.model, g.z, g.R, _gate(gate_probability, n), candidates
        )
        tracks.append(ti)
        dets.append(g.index[mj])
        d2s.append(d2)
        logdets.append(logdet)
        dims.append(np.full(ti.shape, n, dtype=np.intp))
        if n < n_max:  # pad: zeros after y, the identity after L's leading block
            y = np.concatenate([y, np.zeros((y.shape[0], n_max - n))], axis=1)
            pad = np.broadcast_to(np.eye(n_max), (L.shape[0], n_max, n_max)).copy()
            pad[:, :n, :n] = L
            L = pad
        whites.append(y)
        chols.append(L)

    def cat(parts: list, dtype: type) -> NDArray:
        return np.concatenate(parts).astype(dtype) if parts else np.zeros(0, dtype=dtype)

    return ScanPairs(
        n_tracks=n_tracks,
        n_dets=scan.size,
        track=cat(tracks, np.intp),
        det=cat(dets, np.intp),
        d2_maha=cat(d2s, float),
        log_det_s=cat(logdets, float),
        dim=cat(dims, np.intp),
        det_dim=scan.dims,
        white=np.concatenate(whites) if whites else np.zeros((0, n_max)),
        chol=np.concatenate(chols) if chols else np.zeros((0, n_max, n_max)),
    )
