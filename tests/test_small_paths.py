"""The written-out paths for small matrices (tracker.linalg, tracker.filters.kalman,
tracker.scan) against the general ones and against independent references.

References: the general n path reached by embedding a 2 x 2 matrix in a block-diagonal 3 x 3 one
(its first two Cholesky pivots are the 2 x 2 matrix's, the third is 1), numpy's eigvalsh, the
closed-form pivot 1 - rho^2 of a correlation matrix, and textbook Kalman formulas evaluated with
numpy.linalg.inv (test code only)."""

from __future__ import annotations

import numpy as np
import pytest

from tracker.linalg import PD_RTOL, is_positive_definite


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
