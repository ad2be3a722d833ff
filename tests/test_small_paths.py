"""The written-out paths for small matrices (tracker.linalg, tracker.filters.kalman,
tracker.scan) against the general ones and against independent references.

References: the general n path reached by embedding a 2 x 2 matrix in a block-diagonal 3 x 3 one
(its first two Cholesky pivots are the 2 x 2 matrix's, the third is 1), numpy's eigvalsh, the
closed-form pivot 1 - rho^2 of a correlation matrix, and textbook Kalman formulas evaluated with
numpy.linalg.inv (test code only)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from conftest import random_spd

from tracker.errors import DetectionError
from tracker.filters import kalman
from tracker.filters.measurement import H1, H11, measurement_model
from tracker.lifecycle.initiation import OnePointInitiation
from tracker.linalg import PD_RTOL, cholesky_lower, is_positive_definite, solve_lower
from tracker.scan import make_array_scan, make_scan
from tracker.types import Detection


def embedded(S: np.ndarray) -> np.ndarray:
    """[[S, 0], [0, 1]]: the general (n = 3) Cholesky path gives S's two pivots and then 1."""
    out = np.zeros(S.shape[:-2] + (3, 3))
    out[..., :2, :2] = S
    out[..., 2, 2] = 1.0
    return out


def near_singular_2x2(rng: np.random.Generator, m: int) -> np.ndarray:
    """Correlation matrices scaled by random variances, with 1 - rho^2 spread around PD_RTOL."""
    s = np.exp(rng.uniform(-20, 20, size=(m, 2)))
    one_minus_rho2 = 10.0 ** rng.uniform(-16, -8, m)
    rho = np.sqrt(1.0 - one_minus_rho2) * rng.choice([-1.0, 1.0], m)
    R = np.empty((m, 2, 2))
    R[:, 0, 0], R[:, 1, 1] = s[:, 0] ** 2, s[:, 1] ** 2
    R[:, 0, 1] = R[:, 1, 0] = rho * s[:, 0] * s[:, 1]
    return R


def test_2x2_positive_definite_equals_the_general_path(rng):
    """Random, near-singular, indefinite, zero, subnormal and non-finite 2 x 2 stacks: the 2 x 2
    path decides every matrix as the general Cholesky path does."""
    A = rng.normal(size=(3000, 2, 2)) * np.exp(rng.uniform(-30, 30, size=(3000, 1, 1)))
    spd = A @ np.swapaxes(A, -1, -2)
    sym = A + np.swapaxes(A, -1, -2)  # indefinite about half the time
    near = near_singular_2x2(rng, 3000)
    special = []
    for v in [np.nan, np.inf, -np.inf, 0.0, -0.0, 5e-324, 1e-310, 1e308, -1.0]:
        for i, j in [(0, 0), (0, 1), (1, 0), (1, 1)]:
            M = np.eye(2)
            M[i, j] = v
            special.append(M)
    special += [np.zeros((2, 2)), np.diag([5e-324, 5e-324]), np.diag([1e-310, 1.0])]
    S = np.concatenate([spd, sym, near, np.array(special)])
    fast = is_positive_definite(S)
    with np.errstate(over="ignore"):  # the general path squares 1e308
        assert np.array_equal(fast, is_positive_definite(embedded(S)))
    assert fast.dtype == bool and fast.shape == (len(S),)
    # both outcomes occur among the near-singular ones: the tolerance is what decides them
    assert 0 < fast[6000:9000].sum() < 3000
    # leading dimensions broadcast as in the general path
    stacked = is_positive_definite(S[:60].reshape(3, 20, 2, 2))
    assert np.array_equal(stacked, fast[:60].reshape(3, 20))
    assert is_positive_definite(np.eye(2)).shape == ()


def test_2x2_positive_definite_against_eigenvalues_and_the_pivot_rule(rng):
    """Clear cases agree with numpy's eigenvalues; a correlation matrix is accepted exactly
    when its second pivot 1 - rho^2 exceeds PD_RTOL (away from rounding of the threshold)."""
    A = rng.normal(size=(5000, 2, 2))
    S = A + np.swapaxes(A, -1, -2) + rng.uniform(-1, 3, size=(5000, 1, 1)) * np.eye(2)
    ev = np.linalg.eigvalsh(S)
    clear = np.abs(ev).min(axis=1) > 1e-6 * np.abs(ev).max(axis=1)
    assert np.array_equal(is_positive_definite(S)[clear], (ev[:, 0] > 0)[clear])
    for pivot, expect in [(1e-11, True), (2 * PD_RTOL, True), (PD_RTOL / 2, False), (0.0, False)]:
        for sign in (1.0, -1.0):
            rho = sign * np.sqrt(1.0 - pivot)
            R = np.array([[4.0, 6.0 * rho], [6.0 * rho, 9.0]])
            assert bool(is_positive_definite(R)) is expect, (pivot, sign)
    # a looser or stricter tolerance moves the boundary as documented
    R = np.array([[1.0, 0.8], [0.8, 1.0]])  # pivot 0.36
    assert is_positive_definite(R, rtol=0.35) and not is_positive_definite(R, rtol=0.37)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_2x2_positive_definite_rejects_every_non_finite_entry(bad):
    for i in range(2):
        for j in range(2):
            S = np.tile(np.eye(2), (3, 1, 1))
            S[1, i, j] = bad
            assert is_positive_definite(S).tolist() == [True, False, True], (i, j)


# -- the batched Kalman update --------------------------------------------------------------
def textbook_update(x, P, dz, H, R):
    """Joseph-form update of one track with the explicit inverse of S (reference only)."""
    S = H @ P @ H.T + R
    K = P @ H.T @ np.linalg.inv(S)
    A = np.eye(4) - K @ H
    return x + K @ dz, A @ P @ A.T + K @ R @ K.T


@pytest.mark.parametrize("n", [1, 2, 3])
def test_update_equals_the_textbook_joseph_form(rng, n):
    N = 40
    x, P = rng.normal(size=(N, 4)), random_spd(rng, 4, (N,))
    H, R, dz = rng.normal(size=(N, n, 4)), random_spd(rng, n, (N,)), rng.normal(size=(N, n))
    xs, Ps = kalman.update(x, P, dz, H, R)
    L = cholesky_lower(H @ P @ np.swapaxes(H, -1, -2) + R)
    xf, Pf = kalman.update_factored(x, P, H, R, L, solve_lower(L, dz))
    for i in range(N):
        xe, Pe = textbook_update(x[i], P[i], dz[i], H[i], R[i])
        np.testing.assert_allclose(xs[i], xe, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(Ps[i], Pe, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(xf[i], xe, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(Pf[i], Pe, rtol=1e-9, atol=1e-9)
    assert np.array_equal(Ps, np.swapaxes(Ps, -1, -2))  # exactly symmetric
    assert np.array_equal(Pf, np.swapaxes(Pf, -1, -2))


@pytest.mark.parametrize("n", [1, 2])
def test_update_from_a_shared_prior_equals_the_update_of_broadcast_rows(rng, n):
    """One (4, 4) prior and one (n, 4) H for every row (one-point initiation) give exactly the
    results of the per-row arrays, and the textbook values."""

    k = 25
    P0, H = random_spd(rng, 4), rng.normal(size=(n, 4))
    x, R, dz = rng.normal(size=(k, 4)), random_spd(rng, n, (k,)), rng.normal(size=(k, n))
    xs, Ps = kalman.update(x, P0, dz, H, R)
    P_rows = np.ascontiguousarray(np.broadcast_to(P0, (k, 4, 4)))
    H_rows = np.ascontiguousarray(np.broadcast_to(H, (k, n, 4)))
    xr, Pr = kalman.update(x, P_rows, dz, H_rows, R)
    assert xs.shape == (k, 4) and Ps.shape == (k, 4, 4)
    assert np.array_equal(xs, xr) and np.array_equal(Ps, Pr)
    xe, Pe = textbook_update(x[3], P0, dz[3], H, R[3])
    np.testing.assert_allclose(xs[3], xe, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(Ps[3], Pe, rtol=1e-9, atol=1e-9)


# -- scan validation ------------------------------------------------------------------------
def test_scan_keeps_an_exactly_symmetric_R_and_symmetrizes_a_nearly_symmetric_one(rng):
    H3 = measurement_model([[1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, 1.0, 0]])
    for model in (H1, H3):
        n = model.dim
        A = rng.normal(size=(6, n, n))
        R = A @ np.swapaxes(A, -1, -2) + np.eye(n)
        near = R.copy()
        near[:, 0, 1] *= 1 + 1e-12  # within the 1e-9 relative tolerance
        for Rs in (R, near):
            dets = [Detection(rng.normal(size=n), Rs[i], model) for i in range(6)]
            got = make_scan(0.0, dets).groups[0].R
            np.testing.assert_array_equal(got, 0.5 * (Rs + np.swapaxes(Rs, 1, 2)))
            assert np.array_equal(got, np.swapaxes(got, 1, 2))
            assert not any(np.shares_memory(got, d.R) for d in dets)

        @dataclass
        class Arrays:
            model: object
            z: np.ndarray
            R: np.ndarray

        arrays = Arrays(model, rng.normal(size=(6, n)), R)
        got = make_array_scan(0.0, arrays).groups[0].R  # type: ignore[arg-type]
        np.testing.assert_array_equal(got, R)
        assert not np.shares_memory(got, R)  # the scan does not hold the caller's array


@pytest.mark.parametrize("n", [1, 2, 3])
def test_scan_names_the_first_bad_detection_per_check(rng, n):
    """Each check names the first failing detection (as a per-detection loop with numpy's
    eigenvalues would), with detections of two models interleaved."""
    model = measurement_model(np.eye(4)[:n])
    other = H11 if n != 1 else measurement_model([[0.0, 1.0, 0, 0]])

    def good(i):
        m = model if i % 2 else other
        return Detection(np.full(m.dim, float(i)), (1.0 + i) * np.eye(m.dim), m)

    for bad_R, message in [
        (lambda R: R * np.nan, "z or R is not finite"),
        (lambda R: R * 1e101, "z or R has an entry beyond"),
        (lambda R: R + np.triu(np.ones_like(R), 1) * 1e-3, "R is not symmetric"),
        (lambda R: R * 0.0, "R is not positive definite"),
    ]:
        if n == 1 and message == "R is not symmetric":
            continue
        for first in (3, 5):
            dets = [good(i) for i in range(9)]
            for j in (first, 7):
                d = dets[j]
                dets[j] = Detection(d.z, bad_R(d.R), d.model)
            with pytest.raises(DetectionError, match=rf"^detection {first}: {message}"):
                make_scan(0.0, dets)


# -- one-point initiation ---------------------------------------------------------------------
def test_one_point_initiation_rows_whatever_the_grouping_and_order(rng):
    """The tracks of detections in a one-model scan, in a mixed scan, and asked for in any
    order are the same rows; and each equals the textbook update of the prior at z."""
    init = OnePointInitiation(300.0, 7.0)
    P0 = np.diag([300.0**2, 300.0**2, 49.0, 49.0])
    h1 = [Detection(rng.normal(size=2) * 100, random_spd(rng, 2), H1) for _ in range(8)]
    h11 = [Detection(rng.normal(size=1) * 100, random_spd(rng, 1), H11) for _ in range(5)]
    one = make_scan(0.0, h1)
    x1, P1, started = init.initiate(one, np.arange(1, 8))
    assert started.all() and x1.shape == (7, 4)
    for r, d in enumerate(h1[1:]):
        xe, Pe = textbook_update(np.r_[d.z, 0.0, 0.0], P0, np.zeros(2), H1.H, d.R)
        np.testing.assert_allclose(x1[r], xe, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(P1[r], Pe, rtol=1e-9, atol=1e-9)
    # asked in another order: the same rows, permuted
    perm = np.array([6, 2, 4, 1, 3, 7, 5])
    xp, Pp, _ = init.initiate(one, perm)
    assert np.array_equal(xp, x1[perm - 1]) and np.array_equal(Pp, P1[perm - 1])
    # interleaved with detections of another model: the same rows again
    mixed_dets = [h11[0], h1[0], h11[1], *h1[1:5], h11[2], *h1[5:]]
    mixed = make_scan(0.0, mixed_dets)
    pos = [mixed_dets.index(d) for d in h1[1:]]
    xm, Pm, _ = init.initiate(mixed, np.array(pos))
    assert np.array_equal(xm, x1) and np.array_equal(Pm, P1)
