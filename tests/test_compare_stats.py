"""The intervals of ``tracker compare``'s summaries and plots (tracker/experiments/compare/
stats.py): the expanded BCa bootstrap recomputed with plain numpy and scipy.stats, against the
exactly enumerated bootstrap distribution, hand-worked cases, bounds inside each metric's range on
adversarial inputs, pairing by run, determinism, and coverage by simulation."""

import itertools
import math

import numpy as np
import pytest
from scipy import stats

from tracker.experiments.compare.metrics import METRIC_RANGES, MOT_METRICS, RUN_METRICS
from tracker.experiments.compare.stats import (
    BOOTSTRAP_STREAM,
    MAX_BOOTSTRAP_RUNS,
    RESAMPLES,
    difference_range,
    interval,
    interval_bands,
    intervals,
    summarize,
)

INF = math.inf


def plain_bca(x, seed, resamples=RESAMPLES, level=0.95):
    """The documented method written out with plain numpy and scipy.stats: resample indices
    from the documented Generator, the jackknife by leaving each value out, the expanded
    quantile ``sqrt(m / (m - 1)) t_{0.975, m-1}``, np.quantile at the BCa levels."""
    x = np.asarray(x, float)
    m = x.size
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(BOOTSTRAP_STREAM, m)))
    idx = rng.integers(0, m, size=(resamples, m))
    boot = x[idx].mean(axis=1)
    mean = x.mean()
    # resample means equal to the mean but for rounding (a permutation of x) are ties
    tie = np.abs(boot - mean) <= 1e-10 * abs(mean)
    p0 = (np.sum((boot < mean) & ~tie) + 0.5 * np.sum(tie)) / resamples
    z0 = stats.norm.ppf(p0)
    jack = np.array([np.delete(x, i).mean() for i in range(m)])
    u = jack.mean() - jack
    a = np.sum(u**3) / (6 * np.sum(u**2) ** 1.5)
    z = math.sqrt(m / (m - 1)) * stats.t.ppf(0.5 + level / 2, m - 1)
    lv = [stats.norm.cdf(z0 + (z0 + q) / (1 - a * (z0 + q))) for q in (-z, z)]
    return np.quantile(boot, lv), boot


@pytest.mark.parametrize(
    "x",
    [
        [0.3, 1.7, 0.2, 4.1, 0.9, 1.1, 0.05, 2.6],  # skewed, continuous
        [0.0, 1.0, 0.0, 2.0, 0.0, 0.0, 3.0, 1.0, 0.0, 1.0, 0.0, 5.0],  # counts with ties
        [0.91, 0.95, 0.97, 0.99, 1.0, 0.88, 0.93],  # rates near 1
    ],
)
def test_bootstrap_equals_a_plain_numpy_recomputation(x):
    (lo, hi), _ = plain_bca(x, seed=2026)
    r = interval(x, seed=2026)
    assert r["mean"] == pytest.approx(np.mean(x), rel=1e-14)
    assert r["n"] == len(x)
    assert r["low"] == pytest.approx(lo, rel=1e-9, abs=1e-12)
    assert r["high"] == pytest.approx(hi, rel=1e-9, abs=1e-12)


def test_bootstrap_against_the_exactly_enumerated_bootstrap_distribution():
    # five values: the 5^5 = 3125 equally likely ordered resamples are the exact bootstrap
    # distribution of the mean; the seeded Monte-Carlo interval (10 000 resamples) must be close
    # to the interval read off it at the same BCa levels
    x = np.array([0.1, 0.4, 0.5, 0.9, 2.0])
    m = x.size
    exact = np.array([x[list(i)].mean() for i in itertools.product(range(m), repeat=m)])
    mean = x.mean()
    p0 = (np.sum(exact < mean - 1e-12) + 0.5 * np.sum(np.abs(exact - mean) <= 1e-12)) / exact.size
    z0 = stats.norm.ppf(p0)
    d = x - mean
    a = np.sum(d**3) / (6 * np.sum(d**2) ** 1.5)
    z = math.sqrt(m / (m - 1)) * stats.t.ppf(0.975, m - 1)
    lv = [stats.norm.cdf(z0 + (z0 + q) / (1 - a * (z0 + q))) for q in (-z, z)]
    lo, hi = np.quantile(exact, lv)
    for seed in (1, 2, 3):
        r = interval(x, seed=seed)
        assert r["low"] == pytest.approx(lo, abs=0.03)
        assert r["high"] == pytest.approx(hi, abs=0.06)
    # the interval is inside the support of the bootstrap distribution: [min x, max x]
    assert x.min() <= lo < mean < hi <= x.max()


def test_two_runs_give_their_two_values():
    # m = 2: a = 0, z0 = 0 (a quarter of the resamples below the mean, half of them equal),
    # z = sqrt(2) t_{0.975,1} = 17.97, levels Phi(-17.97) ~ 0 and ~ 1: the smallest and the
    # largest resample mean, i.e. the two values (each drawn twice in a quarter of resamples)
    r = interval([3.0, 7.0], (0.0, INF))
    assert (r["mean"], r["low"], r["high"], r["n"]) == (5.0, 3.0, 7.0, 2)


def test_degenerate_cases():
    nan_interval = interval([float("nan"), float("nan")])
    assert math.isnan(nan_interval["mean"]) and nan_interval["n"] == 0
    one = interval([4.0, float("nan")])
    assert one["mean"] == 4.0 and one["n"] == 1
    assert math.isnan(one["low"]) and math.isnan(one["high"])
    for value in (0.0, 1.0, 2.5):
        r = interval([value] * 7, (0.0, INF))
        assert r["low"] == r["high"] == r["mean"] == value
    # undefined runs are left out: the interval of the defined ones, the same resamples
    assert interval([1.0, np.nan, 2.0, 4.0, np.nan], seed=5) == interval([1.0, 2.0, 4.0], seed=5)


@pytest.mark.parametrize(
    "values, range_",
    [
        ([0.0] * 9 + [5.0], (0.0, INF)),  # ID switches: one outlier
        ([0.0] * 29 + [1.0], (0.0, INF)),
        ([1.0] * 19 + [0.0], (0.0, 1.0)),  # a rate at its upper boundary but one run
        ([0.0] * 19 + [1.0], (0.0, 1.0)),
        ([1.0] * 5 + [0.999], (0.0, 1.0)),
        ([0.99, 1.0, 0.98, 1.0, 1.0, 0.97, 1.0, 1.0], (0.0, 1.0)),
        ([1.0, 0.9, 1.0, -3.0, 1.0], (-INF, 1.0)),  # MOTA
    ],
)
def test_bounds_inside_the_range_where_the_t_interval_leaves_it(values, range_):
    x = np.asarray(values)
    n = x.size
    half = stats.t.ppf(0.975, n - 1) * x.std(ddof=1) / math.sqrt(n)
    assert x.mean() - half < range_[0] or x.mean() + half > range_[1]  # the t-interval leaves
    for seed in range(5):
        r = interval(values, range_, seed=seed)
        assert range_[0] <= r["low"] <= r["mean"] <= r["high"] <= range_[1]
        assert x.min() <= r["low"] and r["high"] <= x.max()


def test_one_outlier_among_zeros_has_lower_bound_zero():
    # [0] * 9 + [5]: a resample without the outlier has mean 0, with probability 0.9^10 = 0.349,
    # far above the lower BCa level; the upper bound is a multiple of 5 / 10 (k outliers drawn)
    r = interval([0.0] * 9 + [5.0], (0.0, INF), seed=0)
    assert r["low"] == 0.0
    assert 0.5 < r["high"] <= 5.0


def test_every_metric_has_a_range_containing_its_values():
    assert set(METRIC_RANGES) == set(RUN_METRICS) | set(MOT_METRICS)
    for lo, hi in METRIC_RANGES.values():
        assert lo < hi
    assert METRIC_RANGES["correct_association_rate"] == (0.0, 1.0)
    assert METRIC_RANGES["idf1"] == (0.0, 1.0)
    assert METRIC_RANGES["mota"] == (-INF, 1.0)
    assert difference_range((0.0, 1.0)) == (-1.0, 1.0)
    assert difference_range((0.0, INF)) == (-INF, INF)


def test_paired_differences_are_resampled_by_run():
    # b = a + 0.01 (+ tiny noise) run by run: the paired difference is tight around -0.01 while
    # the runs themselves spread widely; it equals the interval of the per-run differences
    rng = np.random.default_rng(3)
    a = rng.exponential(5.0, 30)
    b = a + 0.01 + rng.normal(0.0, 1e-4, 30)
    values = {"a": {"gospa": list(a)}, "b": {"gospa": list(b)}}
    out = summarize(values, ["a", "b"], ["gospa"], METRIC_RANGES, seed=9)
    d = out["differences"][0]["metrics"]["gospa"]
    direct = interval(a - b, difference_range(METRIC_RANGES["gospa"]), seed=9)
    assert d == direct
    assert -0.0101 < d["low"] < -0.01 < d["high"] < -0.0099
    sa = out["strategies"]["a"]["gospa"]
    assert sa == interval(a, METRIC_RANGES["gospa"], seed=9)
    assert sa["high"] - sa["low"] > 1.0


def test_rate_differences_stay_in_minus_one_one():
    # every run: a has rate 1, b rate 0 but one run: differences all 1 but one 0
    a = [1.0] * 10
    b = [0.0] * 9 + [1.0]
    values = {"a": {"correct_association_rate": a}, "b": {"correct_association_rate": b}}
    out = summarize(values, ["a", "b"], ["correct_association_rate"], METRIC_RANGES)
    d = out["differences"][0]["metrics"]["correct_association_rate"]
    assert d["mean"] == pytest.approx(0.9)
    assert -1.0 <= d["low"] <= d["high"] <= 1.0
    assert d["high"] == 1.0  # a resample without the one run has difference 1


def test_differences_pair_only_runs_defined_for_both():
    a = [1.0, np.nan, 3.0, 4.0]
    b = [0.5, 2.0, np.nan, 1.0]
    out = summarize({"a": {"m": a}, "b": {"m": b}}, ["a", "b"], ["m"], seed=1)
    d = out["differences"][0]["metrics"]["m"]
    assert d["n"] == 2 and d["mean"] == pytest.approx(((1.0 - 0.5) + (4.0 - 1.0)) / 2)
    assert (d["low"], d["high"]) == (0.5, 3.0)  # two runs: their two differences


def test_same_seed_same_interval_and_the_seed_matters():
    x = [0.3, 1.7, 0.2, 4.1, 0.9, 1.1, 0.05, 2.6, 0.4]
    assert interval(x, seed=11) == interval(x, seed=11)
    assert interval(x, seed=11) != interval(x, seed=12)


def test_bands_are_the_summary_interval_per_frame():
    rng = np.random.default_rng(4)
    v = rng.poisson(0.6, (25, 7)).astype(float)
    v[3, 2] = np.nan
    v[:, 5] = 0.0  # a frame with all zeros: zero-width band at 0
    mean, lo, hi = interval_bands(v, (0.0, INF), seed=8, resamples=3000)
    for j in range(v.shape[1]):
        r = interval(v[:, j], (0.0, INF), seed=8, resamples=3000)
        assert mean[j] == pytest.approx(r["mean"], rel=1e-12)
        assert (lo[j], hi[j]) == pytest.approx((r["low"], r["high"]), rel=1e-12)
    assert lo[5] == hi[5] == 0.0
    assert np.all(lo >= 0.0)


def test_many_columns_at_once_equal_one_at_a_time():
    rng = np.random.default_rng(5)
    v = rng.exponential(1.0, (15, 4))
    out = intervals(v, [(0.0, INF)] * 4, seed=2)
    for j in range(4):
        r = interval(v[:, j], (0.0, INF), seed=2)
        # the same resamples; only the matrix product's rounding may differ
        assert out["low"][j] == pytest.approx(r["low"], rel=1e-12)
        assert out["high"][j] == pytest.approx(r["high"], rel=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize(
    "name, draw, truth, range_",
    [
        ("Poisson(1) counts", lambda rng, s: rng.poisson(1.0, s), 1.0, (0.0, INF)),
        ("Binomial(30, 0.9) / 30 rates", lambda rng, s: rng.binomial(30, 0.9, s) / 30, 0.9, (0, 1)),
        ("exponential distances", lambda rng, s: rng.exponential(2.0, s), 2.0, (0.0, INF)),
    ],
)
def test_coverage_by_simulation(name, draw, truth, range_):
    # 2000 studies of 20 runs each, all intervals in one call; the coverage estimate has a
    # standard error of sqrt(0.95 * 0.05 / 2000) = 0.005
    rng = np.random.default_rng(20261216)
    v = draw(rng, (20, 2000)).astype(float)
    out = intervals(v, range_, seed=1)
    covered = np.mean((out["low"] <= truth) & (truth <= out["high"]))
    assert 0.93 <= covered <= 0.97, f"{name}: coverage {covered:.3f}"


def test_many_runs_use_the_t_interval_clipped_to_the_range():
    # above MAX_BOOTSTRAP_RUNS defined runs: mean +- t_{0.975, m-1} s / sqrt(m), clipped
    rng = np.random.default_rng(6)
    x = rng.exponential(3.0, MAX_BOOTSTRAP_RUNS + 500)
    m = x.size
    half = stats.t.ppf(0.975, m - 1) * x.std(ddof=1) / math.sqrt(m)
    r = interval(x, (0.0, INF))
    assert (r["low"], r["high"]) == pytest.approx((x.mean() - half, x.mean() + half), rel=1e-12)
    # one event in m runs: the t-interval's lower bound is negative, clipped to 0
    y = np.zeros(m)
    y[0] = 1.0
    r = interval(y, (0.0, INF))
    half = stats.t.ppf(0.975, m - 1) * y.std(ddof=1) / math.sqrt(m)
    assert r["low"] == 0.0 and r["high"] == pytest.approx(1.0 / m + half, rel=1e-12)
