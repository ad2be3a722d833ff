"""Tests of tracker.association.murty against independent references.

References: brute-force enumeration of all assignments (small matrices), a plain Murty ranking
with one scipy solve per subproblem and no optimisations (medium matrices), the count of global
hypotheses of a truncated association matrix (paper eq_number_of_hypotheses) and
scipy.optimize.linear_sum_assignment for k = 1.
"""

from __future__ import annotations

import heapq
import itertools
import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.optimize import linear_sum_assignment

from tracker.association.murty import k_best_assignments

INF = math.inf


# --- references ------------------------------------------------------------------------------


def brute_force(cost: np.ndarray) -> list[tuple[float, tuple[int, ...]]]:
    """All feasible complete assignments, sorted by cost."""
    n, m = cost.shape
    rows = np.arange(n)
    out = []
    for cols in itertools.permutations(range(m), n):
        total = float(cost[rows, list(cols)].sum()) if n else 0.0
        if math.isfinite(total):
            out.append((total, cols))
    out.sort()
    return out


def plain_murty(cost: np.ndarray, k: int) -> list[float]:
    """Costs of the k best assignments by textbook Murty: every child solved from scratch."""
    n, _ = cost.shape

    def solve(fixed: dict[int, int], forbidden: frozenset[tuple[int, int]]):
        c = cost.copy()
        for i, j in forbidden:
            c[i, j] = INF
        for i, j in fixed.items():
            keep = c[i, j]
            c[i, :] = INF
            c[:, j] = INF
            c[i, j] = keep
        try:
            _, cols = linear_sum_assignment(c)
        except ValueError:
            return None
        total = float(cost[np.arange(n), cols].sum())
        return (total, cols) if math.isfinite(total) else None

    first = solve({}, frozenset())
    if first is None:
        return []
    heap = [(first[0], 0, first[1], {}, frozenset())]
    serial = 1
    out: list[float] = []
    while heap and len(out) < k:
        total, _, cols, fixed, forbidden = heapq.heappop(heap)
        out.append(total)
        fixed_now = dict(fixed)
        for i in range(n):
            if i in fixed:
                continue
            child = solve(fixed_now, forbidden | {(i, int(cols[i]))})
            if child is not None:
                heapq.heappush(
                    heap,
                    (child[0], serial, child[1], dict(fixed_now), forbidden | {(i, int(cols[i]))}),
                )
                serial += 1
            fixed_now[i] = int(cols[i])
    return out


def truncated_matrix(n_tracks: int, n_dets: int, rng: np.random.Generator) -> np.ndarray:
    """Truncated association matrix: tracks, then diagonal false-track and new-track blocks."""
    c = np.full((n_dets, n_tracks + 2 * n_dets), INF)
    c[:, :n_tracks] = rng.uniform(0.0, 10.0, (n_dets, n_tracks))
    diag = np.arange(n_dets)
    c[diag, n_tracks + diag] = rng.uniform(2.0, 6.0, n_dets)
    c[diag, n_tracks + n_dets + diag] = rng.uniform(2.0, 6.0, n_dets)
    return c


def number_of_hypotheses(n_tracks: int, n_dets: int) -> int:
    """eq_number_of_hypotheses of the paper."""
    total = 0
    for n_dt in range(min(n_dets, n_tracks) + 1):
        for n_fd in range(n_dets - n_dt + 1):
            total += (
                math.comb(n_dets, n_dt) * math.comb(n_dets - n_dt, n_fd) * math.perm(n_tracks, n_dt)
            )
    return total


def random_matrix(rng: np.random.Generator, n: int, m: int, ties: bool) -> np.ndarray:
    c = rng.integers(0, 4, (n, m)).astype(float) if ties else rng.uniform(-5.0, 5.0, (n, m))
    c[rng.random((n, m)) < rng.uniform(0.0, 0.5)] = INF
    return c


# --- checks ----------------------------------------------------------------------------------


def assert_valid(cost: np.ndarray, result: list[tuple[float, np.ndarray]]) -> None:
    """Each entry is a distinct complete assignment with its true cost, in cost order."""
    n, m = cost.shape
    seen = set()
    for total, cols in result:
        assert isinstance(cols, np.ndarray)
        assert cols.shape == (n,)
        assert np.issubdtype(cols.dtype, np.integer)
        assert len(set(cols.tolist())) == n, "columns must be distinct"
        assert ((cols >= 0) & (cols < m)).all()
        entries = cost[np.arange(n), cols]
        assert np.isfinite(entries).all(), "forbidden entry used"
        assert total == pytest.approx(float(entries.sum()), rel=1e-12, abs=1e-9)
        seen.add(tuple(cols.tolist()))
    assert len(seen) == len(result), "an assignment was returned twice"
    costs = [total for total, _ in result]
    assert all(a <= b for a, b in itertools.pairwise(costs)), "costs not non-decreasing"


def assert_matches_brute_force(cost: np.ndarray, k: int) -> None:
    result = k_best_assignments(cost, k)
    reference = brute_force(cost)
    assert_valid(cost, result)
    assert len(result) == min(k, len(reference))
    np.testing.assert_allclose(
        [t for t, _ in result], [t for t, _ in reference[: len(result)]], rtol=1e-12, atol=1e-9
    )
    if result:
        # Every assignment cheaper than the k-th best (by more than the rounding of a sum) is
        # among the k returned; ties only at the cut. Both sides are judged by the brute
        # force's own sums, so that an entry as small as the tolerance cannot put one
        # assignment on different sides of the cut for the two (a case hypothesis found).
        ref_cost = {cols: total for total, cols in reference}
        last = reference[len(result) - 1][0]
        tol = 1e-9 * (1.0 + abs(last))
        want = {cols for total, cols in reference if total < last - tol}
        got = {tuple(cols.tolist()) for _, cols in result}
        assert want <= got
        assert {c for c in got if ref_cost[c] < last - tol} == want


# --- tests -----------------------------------------------------------------------------------


@pytest.mark.parametrize("ties", [False, True])
def test_matches_brute_force_on_random_rectangular_matrices(ties: bool) -> None:
    rng = np.random.default_rng(20240611 + ties)
    for _ in range(150):
        n = int(rng.integers(1, 6))
        m = int(rng.integers(n, 8))
        cost = random_matrix(rng, n, m, ties)
        k = int(rng.integers(1, 30))
        assert_matches_brute_force(cost, k)


def test_square_matrices_without_forbidden_entries() -> None:
    rng = np.random.default_rng(7)
    for n in range(1, 6):
        cost = rng.uniform(0.0, 1.0, (n, n))
        assert_matches_brute_force(cost, math.factorial(n))


def test_large_k_returns_every_feasible_assignment_once() -> None:
    rng = np.random.default_rng(11)
    for _ in range(40):
        n = int(rng.integers(1, 5))
        m = int(rng.integers(n, 7))
        cost = random_matrix(rng, n, m, ties=bool(rng.integers(2)))
        reference = brute_force(cost)
        result = k_best_assignments(cost, len(reference) + 50)
        assert_valid(cost, result)
        assert len(result) == len(reference)
        assert {tuple(cols.tolist()) for _, cols in result} == {cols for _, cols in reference}


@pytest.mark.parametrize(
    ("n_tracks", "n_dets"), [(1, 2), (2, 3), (3, 2), (0, 3), (3, 1), (2, 2), (3, 4)]
)
def test_truncated_association_matrix_enumerates_all_hypotheses(n_tracks: int, n_dets: int) -> None:
    rng = np.random.default_rng(100 * n_tracks + n_dets)
    cost = truncated_matrix(n_tracks, n_dets, rng)
    expected = number_of_hypotheses(n_tracks, n_dets)
    result = k_best_assignments(cost, 10 * expected + 10)
    assert_valid(cost, result)
    assert len(result) == expected
    reference = brute_force(cost)
    assert len(reference) == expected
    assert {tuple(cols.tolist()) for _, cols in result} == {cols for _, cols in reference}


def test_number_of_hypotheses_formula() -> None:
    assert number_of_hypotheses(1, 2) == 8
    assert number_of_hypotheses(0, 1) == 2
    assert number_of_hypotheses(1, 1) == 3


def test_truncated_matrix_best_hypotheses_match_brute_force() -> None:
    rng = np.random.default_rng(5)
    for _ in range(5):
        assert_matches_brute_force(truncated_matrix(3, 3, rng), 40)


@pytest.mark.parametrize(("n", "m", "k"), [(8, 10, 60), (12, 12, 40), (6, 14, 80), (15, 15, 25)])
def test_matches_plain_murty_on_medium_matrices(n: int, m: int, k: int) -> None:
    rng = np.random.default_rng(n * 100 + m)
    for ties in (False, True):
        cost = random_matrix(rng, n, m, ties)
        result = k_best_assignments(cost, k)
        assert_valid(cost, result)
        reference = plain_murty(cost, k)
        np.testing.assert_allclose([t for t, _ in result], reference, rtol=1e-12, atol=1e-9)


def test_truncated_matrix_matches_plain_murty() -> None:
    rng = np.random.default_rng(3)
    cost = truncated_matrix(8, 10, rng)
    result = k_best_assignments(cost, 60)
    assert_valid(cost, result)
    np.testing.assert_allclose([t for t, _ in result], plain_murty(cost, 60), rtol=1e-12)


def test_zero_rows_gives_one_empty_assignment() -> None:
    for shape in [(0, 0), (0, 4)]:
        result = k_best_assignments(np.zeros(shape), 5)
        assert len(result) == 1
        total, cols = result[0]
        assert total == 0.0
        assert cols.shape == (0,)
        assert np.issubdtype(cols.dtype, np.integer)


@pytest.mark.parametrize(
    "cost",
    [
        [[INF, INF]],
        [[1.0, INF, INF], [2.0, INF, INF]],  # two rows compete for one column
        [[1.0, 2.0, INF], [INF, INF, INF]],
    ],
)
def test_infeasible_matrix_gives_empty_list(cost: list[list[float]]) -> None:
    assert k_best_assignments(np.array(cost), 3) == []


def test_k_equal_one_matches_linear_sum_assignment() -> None:
    rng = np.random.default_rng(1)
    for n, m in [(1, 1), (3, 5), (10, 10), (20, 35), (50, 50)]:
        cost = rng.uniform(0.0, 1.0, (n, m))
        cost[rng.random((n, m)) < 0.2] = INF
        try:
            rows, cols = linear_sum_assignment(cost)
        except ValueError:
            assert k_best_assignments(cost, 1) == []
            continue
        (total, best), *rest = k_best_assignments(cost, 1)
        assert rest == []
        assert total == pytest.approx(float(cost[rows, cols].sum()), rel=1e-12)
        assert_valid(cost, [(total, best)])


def test_single_row() -> None:
    cost = np.array([[3.0, INF, 1.0, 2.0]])
    result = k_best_assignments(cost, 10)
    assert [t for t, _ in result] == [1.0, 2.0, 3.0]
    assert [int(cols[0]) for _, cols in result] == [2, 3, 0]


def test_larger_matrix_is_consistent() -> None:
    rng = np.random.default_rng(2)
    cost = rng.uniform(0.0, 1.0, (50, 50))
    result = k_best_assignments(cost, 100)
    assert len(result) == 100
    assert_valid(cost, result)
    rows, cols = linear_sum_assignment(cost)
    assert result[0][0] == pytest.approx(float(cost[rows, cols].sum()), rel=1e-12)
    # The first 25 of a longer ranking are the 25-best ranking.
    np.testing.assert_allclose(
        [t for t, _ in k_best_assignments(cost, 25)], [t for t, _ in result[:25]], rtol=1e-12
    )


def test_input_is_not_modified_and_lists_are_accepted() -> None:
    cost = np.array([[1.0, INF, 3.0], [2.0, 0.5, INF]])
    before = cost.copy()
    result = k_best_assignments(cost, 4)
    np.testing.assert_array_equal(cost, before)
    assert [t for t, _ in k_best_assignments(cost.tolist(), 4)] == [t for t, _ in result]


@pytest.mark.parametrize(
    ("cost", "k", "match"),
    [
        (np.array([[1.0, np.nan]]), 1, "NaN"),
        (np.array([[1.0, -INF]]), 1, "-inf"),
        (np.ones((3, 2)), 1, "no more rows than columns"),
        (np.ones(3), 1, "2-D"),
        (np.ones((2, 2, 2)), 1, "2-D"),
        (np.ones((2, 2)), 0, "k must be >= 1"),
        (np.ones((2, 2)), -3, "k must be >= 1"),
        (np.ones((2, 2)), 1.5, "integer"),
        ([["a", "b"]], 1, "numeric"),
    ],
)
def test_invalid_input_raises_value_error(cost: object, k: object, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        k_best_assignments(cost, k)  # type: ignore[arg-type]


@st.composite
def small_problems(draw: st.DrawFn) -> tuple[np.ndarray, int]:
    n = draw(st.integers(0, 4))
    m = draw(st.integers(n, 5))
    values = st.one_of(
        st.sampled_from([0.0, 1.0, 2.0, INF]),
        st.floats(-100.0, 100.0, allow_nan=False, allow_infinity=False),
    )
    entries = draw(st.lists(values, min_size=n * m, max_size=n * m))
    k = draw(st.integers(1, 130))
    return np.array(entries, dtype=float).reshape(n, m), k


@settings(max_examples=200, deadline=None)
@given(small_problems())
@example(  # two assignments 1e-9 below the third: at the test's own tolerance
    (
        np.array(
            [[0.0] * 5, [2.0, INF, 2.0, INF, 0.0], [0.0, 0.0, -1e-9, 0.0, 0.0], [0.0] * 4 + [-34.0]]
        ),
        3,
    )
)
def test_property_matches_brute_force(problem: tuple[np.ndarray, int]) -> None:
    cost, k = problem
    if cost.shape[0] == 0:
        result = k_best_assignments(cost, k)
        assert len(result) == 1 and result[0][0] == 0.0
        return
    assert_matches_brute_force(cost, k)
