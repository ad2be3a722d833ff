"""The paths of large batches (the IMM under mht at 10,000 targets) against the general forms
they stand for: the k-d tree's candidates in chunks of neighbouring tracks and the IMM update
from the likelihoods that the gate computed. Every one must give the same values bit for
bit."""

from __future__ import annotations

import numpy as np
import pytest

from tracker.association import candidates as cand
from tracker.association.imm_pairs import imm_gated_pairs, imm_projections, imm_scan_pairs
from tracker.core.imm_steps import gated_likelihoods, update_imm_pairs
from tracker.filters import imm, kalman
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


class _GeneralEkf(ExtendedKalmanFilter):
    """The ekf through its own projection and update (the IMM takes the selection's path only
    for the ekf itself)."""


def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a).view(np.uint64)


def test_selection_is_found_only_for_selection_matrices():
    from tracker.filters.kalman import selection

    assert selection(np.eye(2, 4)).tolist() == [0, 1]
    assert selection(np.array([[0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 0.0, 0.0]])).tolist() == [2, 0]
    assert selection(np.array([[1.0, -1.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])) is None  # H2
    assert selection(np.array([[2.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])) is None
    assert selection(np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])) is None  # one column twice
    assert selection(np.array([[1.0, 1.0, 0.0], [0.0, 0.0, 1.0]])) is None  # two in a row
    assert selection(np.zeros((2, 2, 4))) is None


@pytest.mark.parametrize("cols", [[0, 1], [2, 0]])
@pytest.mark.parametrize("d", [4, 5])
def test_update_of_a_selection_is_update_factored_bit_for_bit(cols, d):
    from tracker.linalg import cholesky_lower, solve_lower

    rng = np.random.default_rng(d + 10 * cols[0])
    k = 500
    P = _spd(rng, k, d)
    P[:7, 0, 2] = P[:7, 2, 0] = 0.0  # some zero covariances
    H = np.zeros((2, d))
    H[0, cols[0]] = H[1, cols[1]] = 1.0
    R = _spd(rng, k, 2)
    x = rng.standard_normal((k, d))
    L = cholesky_lower(symmetrize(H @ P @ H.T + R))
    y = solve_lower(L, rng.standard_normal((k, 2)))
    sel = kalman.selection(H)
    assert sel is not None
    got = kalman.update_selected(x, P, sel, R, L, y)
    want = kalman.update_factored(x, P, H, R, L, y)
    for a, b in zip(got, want, strict=True):
        assert np.array_equal(a, b)
        assert np.array_equal(_bits(a[7:]), _bits(b[7:]))


def test_imm_projection_and_update_of_a_selection_equal_the_filters_own():
    ms, tracks, scan = _imm_case(8)
    (g,) = scan.groups
    fast, general = ExtendedKalmanFilter(), _GeneralEkf()
    p_fast = imm.project(ms, fast, g.model, tracks)
    p_general = imm.project(ms, general, g.model, tracks)
    assert np.array_equal(_bits(p_fast.z), _bits(p_general.z))
    assert np.array_equal(_bits(p_fast.C), _bits(p_general.C))
    pairs = imm_scan_pairs([p_general], tracks.n, scan, 0.999)
    pos = np.empty(scan.size, np.intp)
    pos[g.index] = np.arange(g.index.size)
    z, R = g.z[pos[pairs.det]], g.R[pos[pairs.det]]
    lik = pair_likelihoods(p_general, pairs.track, z, R)
    got = imm.update(ms, fast, g.model, tracks, lik, z, R)
    want = imm.update(ms, general, g.model, tracks, lik, z, R)
    for name in ("x", "P", "log_mu"):
        assert np.array_equal(_bits(getattr(got, name)), _bits(getattr(want, name)))


def test_imm_takes_the_filters_own_path_for_a_covariance_that_is_not_finite():
    from tracker.filters.imm import _selected

    P = np.broadcast_to(np.eye(4), (3, 4, 4)).copy()
    assert _selected(ExtendedKalmanFilter(), H1, P) is not None
    assert _selected(_GeneralEkf(), H1, P) is None
    P[1, 3, 2] = np.inf
    assert _selected(ExtendedKalmanFilter(), H1, P) is None


def test_model_densities_in_two_halves_are_the_one_formula():
    from tracker.filters.imm_likelihood import log_density, model_factors, model_log_densities
    from tracker.linalg import LOG_2PI, cholesky_lower, log_det_from_cholesky, solve_lower

    rng = np.random.default_rng(9)
    k, r = 400, 2
    z_hat = rng.normal(0, 30, (k, r, 2))
    C = _spd(rng, k * r, 2).reshape(k, r, 2, 2)
    z = rng.normal(0, 30, (k, 1, 2))
    R = np.broadcast_to(np.diag([25.0, 16.0]), (k, 1, 2, 2))
    L = cholesky_lower(C + R)
    y = solve_lower(L, z - z_hat)
    want = -0.5 * (np.sum(y * y, axis=-1) + log_det_from_cholesky(L) + 2 * LOG_2PI)
    got, L_got, y_got = model_log_densities(z_hat, C, z, R)
    assert np.array_equal(_bits(got), _bits(want))
    assert np.array_equal(_bits(L_got), _bits(L)) and np.array_equal(_bits(y_got), _bits(y))
    L2, y2, d2 = model_factors(z_hat, C, z, R)
    keep = rng.random(k) < 0.6  # the densities of a subset: those of the whole, taken
    assert np.array_equal(_bits(log_density(d2[keep], L2[keep])), _bits(want[keep]))


@pytest.mark.parametrize("dtype", [np.intp, np.int32, np.uint8, bool])
def test_sorted_unique_is_numpys_unique(dtype):
    from tracker.mht.runs import sorted_unique

    rng = np.random.default_rng(10)
    for n in (0, 1, 2, 7, 5000):
        a = rng.integers(0, 2 if dtype is bool else 100, n).astype(dtype)
        got, want = sorted_unique(a), np.unique(a)
        assert got.dtype == want.dtype and np.array_equal(got, want)
    f = np.array([3.0, np.nan, 1.0, 3.0, np.nan])
    assert np.array_equal(sorted_unique(f), np.unique(f), equal_nan=True)


def test_scan_link_keys_give_the_links_of_scan_links_in_their_order():
    from tracker.mht.hypotheses import links_with, scan_link_keys, scan_links

    rng = np.random.default_rng(11)
    for trial in range(200):
        n_groups = int(rng.integers(1, 25))
        sizes = rng.integers(0, 12, n_groups)
        group = np.repeat(np.arange(n_groups), sizes)
        ids = rng.integers(0, 15, group.size).astype(np.int64)  # an id may recur in a group
        dets = rng.integers(0, 20, group.size).astype(np.intp)
        keys, starts = scan_link_keys(group, ids, dets, n_groups)
        first = np.r_[0, np.cumsum(sizes)]
        for g in range(n_groups):
            old = [[{(1, 2): 3, (7, 9): 1}], [{(0, 5): 2}, {(3, 4): 1}], [{}]][(trial + g) % 3]
            a, b = first[g], first[g + 1]
            want = scan_links(old, ids[a:b], dets[a:b], 9)
            got = links_with(old, keys[starts[g] : starts[g + 1]], 9)
            assert list(got.items()) == list(want.items())
    assert scan_link_keys(np.zeros(0, np.intp), np.zeros(0, np.int64), np.zeros(0, np.intp), 3) == (
        [],
        [0, 0, 0, 0],
    )


def test_take_rows_is_indexing():
    from tracker.arrays import take_rows

    rng = np.random.default_rng(12)
    paths = rng.integers(-1, 50, (300, 4))
    for index in (rng.integers(0, 300, 500), np.zeros(0, np.intp), np.array([299, 0, -1])):
        assert np.array_equal(take_rows(paths, index), paths[index])
    mask = rng.random(300) < 0.5
    assert np.array_equal(take_rows(paths, mask), paths[mask])
