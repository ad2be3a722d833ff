"""Tests of the per-frame multi-object metrics: GOSPA and OSPA.

Hand-worked values, input validation, hypothesis property tests of the metric axioms, and a
brute-force cross-check of both definitions by enumerating assignments on tiny sets.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tracker.errors import InputError
from tracker.metrics import GospaResult, gospa, ospa
from tracker.metrics.gospa import gospa_assignment

EMPTY = np.zeros((0, 2))
NAN = float("nan")


def _close(a: float, b: float) -> bool:
    return math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-12)


# --------------------------------------------------------------------------------------------
# GOSPA: hand-worked cases
# --------------------------------------------------------------------------------------------


def test_gospa_reference_case() -> None:
    # (0,0)-(3,0) at 3 and (10,0)-(10,1) at 1 are assigned; (50,50) is false: 5^2/2.
    truth = [[0.0, 0.0], [10.0, 0.0]]
    est = [[3.0, 0.0], [10.0, 1.0], [50.0, 50.0]]
    r = gospa(truth, est, c=5, p=2)
    assert isinstance(r, GospaResult)
    assert r.localisation == pytest.approx(10.0, abs=1e-12)
    assert r.missed == 0.0
    assert r.false == pytest.approx(12.5, abs=1e-12)
    assert r.total == pytest.approx(math.sqrt(22.5), rel=1e-12)
    assert gospa_assignment(truth, est, c=5, p=2).tolist() == [[0, 0], [1, 1]]


def test_gospa_reference_case_p1() -> None:
    r = gospa([[0, 0], [10, 0]], [[3, 0], [10, 1], [50, 50]], c=5, p=1)
    assert (r.localisation, r.missed, r.false) == pytest.approx((4.0, 0.0, 2.5))
    assert r.total == pytest.approx(6.5)


def test_gospa_reference_case_swapped_swaps_missed_and_false() -> None:
    r = gospa([[3, 0], [10, 1], [50, 50]], [[0, 0], [10, 0]], c=5, p=2)
    assert (r.localisation, r.missed, r.false) == pytest.approx((10.0, 12.5, 0.0))
    assert gospa_assignment([[3, 0], [10, 1], [50, 50]], [[0, 0], [10, 0]], c=5).tolist() == [
        [0, 0],
        [1, 1],
    ]


def test_gospa_both_empty() -> None:
    assert gospa(EMPTY, EMPTY, c=3) == (0.0, 0.0, 0.0, 0.0)
    assert gospa([], [], c=3) == (0.0, 0.0, 0.0, 0.0)
    assert gospa_assignment(EMPTY, EMPTY, c=3).shape == (0, 2)


def test_gospa_no_truth_all_false() -> None:
    est = [[0.0, 0.0], [1.0, 1.0], [5.0, 5.0]]
    r = gospa(EMPTY, est, c=2, p=1)
    assert (r.localisation, r.missed, r.false) == (0.0, 0.0, 3.0)  # 3 * 2^1 / 2
    assert r.total == pytest.approx(3.0)


def test_gospa_no_estimates_all_missed() -> None:
    r = gospa([[0.0, 0.0], [1.0, 0.0]], [], c=4, p=2)
    assert (r.localisation, r.missed, r.false) == (0.0, 16.0, 0.0)  # 2 * 4^2 / 2
    assert r.total == pytest.approx(4.0)


def test_gospa_all_pairs_beyond_cutoff() -> None:
    truth = [[0.0, 0.0], [1.0, 0.0]]
    est = [[100.0, 0.0]]
    r = gospa(truth, est, c=3, p=1)
    assert (r.localisation, r.missed, r.false) == (0.0, 3.0, 1.5)
    assert r.total == pytest.approx(4.5)
    assert gospa_assignment(truth, est, c=3, p=1).shape == (0, 2)


def test_gospa_pair_at_exactly_cutoff_is_missed_and_false() -> None:
    r = gospa([[0.0, 0.0]], [[3.0, 4.0]], c=5, p=1)
    assert (r.localisation, r.missed, r.false) == (0.0, 2.5, 2.5)
    assert r.total == pytest.approx(5.0)


@pytest.mark.parametrize(("p", "loc"), [(1, 5.0), (2, 25.0), (3, 125.0)])
def test_gospa_single_pair(p: int, loc: float) -> None:
    r = gospa([[0.0, 0.0]], [[3.0, 4.0]], c=10, p=p)
    assert (r.localisation, r.missed, r.false) == pytest.approx((loc, 0.0, 0.0))
    assert r.total == pytest.approx(5.0)


def test_gospa_optimal_not_greedy() -> None:
    # Greedy nearest-pair matching takes (3,0)-(2,0) at 1, then (0,0)-(5,0) at 5: cost 6.
    # The optimum pairs (0,0)-(2,0) and (3,0)-(5,0): cost 2 + 2 = 4.
    truth = [[0.0, 0.0], [3.0, 0.0]]
    est = [[2.0, 0.0], [5.0, 0.0]]
    r = gospa(truth, est, c=10, p=1)
    assert r.localisation == pytest.approx(4.0)
    assert r.total == pytest.approx(4.0)
    assert gospa_assignment(truth, est, c=10, p=1).tolist() == [[0, 0], [1, 1]]


def test_gospa_three_dimensional_points() -> None:
    r = gospa([[0.0, 0.0, 0.0]], [[1.0, 2.0, 2.0]], c=5, p=2)
    assert r.localisation == pytest.approx(9.0)
    assert r.total == pytest.approx(3.0)


def test_gospa_other_alpha_total_only() -> None:
    # Definition 1 with alpha = 1: pairs 3^2 + 1^2, one extra estimate costs 5^2 / 1.
    r = gospa([[0, 0], [10, 0]], [[3, 0], [10, 1], [50, 50]], c=5, p=2, alpha=1)
    assert r.total == pytest.approx(math.sqrt(35.0))
    assert all(math.isnan(x) for x in (r.localisation, r.missed, r.false))


def test_gospa_other_alpha_equal_sizes_does_not_depend_on_alpha() -> None:
    truth = [[0.0, 0.0], [4.0, 0.0]]
    est = [[1.0, 0.0], [40.0, 0.0]]
    # Pairs at 1 and beyond c (cut to c = 5): total^1 = 1 + 5.
    for alpha in (0.5, 1.0, 1.7, 2.0):
        assert gospa(truth, est, c=5, p=1, alpha=alpha).total == pytest.approx(6.0)


def test_gospa_other_metric() -> None:
    r = gospa([[0.0, 0.0]], [[1.0, 2.0]], c=10, p=1, metric="cityblock")
    assert r.localisation == pytest.approx(3.0)


# --------------------------------------------------------------------------------------------
# OSPA: hand-worked cases
# --------------------------------------------------------------------------------------------


def test_ospa_single_pair() -> None:
    assert ospa([[0.0, 0.0]], [[3.0, 4.0]], c=10, p=1) == pytest.approx(5.0)


def test_ospa_cardinality_penalty() -> None:
    # n = 2, m = 1: ((0^2 + 5^2 * 1) / 2)^(1/2).
    value = ospa([[0.0, 0.0], [10.0, 0.0]], [[0.0, 0.0]], c=5, p=2)
    assert value == pytest.approx(math.sqrt(25.0 / 2.0))
    assert ospa([[0.0, 0.0]], [[0.0, 0.0], [10.0, 0.0]], c=5, p=2) == pytest.approx(value)


def test_ospa_three_to_one() -> None:
    # Optimal pair (0,0)-(1,0) at 1, two unmatched truths at c = 5 each: (1 + 10) / 3.
    value = ospa([[0.0, 0.0], [10.0, 0.0], [20.0, 0.0]], [[1.0, 0.0]], c=5, p=1)
    assert value == pytest.approx(11.0 / 3.0)


def test_ospa_empty_sets() -> None:
    assert ospa(EMPTY, EMPTY, c=3) == 0.0
    assert ospa([], [], c=3) == 0.0
    assert ospa(EMPTY, [[1.0, 1.0]], c=3) == 3.0
    assert ospa([[1.0, 1.0], [2.0, 2.0]], EMPTY, c=3, p=2) == 3.0


def test_ospa_all_pairs_beyond_cutoff_is_c() -> None:
    assert ospa([[0.0, 0.0], [1.0, 0.0]], [[100.0, 0.0]], c=3, p=2) == pytest.approx(3.0)


# --------------------------------------------------------------------------------------------
# Validation
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("fn", [gospa, ospa, gospa_assignment])
@pytest.mark.parametrize(
    ("truth", "est", "kwargs"),
    [
        ([1.0, 2.0], [[1.0, 2.0]], {}),  # 1-D non-empty
        ([[[1.0, 2.0]]], [[1.0, 2.0]], {}),  # 3-D
        ([[1.0, 2.0]], [[1.0, 2.0, 3.0]], {}),  # dimension mismatch
        ([[1.0, NAN]], [[1.0, 2.0]], {}),  # nan
        ([[1.0, 2.0]], [[np.inf, 2.0]], {}),  # inf
        ([["a", "b"]], [[1.0, 2.0]], {}),  # not numeric
        ([[1.0, 2.0]], [[1.0, 2.0]], {"c": 0.0}),
        ([[1.0, 2.0]], [[1.0, 2.0]], {"c": -1.0}),
        ([[1.0, 2.0]], [[1.0, 2.0]], {"c": math.inf}),
        ([[1.0, 2.0]], [[1.0, 2.0]], {"c": NAN}),
        ([[1.0, 2.0]], [[1.0, 2.0]], {"p": 0.5}),
        ([[1.0, 2.0]], [[1.0, 2.0]], {"p": math.inf}),
        ([[1.0, 2.0]], [[1.0, 2.0]], {"metric": "no-such-distance"}),
    ],
)
def test_invalid_input(fn, truth, est, kwargs) -> None:
    kwargs = {"c": 1.0} | kwargs
    with pytest.raises(InputError):
        fn(truth, est, **kwargs)


@pytest.mark.parametrize("alpha", [0.0, -1.0, 2.0001, NAN, 3])
def test_gospa_invalid_alpha(alpha: float) -> None:
    with pytest.raises(InputError):
        gospa([[0.0, 0.0]], [[1.0, 1.0]], c=1.0, alpha=alpha)


def test_input_error_is_value_error() -> None:
    with pytest.raises(ValueError, match="c"):
        gospa([[0.0, 0.0]], [[1.0, 1.0]], c=-2.0)


def test_empty_set_of_other_dimension_is_accepted() -> None:
    r = gospa(np.zeros((0, 3)), [[1.0, 2.0]], c=2.0, p=1)
    assert r == (1.0, 0.0, 0.0, 1.0)


# --------------------------------------------------------------------------------------------
# Brute-force references (independent of linear_sum_assignment and cdist)
# --------------------------------------------------------------------------------------------


def _brute_gospa_assignment_form(X, Y, c: float, p: float) -> tuple[float, float, float, float]:
    """Minimise over every partial assignment gamma of pairs at distance < c (alpha = 2).

    Returns the minimal p-th-power cost and the (localisation, missed, false) of one minimiser.
    """
    n, m = len(X), len(Y)
    best = (math.inf, 0.0, 0.0, 0.0)
    for k in range(min(n, m) + 1):
        for rows in itertools.combinations(range(n), k):
            for cols in itertools.permutations(range(m), k):
                dists = [math.dist(X[i], Y[j]) for i, j in zip(rows, cols, strict=True)]
                if any(d >= c for d in dists):
                    continue
                loc = sum(d**p for d in dists)
                missed = c**p / 2 * (n - k)
                false = c**p / 2 * (m - k)
                cost = loc + missed + false
                if cost < best[0]:
                    best = (cost, loc, missed, false)
    return best


def _brute_permutation_min(X, Y, c: float, p: float) -> tuple[float, int, int]:
    """min over injections of the smaller set into the larger of sum min(d, c)^p; sizes."""
    if len(X) > len(Y):
        X, Y = Y, X
    small, big = len(X), len(Y)
    best = 0.0 if small == 0 else math.inf
    for cols in itertools.permutations(range(big), small):
        cost = sum(min(math.dist(X[i], Y[j]), c) ** p for i, j in enumerate(cols))
        best = min(best, cost)
    return best, small, big


def _brute_gospa_definition(X, Y, c: float, p: float, alpha: float) -> float:
    cost, small, big = _brute_permutation_min(X, Y, c, p)
    return (cost + c**p / alpha * (big - small)) ** (1.0 / p)


def _brute_ospa(X, Y, c: float, p: float) -> float:
    cost, small, big = _brute_permutation_min(X, Y, c, p)
    if big == 0:
        return 0.0
    return ((cost + c**p * (big - small)) / big) ** (1.0 / p)


# --------------------------------------------------------------------------------------------
# Hypothesis strategies
# --------------------------------------------------------------------------------------------

coord = st.floats(min_value=-10.0, max_value=10.0, allow_nan=False, allow_infinity=False)
point = st.tuples(coord, coord)


def point_sets(max_size: int = 4) -> st.SearchStrategy[np.ndarray]:
    return st.lists(point, min_size=0, max_size=max_size).map(
        lambda pts: np.array(pts, dtype=float).reshape(len(pts), 2)
    )


cutoffs = st.floats(min_value=0.5, max_value=20.0, allow_nan=False)
orders = st.one_of(st.sampled_from([1.0, 2.0, 3.0]), st.floats(min_value=1.0, max_value=4.0))
alphas = st.one_of(st.just(2.0), st.floats(min_value=0.1, max_value=2.0))

SETTINGS = settings(max_examples=150, deadline=None)
TOL = 1e-9


def _gospa_total(X, Y, c: float, p: float, alpha: float = 2.0) -> float:
    return gospa(X, Y, c=c, p=p, alpha=alpha).total


# --------------------------------------------------------------------------------------------
# GOSPA properties
# --------------------------------------------------------------------------------------------


@SETTINGS
@given(X=point_sets(), Y=point_sets(), c=cutoffs, p=orders)
def test_gospa_matches_brute_force_assignment_form(X, Y, c, p) -> None:
    r = gospa(X, Y, c=c, p=p)
    best, _, _, _ = _brute_gospa_assignment_form(X, Y, c, p)
    assert math.isclose(r.total**p, best, rel_tol=1e-9, abs_tol=1e-9)


@SETTINGS
@given(X=point_sets(), Y=point_sets(), c=cutoffs, p=orders, alpha=alphas)
def test_gospa_matches_brute_force_definition(X, Y, c, p, alpha) -> None:
    r = gospa(X, Y, c=c, p=p, alpha=alpha)
    assert math.isclose(r.total, _brute_gospa_definition(X, Y, c, p, alpha), rel_tol=1e-9)


@SETTINGS
@given(X=point_sets(), Y=point_sets(), c=cutoffs, p=orders)
def test_gospa_parts_sum_to_total_and_match_assignment(X, Y, c, p) -> None:
    r = gospa(X, Y, c=c, p=p)
    assert min(r) >= 0.0
    assert math.isclose(
        r.localisation + r.missed + r.false, r.total**p, rel_tol=1e-12, abs_tol=1e-12
    )
    pairs = gospa_assignment(X, Y, c=c, p=p)
    k = len(pairs)
    assert len(set(pairs[:, 0].tolist())) == k and len(set(pairs[:, 1].tolist())) == k
    dists = [math.dist(X[i], Y[j]) for i, j in pairs]
    assert all(d < c * (1 + 1e-12) for d in dists)
    assert math.isclose(r.localisation, sum(d**p for d in dists), rel_tol=1e-9, abs_tol=1e-9)
    assert r.missed == pytest.approx(c**p / 2 * (len(X) - k))
    assert r.false == pytest.approx(c**p / 2 * (len(Y) - k))


@SETTINGS
@given(X=point_sets(), c=cutoffs, p=orders, alpha=alphas)
def test_gospa_identity(X, c, p, alpha) -> None:
    r = gospa(X, X.copy(), c=c, p=p, alpha=alpha)
    assert r.total == 0.0
    if alpha == 2.0:
        assert (r.localisation, r.missed, r.false) == (0.0, 0.0, 0.0)


@SETTINGS
@given(X=point_sets(), Y=point_sets(), c=cutoffs, p=orders, alpha=alphas)
def test_gospa_symmetry_and_non_negativity(X, Y, c, p, alpha) -> None:
    xy = gospa(X, Y, c=c, p=p, alpha=alpha)
    yx = gospa(Y, X, c=c, p=p, alpha=alpha)
    assert xy.total >= 0.0
    assert math.isclose(xy.total, yx.total, rel_tol=1e-12, abs_tol=1e-12)
    if alpha == 2.0:
        assert math.isclose(xy.missed, yx.false) and math.isclose(xy.false, yx.missed)


@SETTINGS
@given(X=point_sets(), Y=point_sets(), Z=point_sets(), c=cutoffs, p=orders, alpha=alphas)
def test_gospa_triangle_inequality(X, Y, Z, c, p, alpha) -> None:
    xz = _gospa_total(X, Z, c, p, alpha)
    assert xz <= _gospa_total(X, Y, c, p, alpha) + _gospa_total(Y, Z, c, p, alpha) + TOL


@SETTINGS
@given(X=point_sets(), Y=point_sets(), c=cutoffs, p=orders, data=st.data())
def test_gospa_invariant_to_point_order(X, Y, c, p, data) -> None:
    perm_x = data.draw(st.permutations(range(len(X))))
    perm_y = data.draw(st.permutations(range(len(Y))))
    a = gospa(X, Y, c=c, p=p)
    b = gospa(X[list(perm_x)], Y[list(perm_y)], c=c, p=p)
    assert math.isclose(a.total, b.total, rel_tol=1e-12, abs_tol=1e-12)


# --------------------------------------------------------------------------------------------
# OSPA properties
# --------------------------------------------------------------------------------------------


@SETTINGS
@given(X=point_sets(), Y=point_sets(), c=cutoffs, p=orders)
def test_ospa_matches_brute_force(X, Y, c, p) -> None:
    assert math.isclose(ospa(X, Y, c=c, p=p), _brute_ospa(X, Y, c, p), rel_tol=1e-9)


@SETTINGS
@given(X=point_sets(), c=cutoffs, p=orders)
def test_ospa_identity(X, c, p) -> None:
    assert ospa(X, X.copy(), c=c, p=p) == 0.0


@SETTINGS
@given(X=point_sets(), Y=point_sets(), c=cutoffs, p=orders)
def test_ospa_symmetry_and_range(X, Y, c, p) -> None:
    xy = ospa(X, Y, c=c, p=p)
    assert 0.0 <= xy <= c * (1 + 1e-12)
    assert math.isclose(xy, ospa(Y, X, c=c, p=p), rel_tol=1e-12, abs_tol=1e-12)


@SETTINGS
@given(X=point_sets(), Y=point_sets(), Z=point_sets(), c=cutoffs, p=orders)
def test_ospa_triangle_inequality(X, Y, Z, c, p) -> None:
    xz = ospa(X, Z, c=c, p=p)
    assert xz <= ospa(X, Y, c=c, p=p) + ospa(Y, Z, c=c, p=p) + TOL


# --------------------------------------------------------------------------------------------
# Size
# --------------------------------------------------------------------------------------------


def test_larger_sets_agree_with_brute_force_free_bounds() -> None:
    rng = np.random.default_rng(0)
    X = rng.uniform(0, 100, size=(300, 2))
    Y = np.vstack([X[:250] + rng.normal(0, 0.5, size=(250, 2)), rng.uniform(0, 100, (80, 2))])
    r = gospa(X, Y, c=5.0, p=2)
    assert math.isclose(r.localisation + r.missed + r.false, r.total**2, rel_tol=1e-12)
    # Pairing each of the first 250 truths with its own perturbed copy is one feasible
    # assignment, so the optimum costs at most that.
    d_own = np.linalg.norm(Y[:250] - X[:250], axis=1)
    own = np.minimum(d_own, 5.0) ** 2
    feasible = own.sum() + 25.0 / 2 * (50 + 80)
    assert r.total**2 <= feasible + 1e-9
    assert 0.0 <= ospa(X, Y, c=5.0, p=2) <= 5.0


@pytest.mark.parametrize("seed", range(40))
def test_gospa_sparse_equals_the_dense_gospa(seed: int) -> None:
    """gospa_sparse (components of the pairs closer than c) gives the dense assignment's value
    and parts on random sets: clustered points (components of several pairs), empty sets,
    p = 1 and 2, and points exactly c apart (not a localisation pair)."""
    from tracker.metrics import gospa_sparse

    rng = np.random.default_rng(seed)
    n, m = int(rng.integers(0, 30)), int(rng.integers(0, 30))
    side = float(rng.uniform(5.0, 60.0))
    truth = rng.uniform(0.0, side, (n, 2))
    est = rng.uniform(0.0, side, (m, 2))
    c, p = float(rng.uniform(2.0, 10.0)), float(rng.choice([1.0, 2.0]))
    if n and m and seed % 4 == 0:  # an estimate exactly c from a truth
        est[0] = [truth[0][0] + c, truth[0][1]]
    got = gospa_sparse(truth, est, c, p)
    ref = gospa(truth, est, c, p)
    np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-9)
    assert got.missed + got.false <= 0.5 * c**p * (n + m) + 1e-9


# --------------------------------------------------------------------------------------------
# Positions in 3-D
# --------------------------------------------------------------------------------------------

TRUTH_3D = np.array([[0.0, 0.0, 0.0], [100.0, 0.0, 0.0]])
#: 13 m from truth 0 (3-4-12), 50 m above truth 1 (beyond c = 20), and far from both
EST_3D = np.array([[3.0, 4.0, 12.0], [100.0, 0.0, 50.0], [500.0, 500.0, 500.0]])


def test_gospa_of_3d_positions_by_hand() -> None:
    """c = 20, p = 2: truth 0 with the estimate 13 m away (localisation 13^2 = 169); truth 1 is
    missed (its estimate sits 50 m above it: in the x-y plane alone it would be a perfect
    match) and two estimates are false: c^2 / 2 = 200 each."""
    r = gospa(TRUTH_3D, EST_3D, c=20.0, p=2)
    assert (r.localisation, r.missed, r.false) == (169.0, 200.0, 400.0)
    assert _close(r.total, math.sqrt(769.0))
    assert gospa_assignment(TRUTH_3D, EST_3D, c=20.0).tolist() == [[0, 0]]
    flat = gospa(TRUTH_3D[:, :2], EST_3D[:, :2], c=20.0, p=2)
    assert (flat.localisation, flat.missed, flat.false) == (25.0, 0.0, 200.0)


def test_ospa_of_3d_positions_by_hand() -> None:
    """p = 1, c = 20: the two truths matched to the 13 m estimate and, cut at c, to one of the
    others (20), plus c for the third estimate, over 3: (13 + 20 + 20) / 3."""
    assert _close(ospa(TRUTH_3D, EST_3D, c=20.0, p=1), 53.0 / 3.0)
    # p = 2: sqrt((13^2 + 20^2 + 20^2) / 3)
    assert _close(ospa(TRUTH_3D, EST_3D, c=20.0, p=2), math.sqrt(969.0 / 3.0))


@pytest.mark.parametrize("seed", range(12))
def test_3d_gospa_equals_its_definition_by_enumeration(seed: int) -> None:
    """Definition 1 by enumerating every injective matching of the smaller set into the larger
    one (no assignment solver), on small random sets of 3-D points; the sparse variant gives
    the same."""
    from tracker.metrics import gospa_sparse

    rng = np.random.default_rng(100 + seed)
    n, m = int(rng.integers(0, 5)), int(rng.integers(0, 5))
    X, Y = rng.uniform(0, 30, (n, 3)), rng.uniform(0, 30, (m, 3))
    c, p = float(rng.uniform(5.0, 25.0)), float(rng.choice([1.0, 2.0, 3.0]))
    small, big = (X, Y) if n <= m else (Y, X)
    best = math.inf
    for perm in itertools.permutations(range(len(big)), len(small)):
        cost = sum(min(math.dist(small[i], big[j]), c) ** p for i, j in enumerate(perm))
        best = min(best, cost)
    if not len(small):
        best = 0.0
    expected = (best + c**p / 2 * abs(n - m)) ** (1 / p)
    assert math.isclose(gospa(X, Y, c, p).total, expected, rel_tol=1e-10, abs_tol=1e-10)
    assert math.isclose(gospa_sparse(X, Y, c, p).total, expected, rel_tol=1e-10, abs_tol=1e-10)


def test_point_sets_of_different_dimensions_are_refused() -> None:
    with pytest.raises(InputError, match="point dimensions differ: truth has 3, estimates have 2"):
        gospa(TRUTH_3D, EST_3D[:, :2], c=20.0)
    # an empty set takes the other's dimension
    assert gospa(np.zeros((0, 3)), EST_3D, c=20.0).false == 600.0
