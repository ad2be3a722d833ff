"""The steps of a scan that differ for IMM tracks (docs/imm.md, "Inside the tracker"): the
prediction of every model, the gated pairs of the mixture, the update of the rows and the
IMM-PDA soft update of jpda. :class:`tracker.core.Tracker` calls them in place of the
single-model steps of :mod:`tracker.core.steps` when its motion is an
:class:`~tracker.filters.imm.ImmModels`.

A track's models live in the :class:`~tracker.trackset.TrackSet` (``mode_x``, ``mode_P``,
``log_mu``); its ``x`` and ``P`` are always their moment-matched combination
(:func:`tracker.filters.imm.combine`), which the lifecycle, the birth gate and the output
read as those of any track.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from tracker.association.imm_pairs import imm_gated_pairs, imm_projections
from tracker.association.pairs import ScanPairs
from tracker.association.plan import SoftUpdate
from tracker.filters.gaussian import Filter
from tracker.filters.imm import (
    ImmModels,
    ImmTracks,
    combine,
    logsumexp,
    pair_likelihoods,
    predict,
    start_tracks,
    update,
)
from tracker.filters.imm_likelihood import ImmProjection, PairLikelihood
from tracker.filters.pda import mixture_moments
from tracker.scan import Scan
from tracker.trackset import TrackSet

Array = NDArray[np.float64]


def imm_of(tracks: TrackSet) -> ImmTracks:
    """The tracks' models as :class:`~tracker.filters.imm.ImmTracks` (shared arrays)."""
    assert tracks.mode_x is not None and tracks.mode_P is not None and tracks.log_mu is not None
    return ImmTracks(tracks.mode_x, tracks.mode_P, tracks.log_mu)


def set_modes(tracks: TrackSet, rows: NDArray[np.intp] | slice, imm: ImmTracks) -> None:
    """Rows ``rows`` of ``tracks`` take the models ``imm`` and their combination, in place."""
    assert tracks.mode_x is not None and tracks.mode_P is not None and tracks.log_mu is not None
    tracks.mode_x[rows], tracks.mode_P[rows], tracks.log_mu[rows] = imm.x, imm.P, imm.log_mu
    tracks.x[rows], tracks.P[rows] = combine(imm)


def start_modes(models: ImmModels, x: Array, P: Array) -> tuple[Array, Array, Array]:
    """The models of new tracks started at ``x (k, d)``, ``P (k, d, d)`` (an initiation's, in
    the common state): every model from them, the entries it lacks at their fill prior, the
    modes at the set's ``initial`` probabilities (:func:`tracker.filters.imm.start_tracks`)."""
    imm = start_tracks(models, x, P)
    return imm.x, imm.P, imm.log_mu


def predict_imm(tracks: TrackSet, models: ImmModels, dt: float, filt: Filter) -> None:
    """Every track's IMM prediction by ``dt`` (mixing, then every model by ``filt``), and its
    combination, as new arrays of ``tracks`` (docs/architecture.md, "One scan", step 2)."""
    pred = predict(models, filt, imm_of(tracks), dt)
    tracks.mode_x, tracks.mode_P, tracks.log_mu = pred.x, pred.P, pred.log_mu
    tracks.x, tracks.P = combine(pred)


def imm_pairs(
    models: ImmModels, filt: Filter, predicted: TrackSet, scan: Scan, gate_probability: float
) -> tuple[ScanPairs, list[ImmProjection]]:
    """The gated pairs of the predicted IMM tracks (:mod:`tracker.association.imm_pairs`) and
    every detection group's projection, with the likelihoods of its gated pairs, which the
    update reuses (:func:`~tracker.association.imm_pairs.imm_gated_pairs`)."""
    proj = imm_projections(models, filt, imm_of(predicted), scan)
    return imm_gated_pairs(proj, len(predicted), scan, gate_probability)


def update_imm_pairs(
    models: ImmModels,
    filt: Filter,
    predicted: TrackSet,
    scan: Scan,
    projections: list[ImmProjection],
    track: NDArray[np.intp],
    det: NDArray[np.intp],
    pair: NDArray[np.intp] | None = None,
) -> ImmTracks:
    """The IMM update of predicted row ``track[k]`` with detection ``det[k]`` for every k
    (:func:`tracker.filters.imm.update`: every model by the filter, the mode probabilities
    mu_j = c_j Lambda_j / sum_i c_i Lambda_i), one call per measurement model of the scan.
    ``pair``: each one's index among the scan's gated pairs (group after group), whose
    likelihoods the projections hold from the gate (``gated``,
    :func:`~tracker.association.imm_pairs.imm_gated_pairs`): they are taken instead of
    computed again (the same values)."""
    imm = imm_of(predicted)
    k = track.size
    x = np.empty((k,) + imm.x.shape[1:])
    P = np.empty((k,) + imm.P.shape[1:])
    log_mu = np.empty((k, imm.log_mu.shape[1]))
    pos = np.empty(scan.size, np.intp)  # of each detection in its group
    group = np.empty(scan.size, np.intp)
    for gi, g in enumerate(scan.groups):
        pos[g.index], group[g.index] = np.arange(g.index.size), gi
    start = 0  # of the group's gated pairs
    for gi, (g, proj) in enumerate(zip(scan.groups, projections, strict=True)):
        gated = proj.gated
        first, start = start, start + (0 if gated is None else gated.track.size)
        sel = np.flatnonzero(group[det] == gi)
        if sel.size == 0:
            continue
        j = pos[det[sel]]
        z, R = np.take(g.z, j, axis=0), np.take(g.R, j, axis=0)
        lik = None
        if pair is not None and gated is not None:
            lik = gated_likelihoods(gated, pair[sel] - first, track[sel])
        if lik is None:
            lik = pair_likelihoods(proj, track[sel], z, R)
        out = update(models, filt, g.model, imm, lik, z, R)
        if sel.size == k:  # every pair of this group, in order: the update's arrays themselves
            return out
        x[sel], P[sel], log_mu[sel] = out.x, out.P, out.log_mu
    return ImmTracks(x, P, log_mu)


def imm_update_rows(
    models: ImmModels,
    filt: Filter,
    predicted: TrackSet,
    scan: Scan,
    projections: list[ImmProjection],
    pairs: ScanPairs,
    rows: NDArray[np.intp],
    det: NDArray[np.intp],
    soft: SoftUpdate | None,
    tracks: TrackSet,
) -> Array:
    """Step 5 for IMM tracks, as :func:`tracker.core.steps.update_rows`: every row ``a`` of
    ``tracks`` (predicted row ``rows[a]``) with a detection ``det[a] >= 0`` takes the IMM
    update with it, except the first ``soft.miss.size`` rows under a soft plan (jpda), which
    take the IMM-PDA update (:func:`soft_imm_update`). Writes the rows' models and their
    combination in place; returns each row's ln p(z) = ln sum_j c_j N(z; z_j, S_j) at the
    prediction (nan for a row without a detection)."""
    hit, k, loglik = pairs.assigned(rows, det)
    n_soft = 0 if soft is None else soft.miss.size
    hard = hit >= n_soft
    hit, k = hit[hard], k[hard]
    if soft is not None and n_soft:
        soft_imm_update(models, filt, predicted, scan, projections, rows[:n_soft], soft, tracks)
    if hit.size:
        out = update_imm_pairs(models, filt, predicted, scan, projections, rows[hit], det[hit], k)
        set_modes(tracks, hit, out)
    return loglik


def gated_likelihoods(
    gated: PairLikelihood, local: NDArray[np.intp], track: NDArray[np.intp]
) -> PairLikelihood | None:
    """The pairs ``local`` of a group's gated pairs ``gated`` (indices in the group), which
    must be of the rows ``track``: their :class:`PairLikelihood` as the gate computed it, or
    None when the indices do not match those pairs (then the caller computes them)."""
    n = gated.track.size
    if local.size and (local.min() < 0 or local.max() >= n):
        return None
    if not np.array_equal(gated.track[local], track):
        return None
    return PairLikelihood(
        track,
        np.take(gated.log_model, local, axis=0),
        gated.log_lik[local],
        np.take(gated.L, local, axis=0),
        np.take(gated.y, local, axis=0),
    )


def soft_imm_update(
    models: ImmModels,
    filt: Filter,
    predicted: TrackSet,
    scan: Scan,
    projections: list[ImmProjection],
    src: NDArray[np.intp],
    soft: SoftUpdate,
    tracks: TrackSet,
) -> None:
    """The IMM-PDA update of the first ``src.size`` rows of ``tracks`` (predicted rows ``src``;
    docs/strategies.md, "IMM tracks"). The posterior of a track is the mixture over the
    association events a (missed, or detection k with the JPDA marginal beta_a) and the modes
    j, with weights beta_a mu_{j|a}: mu_{j|miss} = c_j, mu_{j|k} = c_j Lambda_j(z_k) / p(z_k).
    Its mode probabilities are mu_j = sum_a beta_a mu_{j|a}, and model j's estimate is the PDA
    moments (:func:`tracker.filters.pda.mixture_moments`) of model j's miss and per-detection
    updates with the weights beta_a mu_{j|a} / mu_j. A one-model set has mu_{1|a} = 1: the
    weights are the marginals themselves, the PDA update of a single-model track."""
    alt = soft.pairs
    n = src.size
    pred = imm_of(predicted).take(src)
    if alt.size:
        upd = update_imm_pairs(models, filt, predicted, scan, projections, src[alt.track], alt.det)
    else:
        upd = ImmTracks(pred.x[:0], pred.P[:0], pred.log_mu[:0])
    r = pred.r
    if r == 1:
        x, P = mixture_moments(
            pred.x[:, 0], pred.P[:, 0], soft.miss, alt.track, soft.beta, upd.x[:, 0], upd.P[:, 0]
        )
        set_modes(tracks, slice(0, n), ImmTracks(x[:, None], P[:, None], pred.log_mu))
        return
    with np.errstate(divide="ignore"):
        log_w0 = np.log(soft.miss)[:, None] + pred.log_mu  # (n, r)
        log_wk = np.log(soft.beta)[:, None] + upd.log_mu  # (K, r)
    # ln mu_j = ln(w0_j + sum_k of the track w_kj), the largest term of each track taken out
    top = log_w0.copy()
    np.maximum.at(top, alt.track, log_wk)
    shift = np.where(np.isfinite(top), top, 0.0)
    total = np.exp(log_w0 - shift)
    np.add.at(total, alt.track, np.exp(log_wk - shift[alt.track]))
    with np.errstate(divide="ignore"):
        log_mu = np.log(total) + shift
    dead = np.isneginf(log_mu)
    with np.errstate(invalid="ignore"):
        b0 = np.where(dead, 1.0, np.exp(log_w0 - log_mu))
        bk = np.where(dead[alt.track], 0.0, np.exp(log_wk - log_mu[alt.track]))
    x = np.empty(pred.x.shape)
    P = np.empty(pred.P.shape)
    for j in range(r):
        x[:, j], P[:, j] = mixture_moments(
            pred.x[:, j], pred.P[:, j], b0[:, j], alt.track, bk[:, j], upd.x[:, j], upd.P[:, j]
        )
    log_mu = log_mu - logsumexp(log_mu, axis=1)[:, None]
    set_modes(tracks, slice(0, n), ImmTracks(x, P, log_mu))
