"""The gated pairs of IMM tracks: every (track, detection) pair whose mixture likelihood a
strategy can use (docs/strategies.md, "IMM tracks"; docs/imm.md).

An IMM track predicts the measurement with the mixture p(z) = sum_j c_j N(z; z_j, S_j) of its
r models (:func:`tracker.filters.imm.project`). For each detection group the pairs carry

* ``log_lik``: ln p(z), in the log domain (:func:`tracker.filters.imm_likelihood.logsumexp`),
  which replaces the single Gaussian's ln N(z; h(x^-), S) in gnn-assoll's and the mht's
  entries, jpda's marginals and the score logic's increments
  (:meth:`ScanPairs.neg_log_likelihood2 <tracker.association.pairs.ScanPairs.neg_log_likelihood2>`);
* ``d2_maha`` and ``log_det_s``: those of the moment-matched measurement z_bar, S_bar = C_bar
  + R (:func:`~tracker.filters.imm_likelihood.moment_matched_measurement`), gnn-maha's cost;
* ``d2_gate`` = min(d2_bar, min_j d2_j) over the modes of c_j > 0: a pair is gated when the
  detection is inside the chi-square gate of the moment-matched measurement or of any one
  model (the union of the gates; the argument is in docs/strategies.md).

The candidates before the exact gate come from the trace bound of
:func:`tracker.association.candidates.candidate_pairs` about z_bar, widened to hold every
model's gate: with a_j = |z_j - z_bar| and t = chi2.ppf(P_G, n), a detection inside model
j's bound |z - z_j|^2 <= t (tr C_j + tr R) has |z - z_bar| <= a_j + sqrt(t (tr C_j + tr R)),
so |z - z_bar|^2 <= 2 a_j^2 + 2 t (tr C_j + tr R) = 2t (a_j^2 / t + tr C_j + tr R): the bound
at 2t with the track's trace max(tr C_bar, max_j (a_j^2 / t + tr C_j)) keeps it.

A one-model set's mixture is its one Gaussian: its pairs are those of the single-model
tracker, d2_Maha and ln|S| of that model with ``log_lik`` and ``d2_gate`` None, so that every
strategy computes the same numbers as for a single-model track.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from tracker.arrays import take_rows
from tracker.association.candidates import Candidates, candidate_pairs
from tracker.association.pairs import ScanPairs, _gate, _GroupPairs, _joined
from tracker.filters.gaussian import Filter
from tracker.filters.imm import ImmModels, ImmTracks, project
from tracker.filters.imm_likelihood import (
    ImmProjection,
    PairLikelihood,
    log_density,
    logsumexp,
    model_factors,
    moment_matched_measurement,
)
from tracker.linalg import cholesky_lower, log_det_from_cholesky, solve_lower
from tracker.scan import DetectionGroup, Scan

Array = NDArray[np.float64]


def _widened_trace(proj: ImmProjection, z_bar: Array, C_bar: Array, threshold: float) -> Array:
    """Per track the trace of the module docstring's widened bound (N,)."""
    tr_bar = np.einsum("nii->n", C_bar)
    if not (np.isfinite(threshold) and threshold > 0.0):
        return tr_bar
    a = proj.residual(proj.z, z_bar[:, None])  # (N, r, n)
    per_model = np.einsum("nri,nri->nr", a, a) / threshold + np.einsum("nrii->nr", proj.C)
    per_model = np.where(np.isneginf(proj.log_mu), -np.inf, per_model)
    return np.maximum(tr_bar, per_model.max(axis=1))


def _group_pairs(
    proj: ImmProjection, group: DetectionGroup, threshold: float, candidates: Candidates
) -> tuple[_GroupPairs, Array | None, Array | None, PairLikelihood | None]:
    """One detection group's gated pairs (module docstring): the pairs with the moment-matched
    d2 and ln|S|, their mixture log-likelihood and gate statistic, and every model's density,
    factor and whitened innovation of the pairs (:class:`PairLikelihood`; None for r = 1)."""
    r = proj.z.shape[1]
    if r == 1:  # the one Gaussian itself
        z_bar, C_bar = proj.z[:, 0], proj.C[:, 0]
        wide, tr = threshold, None
    else:
        z_bar, C_bar = moment_matched_measurement(proj)
        tr = _widened_trace(proj, z_bar, C_bar, threshold)
        wide = 2.0 * threshold
    n = group.model.dim
    bound_C = C_bar if tr is None else tr[:, None, None] * (np.eye(n) / n)
    ti, mj, dz = candidate_pairs(group.model, group.z, group.R, z_bar, bound_C, wide, candidates)
    R_m = take_rows(group.R, mj)
    L = cholesky_lower(take_rows(C_bar, ti) + R_m)
    y = solve_lower(L, dz)
    d2 = np.sum(y * y, axis=-1)
    if r == 1:
        inside = d2 <= threshold
        models = gate = None
    else:
        # every model's factor and d2 for the gate; the densities only for the pairs inside
        L_j, y_j, d2_j = model_factors(
            take_rows(proj.z, ti),
            take_rows(proj.C, ti),
            take_rows(group.z, mj)[:, None, :],
            R_m[:, None],
            proj.residual,
        )
        log_c = take_rows(proj.log_mu, ti)
        gate = np.minimum(d2, np.where(np.isneginf(log_c), np.inf, d2_j).min(axis=1))
        inside = gate <= threshold  # nan (a covariance not PD) compares False: dropped
    if not inside.all():
        keep = np.flatnonzero(inside)
        ti, mj, d2, y, L = ti[keep], mj[keep], d2[keep], take_rows(y, keep), take_rows(L, keep)
        if gate is not None:
            gate, log_c = gate[keep], take_rows(log_c, keep)
            L_j, y_j, d2_j = take_rows(L_j, keep), take_rows(y_j, keep), take_rows(d2_j, keep)
    logdet = log_det_from_cholesky(L)
    if gate is not None:
        log_model = log_density(d2_j, L_j)
        log_lik = logsumexp(log_c + log_model, axis=-1)
        models = PairLikelihood(ti, log_model, log_lik, L_j, y_j)
    pairs = _GroupPairs(ti, group.index[mj], d2, logdet, y, L, n)
    return pairs, (None if models is None else models.log_lik), gate, models


def imm_projections(
    models: ImmModels, filt: Filter, tracks: ImmTracks, scan: Scan
) -> list[ImmProjection]:
    """Every detection group's :class:`ImmProjection` of the predicted ``tracks``, in the order
    of ``scan.groups``."""
    return [project(models, filt, g.model, tracks) for g in scan.groups]


def imm_scan_pairs(
    projections: list[ImmProjection],
    n_tracks: int,
    scan: Scan,
    gate_probability: float,
    candidates: Candidates = "auto",
) -> ScanPairs:
    """The gated pairs of IMM tracks (module docstring), from each group's projection
    (:func:`imm_projections`). ``white`` and ``chol`` are None: an IMM pair's update factors
    each model's S_j (:func:`tracker.filters.imm.update`)."""
    return imm_gated_pairs(projections, n_tracks, scan, gate_probability, candidates)[0]


def imm_gated_pairs(
    projections: list[ImmProjection],
    n_tracks: int,
    scan: Scan,
    gate_probability: float,
    candidates: Candidates = "auto",
) -> tuple[ScanPairs, list[ImmProjection]]:
    """:func:`imm_scan_pairs` and the projections with the gate's
    :class:`~tracker.filters.imm_likelihood.PairLikelihood` of each group's gated pairs
    (``gated``, in the order of the group's pairs; r = 1: the projections themselves), which
    :func:`tracker.core.imm_steps.update_imm_pairs` takes instead of computing them again."""
    parts = [
        _group_pairs(proj, g, _gate(gate_probability, g.model.dim), candidates)
        for proj, g in zip(projections, scan.groups, strict=True)
    ]
    joined = _joined(n_tracks, scan, [p[0] for p in parts])
    log_liks = [p[1] for p in parts if p[1] is not None]
    gates = [p[2] for p in parts if p[2] is not None]
    if not log_liks:  # one model: its one Gaussian's pairs
        return replace(joined, white=None, chol=None), projections
    kept = [
        proj if p[3] is None else replace(proj, gated=p[3])
        for proj, p in zip(projections, parts, strict=True)
    ]
    pairs = replace(
        joined,
        white=None,
        chol=None,
        log_lik=np.concatenate(log_liks),
        d2_gate=np.concatenate(gates),
    )
    return pairs, kept
