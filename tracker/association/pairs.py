"""Pair quantities of a scan: every (track, detection) innovation, gated, in sparse form.

docs/architecture.md, "One scan", step 3: for track i and detection j, dz_ij = z_j - h_j(x_i^-) and
S_ij = H_j P_i^- H_j^T + R_j, with H_j the Jacobian of detection j's own model at x_i^-. The pairs
are computed group by group (detections that share a measurement model, hence a dimension), each
group vectorised, with one unrolled Cholesky of every S_ij among the candidates of a
conservative trace bound (:mod:`tracker.association.candidates`: every track x detection, or
the same pairs from k-d trees for a linear model above TREE_MIN_PAIRS).

The result keeps only the pairs inside the chi-square gate, as coordinate arrays (track, det,
d2_Maha, ln|S|, n): association strategies build their cost matrices from it, and its size grows
with the number of gated pairs, not with N_T x N_D.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from tracker.arrays import filled
from tracker.association.candidates import TREE_MIN_PAIRS as TREE_MIN_PAIRS
from tracker.association.candidates import Candidates, candidate_pairs
from tracker.association.distances import asso_ll_from_maha, gate_threshold
from tracker.association.sparse_assignment import FEW_PAIRS
from tracker.errors import InputError
from tracker.filters.gaussian import ExtendedKalmanFilter, Filter
from tracker.linalg import cholesky_lower, log_det_from_cholesky, solve_lower
from tracker.scan import DetectionGroup, Scan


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
        them (then the update factors S itself), and for IMM pairs (whose update factors each
        model's S_j, :func:`tracker.filters.imm.update`).
    log_false : float array (N_D,) or None
        Every detection's ln(beta_FD,j / beta_FD) from its score (None: none).
    log_new : float array (N_D,) or None
        Every detection's ln(beta_NT,j / beta_NT) from a new target's state prior
        (:mod:`tracker.lifecycle.birth`; None: none).
    log_lik : float array (M,) or None
        IMM pairs (:mod:`tracker.association.imm_pairs`): the mixture log-likelihood
        ln sum_j c_j N(z; z_j, S_j) of each pair, which replaces the single Gaussian's
        ln N = -(d2_Maha + ln|S| + n ln 2pi) / 2 wherever a strategy or the score reads it
        (:meth:`neg_log_likelihood2`); ``d2_maha`` and ``log_det_s`` are then those of the
        moment-matched measurement z_bar, S_bar. None: single-Gaussian pairs.
    d2_gate : float array (M,) or None
        IMM pairs: the gate statistic, min(d2 of z_bar, S_bar; min_j d2 of model j), compared
        with chi2.ppf(P_G, n) by :meth:`gated` (docs/strategies.md, "IMM tracks"). None: the
        gate is d2_Maha.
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
    log_false: NDArray[np.float64] | None = None
    log_lik: NDArray[np.float64] | None = None
    d2_gate: NDArray[np.float64] | None = None
    log_new: NDArray[np.float64] | None = None

    @property
    def size(self) -> int:
        """The number of gated pairs M."""
        return int(self.track.shape[0])

    def neg_log_likelihood2(self) -> NDArray[np.float64]:
        """-2 ln N(z_j; h(x_i^-), S_ij) per pair = d2_Maha + ln|S| + n ln 2pi (d2_AssoLL with
        P_D = 1, :func:`~tracker.association.distances.asso_ll_from_maha`); for IMM pairs
        -2 ln sum_j c_j N(z_j; z_ij, S_ij), -2 x :attr:`log_lik` (docs/imm.md, "Association
        distance")."""
        if self.log_lik is not None:
            return -2.0 * self.log_lik
        return asso_ll_from_maha(self.d2_maha, self.log_det_s, self.dim)

    def select(self, tracks: NDArray[np.intp], dets: NDArray[np.intp]) -> ScanPairs:
        """The pairs between the tracks ``tracks`` and the detections ``dets`` (index arrays),
        renumbered: track ``tracks[a]`` becomes ``a`` and detection ``dets[b]`` becomes ``b``."""
        tracks, dets = np.asarray(tracks, np.intp), np.asarray(dets, np.intp)
        if self.size <= FEW_PAIRS:
            return self._few_select(tracks, dets)
        return self._masked_select(tracks, dets)

    def _masked_select(self, tracks: NDArray[np.intp], dets: NDArray[np.intp]) -> ScanPairs:
        """:meth:`select` through arrays of every track's and detection's new number."""
        t_new = np.full(self.n_tracks, -1, np.intp)
        t_new[tracks] = np.arange(tracks.size)
        d_new = np.full(self.n_dets, -1, np.intp)
        d_new[dets] = np.arange(dets.size)
        keep = ((t_new[self.track] >= 0) & (d_new[self.det] >= 0)).nonzero()[0]
        return self._taken(
            keep,
            int(tracks.size),
            int(dets.size),
            t_new[self.track[keep]],
            d_new[self.det[keep]],
            self.det_dim[dets],
            dets,
        )

    def _few_select(self, tracks: NDArray[np.intp], dets: NDArray[np.intp]) -> ScanPairs:
        """:meth:`select` of at most :data:`FEW_PAIRS` pairs, the renumbering in Python
        scalars: the same pairs, in the same order, with the same new numbers."""
        t_new = {t: a for a, t in enumerate(tracks.tolist())}
        d_new = {d: b for b, d in enumerate(dets.tolist())}
        keep, track, det = [], [], []
        for e, (t, d) in enumerate(zip(self.track.tolist(), self.det.tolist(), strict=True)):
            if t in t_new and d in d_new:
                keep.append(e)
                track.append(t_new[t])
                det.append(d_new[d])
        return self._taken(
            np.array(keep, np.intp),
            int(tracks.size),
            int(dets.size),
            np.array(track, np.intp),
            np.array(det, np.intp),
            self.det_dim[dets],
            dets,
        )

    def head(self, n_tracks: int) -> ScanPairs:
        """The pairs of the tracks ``0 .. n_tracks - 1`` with every detection (``select`` of
        those tracks and all detections, whose numbers stay as they are)."""
        if n_tracks == self.n_tracks:
            return self
        rows = (self.track < n_tracks).nonzero()[0]
        keep: NDArray[np.intp] | slice = rows
        if rows.size == 0 or rows[-1] == rows.size - 1:  # the first pairs (in track order): views
            keep = slice(0, rows.size)
        return self._taken(
            keep, n_tracks, self.n_dets, self.track[keep], self.det[keep], self.det_dim
        )

    def _taken(
        self,
        keep: NDArray[np.intp] | slice,
        n_tracks: int,
        n_dets: int,
        track: NDArray[np.intp],
        det: NDArray[np.intp],
        det_dim: NDArray[np.intp],
        dets: NDArray[np.intp] | None = None,
    ) -> ScanPairs:
        """The pairs ``keep`` (indices, or a slice: views of these arrays, which no one writes
        into) with the track and detection numbers ``track``, ``det`` of the subset's
        ``n_tracks`` tracks and ``n_dets`` detections (dimensions ``det_dim``; ``dets``: the
        detections kept, None for all)."""
        return _made_pairs(
            n_tracks=n_tracks,
            n_dets=n_dets,
            track=track,
            det=det,
            d2_maha=self.d2_maha[keep],
            log_det_s=self.log_det_s[keep],
            dim=self.dim[keep],
            det_dim=det_dim,
            white=None if self.white is None else self.white[keep],
            chol=None if self.chol is None else self.chol[keep],
            log_false=(
                self.log_false if self.log_false is None or dets is None else self.log_false[dets]
            ),
            log_lik=None if self.log_lik is None else self.log_lik[keep],
            d2_gate=None if self.d2_gate is None else self.d2_gate[keep],
            log_new=self.log_new if self.log_new is None or dets is None else self.log_new[dets],
        )

    def with_log_false(self, log_false: NDArray[np.float64]) -> ScanPairs:
        """These pairs with every detection's ln(beta_FD,j / beta_FD) (N_D,), from its score
        (:mod:`tracker.lifecycle.confidence`)."""
        # a new frozen instance of the same fields (dataclasses.replace costs twice as much)
        return _made_pairs(**{**vars(self), "log_false": np.asarray(log_false, dtype=float)})

    def with_log_new(self, log_new: NDArray[np.float64]) -> ScanPairs:
        """These pairs with every detection's ln(beta_NT,j / beta_NT) (N_D,), from a new
        target's state prior (:mod:`tracker.lifecycle.birth`)."""
        return _made_pairs(**{**vars(self), "log_new": np.asarray(log_new, dtype=float)})

    def new_costs(self, beta_nt: float) -> NDArray[np.float64]:
        """-2 ln beta_NT,j of every detection (N_D,): -2 ln beta_NT where no birth model says
        more (+inf where beta_NT,j = 0)."""
        new = math.inf if beta_nt <= 0.0 else -2.0 * math.log(beta_nt)
        if self.log_new is None:
            return np.full(self.n_dets, new)
        return new - 2.0 * self.log_new

    def false_costs(self, beta_fd: float) -> NDArray[np.float64]:
        """-2 ln beta_FD,j of every detection (N_D,): -2 ln beta_FD where no score says more."""
        false = math.inf if beta_fd <= 0.0 else -2.0 * math.log(beta_fd)
        if self.log_false is None:
            return np.full(self.n_dets, false)
        return false - 2.0 * self.log_false

    def unassigned_shift(self, beta_fd: float, beta_nt: float) -> NDArray[np.float64] | None:
        """2 ln(lambda_j / lambda) per detection (N_D,), lambda_j = beta_FD,j + beta_NT the
        density of a detection no track explains and lambda = beta_FD + beta_NT: added to a
        pair's -2 ln-likelihood it gives a strategy with one unassigned density lambda (jpda,
        the mht) each detection's own (every hypothesis holds every detection once, so a
        factor per detection changes no ranking). With a birth model (:attr:`log_new`)
        lambda_j = beta_FD,j + beta_NT,j. None without scores and without a birth model."""
        if self.log_new is not None:
            return _unassigned_shift(beta_fd, beta_nt, self.log_false, self.log_new)
        if self.log_false is None:
            return None
        lam = beta_fd + beta_nt
        lam_j = beta_fd * np.exp(self.log_false) + beta_nt
        return 2.0 * (np.log(lam_j) - np.log(lam))

    def outside_gates(self, tracks: NDArray[np.intp], dets: NDArray[np.intp]) -> NDArray[np.intp]:
        """The detections of ``dets`` that form no pair with any track of ``tracks``, in order
        (the detections of ``select(tracks, dets)`` left out)."""
        if self.size <= FEW_PAIRS:  # in Python scalars
            wanted = set(tracks.tolist())
            pairs = zip(self.track.tolist(), self.det.tolist(), strict=True)
            near_set = {d for t, d in pairs if t in wanted}
            return dets[np.array([d not in near_set for d in dets.tolist()], bool)]
        near = np.zeros(self.n_dets + 1, bool)  # the last entry: a pair of another track
        of_tracks = np.zeros(self.n_tracks, bool)
        of_tracks[tracks] = True
        near[np.where(of_tracks[self.track], self.det, self.n_dets)] = True
        return dets[~near[dets]]

    def gated(self, gate_probability: float) -> ScanPairs:
        """The pairs with d2_Maha <= chi2.ppf(gate_probability, n) (a narrower gate than the
        one they were formed with); IMM pairs compare :attr:`d2_gate` instead."""
        d2 = self.d2_maha if self.d2_gate is None else self.d2_gate
        keep = (d2 <= gate_table(gate_probability)[self.dim]).nonzero()[0]
        if keep.size == self.size:
            return self
        return self._taken(
            keep, self.n_tracks, self.n_dets, self.track[keep], self.det[keep], self.det_dim
        )

    def index(self, track: NDArray[np.intp], det: NDArray[np.intp]) -> NDArray[np.intp]:
        """The index of the pair (``track[a]``, ``det[a]``) for every a, -1 where that pair is not
        among these pairs (binary search on the sorted keys track * N_D + det; a dictionary
        of the pairs for at most :data:`FEW_PAIRS` of them)."""
        track, det = np.asarray(track, np.intp), np.asarray(det, np.intp)
        if self.size <= FEW_PAIRS and track.ndim == 1:
            return self._few_index(track, det)
        return self._searched_index(track, det)

    def _searched_index(self, track: NDArray[np.intp], det: NDArray[np.intp]) -> NDArray[np.intp]:
        """:meth:`index` by binary search on the sorted keys track * N_D + det."""
        want = track * self.n_dets + det
        if self.size == 0:
            return np.full(want.shape, -1, np.intp)
        keys = self.track * self.n_dets + self.det
        if (keys[1:] > keys[:-1]).all():  # in key order already (one model's pairs)
            found = np.minimum(np.searchsorted(keys, want), self.size - 1)
        else:
            order = np.argsort(keys, kind="stable")
            found = order[np.minimum(np.searchsorted(keys[order], want), self.size - 1)]
        return np.where(keys[found] == want, found, -1).astype(np.intp, copy=False)

    def _few_index(self, track: NDArray[np.intp], det: NDArray[np.intp]) -> NDArray[np.intp]:
        """:meth:`index` of at most :data:`FEW_PAIRS` pairs, from a dictionary of the pairs
        (the first of equal pairs, as the stable sort finds it) in Python scalars."""
        at: dict[tuple[int, int], int] = {}
        for e, key in enumerate(zip(self.track.tolist(), self.det.tolist(), strict=True)):
            at.setdefault(key, e)
        wanted = zip(track.tolist(), det.tolist(), strict=True)
        return np.array([at.get(key, -1) for key in wanted], np.intp)

    def assigned(
        self, rows: NDArray[np.intp], det: NDArray[np.intp]
    ) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64]]:
        """The rows of a plan that have a detection, ``hit`` (``det[hit] >= 0``), the index of
        each one's pair (``rows[hit]``, ``det[hit]``) and every row's ln N(z; h(x^-), S) of its
        detection (-0.5 :meth:`neg_log_likelihood2`; nan for a row without one). A pair that is
        not among these pairs is an InputError: a strategy assigned a detection outside its
        gate."""
        hit = (det >= 0).nonzero()[0]
        k = self.index(rows[hit], det[hit])
        if (k < 0).any():
            raise InputError("a track was assigned a detection outside its gate", "strategy")
        loglik = filled(det.size, np.nan, float)
        loglik[hit] = -0.5 * self.neg_log_likelihood2()[k]
        return hit, k, loglik

    def dense(self, values: NDArray[np.float64], fill: float = np.inf) -> NDArray[np.float64]:
        """Scatter per-pair ``values`` into an (N_T, N_D) matrix, ``fill`` elsewhere."""
        out = np.full((self.n_tracks, self.n_dets), fill)
        out[self.track, self.det] = values
        return out


#: The fields of :class:`ScanPairs` that default to None.
_PAIR_DEFAULTS = dict.fromkeys(("white", "chol", "log_false", "log_lik", "d2_gate", "log_new"))


@np.errstate(divide="ignore")
def _unassigned_shift(
    beta_fd: float,
    beta_nt: float,
    log_false: NDArray[np.float64] | None,
    log_new: NDArray[np.float64],
) -> NDArray[np.float64]:
    """:meth:`ScanPairs.unassigned_shift` with each detection's beta_NT,j = beta_NT
    exp(``log_new``) (and beta_FD,j = beta_FD exp(``log_false``) when given), in the log
    domain: 2 (ln(beta_FD,j + beta_NT,j) - ln(beta_FD + beta_NT))."""
    ln_fd = math.log(beta_fd) if beta_fd > 0.0 else -math.inf
    ln_nt = math.log(beta_nt) if beta_nt > 0.0 else -math.inf
    fd_j = ln_fd if log_false is None else ln_fd + log_false
    lam_j = np.logaddexp(fd_j, ln_nt + log_new)
    return 2.0 * (lam_j - np.logaddexp(ln_fd, ln_nt))


def _made_pairs(**fields: object) -> ScanPairs:
    """``ScanPairs(**fields)`` without the frozen dataclass's ``__init__`` (which sets each of
    its fields through ``object.__setattr__``: more than a scan's handful of pairs costs to
    select): the same fields, None for an optional one not given."""
    out = object.__new__(ScanPairs)
    out.__dict__.update(_PAIR_DEFAULTS)
    out.__dict__.update(fields)
    return out


class _GroupPairs(NamedTuple):
    """The gated pairs of one detection group (one measurement model, dimension ``dim``):
    ``track``, ``det`` (scan indices), ``d2_maha``, ``log_det_s``, the whitened innovation
    ``white`` y = L^-1 dz (M, dim) and the Cholesky factor ``chol`` L of S (M, dim, dim)."""

    track: NDArray[np.intp]
    det: NDArray[np.intp]
    d2_maha: NDArray[np.float64]
    log_det_s: NDArray[np.float64]
    white: NDArray[np.float64]
    chol: NDArray[np.float64]
    dim: int

    def padded(self, n_max: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``white`` and ``chol`` for ``n_max >= dim``: zeros after y, the identity after L's
        leading block."""
        if self.dim == n_max:
            return self.white, self.chol
        m, n = self.track.shape[0], self.dim
        white = np.concatenate([self.white, np.zeros((m, n_max - n))], axis=1)
        chol = np.broadcast_to(np.eye(n_max), (m, n_max, n_max)).copy()
        chol[:, :n, :n] = self.chol
        return white, chol


def _group_pairs(
    z_pred: NDArray[np.float64],
    HPHt: NDArray[np.float64],
    group: DetectionGroup,
    threshold: float,
    candidates: Candidates = "auto",
) -> _GroupPairs:
    """The pairs of one detection group with d2_Maha <= ``threshold``.

    ``z_pred (N_T, n)`` and ``HPHt (N_T, n, n)`` are the tracks' predicted measurements and
    their covariance without R (the filter's projection, :meth:`Filter.project
    <tracker.filters.gaussian.Filter.project>`: h(x^-) and H P^- H^T for the Kalman filter).
    The trace bound's candidates (:func:`~tracker.association.candidates.candidate_pairs`) get
    one Cholesky factor L of S and one triangular solve y = L^-1 dz each: d2_Maha = |y|^2 and
    ln|S| from L. A pair whose S is not positive definite (nan) is not gated.
    """
    ti, mj, dz = candidate_pairs(group.model, group.z, group.R, z_pred, HPHt, threshold, candidates)
    R = group.R
    # one R broadcast over the detections (stride 0, a configured R): added as one matrix
    L = cholesky_lower(HPHt[ti] + (R[0] if R.strides[0] == 0 and R.shape[0] else R[mj]))
    y = solve_lower(L, dz)
    d2 = (y * y).sum(axis=-1)
    logdet = log_det_from_cholesky(L)
    inside = d2 <= threshold  # nan (S not PD, degenerate track) compares False: dropped
    if not inside.all():
        keep = inside.nonzero()[0]
        ti, mj, d2, logdet, y, L = ti[keep], mj[keep], d2[keep], logdet[keep], y[keep], L[keep]
    return _GroupPairs(ti, group.index[mj], d2, logdet, y, L, group.model.dim)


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
    groups = [
        _group_pairs(
            *filter.project(g.model, x, P), g, _gate(gate_probability, g.model.dim), candidates
        )
        for g in scan.groups
    ]
    if len(groups) == 1:  # one model: nothing to join
        (g,) = groups
        return _made_pairs(
            n_tracks=int(x.shape[0]),
            n_dets=scan.size,
            track=g.track.astype(np.intp, copy=False),
            det=g.det.astype(np.intp, copy=False),
            d2_maha=g.d2_maha,
            log_det_s=g.log_det_s,
            dim=filled(g.track.shape, g.dim, np.intp),
            det_dim=filled(scan.size, g.dim, np.intp),
            white=g.white,
            chol=g.chol,
        )
    return _joined(int(x.shape[0]), scan, groups)


def _joined(n_tracks: int, scan: Scan, groups: list[_GroupPairs]) -> ScanPairs:
    """The pairs of several detection groups (or none) of one scan in one :class:`ScanPairs`,
    group after group; ``white`` and ``chol`` padded to the largest dimension."""
    n_max = max((g.dim for g in groups), default=1)
    padded = [g.padded(n_max) for g in groups]

    def cat(parts: list, dtype: type) -> NDArray:
        return np.concatenate(parts).astype(dtype) if parts else np.zeros(0, dtype=dtype)

    return ScanPairs(
        n_tracks=n_tracks,
        n_dets=scan.size,
        track=cat([g.track for g in groups], np.intp),
        det=cat([g.det for g in groups], np.intp),
        d2_maha=cat([g.d2_maha for g in groups], float),
        log_det_s=cat([g.log_det_s for g in groups], float),
        dim=cat([np.full(g.track.shape, g.dim, dtype=np.intp) for g in groups], np.intp),
        det_dim=scan.dims,
        white=np.concatenate([w for w, _ in padded]) if groups else np.zeros((0, n_max)),
        chol=np.concatenate([c for _, c in padded]) if groups else np.zeros((0, n_max, n_max)),
    )
