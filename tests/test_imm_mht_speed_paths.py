"""The paths of large batches (the IMM under mht at 10,000 targets) against the general forms
they stand for: the k-d tree's candidates in chunks of neighbouring tracks and the IMM update
from the likelihoods that the gate computed. Every one must give the same values bit for
bit."""

from __future__ import annotations

import numpy as np

from tracker.association import candidates as cand
from tracker.association.imm_pairs import imm_gated_pairs, imm_projections, imm_scan_pairs
from tracker.core.imm_steps import gated_likelihoods, update_imm_pairs
from tracker.filters import imm
from tracker.filters.gaussian import ExtendedKalmanFilter
from tracker.filters.imm import ImmModels
from tracker.filters.imm_likelihood import pair_likelihoods
from tracker.filters.measurement import H1
from tracker.filters.motion import ConstantVelocity, CoordinatedTurn
from tracker.linalg import symmetrize
from tracker.scan import make_scan
from tracker.trackset import TrackSet
from tracker.types import Detection


def _spd(rng: np.random.Generator, n: int, d: int) -> np.ndarray:
    A = rng.standard_normal((n, d, d))
    return symmetrize(A @ A.swapaxes(-1, -2) + d * np.eye(d))


def test_tree_candidates_in_strips_equal_all_pairs(monkeypatch):
    """More track x detection pairs than MAX_CANDIDATE_PAIRS: the tracks are searched in
    chunks of neighbouring tracks; the pairs and their dz are those of the all-pairs bound."""
    rng = np.random.default_rng(4)
    n_t, n_d = 3000, 2000
    z_pred = rng.uniform(0, 4000, (n_t, 2))
    z = rng.uniform(0, 4000, (n_d, 2))
    tr_t = rng.uniform(200, 3000, n_t)
    tr_d = np.full(n_d, 50.0)
    thr = 9.21
    want = cand.all_pairs_candidates(H1, z, z_pred, tr_t, tr_d, thr)
    monkeypatch.setattr(cand, "MAX_CANDIDATE_PAIRS", 200_000)  # 100 tracks a chunk
    got = cand.tree_candidates(H1, z, z_pred, tr_t, tr_d, thr)
    assert want[0].size > n_t
    for a, b in zip(got, want, strict=True):
        assert np.array_equal(a, b)


def _imm_case(seed: int):
    rng = np.random.default_rng(seed)
    ms = ImmModels(
        [ConstantVelocity(q=0.5), CoordinatedTurn(q=0.5, q_omega=1e-3)],
        transition=[[0.9, 0.1], [0.2, 0.8]],
        initial=[0.7, 0.3],
        fill={"omega": (0.0, 0.01)},
    )
    n_t, n_d = 60, 150
    x0 = np.concatenate(
        [rng.uniform(-400, 400, (n_t, 2)), rng.normal(0, 5, (n_t, 2)), np.zeros((n_t, 1))],
        axis=1,
    )
    P0 = np.broadcast_to(np.diag([100.0, 100.0, 10.0, 10.0, 0.01]), (n_t, 5, 5))
    tracks = imm.predict(ms, ExtendedKalmanFilter(), imm.start_tracks(ms, x0, P0), 1.0)
    z = rng.uniform(-420, 420, (n_d, 2))
    R = np.broadcast_to(np.diag([25.0, 16.0]), (n_d, 2, 2))
    scan = make_scan(0.0, [Detection.make(a, b) for a, b in zip(z, R, strict=True)], ms.common)
    return ms, tracks, scan


def test_gate_likelihoods_are_those_the_update_computes():
    ms, tracks, scan = _imm_case(5)
    filt = ExtendedKalmanFilter()
    proj = imm_projections(ms, filt, tracks, scan)
    pairs, kept = imm_gated_pairs(proj, tracks.n, scan, 0.999)
    assert pairs.size > tracks.n
    want_pairs = imm_scan_pairs(proj, tracks.n, scan, 0.999)
    for name in ("track", "det", "d2_maha", "log_det_s", "log_lik", "d2_gate"):
        assert np.array_equal(getattr(pairs, name), getattr(want_pairs, name))
    (g,) = scan.groups
    (p,) = kept
    assert p.gated is not None and proj[0].gated is None
    pos = np.empty(scan.size, np.intp)
    pos[g.index] = np.arange(g.index.size)
    j = pos[pairs.det]
    want = pair_likelihoods(proj[0], pairs.track, g.z[j], g.R[j])
    for name in ("track", "log_model", "log_lik", "L", "y"):
        assert np.array_equal(getattr(p.gated, name), getattr(want, name))
    assert np.array_equal(p.gated.log_lik, pairs.log_lik)


def test_imm_update_from_the_gate_equals_the_update_that_computes_them():
    ms, tracks, scan = _imm_case(6)
    filt = ExtendedKalmanFilter()
    x, P = imm.combine(tracks)
    n = tracks.n
    predicted = TrackSet.new(
        np.arange(n, dtype=np.int64),
        x,
        P,
        0.0,
        np.full(n, -1, np.intp),
        modes=(tracks.x, tracks.P, tracks.log_mu),
    )
    proj = imm_projections(ms, filt, tracks, scan)
    pairs, kept = imm_gated_pairs(proj, tracks.n, scan, 0.999)
    rng = np.random.default_rng(0)
    pick = np.sort(rng.choice(pairs.size, pairs.size // 2, replace=False))
    track, det = pairs.track[pick], pairs.det[pick]
    want = update_imm_pairs(ms, filt, predicted, scan, proj, track, det)
    got = update_imm_pairs(ms, filt, predicted, scan, kept, track, det, pick)
    for name in ("x", "P", "log_mu"):
        assert np.array_equal(getattr(got, name), getattr(want, name))
    # indices that are not those pairs' fall back to computing them
    wrong = update_imm_pairs(ms, filt, predicted, scan, kept, track, det, pick[::-1].copy())
    for name in ("x", "P", "log_mu"):
        assert np.array_equal(getattr(wrong, name), getattr(want, name))


def test_gated_likelihoods_refuse_indices_of_other_pairs():
    ms, tracks, scan = _imm_case(7)
    proj = imm_projections(ms, ExtendedKalmanFilter(), tracks, scan)
    _, kept = imm_gated_pairs(proj, tracks.n, scan, 0.999)
    gated = kept[0].gated
    assert gated is not None
    n = gated.track.size
    local = np.arange(0, n, 3)
    assert gated_likelihoods(gated, local, gated.track[local]) is not None
    assert gated_likelihoods(gated, local, gated.track[local] + 1) is None
    assert gated_likelihoods(gated, np.array([n]), gated.track[:1]) is None
    assert gated_likelihoods(gated, np.array([-1]), gated.track[:1]) is None
