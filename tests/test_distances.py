"""Distances against scipy.stats and direct linear solves."""

import math

import numpy as np
import pytest
from conftest import random_spd
from scipy import stats

from tracker.association.distances import (
    asso_ll_from_maha,
    asso_ll_sq,
    gate_threshold,
    mahalanobis_sq,
    pair_distances,
)
from tracker.linalg import cholesky_lower


@pytest.mark.parametrize("n", [1, 2, 3, 4, 7])
@pytest.mark.parametrize("p_d", [1.0, 0.9, 0.35])
def test_asso_ll_equals_scipy_logpdf(rng, n, p_d):
    S = random_spd(rng, n, (20,))
    dz = rng.normal(size=(20, n)) * 3
    got = asso_ll_sq(dz, S, p_d)
    ref = np.array(
        [-2 * stats.multivariate_normal(np.zeros(n), S[k]).logpdf(dz[k]) for k in range(20)]
    ) - 2 * math.log(p_d)
    np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("n", [1, 2, 3, 4, 8])
def test_mahalanobis_equals_direct_solve(rng, n):
    S = random_spd(rng, n, (15,))
    dz = rng.normal(size=(15, n))
    ref = np.array([dz[k] @ np.linalg.solve(S[k], dz[k]) for k in range(15)])
    np.testing.assert_allclose(mahalanobis_sq(dz, S), ref, rtol=1e-10)


def test_broadcasting_over_leading_dimensions(rng):
    S = random_spd(rng, 2, (4, 1))  # (4, 1, 2, 2)
    dz = rng.normal(size=(1, 5, 2))  # (1, 5, 2)
    got = mahalanobis_sq(dz, S)
    assert got.shape == (4, 5)
    for i in range(4):
        for j in range(5):
            assert got[i, j] == pytest.approx(dz[0, j] @ np.linalg.solve(S[i, 0], dz[0, j]))


def test_one_dimensional_closed_form():
    # d2_AssoLL = dz^2/s + ln s + ln 2pi - 2 ln P_D, worked by hand for dz = 0.7, s = 2
    got = asso_ll_sq([0.7], [[2.0]], 0.5)
    assert float(got) == pytest.approx(
        0.49 / 2 + math.log(2) + math.log(2 * math.pi) - 2 * math.log(0.5)
    )


def test_p_d_zero_is_impossible():
    assert asso_ll_sq([0.1], [[1.0]], 0.0) == math.inf


@pytest.mark.parametrize(
    ("log_det", "dim_term", "expected"),
    [
        # dz = 0.7, s = 2, P_D = 0.5: 0.245 + ln 2 + ln 2pi + 2 ln 2, then without each term
        (True, True, 4.162318608089182),
        (False, True, 3.4691714275292362),
        (True, False, 2.324441541679836),
        (False, False, 1.6312943611198905),
    ],
)
def test_the_pair_term_with_each_term_left_out_by_hand(log_det, dim_term, expected):
    got = asso_ll_from_maha(
        np.array([0.49 / 2]), np.array([math.log(2.0)]), 1, 0.5, log_det=log_det, dim_term=dim_term
    )
    assert float(got[0]) == pytest.approx(expected, rel=1e-14)


@pytest.mark.parametrize("n", [1, 2, 3])
@pytest.mark.parametrize(("log_det", "dim_term"), [(True, False), (False, True), (False, False)])
def test_the_pair_term_without_a_term_equals_scipy_logpdf_less_that_term(rng, n, log_det, dim_term):
    """d2_AssoLL from d2_Maha (numpy's solve) and ln|S| (slogdet), less ln|S| or n ln 2pi,
    against -2 x scipy's log density less the same term, and -2 ln P_D."""
    S = random_spd(rng, n, (12,))
    dz = rng.normal(size=(12, n)) * 2
    d2 = np.array([dz[k] @ np.linalg.solve(S[k], dz[k]) for k in range(12)])
    log_det_s = np.linalg.slogdet(S)[1]
    full = np.array(
        [-2 * stats.multivariate_normal(np.zeros(n), S[k]).logpdf(dz[k]) for k in range(12)]
    )
    ref = full - 2 * math.log(0.7)
    ref -= 0.0 if log_det else log_det_s
    ref -= 0.0 if dim_term else n * math.log(2 * math.pi)
    got = asso_ll_from_maha(d2, log_det_s, n, 0.7, log_det=log_det, dim_term=dim_term)
    np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-10)
    if not (log_det or dim_term):
        np.testing.assert_allclose(got, d2 - 2 * math.log(0.7), rtol=1e-12)


def test_the_pair_term_broadcasts_p_d_and_writes_into_out():
    d2, log_det_s, dims = np.array([1.0, 4.0]), np.array([0.5, -0.25]), np.array([1, 2])
    # one P_D per row of a (3, 2) result, P_D = 0 impossible
    got = asso_ll_from_maha(d2, log_det_s, dims, np.array([[1.0], [0.25], [0.0]]))
    two_pi = math.log(2 * math.pi)
    row = [1.5 + two_pi, 3.75 + 2 * two_pi]
    np.testing.assert_allclose(got[0], row, rtol=1e-15)
    np.testing.assert_allclose(got[1], np.add(row, 2 * math.log(4.0)), rtol=1e-15)
    assert np.isinf(got[2]).all()
    out = np.full(2, np.nan)
    assert asso_ll_from_maha(d2, log_det_s, dims, 0.25, out=out) is out
    np.testing.assert_allclose(out, got[1], rtol=1e-15)
    alone = asso_ll_from_maha(d2, log_det_s, dims, log_det=False, dim_term=False)
    assert alone is not d2 and alone.tolist() == [1.0, 4.0]


def test_not_positive_definite_gives_nan():
    L = cholesky_lower(np.array([[[1.0, 2.0], [2.0, 1.0]], [[2.0, 0.0], [0.0, 3.0]]]))
    assert np.isnan(L[0]).any()
    np.testing.assert_allclose(L[1], np.diag(np.sqrt([2.0, 3.0])))


@pytest.mark.parametrize("p", [0.9, 0.99, 0.999])
@pytest.mark.parametrize("n", [1, 2, 3])
def test_gate_threshold_is_chi2_quantile(p, n):
    assert gate_threshold(p, n) == pytest.approx(stats.chi2.ppf(p, n))
    np.testing.assert_allclose(gate_threshold(p, np.array([1, 2])), stats.chi2.ppf(p, [1, 2]))


def test_gate_threshold_rejects_bad_probability():
    with pytest.raises(ValueError):
        gate_threshold(0.0, 2)
    assert gate_threshold(1.0, 2) == math.inf


@pytest.mark.parametrize("n", [1, 2, 3])
def test_pair_distances_equal_the_per_pair_distances_and_scipy_logpdf(rng, n):
    """Every (track i, measurement j) pair of pair_distances: dz = z_j - z_pred_i,
    S = HPHt_i + R_j; against mahalanobis_sq / asso_ll_sq and scipy's logpdf."""
    B, N, M = 2, 4, 3
    z_pred, z = rng.normal(size=(B, N, n)), 3.0 * rng.normal(size=(B, M, n))
    HPHt, R = random_spd(rng, n, (B, N)), random_spd(rng, n, (B, M))
    maha, asso = pair_distances(z_pred, HPHt, z, R)
    assert maha.shape == asso.shape == (B, N, M)
    for b in range(B):
        for i in range(N):
            for j in range(M):
                dz, S = z[b, j] - z_pred[b, i], HPHt[b, i] + R[b, j]
                ll = stats.multivariate_normal(mean=z_pred[b, i], cov=S).logpdf(z[b, j])
                assert asso[b, i, j] == pytest.approx(-2.0 * ll, rel=1e-10, abs=1e-10)
                assert asso[b, i, j] == pytest.approx(asso_ll_sq(dz, S), rel=1e-12, abs=1e-12)
                direct = dz @ np.linalg.solve(S, dz)
                assert maha[b, i, j] == pytest.approx(direct, rel=1e-10, abs=1e-12)
    # into given arrays, with scratch arrays for n = 2
    out = (np.empty((B, N, M)), np.empty((B, N, M)))
    work = [np.empty((B, N, M)) for _ in range(6)]
    got = pair_distances(z_pred, HPHt, z, R, out=out, work=work)
    assert got[0] is out[0] and got[1] is out[1]
    np.testing.assert_allclose(out[0], maha, rtol=1e-13)
    np.testing.assert_allclose(out[1], asso, rtol=1e-13)
