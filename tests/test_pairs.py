"""Gated scan pairs against a direct per-pair computation (the pre-gate must be exact)."""

import numpy as np
import pytest
from conftest import random_spd
from scipy import stats

import tracker.association.candidates as candidates_mod
from tracker import Detection
from tracker.association.pairs import scan_pairs
from tracker.filters.measurement import H1, H2, H11, LinearMeasurement, RangeBearing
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


def test_neg_log_likelihood2_is_minus_twice_scipy_logpdf_per_pair(rng):
    """-2 ln N(z_j; h(x_i^-), S_ij) of every gated pair of a scan mixing 1-D, 2-D and
    range-bearing detections, against scipy's Gaussian density of the residual."""
    x, P, dets = _mixed_case(rng)
    pairs = scan_pairs(x, P, make_scan(0.0, dets), 0.9999)
    got = pairs.neg_log_likelihood2()
    assert pairs.size > 10 and got.shape == (pairs.size,)
    for k, (i, j) in enumerate(zip(pairs.track, pairs.det, strict=True)):
        m = dets[j].model
        H = m.jacobian(x[i])
        S = H @ P[i] @ H.T + dets[j].R
        dz = m.residual(dets[j].z, m.h(x[i]))
        ref = -2.0 * stats.multivariate_normal(np.zeros(m.dim), S).logpdf(dz)
        assert got[k] == pytest.approx(ref, rel=1e-10, abs=1e-10)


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


def test_select_without_a_pair_keeps_shapes_and_dimensions(rng):
    """``select`` of tracks and detections that form no pair: empty pair arrays with the
    factor's and the whitened innovation's widths, and the selected detections' dimensions."""
    x, P, dets = _mixed_case(rng)
    pairs = scan_pairs(x, P, make_scan(0.0, dets), 0.99)
    kept = set(zip(pairs.track.tolist(), pairs.det.tolist(), strict=True))
    lone = [j for j in range(len(dets)) if not any((i, j) in kept for i in range(len(x)))]
    tracks = np.arange(len(x))
    if not lone:  # every detection pairs with some track: take no track instead
        tracks, lone = np.zeros(0, np.intp), list(range(len(dets)))
    sub = pairs.select(tracks, np.array(lone, np.intp))
    assert sub.size == 0 and (sub.n_tracks, sub.n_dets) == (tracks.size, len(lone))
    np.testing.assert_array_equal(sub.det_dim, pairs.det_dim[lone])
    assert sub.white.shape == (0, pairs.white.shape[1])
    assert sub.chol.shape == (0, *pairs.chol.shape[1:])


def test_head_and_outside_gates_agree_with_the_pair_sets(rng):
    """``head(n)`` holds exactly the pairs of tracks below n (all detections, numbers kept);
    ``outside_gates(tracks, dets)`` the detections of ``dets`` that pair with none of
    ``tracks``, both checked against the set of gated (track, detection) pairs."""
    x, P, dets = _mixed_case(rng)
    pairs = scan_pairs(x, P, make_scan(0.0, dets), 0.99)
    kept = set(zip(pairs.track.tolist(), pairs.det.tolist(), strict=True))
    for n in range(len(x) + 1):
        head = pairs.head(n)
        assert (head.n_tracks, head.n_dets) == (n, pairs.n_dets)
        assert set(zip(head.track.tolist(), head.det.tolist(), strict=True)) == {
            (i, j) for i, j in kept if i < n
        }
        np.testing.assert_array_equal(
            head.d2_maha, pairs.d2_maha[pairs.index(head.track, head.det)]
        )
    for _ in range(20):
        tracks = np.flatnonzero(rng.random(len(x)) < 0.5)
        some = np.flatnonzero(rng.random(len(dets)) < 0.7)
        expected = [j for j in some.tolist() if not any((i, j) in kept for i in tracks.tolist())]
        assert pairs.outside_gates(tracks, some).tolist() == expected


def test_update_from_the_gate_factor_equals_a_fresh_kalman_update(rng, monkeypatch):
    """update_rows with the pairs' factors gives filterpy's update (x, P, ln N), and it forms
    no Cholesky factor of its own: the factor of S comes from the gate."""
    from filterpy.kalman import KalmanFilter

    import tracker.core as core
    import tracker.filters.kalman as kalman
    from tracker.filters.gaussian import ExtendedKalmanFilter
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
    predicted = TrackSet.new(np.arange(len(x)), x.copy(), P.copy(), 0.0, det)
    tracks = predicted.copy()

    def no_factor(*a, **k):
        raise AssertionError("S factored again")

    monkeypatch.setattr(kalman, "cholesky_lower", no_factor)
    rows = np.arange(len(x), dtype=np.intp)
    loglik = core.update_rows(
        ExtendedKalmanFilter(), predicted, scan, pairs, rows, det, None, tracks
    )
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


# -- candidates from k-d trees: the same pairs as the all-pairs trace bound ----------------------

_FIELDS = ("track", "det", "d2_maha", "log_det_s", "dim", "det_dim", "white", "chol")
_H3 = LinearMeasurement(np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0], [1.0, 1.0, 0.5, 0]]), "H3")


def _assert_same_pairs(a, b):
    assert (a.n_tracks, a.n_dets) == (b.n_tracks, b.n_dets)
    for f in _FIELDS:
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)


def _wide_scene(rng, n_t, n_d, models, side=400.0, n_huge=3):
    """Tracks and detections on a square of ``side``: detections of the tracks (perturbed),
    clutter, ``n_huge`` tracks with a covariance 1e4 to 1e6 times the others' and ``n_huge``
    detections with an R 1e3 to 1e5 times the others'."""
    x = np.concatenate([rng.uniform(0, side, (n_t, 2)), rng.normal(size=(n_t, 2))], axis=1)
    P = random_spd(rng, 4, (n_t,)) * rng.uniform(0.5, 20.0, (n_t, 1, 1))
    P[:n_huge] *= 10.0 ** rng.uniform(4, 6, (n_huge, 1, 1))
    dets = []
    for j in range(n_d):
        m = models[j % len(models)]
        src = x[j % n_t] if j % 3 else np.array([*rng.uniform(0, side, 2), 0, 0])
        z = m.h(src + np.array([*rng.normal(scale=4.0, size=2), 0, 0]))
        R = random_spd(rng, m.dim) * (1e-4 if m.name == "range-bearing" else 10)
        if n_d - j <= n_huge:
            R *= 10.0 ** rng.uniform(3, 5)
        dets.append(Detection.make(z, R, m))
    return x, P, dets


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("gate", [0.95, 0.9999])
def test_tree_candidates_give_the_all_pairs_result(seed, gate, monkeypatch):
    """Random scenes of mixed models (2-D, sheared, 1-D, 3-D linear, range-bearing) with a few
    very uncertain tracks: the k-d tree and the all-pairs bound give the same pairs, in the same
    order, with the same d2, ln|S|, factor and whitened innovation, and the tree was used for
    every linear group."""
    rng = np.random.default_rng(seed)
    models = [H1, H2, H11, _H3, RangeBearing(position=(-100.0, 20.0))]
    x, P, dets = _wide_scene(rng, 150, 250, models)
    scan = make_scan(0.0, dets)
    calls = []
    tree = candidates_mod.tree_candidates
    monkeypatch.setattr(
        candidates_mod, "tree_candidates", lambda *a: calls.append(a[0].name) or tree(*a)
    )
    ref = scan_pairs(x, P, scan, gate, candidates="all-pairs")
    assert not calls
    got = scan_pairs(x, P, scan, gate, candidates="tree")
    assert sorted(calls) == ["H1", "H11", "H2", "H3"]
    assert ref.size > 150 and set(ref.dim.tolist()) == {1, 2, 3}
    assert np.isin(np.arange(3), ref.track).all()  # the huge tracks have pairs
    assert np.isin(np.arange(len(dets) - 3, len(dets)), ref.det).all()  # the huge detections
    _assert_same_pairs(got, ref)
    monkeypatch.setattr(candidates_mod, "TREE_MIN_PAIRS", 0)  # auto: every linear group is above it
    _assert_same_pairs(scan_pairs(x, P, scan, gate), ref)
    assert len(calls) == 8


def test_tree_pairs_equal_direct_computation(rng):
    """The tree's pairs against d2 and ln|S| from numpy's solve and slogdet per pair."""
    x, P, dets = _wide_scene(rng, 60, 90, [H1, H11, H2])
    pg = 0.999
    pairs = scan_pairs(x, P, make_scan(0.0, dets), pg, candidates="tree")
    got = {
        (int(t), int(d)): (v, ld)
        for t, d, v, ld in zip(pairs.track, pairs.det, pairs.d2_maha, pairs.log_det_s, strict=True)
    }
    expected = {}
    for i in range(len(x)):
        for j, det in enumerate(dets):
            H = det.model.H
            S = H @ P[i] @ H.T + det.R
            dz = det.z - H @ x[i]
            d2 = float(dz @ np.linalg.solve(S, dz))
            if d2 <= stats.chi2.ppf(pg, det.model.dim):
                expected[(i, j)] = (d2, float(np.linalg.slogdet(S)[1]))
    assert set(got) == set(expected) and len(expected) > 60
    for key, (d2, ld) in expected.items():
        np.testing.assert_allclose(got[key], (d2, ld), rtol=1e-9, atol=1e-9)


def test_tree_candidates_of_one_dimensional_detections(rng):
    """Only 1-D detections (H11): the tree runs on a line; the gate is then tr(S) itself."""
    x, P, dets = _wide_scene(rng, 200, 220, [H11], side=2000.0)
    scan = make_scan(0.0, dets)
    ref = scan_pairs(x, P, scan, 0.99, candidates="all-pairs")
    assert ref.size > 200
    _assert_same_pairs(scan_pairs(x, P, scan, 0.99, candidates="tree"), ref)


def test_tree_candidates_of_empty_scans_and_degenerate_tracks(rng):
    """No tracks, no detections, a gate of probability 1 (every pair), and tracks with a nan or
    infinite covariance or state: the tree path gives what the all-pairs path gives."""
    x, P, dets = _wide_scene(rng, 40, 50, [H1, H11])
    scan = make_scan(0.0, dets)
    none = np.zeros((0, 4)), np.zeros((0, 4, 4))
    for xs, Ps, sc in [
        (x, P, make_scan(0.0, [])),
        (*none, scan),
        (*none, make_scan(0.0, [])),
    ]:
        ref = scan_pairs(xs, Ps, sc, 0.99, candidates="all-pairs")
        assert ref.size == 0
        _assert_same_pairs(scan_pairs(xs, Ps, sc, 0.99, candidates="tree"), ref)
    ref = scan_pairs(x, P, scan, 1.0, candidates="all-pairs")
    assert ref.size == len(x) * len(dets)
    _assert_same_pairs(scan_pairs(x, P, scan, 1.0, candidates="tree"), ref)
    x, P = x.copy(), P.copy()
    P[0, 0, 0] = np.nan
    P[1] = np.inf
    x[2, 0] = np.inf
    P[3, :2, :2] = -P[3, :2, :2]  # a negative tr(H P H^T)
    with np.errstate(invalid="ignore", divide="ignore"):
        ref = scan_pairs(x, P, scan, 0.999, candidates="all-pairs")
        got = scan_pairs(x, P, scan, 0.999, candidates="tree")
    assert ref.size > 20 and not np.isin([0, 1, 2], ref.track).any()
    _assert_same_pairs(got, ref)


def test_auto_keeps_all_pairs_below_the_crossover(rng, monkeypatch):
    x, P, dets = _mixed_case(rng)
    scan = make_scan(0.0, [d for d in dets if d.model.name != "range-bearing"])
    assert len(x) * scan.size < candidates_mod.TREE_MIN_PAIRS

    def no_tree(*a):
        raise AssertionError("tree used below the crossover")

    monkeypatch.setattr(candidates_mod, "tree_candidates", no_tree)
    scan_pairs(x, P, scan, 0.99)
