"""The batch assignment solver against brute-force enumeration and scipy."""

from __future__ import annotations

from itertools import permutations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linear_sum_assignment

from tracker.association import batch_assignment as ba
from tracker.association.batch_assignment import (
    assign_batch,
    count_diagonal_assignments,
    resolve_solver,
)
from tracker.errors import InputError

needs_numba = pytest.mark.skipif(not ba.HAVE_NUMBA, reason="numba (the 'fast' extra) missing")


def _cost(c: np.ndarray, cols: np.ndarray) -> float:
    return float(c[np.arange(len(cols)), cols].sum())


def _is_permutation(cols: np.ndarray) -> bool:
    return sorted(cols.tolist()) == list(range(len(cols)))


@needs_numba
@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 6, 7])
def test_jv_equals_brute_force(n):
    """The optimal cost and (unique optimum) assignment equal full enumeration of n! perms."""
    rng = np.random.default_rng(n)
    costs = rng.gamma(2.0, 3.0, size=(60, n, n)) + rng.normal(0, 4, size=(60, 1, n))
    perms = np.array(list(permutations(range(n))))
    cols = assign_batch(costs, solver="jv")
    for c, got in zip(costs, cols, strict=True):
        totals = c[np.arange(n), perms].sum(axis=1)
        assert (got == perms[np.argmin(totals)]).all()
        assert _cost(c, got) == pytest.approx(totals.min(), rel=1e-12)


@needs_numba
@pytest.mark.parametrize("n", [10, 30, 50, 80])
def test_jv_equals_scipy_on_random_problems(n):
    rng = np.random.default_rng(100 + n)
    # uniform, heavy-tailed, and nearly diagonal problems
    costs = np.concatenate(
        [
            rng.uniform(0, 1, size=(20, n, n)),
            rng.standard_cauchy(size=(20, n, n)),
            rng.exponential(1.0, size=(20, n, n)) + 50.0 * (1 - np.eye(n)),
        ]
    )
    cols = assign_batch(costs, solver="jv")
    for c, got in zip(costs, cols, strict=True):
        want = linear_sum_assignment(c)[1]
        assert (got == want).all()


@needs_numba
def test_jv_optimal_with_ties():
    """Integer costs have many equal optima: the cost must be optimal, the result a permutation."""
    rng = np.random.default_rng(5)
    for n in (2, 5, 12, 40):
        costs = rng.integers(0, 4, size=(50, n, n)).astype(float)
        cols = assign_batch(costs, solver="jv")
        for c, got in zip(costs, cols, strict=True):
            assert _is_permutation(got)
            want = linear_sum_assignment(c)[1]
            assert _cost(c, got) == _cost(c, want)
    # all costs equal; a constant column; a constant row
    flat = np.zeros((1, 6, 6))
    assert _is_permutation(assign_batch(flat, solver="jv")[0])
    col = rng.normal(size=(1, 6, 6))
    col[0, :, 2] = -100.0
    got = assign_batch(col, solver="jv")[0]
    assert _cost(col[0], got) == pytest.approx(_cost(col[0], linear_sum_assignment(col[0])[1]))


@needs_numba
@settings(max_examples=200, deadline=None)
@given(
    n=st.integers(1, 9),
    seed=st.integers(0, 2**31 - 1),
    levels=st.sampled_from([2, 3, 10, 0]),
    scale=st.sampled_from([1e-9, 1.0, 1e9]),
)
def test_jv_property_optimal_cost(n, seed, levels, scale):
    """Random problems with few distinct values (ties) or continuous values at any scale."""
    rng = np.random.default_rng(seed)
    if levels:
        c = rng.integers(0, levels, size=(1, n, n)) * scale
    else:
        c = rng.normal(size=(1, n, n)) * scale
    got = assign_batch(c, solver="jv")[0]
    assert _is_permutation(got)
    want = linear_sum_assignment(c[0])[1]
    assert _cost(c[0], got) == pytest.approx(_cost(c[0], want), rel=1e-12, abs=1e-12 * scale)


@needs_numba
def test_leading_block_and_layouts():
    """n < N solves the leading block; strided and integer input give the same answer."""
    rng = np.random.default_rng(9)
    costs = rng.normal(size=(30, 12, 12))
    lead = assign_batch(costs, n=7, solver="jv")
    assert lead.shape == (30, 7)
    for c, got in zip(costs, lead, strict=True):
        assert (got == linear_sum_assignment(c[:7, :7])[1]).all()
    strided = np.swapaxes(costs, 1, 2)
    want = np.array([linear_sum_assignment(c)[1] for c in strided])
    assert (assign_batch(strided, solver="jv") == want).all()
    ints = rng.integers(0, 1000, size=(10, 8, 8))
    assert all(
        _cost(c, g) == _cost(c, linear_sum_assignment(c)[1])
        for c, g in zip(ints, assign_batch(ints, solver="jv"), strict=True)
    )
    assert assign_batch(np.zeros((4, 3, 3)), n=0).shape == (4, 0)
    assert assign_batch(np.zeros((0, 3, 3))).shape == (0, 3)


@pytest.mark.parametrize("solver", ["scipy", pytest.param("jv", marks=needs_numba)])
def test_count_diagonal_hand_worked(solver):
    # optimum swaps rows 0 and 1 (cost 0 + 0 + 0) -> one row keeps its own column
    swapped = np.array([[[1.0, 0.0, 5.0], [0.0, 1.0, 5.0], [5.0, 5.0, 0.0]]])
    assert count_diagonal_assignments(swapped, solver=solver) == 1
    # a 3-cycle is cheapest -> no row keeps its own column
    cycle = np.array([[[9.0, 0.0, 9.0], [9.0, 9.0, 0.0], [0.0, 9.0, 9.0]]])
    assert count_diagonal_assignments(cycle, solver=solver) == 0
    assert count_diagonal_assignments(np.stack([swapped[0], cycle[0]]), solver=solver) == 1
    # the leading 2 x 2 block of the cycle: the swap (0 + 9) beats the identity (9 + 9)
    assert count_diagonal_assignments(cycle, n=2, solver=solver) == 0


@needs_numba
def test_count_diagonal_equals_scipy():
    rng = np.random.default_rng(3)
    costs = rng.normal(size=(200, 20, 20)) + 3.0 * (1 - np.eye(20))
    for n in (1, 5, 20):
        jv = count_diagonal_assignments(costs, n, solver="jv")
        sp = count_diagonal_assignments(costs, n, solver="scipy")
        assert jv == sp
        direct = sum(
            int(np.count_nonzero(linear_sum_assignment(c[:n, :n])[1] == np.arange(n)))
            for c in costs
        )
        assert jv == direct


@pytest.mark.parametrize("solver", ["scipy", pytest.param("jv", marks=needs_numba)])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf, 1.01e300, -1e301])
def test_bad_cost_is_named(solver, bad):
    costs = np.zeros((5, 4, 4))
    costs[3, 2, 1] = bad
    with pytest.raises(InputError, match=r"cost \[3, 2, 1\] = .* is not finite or exceeds"):
        assign_batch(costs, solver=solver)
    with pytest.raises(InputError, match=r"cost \[3, 2, 1\] = .* is not finite or exceeds"):
        count_diagonal_assignments(costs, solver=solver)
    # outside the solved leading block it does not matter
    assert assign_batch(costs, n=1, solver=solver).shape == (5, 1)


@needs_numba
def test_largest_accepted_costs():
    """Costs of +-MAX_ABS_COST are solved exactly (no overflow in the reduced costs)."""
    big = ba.MAX_ABS_COST
    c = np.array([[[big, -big, 0.0], [-big, big, 0.0], [0.0, 0.0, -big]]])
    got = assign_batch(c, solver="jv")[0]
    assert got.tolist() == [1, 0, 2]
    assert got.tolist() == linear_sum_assignment(c[0])[1].tolist()


def test_bad_shapes_and_solver_names():
    with pytest.raises(InputError, match="shape"):
        assign_batch(np.zeros((3, 4)))
    with pytest.raises(InputError, match="shape"):
        assign_batch(np.zeros((2, 3, 4)))
    with pytest.raises(InputError, match="n must be"):
        assign_batch(np.zeros((2, 3, 3)), n=4)
    with pytest.raises(InputError, match="unknown solver"):
        resolve_solver("hungarian")
    assert resolve_solver("scipy") == "scipy"
    assert resolve_solver("auto") == ("jv" if ba.HAVE_NUMBA else "scipy")


def test_jv_without_numba_is_a_clear_error(monkeypatch):
    monkeypatch.setattr(ba, "HAVE_NUMBA", False)
    with pytest.raises(InputError, match="needs numba"):
        resolve_solver("jv")
    assert resolve_solver("auto") == "scipy"
    # the fallback still solves
    assert count_diagonal_assignments(np.eye(3)[None] * -1.0) == 3
