"""Gated scan pairs against a direct per-pair computation (the pre-gate must be exact)."""

import numpy as np
from conftest import random_spd
from scipy import stats

from tracker import Detection
from tracker.association.pairs import scan_pairs
from tracker.filters.measurement import H1, H2, H11, RangeBearing
from tracker.scan import make_scan


def test_scan_pairs_equal_direct_computation(rng):
    n_t = 30
    x = np.concatenate([rng.uniform(-50, 50, (n_t, 2)), rng.normal(size=(n_t, 2))], axis=1)
    P = random_spd(rng, 4, (n_t,)) * 5
    models = [H1, H2, H11, RangeBearing(position=(-100.0, 20.0))]
    dets = []
    for j in range(40):
        m = models[j % 4]
        z = m.h(np.array([*rng.uniform(-50, 50, 2), 0, 0]))
        R = random_spd(rng, m.dim) * (0.01 if m.name == "range-bearing" else 10)
        dets.append(Detection.make(z, R, m))
    scan = make_scan(0.0, dets)
    pg = 0.99
    pairs = scan_pairs(x, P, scan, pg)
    got = {
        (int(t), int(d)): (v, ld)
        for t, d, v, ld in zip(pairs.track, pairs.det, pairs.d2_maha, pairs.log_det_s, strict=True)
    }
    expected = {}
    for i in range(n_t):
        for j, det in enumerate(dets):
            m = det.model
            H = m.jacobian(x[i])
            S = H @ P[i] @ H.T + det.R
            dz = m.residual(det.z, m.h(x[i]))
            d2 = float(dz @ np.linalg.solve(S, dz))
            if d2 <= stats.chi2.ppf(pg, m.dim):
                expected[(i, j)] = (d2, float(np.linalg.slogdet(S)[1]))
    assert set(got) == set(expected)
    assert len(expected) > 10  # the case exercises the gate
    for key, (d2, ld) in expected.items():
        np.testing.assert_allclose(got[key], (d2, ld), rtol=1e-9, atol=1e-9)
    for j, n in zip(pairs.det.tolist(), pairs.dim.tolist(), strict=True):
        assert n == dets[j].model.dim


def _mixed_case(rng, n_t=12, n_d=16):
    x = np.concatenate([rng.uniform(-30, 30, (n_t, 2)), rng.normal(size=(n_t, 2))], axis=1)
    P = random_spd(rng, 4, (n_t,)) * 5
    models = [H1, H2, H11, RangeBearing(position=(-100.0, 20.0))]
    dets = []
    for j in range(n_d):
        m = models[j % 4]
        z = m.h(np.array([*rng.uniform(-30, 30, 2), 0, 0]))
        R = random_spd(rng, m.dim) * (0.01 if m.name == "range-bearing" else 10)
        dets.append(Detection.make(z, R, m))
    return x, P, dets


def test_pairs_keep_the_factor_and_whitened_innovation_of_each_pair(rng):
    """L L^T = S and L y = dz for every gated pair, padded with the identity and zeros where a
    pair's dimension is below the scan's largest (numpy's own S and residual as reference)."""
    x, P, dets = _mixed_case(rng)
    pairs = scan_pairs(x, P, make_scan(0.0, dets), 0.9999)
    assert pairs.size > 10 and set(pairs.dim.tolist()) == {1, 2}
    for k, (i, j, n) in enumerate(zip(pairs.track, pairs.det, pairs.dim, strict=True)):
        m = dets[j].model
        H = m.jacobian(x[i])
        S = H @ P[i] @ H.T + dets[j].R
        L, y = pairs.chol[k], pairs.white[k]
        np.testing.assert_allclose(L[:n, :n] @ L[:n, :n].T, S, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(L[:n, :n] @ y[:n], m.residual(dets[j].z, m.h(x[i])), atol=1e-9)
        np.testing.assert_array_equal(L[n:, n:], np.eye(2 - n))
        assert not y[n:].any()


def test_pair_index_finds_every_pair_and_only_those(rng):
    x, P, dets = _mixed_case(rng)
    pairs = scan_pairs(x, P, make_scan(0.0, dets), 0.99)
    np.testing.assert_array_equal(pairs.index(pairs.track, pairs.det), np.arange(pairs.size))
    kept = set(zip(pairs.track.tolist(), pairs.det.tolist(), strict=True))
    t, d = (a.ravel() for a in np.indices((len(x), len(dets))))
    idx = pairs.index(t, d)
    for a in range(t.size):
        assert (idx[a] >= 0) == ((int(t[a]), int(d[a])) in kept)
    assert pairs.select(np.array([], np.intp), np.array([], np.intp)).index(t, d).max() == -1


def test_update_from_the_gate_factor_equals_a_fresh_kalman_update(rng, monkeypatch):
    """update_tracks with the pairs' factors gives filterpy's update (x, P, ln N), and it forms
    no Cholesky factor of its own: the factor of S comes from the gate."""
    from filterpy.kalman import KalmanFilter

    import tracker.core as core
    from tracker.trackset import TrackSet

    x, P, dets = _mixed_case(rng)
    lin = [d for d in dets if d.model.name != "range-bearing"]
    scan = make_scan(0.0, lin)
    pairs = scan_pairs(x, P, scan, 0.9999)
    # each track takes the first detection in its gate (a test assignment, not a strategy's)
    det = np.full(len(x), -1, np.intp)
    for i in range(len(x)):
        mine = pairs.det[pairs.track == i]
        det[i] = mine.min() if mine.size else -1
    assert (det >= 0).sum() >= 4
    tracks = TrackSet.new(np.arange(len(x)), x.copy(), P.copy(), 0.0, det)
    track_pair = np.where(det >= 0, pairs.index(np.arange(len(x)), np.maximum(det, 0)), -1)

    def no_factor(*a, **k):
        raise AssertionError("S factored again")

    monkeypatch.setattr(core, "cholesky_lower", no_factor)
    loglik = core.update_tracks(tracks, scan, det, "batched", pairs, track_pair)
    for i in range(len(x)):
        if det[i] < 0:
            assert np.isnan(loglik[i])
            np.testing.assert_array_equal(tracks.x[i], x[i])
            continue
        d = lin[det[i]]
        kf = KalmanFilter(dim_x=4, dim_z=d.model.dim)
        kf.x, kf.P, kf.H, kf.R = x[i].copy(), P[i].copy(), d.model.jacobian(x[i]), d.R
        S = kf.H @ kf.P @ kf.H.T + kf.R
        ref = stats.multivariate_normal(kf.H @ x[i], S).logpdf(d.z)
        kf.update(d.z)
        np.testing.assert_allclose(tracks.x[i], kf.x, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(tracks.P[i], kf.P, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(loglik[i], ref, rtol=1e-10)
