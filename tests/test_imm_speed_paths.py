"""The written-out two-model paths of the IMM (mixture covariance, logsumexp, combination) and
the state-map slices against the general forms they replace."""

from __future__ import annotations

import numpy as np
import pytest

from tracker.filters.imm import ImmTracks, combine
from tracker.filters.imm_likelihood import logsumexp, mixture_covariance
from tracker.filters.imm_models import (
    model_rows,
    state_map,
    to_common,
    to_common_into,
    to_model,
)
from tracker.filters.state import StateLayout


def _general_covariance(w, C, x):
    """sum_j w_j C_j + sum_{i<k} w_i w_k (x_i - x_k)(x_i - x_k)^T by matrix products."""
    r, n = w.shape[-1], C.shape[-1]
    covs = w[..., None, :] @ np.reshape(C, C.shape[:-2] + (n * n,))
    i, k = np.triu_indices(r, 1)
    diff = x[..., i, :] - x[..., k, :]
    outer = np.reshape(diff[..., :, None] * diff[..., None, :], diff.shape[:-1] + (n * n,))
    spread = (w[..., i] * w[..., k])[..., None, :] @ outer
    return np.reshape(covs + spread, w.shape[:-1] + (n, n))


def _general_logsumexp(a, axis):
    m = np.max(a, axis=axis, keepdims=True)
    shift = np.where(np.isfinite(m), m, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.log(np.sum(np.exp(a - shift), axis=axis, keepdims=True)) + shift
    return np.squeeze(out, axis=axis)


@pytest.mark.parametrize("n", [2, 5])
def test_two_model_mixture_covariance_matches_the_general_form(n):
    rng = np.random.default_rng(0)
    N = 300
    C = rng.standard_normal((N, 2, n, n))
    C = C + np.swapaxes(C, -1, -2)
    x = rng.standard_normal((N, 2, n)) * 50.0
    w = rng.random((N, 2))
    w /= w.sum(axis=1, keepdims=True)
    np.testing.assert_allclose(
        mixture_covariance(w, C, x), _general_covariance(w, C, x), rtol=1e-13, atol=1e-9
    )
    W = rng.random((N, 2, 2))
    W /= W.sum(axis=-1, keepdims=True)  # mix's weights, broadcast against (N, 1, 2, ...)
    got = mixture_covariance(W, C[:, None], x[:, None])
    assert got.shape == (N, 2, n, n)
    np.testing.assert_allclose(
        got, _general_covariance(W, C[:, None], x[:, None]), rtol=1e-13, atol=1e-9
    )
    # the written-out order: w_1 C_1 + w_2 C_2 + (w_1 w_2) D, exactly
    d = x[:, 0] - x[:, 1]
    want = w[:, 0, None, None] * C[:, 0] + w[:, 1, None, None] * C[:, 1]
    want = want + (d[:, :, None] * d[:, None, :]) * (w[:, 0] * w[:, 1])[:, None, None]
    np.testing.assert_array_equal(mixture_covariance(w, C, x), want)


@pytest.mark.parametrize("axis", [0, 1, -1])
def test_logsumexp_of_two_terms_matches_the_general_form(axis):
    rng = np.random.default_rng(1)
    a = rng.standard_normal((2, 2, 2) if axis == 0 else (400, 2)) * 300.0
    if axis == 0:
        a = np.concatenate([a, rng.standard_normal((2, 2, 2))], axis=1)
    flat = a.reshape(-1)
    flat[rng.random(flat.size) < 0.2] = -np.inf
    flat[:2] = np.nan
    flat[3] = np.inf
    got = logsumexp(a, axis=axis)
    np.testing.assert_array_equal(got, _general_logsumexp(a, axis))
    both_dead = np.full((3, 2), -np.inf)
    assert np.all(np.isneginf(logsumexp(both_dead, axis=1)))


def test_two_model_combination_matches_the_product():
    rng = np.random.default_rng(2)
    N, d = 200, 5
    x = rng.standard_normal((N, 2, d)) * 100.0
    P = rng.standard_normal((N, 2, d, d))
    P = P @ np.swapaxes(P, -1, -2)
    mu = rng.random((N, 2))
    mu /= mu.sum(axis=1, keepdims=True)
    xc, Pc = combine(ImmTracks(x, P, np.log(mu)))
    np.testing.assert_allclose(xc, (np.exp(np.log(mu))[:, None, :] @ x)[:, 0], rtol=1e-14)
    np.testing.assert_array_equal(Pc, np.swapaxes(Pc, -1, -2))


@pytest.mark.parametrize(
    "model_names", [("x", "y", "vx", "vy"), ("vx", "vy", "omega"), ("x", "vx", "y", "vy")]
)
def test_state_map_slices_match_the_gather(model_names):
    common = StateLayout(("x", "y", "vx", "vy", "omega"))
    model = StateLayout(model_names)
    fill = {n: (0.5, 2.0) for n in common.names if n not in model_names}
    m = state_map(common, model, fill, "m")
    rng = np.random.default_rng(3)
    N, r = 6, 2
    X = rng.standard_normal((N, r, 5))
    P = rng.standard_normal((N, r, 5, 5))
    idx = np.asarray(m.index)
    xj, Pj = to_model(m, X[:, 1], P[:, 1])
    np.testing.assert_array_equal(xj, X[:, 1][:, idx])
    np.testing.assert_array_equal(Pj, P[:, 1][:, idx[:, None], idx[None, :]])
    if m.index == tuple(range(m.index[0], m.index[0] + len(m.index))):  # a run: slices
        assert xj.flags.c_contiguous and Pj.flags.c_contiguous
    rows = np.array([4, 0, 4, 2])
    xr, Pr = model_rows(m, X, P, rows, 1)
    np.testing.assert_array_equal(xr, X[rows, 1][:, idx])
    np.testing.assert_array_equal(Pr, P[rows, 1][:, idx[:, None], idx[None, :]])
    xc, Pc = to_common(m, xj, Pj)
    out_x, out_P = np.full((N, r, 5), np.nan), np.full((N, r, 5, 5), np.nan)
    to_common_into(m, xj, Pj, out_x[:, 0], out_P[:, 0])
    np.testing.assert_array_equal(out_x[:, 0], xc)
    np.testing.assert_array_equal(out_P[:, 0], Pc)
    assert np.isnan(out_x[:, 1]).all()
    lacks = [common.index(n) for n in common.names if n not in model_names]
    np.testing.assert_array_equal(xc[:, idx], xj)
    np.testing.assert_array_equal(xc[:, lacks], 0.5)
    np.testing.assert_array_equal(Pc[:, idx[:, None], idx[None, :]], Pj)
    np.testing.assert_array_equal(Pc[:, lacks, lacks], 2.0)
    others = np.ones((5, 5), bool)
    others[idx[:, None], idx[None, :]] = False
    others[lacks, lacks] = False
    assert (Pc[:, others] == 0.0).all()
