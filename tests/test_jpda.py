"""JPDA marginals (tracker.association.jpda) and the PDA update (tracker.filters.pda).

The marginals are held to a brute-force enumeration of every joint hypothesis whose probability
(eq_joint_association_probability) is computed here independently, in the linear domain, from
scipy.stats.multivariate_normal densities; the PDA update to a hand-worked case, the textbook
form of Bar-Shalom's PDA filter and filterpy's Kalman filter.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from conftest import random_spd
from filterpy.kalman import KalmanFilter
from oracles import PdaAlternatives, pda_update
from scipy.stats import multivariate_normal

from tracker.association import jpda, jpda_slots
from tracker.association.jpda import EXACT_MAX, jpda_marginals, jpda_marginals_from_pairs
from tracker.association.pairs import ScanPairs
from tracker.association.strategy import AssociationParams
from tracker.errors import InputError
from tracker.linalg import LOG_2PI

# --------------------------------------------------------------------------------------------
# random scans and the brute-force reference


def random_scan(rng: np.random.Generator, n_t: int, n_d: int, p_gate: float, cover: bool):
    """A scan of mixed 1-D / 2-D detections: gated pairs with their innovations and S.

    ``cover`` gates track i with detection i (needs n_t <= n_d) so that an assignment covering
    every track exists (P_D = 1); when n_d <= n_t it likewise gates detection j with track j.
    Returns ``(pairs, dens)``: a ScanPairs and the dict of N(dz; 0, S) of every pair.
    """
    dims = rng.integers(1, 3, n_d)
    gate = rng.random((n_t, n_d)) < p_gate
    if cover:
        m = min(n_t, n_d)
        gate[np.arange(m), np.arange(m)] = True
    track, det = np.nonzero(gate)
    d2, logdet, dim, dens = [], [], [], {}
    for i, j in zip(track.tolist(), det.tolist(), strict=True):
        n = int(dims[j])
        S = random_spd(rng, n) + 0.5 * np.eye(n)
        dz = rng.normal(0.0, 1.0, n)
        d2.append(float(dz @ np.linalg.solve(S, dz)))
        logdet.append(float(np.linalg.slogdet(S)[1]))
        dim.append(n)
        dens[i, j] = float(multivariate_normal(np.zeros(n), S).pdf(dz))
    pairs = ScanPairs(
        n_tracks=n_t,
        n_dets=n_d,
        track=track.astype(np.intp),
        det=det.astype(np.intp),
        d2_maha=np.array(d2),
        log_det_s=np.array(logdet),
        dim=np.array(dim, np.intp),
        det_dim=dims.astype(np.intp),
    )
    return pairs, dens


def brute_force(n_t: int, n_d: int, dens: dict, p_d: np.ndarray, beta: float):
    """Normalised marginals (pair dict, miss, none) and the hypothesis weights, by enumeration.

    Every track takes one of its gated detections or none, detections distinct; the weight is
    prod P_D N * prod (1 - P_D) * beta^(unassigned detections), in the linear domain.
    """
    options = [[None] + [j for j in range(n_d) if (i, j) in dens] for i in range(n_t)]
    weights, hyps = [], []
    for choice in itertools.product(*options):
        used = [j for j in choice if j is not None]
        if len(set(used)) != len(used):
            continue
        w = 1.0
        for i, j in enumerate(choice):
            w *= (1.0 - p_d[i]) if j is None else p_d[i] * dens[i, j]
        w *= beta ** (n_d - len(used))
        if w > 0.0:
            weights.append(w)
            hyps.append(choice)
    z = math.fsum(weights)
    pair = {key: 0.0 for key in dens}
    miss = np.zeros(n_t)
    none = np.ones(n_d)
    for w, choice in zip(weights, hyps, strict=True):
        for i, j in enumerate(choice):
            if j is None:
                miss[i] += w / z
            else:
                pair[i, j] += w / z
                none[j] -= w / z
    return pair, miss, none, np.array(weights) / z


def assert_marginals(result, pairs, ref, atol=1e-12):
    pair, miss, none, _ = ref
    expected = np.array([pair[i, j] for i, j in zip(pairs.track, pairs.det, strict=True)])
    np.testing.assert_allclose(result.pair, expected, rtol=0, atol=atol)
    np.testing.assert_allclose(result.miss, miss, rtol=0, atol=atol)
    np.testing.assert_allclose(result.none, none, rtol=0, atol=atol)


# --------------------------------------------------------------------------------------------
# exact marginals


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("p_d_kind", ["scalar", "per-track", "one"])
@pytest.mark.parametrize("slots_from", [jpda_slots.SLOTS_FROM, 0])
def test_exact_marginals_equal_enumeration(seed, p_d_kind, slots_from, monkeypatch):
    """slots_from = 0: every cluster shares slots between columns (the net of EHM)."""
    monkeypatch.setattr(jpda_slots, "SLOTS_FROM", slots_from)
    rng = np.random.default_rng([seed, 101])
    n_t = int(rng.integers(1, 7))
    n_d = int(rng.integers(1, 9))
    p_gate = float(rng.uniform(0.2, 0.9))
    cover = p_d_kind == "one"
    if cover:  # P_D = 1 needs at least as many detections as tracks
        n_t, n_d = min(n_t, n_d), max(n_t, n_d)
    pairs, dens = random_scan(rng, n_t, n_d, p_gate, cover)
    p_d = {
        "scalar": np.full(n_t, rng.uniform(0.5, 0.99)),
        "per-track": rng.uniform(0.3, 0.99, n_t),
        "one": np.ones(n_t),
    }[p_d_kind]
    params = AssociationParams(p_d=0.9, beta_fd=rng.uniform(0.005, 0.05), beta_nt=0.01)
    beta = params.beta_fd + params.beta_nt
    ref = brute_force(n_t, n_d, dens, p_d, beta)
    result = jpda_marginals_from_pairs(pairs, params, p_d=p_d)
    assert result.exact.all()
    assert result.possible.all()
    assert_marginals(result, pairs, ref)
    # each track's and each detection's alternatives sum to one
    np.testing.assert_allclose(
        result.miss + np.bincount(pairs.track, result.pair, n_t), 1.0, atol=1e-12
    )
    np.testing.assert_allclose(
        result.none + np.bincount(pairs.det, result.pair, n_d), 1.0, atol=1e-12
    )


@pytest.mark.parametrize("seed", range(4))
def test_exact_marginals_every_detection_assigned(seed):
    """beta_FD = beta_NT = 0: every detection must belong to a track."""
    rng = np.random.default_rng([seed, 202])
    n_t, n_d = 6, int(rng.integers(1, 7))
    pairs, dens = random_scan(rng, n_t, n_d, 0.5, cover=True)
    p_d = rng.uniform(0.5, 0.95, n_t)
    ref = brute_force(n_t, n_d, dens, p_d, 0.0)
    result = jpda_marginals_from_pairs(pairs, AssociationParams(beta_fd=0.0, beta_nt=0.0), p_d=p_d)
    assert_marginals(result, pairs, ref)
    np.testing.assert_array_equal(result.none, 0.0)


def side_by_side(scans):
    """Scans ``(ScanPairs, p_d (n_t,))`` as one scan of independent clusters: the
    ``jpda_marginals`` arguments up to the densities, and each scan's (first track, first
    detection, first pair) in it."""
    tracks, dets, lls, p_ds, offsets = [], [], [], [], []
    n_t = n_d = m = 0
    for pairs, p_d in scans:
        offsets.append((n_t, n_d, m))
        tracks.append(pairs.track + n_t)
        dets.append(pairs.det + n_d)
        lls.append(-0.5 * pairs.neg_log_likelihood2())
        p_ds.append(p_d)
        n_t, n_d, m = n_t + pairs.n_tracks, n_d + pairs.n_dets, m + pairs.size
    joined = (np.concatenate(tracks), np.concatenate(dets), np.concatenate(lls))
    return (n_t, n_d, *joined, np.concatenate(p_ds)), offsets


def test_many_clusters_in_one_call():
    """Many random clusters side by side (one batch per shape) equal each cluster alone."""
    rng = np.random.default_rng(7)
    scans, refs = [], []
    for _ in range(30):
        a, b = int(rng.integers(1, 5)), int(rng.integers(1, 6))
        pairs, dens = random_scan(rng, a, b, 0.6, cover=False)
        scans.append((pairs, np.full(a, 0.8)))
        refs.append((pairs, brute_force(a, b, dens, np.full(a, 0.8), 0.02)))
    args, offsets = side_by_side(scans)
    result = jpda_marginals(*args, 0.01, 0.01)
    for (t0, d0, offset), (pairs, (pair, miss, none, _)) in zip(offsets, refs, strict=True):
        m = pairs.size
        expected = [pair[i, j] for i, j in zip(pairs.track, pairs.det, strict=True)]
        np.testing.assert_allclose(result.pair[offset : offset + m], expected, atol=1e-12)
        np.testing.assert_allclose(result.miss[t0 : t0 + pairs.n_tracks], miss, atol=1e-12)
        np.testing.assert_allclose(result.none[d0 : d0 + pairs.n_dets], none, atol=1e-12)


@pytest.mark.parametrize("beta", [0.02, 0.0])
@pytest.mark.parametrize("seed", range(3))
def test_star_clusters_equal_enumeration(seed, beta):
    """Clusters of one track (and several detections) or one detection (and several tracks),
    solved in closed form, side by side, with P_D = 1 for some tracks: each equals its own
    enumeration (an impossible star is NaN, as its enumeration has no hypothesis)."""
    rng = np.random.default_rng([seed, 909])
    scans, refs = [], []
    for s in range(24):
        a, b = (1, int(rng.integers(1, 5))) if s % 2 else (int(rng.integers(2, 5)), 1)
        pairs, dens = random_scan(rng, a, b, 1.0, cover=False)  # every pair gated: a star
        p_d = np.where(rng.random(a) < 0.25, 1.0, rng.uniform(0.5, 0.95, a))
        scans.append((pairs, p_d))
        refs.append((pairs, brute_force(a, b, dens, p_d, beta)))
    args, offsets = side_by_side(scans)
    result = jpda_marginals(*args, beta, 0.0)
    assert result.exact.all() and (result.width == 1).all()
    for (t0, d0, offset), (pairs, (pair, miss, none, weights)) in zip(offsets, refs, strict=True):
        m = pairs.size
        got = (
            result.pair[offset : offset + m],
            result.miss[t0 : t0 + pairs.n_tracks],
            result.none[d0 : d0 + pairs.n_dets],
        )
        if weights.size == 0:
            assert all(np.isnan(g).all() for g in got)
        else:
            expected = [pair[i, j] for i, j in zip(pairs.track, pairs.det, strict=True)]
            np.testing.assert_allclose(got[0], expected, rtol=0, atol=1e-12)
            np.testing.assert_allclose(got[1], miss, rtol=0, atol=1e-12)
            np.testing.assert_allclose(got[2], none, rtol=0, atol=1e-12)
    if beta == 0.0:  # the NaN path is taken: a track with two detections and no clutter
        assert not result.possible.all()


@pytest.mark.parametrize("seed", range(4))
def test_linear_and_log_domain_passes_agree(seed):
    rng = np.random.default_rng([seed, 505])
    pairs, _ = random_scan(rng, 9, 11, 0.3, cover=True)
    params = AssociationParams(p_d=0.8, beta_fd=0.01, beta_nt=0.01)
    lin = jpda_marginals_from_pairs(pairs, params)
    log = jpda_marginals_from_pairs(pairs, params, log_domain=True)
    for name in ("pair", "miss", "none", "log_norm"):
        np.testing.assert_allclose(getattr(lin, name), getattr(log, name), rtol=0, atol=1e-12)


def _chain_scan(rng, n_t, n_d, reach=2):
    """Track i gates detections near i * n_d / n_t: a band, as targets in a row."""
    centre = np.arange(n_t) * n_d / n_t
    gate = np.abs(np.arange(n_d)[None, :] - centre[:, None]) <= reach
    gate &= rng.random(gate.shape) < 0.8
    track, det = np.nonzero(gate)
    ll = rng.normal(-3.0, 1.0, track.size)
    return track, det, ll


@pytest.mark.parametrize("seed", range(4))
def test_shared_slots_and_numbering_do_not_change_the_marginals(seed, monkeypatch):
    """Banded clusters of up to 12 columns: one slot per column (the reference, held to
    enumeration above), slots shared, and the same scan with tracks and detections renumbered
    (another row order, other slots) give the same marginals."""
    rng = np.random.default_rng([seed, 606])
    n_t, n_d = 12, 14
    track, det, ll = _chain_scan(rng, n_t, n_d)
    p_d = rng.uniform(0.6, 0.95, n_t)
    args = (n_t, n_d, track, det, ll, p_d, 0.02, 0.01)
    monkeypatch.setattr(jpda_slots, "SLOTS_FROM", 100)
    ref = jpda_marginals(*args)
    monkeypatch.setattr(jpda_slots, "SLOTS_FROM", 0)
    shared = jpda_marginals(*args)
    pt, pd_ = rng.permutation(n_t), rng.permutation(n_d)  # new index of each old one
    order = rng.permutation(track.size)
    renum = jpda_marginals(
        n_t, n_d, pt[track][order], pd_[det][order], ll[order], p_d[np.argsort(pt)], 0.02, 0.01
    )
    assert ref.exact.all() and shared.exact.all() and renum.exact.all()
    for r in (shared,):
        np.testing.assert_allclose(r.pair, ref.pair, rtol=0, atol=1e-12)
        np.testing.assert_allclose(r.miss, ref.miss, rtol=0, atol=1e-12)
        np.testing.assert_allclose(r.none, ref.none, rtol=0, atol=1e-12)
    back = np.empty(track.size)
    back[order] = renum.pair
    np.testing.assert_allclose(back, ref.pair, rtol=0, atol=1e-12)
    np.testing.assert_allclose(renum.miss[pt], ref.miss, rtol=0, atol=1e-12)
    np.testing.assert_allclose(renum.none[pd_], ref.none, rtol=0, atol=1e-12)


def test_long_band_is_exact_beyond_the_column_limit():
    """A row of 60 tracks and 66 detections: 60 columns, but a narrow band, so exact; the
    marginals are a distribution per track and per detection, and agree with the log-domain
    passes."""
    rng = np.random.default_rng(707)
    n_t, n_d = 60, 66
    track, det, ll = _chain_scan(rng, n_t, n_d)
    r = jpda_marginals(n_t, n_d, track, det, ll, 0.9, 0.02, 0.01)
    assert r.exact.all()
    assert np.bincount(r.track_cluster).max() > EXACT_MAX
    np.testing.assert_allclose(r.miss + np.bincount(track, r.pair, n_t), 1.0, atol=1e-12)
    np.testing.assert_allclose(r.none + np.bincount(det, r.pair, n_d), 1.0, atol=1e-12)
    log = jpda_marginals(n_t, n_d, track, det, ll, 0.9, 0.02, 0.01, log_domain=True)
    np.testing.assert_allclose(r.pair, log.pair, rtol=0, atol=1e-12)


def test_extreme_likelihoods_fall_back_to_the_log_domain():
    """Weights far below the smallest double: every detection must be assigned (beta = 0),
    and the only possible hypotheses have weights of about e^-1500 against e^0 of the
    partial ones, which underflow in the linear domain."""
    track = [0, 0, 1, 1]
    det = [0, 1, 0, 1]
    ll = [-1500.0, 0.0, -1501.0, -3000.0]  # the full assignments: (0,0)+(1,1), (0,1)+(1,0)
    r = jpda_marginals(2, 2, track, det, ll, 0.5, 0.0, 0.0)
    log = jpda_marginals(2, 2, track, det, ll, 0.5, 0.0, 0.0, log_domain=True)
    w = np.array([-4500.0, -1501.0])  # ln weights of (0,0)+(1,1) and (0,1)+(1,0), less ln 1/4
    p = np.exp(w - w.max()) / np.exp(w - w.max()).sum()
    np.testing.assert_allclose(r.pair, [p[0], p[1], p[1], p[0]], atol=1e-15)
    np.testing.assert_allclose(r.pair, log.pair, atol=1e-15)
    assert np.isfinite(r.log_norm).all()


def test_isolated_tracks_and_detections():
    r = jpda_marginals(3, 2, [1], [1], [-1.0], [0.9, 0.8, 0.7], 0.1, 0.0)
    np.testing.assert_allclose(r.miss[[0, 2]], 1.0)
    assert r.none[0] == 1.0
    w_hit, w_miss = 0.8 * math.exp(-1.0), 0.2 * 0.1
    np.testing.assert_allclose(r.pair, [w_hit / (w_hit + w_miss)], rtol=1e-14)
    np.testing.assert_allclose(r.miss[1], w_miss / (w_hit + w_miss), rtol=1e-14)
    # no pairs at all
    r = jpda_marginals(2, 3, [], [], [], 0.9, 0.1, 0.1)
    np.testing.assert_array_equal(r.miss, 1.0)
    np.testing.assert_array_equal(r.none, 1.0)
    assert r.pair.shape == (0,)


def test_impossible_cluster_is_nan_and_reported():
    # P_D = 1 and two tracks share their only detection
    r = jpda_marginals(3, 2, [0, 1, 2], [0, 0, 1], [-1.0, -2.0, -1.0], 1.0, 0.1, 0.1)
    assert not r.possible[r.track_cluster[0]]
    assert np.isnan(r.pair[:2]).all() and np.isnan(r.miss[:2]).all()
    assert r.possible[r.track_cluster[2]]
    np.testing.assert_allclose(r.pair[2], 1.0)
    with pytest.raises(InputError, match="no joint hypothesis"):
        r.check_possible()


def test_input_errors():
    with pytest.raises(InputError, match="twice"):
        jpda_marginals(1, 1, [0, 0], [0, 0], [0.0, 0.0], 0.9, 0.1, 0.1)
    with pytest.raises(InputError, match="out of range"):
        jpda_marginals(1, 1, [1], [0], [0.0], 0.9, 0.1, 0.1)
    with pytest.raises(InputError, match="log_lik"):
        jpda_marginals(1, 1, [0], [0], [np.nan], 0.9, 0.1, 0.1)
    with pytest.raises(InputError, match="p_d"):
        jpda_marginals(1, 1, [0], [0], [0.0], 1.5, 0.1, 0.1)
    with pytest.raises(InputError, match="exact_max"):
        jpda_marginals(1, 1, [0], [0], [0.0], 0.9, 0.1, 0.1, exact_max=40)


# --------------------------------------------------------------------------------------------
# k-best marginals


def _max_error(result, pairs, ref):
    pair, miss, none, _ = ref
    expected = np.array([pair[i, j] for i, j in zip(pairs.track, pairs.det, strict=True)])
    return max(
        np.abs(result.pair - expected).max(initial=0.0),
        np.abs(result.miss - miss).max(),
        np.abs(result.none - none).max(),
    )


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("p_d_one", [False, True])
def test_kbest_marginals_converge(seed, p_d_one):
    """k-best marginals are within the truncation's total variation 1 - W_k / Z of the exact
    ones; that bound is non-increasing in k, and the error is zero once k covers every
    hypothesis."""
    rng = np.random.default_rng([seed, 303])
    n_t, n_d = 4, 6
    pairs, dens = random_scan(rng, n_t, n_d, 0.7, cover=True)
    p_d = np.ones(n_t) if p_d_one else np.full(n_t, 0.85)
    params = AssociationParams(beta_fd=0.01, beta_nt=0.01)
    ref = brute_force(n_t, n_d, dens, p_d, 0.02)
    n_hyp = ref[3].size
    exact = jpda_marginals_from_pairs(pairs, params, p_d=p_d)
    assert_marginals(exact, pairs, ref)
    bounds, errors = [], []
    ks = sorted({1, 2, 3, 5, 10, 20, 50, n_hyp // 2 + 1, n_hyp, n_hyp + 5})
    for k in ks:
        approx = jpda_marginals_from_pairs(pairs, params, p_d=p_d, exact_max=0, k=k)
        assert not approx.exact[approx.possible].any()
        # the mass of the k best hypotheses of each cluster, relative to the exact normaliser
        tv = 1.0 - np.exp(np.sum(approx.log_norm) - np.sum(exact.log_norm))
        err = _max_error(approx, pairs, ref)
        assert err <= max(tv, 0.0) + 1e-12
        bounds.append(tv)
        errors.append(err)
        if k >= n_hyp:
            assert err <= 1e-12
    assert np.all(np.diff(bounds) <= 1e-12)
    assert errors[-1] <= 1e-12


def test_kbest_error_itself_is_not_monotone_in_k():
    """Why the test above holds the error to the bound and not to its own previous value: adding
    a hypothesis moves every renormalised marginal, and one that was already too small gets
    smaller. On this cluster the largest error grows from k = 6 to k = 7 while the bound
    falls."""
    rng = np.random.default_rng([1, 303])
    pairs, dens = random_scan(rng, 4, 6, 0.7, cover=True)
    params = AssociationParams(beta_fd=0.01, beta_nt=0.01)
    p_d = np.full(4, 0.85)
    ref = brute_force(4, 6, dens, p_d, 0.02)
    exact = jpda_marginals_from_pairs(pairs, params, p_d=p_d)
    err, tv = [], []
    for k in (6, 7):
        approx = jpda_marginals_from_pairs(pairs, params, p_d=p_d, exact_max=0, k=k)
        err.append(_max_error(approx, pairs, ref))
        tv.append(1.0 - np.exp(np.sum(approx.log_norm) - np.sum(exact.log_norm)))
    assert err[1] > err[0] and tv[1] < tv[0]


def test_kbest_at_the_exact_limit():
    """A cluster of EXACT_MAX tracks and EXACT_MAX + 2 detections: the k best (default k)
    agree with the exact marginals to within the truncation bound."""
    rng = np.random.default_rng(404)
    n_t, n_d = EXACT_MAX, EXACT_MAX + 2
    pairs, _ = random_scan(rng, n_t, n_d, 0.25, cover=True)
    params = AssociationParams(p_d=0.9, beta_fd=0.01, beta_nt=0.01)
    exact = jpda_marginals_from_pairs(pairs, params)
    approx = jpda_marginals_from_pairs(pairs, params, exact_max=0)
    assert exact.exact.all() and not approx.exact.any()
    tv = 1.0 - np.exp(np.sum(approx.log_norm) - np.sum(exact.log_norm))
    err = max(
        np.abs(exact.pair - approx.pair).max(),
        np.abs(exact.miss - approx.miss).max(),
        np.abs(exact.none - approx.none).max(),
    )
    assert err <= tv + 1e-12


# --------------------------------------------------------------------------------------------
# PDA update


def test_pda_hand_worked():
    """x = 0, P = 1, H = R = 1, detections +1 and -1 with beta 1/4 each, beta_0 = 1/2:
    K = 1/2, x_j = +-1/2, P_j = 1/2; x+ = 0 and
    P+ = 1/2 * 1 + 1/2 * 1/2 + 2 * 1/4 * (1/2)^2 = 7/8."""
    alt = PdaAlternatives.of(
        [0, 0], [[1.0], [-1.0]], np.ones((2, 1, 1)), np.ones((2, 1, 1)), [0.25, 0.25]
    )
    x, P = pda_update(np.zeros((1, 1)), np.ones((1, 1, 1)), [0.5], [alt])
    np.testing.assert_allclose(x, [[0.0]], atol=1e-15)
    np.testing.assert_allclose(P, [[[0.875]]], rtol=1e-15)


def _random_tracks(rng, n, d=4):
    return rng.normal(0.0, 10.0, (n, d)), random_spd(rng, d, (n,)) + np.eye(d)


def _random_betas(rng, counts):
    """beta_0 (N,) and the alternatives' beta, each track's summing to one."""
    b0, beta = [], []
    for c in counts:
        w = rng.dirichlet(np.ones(c + 1))
        b0.append(w[0])
        beta.extend(w[1:])
    return np.array(b0), np.array(beta)


@pytest.mark.parametrize("dense_max", [1 << 16, 0])
def test_pda_equals_textbook_form(rng, dense_max, monkeypatch):
    """Same H and R for every detection of a track: Bar-Shalom's form (the sums over the
    alternatives as a dense product and as segment sums)."""
    import tracker.filters.pda as pda_mod

    monkeypatch.setattr(pda_mod, "DENSE_WEIGHTS_MAX", dense_max)
    n, d, m = 7, 4, 2
    x, P = _random_tracks(rng, n, d)
    counts = rng.integers(0, 5, n)
    track = np.repeat(np.arange(n), counts)
    H_t = rng.normal(size=(n, m, d))
    R_t = random_spd(rng, m, (n,))
    dz = rng.normal(0.0, 3.0, (track.size, m))
    b0, beta = _random_betas(rng, counts)
    alt = PdaAlternatives.of(track, dz, H_t[track], R_t[track], beta)
    x_new, P_new = pda_update(x, P, b0, [alt])
    for i in range(n):
        H, R = H_t[i], R_t[i]
        S = H @ P[i] @ H.T + R
        K = np.linalg.solve(S, H @ P[i]).T
        sel = track == i
        nu_j, b_j = dz[sel], beta[sel]
        nu = b_j @ nu_j
        Pc = (np.eye(d) - K @ H) @ P[i]
        spread = K @ ((nu_j.T * b_j) @ nu_j - np.outer(nu, nu)) @ K.T
        x_ref = x[i] + K @ nu
        P_ref = b0[i] * P[i] + (1.0 - b0[i]) * Pc + spread
        np.testing.assert_allclose(x_new[i], x_ref, rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(P_new[i], P_ref, rtol=1e-9, atol=1e-9 * np.abs(P_ref).max())


def test_pda_mixed_sensors_equal_mixture_of_filterpy_updates(rng):
    """1-D and 2-D detections on the same tracks: the moments of the mixture of filterpy
    Kalman updates, computed track by track."""
    n, d = 5, 4
    x, P = _random_tracks(rng, n, d)
    counts1, counts2 = rng.integers(0, 3, n), rng.integers(0, 3, n)
    b0, beta = _random_betas(rng, counts1 + counts2)
    groups, refs = [], {i: [] for i in range(n)}
    start = np.concatenate([[0], np.cumsum(counts1 + counts2)])
    for dim, counts, shift in ((1, counts1, np.zeros(n, np.intp)), (2, counts2, counts1)):
        track = np.repeat(np.arange(n), counts)
        M = track.size
        H = rng.normal(size=(M, dim, d))
        R = random_spd(rng, dim, (M,))
        dz = rng.normal(0.0, 2.0, (M, dim))
        local = np.arange(M) - np.repeat(np.concatenate([[0], np.cumsum(counts)[:-1]]), counts)
        b = beta[start[track] + shift[track] + local]
        groups.append(PdaAlternatives.of(track, dz, H, R, b))
        for e in range(M):
            i = int(track[e])
            kf = KalmanFilter(dim_x=d, dim_z=dim)
            kf.x, kf.P = x[i].copy(), P[i].copy()
            kf.H, kf.R = H[e], R[e]
            kf.update(dz[e] + H[e] @ x[i])
            refs[i].append((b[e], kf.x.copy(), kf.P.copy()))
    x_new, P_new = pda_update(x, P, b0, groups)
    for i in range(n):
        comps = [(b0[i], x[i], P[i])] + refs[i]
        xm = sum(w * xj for w, xj, _ in comps)
        Pm = sum(w * (Pj + np.outer(xj - xm, xj - xm)) for w, xj, Pj in comps)
        np.testing.assert_allclose(x_new[i], xm, rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(P_new[i], Pm, rtol=1e-9, atol=1e-9 * np.abs(Pm).max())


def test_pda_all_missed_returns_prediction(rng):
    x, P = _random_tracks(rng, 4)
    alt = PdaAlternatives.of(
        [1, 2],
        rng.normal(size=(2, 2)),
        rng.normal(size=(2, 2, 4)),
        random_spd(rng, 2, (2,)),
        [0.0, 0.0],
    )
    x_new, P_new = pda_update(x, P, np.ones(4), [alt])
    np.testing.assert_array_equal(x_new, x)
    np.testing.assert_allclose(P_new, P, rtol=1e-15, atol=0)
    x_new, P_new = pda_update(x, P, np.ones(4), [])
    np.testing.assert_array_equal(x_new, x)


@pytest.mark.parametrize("dim", [1, 2])
def test_pda_single_certain_detection_is_the_kalman_update(rng, dim):
    n, d = 6, 4
    x, P = _random_tracks(rng, n, d)
    H = rng.normal(size=(n, dim, d))
    R = random_spd(rng, dim, (n,))
    z = rng.normal(0.0, 10.0, (n, dim))
    dz = z - np.einsum("nij,nj->ni", H, x)
    alt = PdaAlternatives.of(np.arange(n), dz, H, R, np.ones(n))
    x_new, P_new = pda_update(x, P, np.zeros(n), [alt])
    for i in range(n):
        kf = KalmanFilter(dim_x=d, dim_z=dim)
        kf.x, kf.P, kf.H, kf.R = x[i].copy(), P[i].copy(), H[i], R[i]
        kf.update(z[i])
        np.testing.assert_allclose(x_new[i], kf.x, rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(P_new[i], kf.P, rtol=1e-9, atol=1e-12 * np.abs(kf.P).max())


def test_pda_rejects_unnormalised_probabilities(rng):
    x, P = _random_tracks(rng, 2)
    alt = PdaAlternatives.of([0], [[1.0, 0.0]], np.ones((1, 2, 4)), np.eye(2)[None], [0.5])
    with pytest.raises(InputError, match="sum to"):
        pda_update(x, P, [0.4, 1.0], [alt])
    with pytest.raises(InputError, match="H must have shape"):
        PdaAlternatives.of([0], [[1.0, 0.0]], np.ones((1, 3, 4)), np.eye(2)[None], [0.5])


def test_jpda_marginals_feed_the_pda_update(rng):
    """The marginals of a scan are valid PDA weights: every track's sum to one."""
    n_t, n_d = 5, 7
    pairs, _ = random_scan(rng, n_t, n_d, 0.5, cover=False)
    r = jpda_marginals_from_pairs(pairs, AssociationParams(p_d=0.9))
    x, P = _random_tracks(rng, n_t)
    dims = pairs.dim
    groups = []
    for n in (1, 2):
        sel = np.flatnonzero(dims == n)
        groups.append(
            PdaAlternatives.of(
                pairs.track[sel],
                rng.normal(size=(sel.size, n)),
                rng.normal(size=(sel.size, n, 4)),
                random_spd(rng, n, (sel.size,)),
                r.pair[sel],
            )
        )
    x_new, P_new = pda_update(x, P, r.miss, groups)
    assert np.isfinite(x_new).all() and np.isfinite(P_new).all()


def test_log_lik_convention():
    """jpda_marginals_from_pairs uses ln N = -(d2 + ln|S| + n ln 2pi) / 2."""
    pairs = ScanPairs(
        1,
        1,
        np.array([0]),
        np.array([0]),
        np.array([1.5]),
        np.array([0.3]),
        np.array([2]),
        np.array([2]),
    )
    r = jpda_marginals_from_pairs(pairs, AssociationParams(p_d=0.7, beta_fd=0.02, beta_nt=0.03))
    w = 0.7 * math.exp(-0.5 * (1.5 + 0.3 + 2 * LOG_2PI))
    np.testing.assert_allclose(r.pair, [w / (w + 0.3 * 0.05)], rtol=1e-14)


def best_hypothesis(n_t: int, n_d: int, dens: dict, p_d: np.ndarray, beta: float):
    """The most probable joint hypothesis by enumeration: (track -> detection or None, weight)."""
    options = [[None] + [j for j in range(n_d) if (i, j) in dens] for i in range(n_t)]
    best, best_w = None, -1.0
    for choice in itertools.product(*options):
        used = [j for j in choice if j is not None]
        if len(set(used)) != len(used):
            continue
        w = beta ** (n_d - len(used))
        for i, j in enumerate(choice):
            w *= (1.0 - p_d[i]) if j is None else p_d[i] * dens[i, j]
        if w > best_w:
            best, best_w = choice, w
    return best, best_w


@pytest.mark.parametrize("seed", range(6))
def test_cluster_above_max_cluster_takes_its_best_hypothesis(seed):
    """A cluster above the exact limit with more detections than max_cluster: marginals 0 / 1
    of the enumerated best hypothesis, its log weight, and a ClusterSizeWarning."""
    from tracker.errors import ClusterSizeWarning

    rng = np.random.default_rng([seed, 313])
    n_t, n_d = 4, 6
    pairs, dens = random_scan(rng, n_t, n_d, 1.0, cover=False)  # every pair gated: one cluster
    p_d = rng.uniform(0.5, 0.95, n_t)
    params = AssociationParams(p_d=0.9, beta_fd=rng.uniform(0.001, 0.05), beta_nt=0.01)
    beta = params.beta_fd + params.beta_nt
    choice, weight = best_hypothesis(n_t, n_d, dens, p_d, beta)
    with pytest.warns(ClusterSizeWarning, match="larger than max_cluster = 2"):
        r = jpda_marginals_from_pairs(pairs, params, p_d=p_d, exact_max=0, max_cluster=2)
    assert r.log_norm.shape == (1,) and not r.exact[0]
    expected = [1.0 if choice[i] == j else 0.0 for i, j in zip(pairs.track, pairs.det, strict=True)]
    np.testing.assert_array_equal(r.pair, expected)
    np.testing.assert_array_equal(r.miss, [1.0 if c is None else 0.0 for c in choice])
    used = {j for j in choice if j is not None}
    np.testing.assert_array_equal(r.none, [0.0 if j in used else 1.0 for j in range(n_d)])
    assert r.log_norm[0] == pytest.approx(math.log(weight), rel=1e-12)


def _joined_pairs(scans):
    """ScanPairs of scans side by side (independent clusters), without white/chol."""
    (n_t, n_d, track, det, ll, _), offsets = side_by_side([(p, np.ones(p.n_tracks)) for p in scans])
    cat = np.concatenate
    pairs = ScanPairs(
        n_t,
        n_d,
        track.astype(np.intp),
        det.astype(np.intp),
        cat([p.d2_maha for p in scans]),
        cat([p.log_det_s for p in scans]),
        cat([p.dim for p in scans]).astype(np.intp),
        cat([p.det_dim for p in scans]).astype(np.intp),
    )
    return pairs, offsets


@pytest.mark.parametrize("betas", [(0.02, 0.001), (0.001, 0.02), (0.3, 0.3)])
@pytest.mark.parametrize("seed", range(3))
def test_star_best_labels_equal_enumerated_best_hypothesis(seed, betas):
    """The best hypothesis of an all-star scan read from the stars (no assignment solved) is
    each star's enumerated best (-2 ln P(theta): d2_AssoLL per pair, -2 ln(1 - P_D) per missed
    track, -2 ln max(beta_FD, beta_NT) per unassigned detection) and gnn-assoll's assignment;
    an unassigned detection is false when beta_FD >= beta_NT, new otherwise."""
    from tracker.association.assoll import GnnAssoLL
    from tracker.association.jpda_strategy import star_best_labels
    from tracker.association.strategy import FALSE_TRACK, NEW_TRACK

    rng = np.random.default_rng([seed, 4242])
    beta_fd, beta_nt = betas
    params = AssociationParams(p_d=0.8, beta_fd=beta_fd, beta_nt=beta_nt)
    scans = []
    for s in range(30):
        a, b = (1, int(rng.integers(0, 5))) if s % 2 else (int(rng.integers(1, 5)), 1)
        pairs, _ = random_scan(rng, a, b, 1.0, cover=False)
        scans.append(pairs)
    pairs, offsets = _joined_pairs(scans)
    m = jpda_marginals_from_pairs(pairs, params)
    labels = star_best_labels(pairs, params, m)
    assert labels is not None
    unassigned = FALSE_TRACK if beta_fd >= beta_nt else NEW_TRACK
    miss, none = -2 * math.log(0.2), -2 * math.log(max(beta_fd, beta_nt))
    for (t0, d0, _), p in zip(offsets, scans, strict=True):
        d2_assoll = p.d2_maha + p.log_det_s + p.dim * LOG_2PI - 2 * math.log(0.8)
        # hypothesis "no pair", then one per pair of the star
        costs = [p.n_tracks * miss + p.n_dets * none]
        costs += [c + (p.n_tracks - 1) * miss + (p.n_dets - 1) * none for c in d2_assoll]
        best = int(np.argmin(costs))
        expected = np.full(p.n_dets, unassigned)
        if best > 0:
            expected[p.det[best - 1]] = t0 + p.track[best - 1]
        np.testing.assert_array_equal(labels[d0 : d0 + p.n_dets], expected)
    np.testing.assert_array_equal(labels, GnnAssoLL().assign(pairs, params)[0].det_track)


def test_star_best_labels_only_for_stars_and_possible_hypotheses():
    """A cluster of width 2 (two tracks sharing two detections), P_D = 1 or beta_FD = beta_NT =
    0: no labels from the stars (gnn-assoll's assignment decides, or says what is impossible)."""
    from tracker.association.jpda_strategy import star_best_labels

    rng = np.random.default_rng(5)
    square, _ = random_scan(rng, 2, 2, 1.0, cover=True)
    star, _ = random_scan(rng, 1, 3, 1.0, cover=False)
    params = AssociationParams(p_d=0.9, beta_fd=0.01, beta_nt=0.01)
    assert star_best_labels(square, params, jpda_marginals_from_pairs(square, params)) is None
    for bad in (
        AssociationParams(p_d=1.0, beta_fd=0.01, beta_nt=0.01),
        AssociationParams(p_d=0.9, beta_fd=0.0, beta_nt=0.0),
    ):
        assert star_best_labels(star, bad, jpda_marginals_from_pairs(star, bad)) is None
    assert star_best_labels(star, params, jpda_marginals_from_pairs(star, params)) is not None


@pytest.mark.parametrize("seed", range(4))
def test_possible_stars_equal_enumeration(seed, monkeypatch):
    """A scan of stars and lone tracks and detections with P_D < 1 and beta > 0 (every
    hypothesis possible: the closed form relative to "no pair"): each cluster equals its own
    enumeration, and its log-normaliser is ln(w_0 + sum_e w_e) of the star's hypotheses."""
    called = []
    original = jpda.possible_star_marginals
    monkeypatch.setattr(jpda, "possible_star_marginals", lambda g: called.append(1) or original(g))
    rng = np.random.default_rng([seed, 3131])
    beta = 0.02
    scans, refs = [], []
    for s in range(24):
        a, b = (1, int(rng.integers(0, 5))) if s % 2 else (int(rng.integers(1, 5)), 1)
        pairs, dens = random_scan(rng, a, b, 1.0, cover=False)
        p_d = rng.uniform(0.5, 0.95, a)
        scans.append((pairs, p_d))
        # a star's hypotheses: no pair, and each pair alone
        miss_all = float(np.prod(1.0 - p_d))
        z = miss_all * beta**b + sum(
            p_d[i] * w * miss_all / (1.0 - p_d[i]) * beta ** (b - 1) for (i, _), w in dens.items()
        )
        refs.append((pairs, brute_force(a, b, dens, p_d, beta), z))
    args, offsets = side_by_side(scans)
    result = jpda_marginals(*args, 0.015, 0.005)
    assert called and result.exact.all() and (result.width <= 1).all()
    for (t0, d0, offset), (pairs, (pair, miss, none, _), z) in zip(offsets, refs, strict=True):
        expected = [pair[i, j] for i, j in zip(pairs.track, pairs.det, strict=True)]
        np.testing.assert_allclose(result.pair[offset : offset + pairs.size], expected, atol=1e-12)
        np.testing.assert_allclose(result.miss[t0 : t0 + pairs.n_tracks], miss, atol=1e-12)
        np.testing.assert_allclose(result.none[d0 : d0 + pairs.n_dets], none, atol=1e-12)
        c = result.track_cluster[t0] if pairs.n_tracks else result.det_cluster[d0]
        np.testing.assert_allclose(result.log_norm[c], math.log(z), rtol=1e-12)


def test_possible_stars_of_extreme_likelihoods():
    """One track with two detections of ln-likelihood +800 and +799 (e^800 overflows) and one
    detection with two tracks of ln-likelihood -800 and -801: finite marginals, by hand."""
    t = np.array([0, 0, 1, 2], np.intp)
    d = np.array([0, 1, 2, 2], np.intp)
    ll = np.array([800.0, 799.0, -800.0, -801.0])
    res = jpda_marginals(3, 3, t, d, ll, 0.5, 0.5, 0.5)  # ln a - ln(1 - P_D) - ln beta = ll
    e = math.e
    np.testing.assert_allclose(res.pair[:2], [e / (1 + e), 1 / (1 + e)], rtol=1e-12)
    np.testing.assert_allclose(res.miss[0], 0.0, atol=1e-300)
    # the second star: weights 1 (no pair), e^-800, e^-801 relative to it
    np.testing.assert_allclose(res.pair[2:], [math.exp(-800), math.exp(-801)], rtol=1e-12)
    np.testing.assert_allclose(res.none[2], 1.0, rtol=1e-15)
    # ln Z of the first star: w_0 = ln 0.5 + 2 ln 1, plus 800 + ln(1 + e^-800 + e^-1)
    np.testing.assert_allclose(res.log_norm[0], math.log(0.5) + 800 + math.log1p(1 / e), rtol=1e-15)


@pytest.mark.parametrize("seed", range(4))
def test_stars_beside_a_wider_cluster_equal_their_enumeration(seed, monkeypatch):
    """The same stars (1 x 1 ones included, every hypothesis possible) alone in a scan, where
    their weights are taken relative to "no pair", and beside a dense 3 x 3 cluster, where they
    are absolute: both equal each star's enumeration, and ln Z its enumerated ln(sum of
    weights)."""
    called = []
    original = jpda.possible_star_marginals
    monkeypatch.setattr(jpda, "possible_star_marginals", lambda g: called.append(1) or original(g))
    rng = np.random.default_rng([seed, 4242])
    beta_fd, beta_nt = 0.004, 0.011
    beta = beta_fd + beta_nt
    stars = []
    for s in range(12):
        a, b = (1, int(rng.integers(1, 4))) if s % 2 else (int(rng.integers(1, 4)), 1)
        pairs, dens = random_scan(rng, a, b, 1.0, cover=False)
        stars.append((pairs, dens, rng.uniform(0.5, 0.95, a)))
    wide, wide_dens = random_scan(rng, 3, 3, 1.0, cover=False)
    scans = [(p, p_d) for p, _, p_d in stars]
    for with_wide in (False, True):
        called.clear()
        args, offsets = side_by_side(scans + [(wide, np.full(3, 0.9))] if with_wide else scans)
        result = jpda_marginals(*args, beta_fd, beta_nt)
        assert bool(called) != with_wide  # the relative form alone, the absolute one beside
        for (t0, d0, offset), (pairs, dens, p_d) in zip(offsets, stars, strict=False):
            pair, miss, none, _ = brute_force(pairs.n_tracks, pairs.n_dets, dens, p_d, beta)
            expected = [pair[i, j] for i, j in zip(pairs.track, pairs.det, strict=True)]
            got = result.pair[offset : offset + pairs.size]
            np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
            np.testing.assert_allclose(
                result.miss[t0 : t0 + pairs.n_tracks], miss, rtol=0, atol=1e-12
            )
            np.testing.assert_allclose(
                result.none[d0 : d0 + pairs.n_dets], none, rtol=0, atol=1e-12
            )
            # Z: "no pair" and each pair alone, in the linear domain
            w0 = float(np.prod(1.0 - p_d)) * beta**pairs.n_dets
            z = w0 + sum(w0 * p_d[i] * w / ((1.0 - p_d[i]) * beta) for (i, _), w in dens.items())
            assert result.log_norm[result.track_cluster[t0]] == pytest.approx(
                math.log(z), rel=1e-12
            )


def test_limits_name_their_argument_at_both_entries():
    """exact_max, k and max_cluster are checked the same way by jpda_marginals and
    jpda_marginals_from_pairs; the error names the argument."""
    pairs, _ = random_scan(np.random.default_rng(5), 2, 2, 1.0, cover=False)
    params = AssociationParams(p_d=0.9, beta_fd=0.01, beta_nt=0.01)
    for key, bad in (("exact_max", 21), ("exact_max", -1), ("k", 0), ("max_cluster", True)):
        with pytest.raises(InputError) as direct:
            jpda_marginals(1, 1, [0], [0], [0.0], 0.9, 0.1, 0.1, **{key: bad})
        with pytest.raises(InputError) as from_pairs:
            jpda_marginals_from_pairs(pairs, params, **{key: bad})
        assert direct.value.where == from_pairs.value.where == key
        assert str(direct.value) == str(from_pairs.value)


def test_cluster_size_warning_names_the_line_that_asked_for_the_plan():
    """The ClusterSizeWarning of a cluster above max_cluster points at the caller of the jpda
    strategy's plan (in a tracker: the engine's scan), not inside the marginals."""
    import inspect

    from tracker.association.jpda_strategy import JpdaStrategy
    from tracker.errors import ClusterSizeWarning

    pairs, _ = random_scan(np.random.default_rng(17), 3, 5, 1.0, cover=False)
    hypotheses = JpdaStrategy(exact_max=0, max_cluster=2).make_hypotheses()
    params = AssociationParams(p_d=0.9, beta_fd=0.01, beta_nt=0.01)
    with pytest.warns(ClusterSizeWarning) as record:
        line = inspect.currentframe().f_lineno + 1
        hypotheses.plan(pairs, params, np.arange(3))
    assert (record[0].filename, record[0].lineno) == (__file__, line)
