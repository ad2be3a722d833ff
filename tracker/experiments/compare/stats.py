"""Means over runs with 95 % bootstrap intervals inside each metric's range, and paired
differences between strategies.

Each run contributes one value per (strategy, metric) (its run value); a metric's summary is the
mean over the m runs where the value is defined (not nan) and an interval for it:

**Expanded BCa bootstrap.** The m defined values are resampled with replacement ``B`` times
(:data:`RESAMPLES`; the index matrix is drawn from a numpy Generator seeded by the study's seed
and m, :func:`resample_counts`) and the interval is read off the sorted resample means at the
bias-corrected and accelerated (BCa) levels of Efron (1987),

    alpha_lo,hi = Phi(z0 + (z0 -+ z) / (1 - a (z0 -+ z))),

with ``z0 = Phi^-1(share of resample means below the mean, ties counting half)`` and the
jackknife acceleration of the mean, ``a = sum(d^3) / (6 (sum(d^2))^(3/2))``, ``d = x - mean``.
For small m the nominal ``z = Phi^-1(0.975)`` is replaced by ``sqrt(m / (m - 1)) t_{0.975, m-1}``,
the "expanded" levels of Hesterberg (2015, The American Statistician 69(4), "What teachers
should know about the bootstrap"), which undo the plug-in variance's narrowness (divisor m) and
the normal quantile's; for m = 100 it is 1.994 instead of 1.960. Quantiles interpolate linearly
between order statistics (numpy's default).

Every resample mean lies between the smallest and the largest value, so the interval stays in
the metric's range by construction (a rate in [0, 1], a count or a distance >= 0, MOTA <= 1); the
bounds are also clipped to the declared range (:data:`~tracker.experiments.compare.metrics.
METRIC_RANGES`) against rounding. Degenerate cases: no defined run, nan everywhere; one run, the
mean with a nan interval (undefined); all values equal (all zeros too), the zero-width interval
[mean, mean].

A difference between strategies A and B is paired by run: the per-run ``A - B`` over the runs
where both are defined, resampled by run (so both strategies of a resampled run move together),
in the range ``[lo - hi, hi - lo]`` of the metric's range ``[lo, hi]``.

Above :data:`MAX_BOOTSTRAP_RUNS` defined runs the mean's sampling distribution is normal to a
good approximation and the bootstrap's cost (``B`` times m) is not worth paying: the interval is
the t-interval ``mean +- t_{0.975, m-1} s / sqrt(m)`` clipped to the range.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.special import ndtr, ndtri, stdtrit

LEVEL = 0.95
#: Bootstrap resamples of a summary (summary.json, summary.md).
RESAMPLES = 10_000
#: Bootstrap resamples of a plot's per-frame bands.
BAND_RESAMPLES = 2_000
#: Above this many defined runs the interval is the t-interval, clipped to the range.
MAX_BOOTSTRAP_RUNS = 1_000
#: The bootstrap's stream: its Generator is ``SeedSequence(seed, spawn_key=(BOOTSTRAP_STREAM,
#: m))``, apart from every run's ``SeedSequence(seed, spawn_key=(run,))``.
BOOTSTRAP_STREAM = 0xB007
#: Resample-matrix entries computed at once (memory bound of the resample means).
_CHUNK = 4_000_000

INTERVAL_DESCRIPTION = (
    "95 % BCa bootstrap interval with expanded levels (Hesterberg 2015) over per-run values,"
    f" {RESAMPLES} resamples of the runs, seeded by the study seed; t-interval above"
    f" {MAX_BOOTSTRAP_RUNS} runs; inside each metric's range; differences paired by run"
)

Range = tuple[float, float]


def expanded_z(m: int, level: float = LEVEL) -> float:
    """``sqrt(m / (m - 1)) t_{(1 + level) / 2, m - 1}``: the expanded normal quantile (m >= 2)."""
    return float(np.sqrt(m / (m - 1)) * stdtrit(m - 1, 0.5 + level / 2))


def resample_counts(m: int, resamples: int, seed: int) -> np.ndarray:
    """``(resamples, m)`` counts: how often each of m values is drawn in each resample.

    Row b counts the indices ``rng.integers(0, m, size=(resamples, m))[b]`` of the Generator
    ``default_rng(SeedSequence(seed, spawn_key=(BOOTSTRAP_STREAM, m)))``.
    """
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(BOOTSTRAP_STREAM, m)))
    idx = rng.integers(0, m, size=(resamples, m))
    counts = np.empty((resamples, m))
    step = max(1, _CHUNK // m)
    for i in range(0, resamples, step):  # row blocks: bounded temporary memory
        rows = idx[i : i + step]
        flat = (np.arange(rows.shape[0])[:, None] * m + rows).reshape(-1)
        counts[i : i + step] = np.bincount(flat, minlength=rows.size).reshape(rows.shape)
    return counts


def _quantiles(sorted_boot: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Per column j the ``q[j]`` quantile of ``sorted_boot[:, j]`` (linear interpolation)."""
    b = sorted_boot.shape[0]
    pos = np.clip(q, 0.0, 1.0) * (b - 1)
    i0 = np.floor(pos).astype(np.int64)
    i1 = np.minimum(i0 + 1, b - 1)
    frac = pos - i0
    lo = np.take_along_axis(sorted_boot, i0[None, :], 0)[0]
    hi = np.take_along_axis(sorted_boot, i1[None, :], 0)[0]
    return lo + frac * (hi - lo)


def bca_bounds(boot: np.ndarray, x: np.ndarray, z: float) -> tuple[np.ndarray, np.ndarray]:
    """BCa bounds per column of the resample means ``boot`` (B, k) of the samples ``x`` (m, k)
    at the normal quantile ``z`` (see the module docstring)."""
    mean = x.mean(axis=0)
    d = x - mean
    s2 = (d * d).sum(axis=0)
    s3 = (d * d * d).sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        a = np.where(s2 > 0, s3 / (6.0 * s2**1.5), 0.0)
    b = boot.shape[0]
    tol = 1e-12 * np.maximum(np.abs(mean), np.sqrt(s2 / x.shape[0]))
    below = (boot < mean - tol).sum(axis=0)
    ties = (np.abs(boot - mean) <= tol).sum(axis=0)
    p0 = np.clip((below + 0.5 * ties) / b, 0.5 / b, 1.0 - 0.5 / b)
    z0 = ndtri(p0)
    levels = []
    for zq in (-z, z):
        num = z0 + zq
        den = 1.0 - a * num
        with np.errstate(invalid="ignore", divide="ignore"):
            inner = np.where(den > 0, z0 + num / den, np.where(num > 0, np.inf, -np.inf))
        levels.append(ndtr(inner))
    srt = np.sort(boot, axis=0)
    return _quantiles(srt, levels[0]), _quantiles(srt, levels[1])


def intervals(
    values: ArrayLike,
    ranges: list[Range] | Range = (-np.inf, np.inf),
    *,
    level: float = LEVEL,
    seed: int = 0,
    resamples: int = RESAMPLES,
) -> dict[str, np.ndarray]:
    """Mean and interval of every column of ``values`` (runs, k) over its defined runs.

    ``ranges``: one ``(lo, hi)`` for every column, or a list of k. Returns ``{"mean", "low",
    "high", "n"}``, arrays of shape (k,); see the module docstring for the method.
    """
    v = np.asarray(values, float)
    if v.ndim == 1:
        v = v[:, None]
    n_runs, k = v.shape
    if n_runs == 0:
        nan = np.full(k, np.nan)
        return {"mean": nan, "low": nan.copy(), "high": nan.copy(), "n": np.zeros(k, np.int64)}
    r = np.broadcast_to(np.asarray(ranges, float).reshape(-1, 2), (k, 2))
    ok = np.isfinite(v)
    count = ok.sum(axis=0)
    mean = np.full(k, np.nan)
    low = np.full(k, np.nan)
    high = np.full(k, np.nan)
    masks, group = np.unique(ok.T, axis=0, return_inverse=True)
    group = np.asarray(group).reshape(-1)
    counts_cache: dict[int, np.ndarray] = {}
    for g, mask in enumerate(masks):
        cols = np.flatnonzero(group == g)
        m = int(mask.sum())
        if m == 0:
            continue
        x = v[mask][:, cols]
        mean[cols] = x.mean(axis=0)
        if m < 2:
            continue
        flat = np.ptp(x, axis=0) == 0
        lo, hi = np.array(mean[cols]), np.array(mean[cols])
        vary = np.flatnonzero(~flat)
        if vary.size:
            xv = x[:, vary]
            if m > MAX_BOOTSTRAP_RUNS:
                t = stdtrit(m - 1, 0.5 + level / 2)
                half = t * xv.std(axis=0, ddof=1) / np.sqrt(m)
                lo[vary] = mean[cols][vary] - half
                hi[vary] = mean[cols][vary] + half
            else:
                if m not in counts_cache:
                    counts_cache[m] = resample_counts(m, resamples, seed)
                w = counts_cache[m]
                step = max(1, _CHUNK // max(m, xv.shape[1]))
                boot = np.concatenate(
                    [w[i : i + step] @ xv for i in range(0, resamples, step)], axis=0
                )
                boot /= m
                lo[vary], hi[vary] = bca_bounds(boot, xv, expanded_z(m, level))
        low[cols] = np.clip(lo, r[cols, 0], r[cols, 1])
        high[cols] = np.clip(hi, r[cols, 0], r[cols, 1])
    return {"mean": mean, "low": low, "high": high, "n": count}


def interval(
    values: ArrayLike,
    range_: Range = (-np.inf, np.inf),
    *,
    level: float = LEVEL,
    seed: int = 0,
    resamples: int = RESAMPLES,
) -> dict[str, Any]:
    """``{"mean", "low", "high", "n"}`` of one metric's run values (nan where undefined)."""
    out = intervals(
        np.asarray(values, float).reshape(-1, 1),
        range_,
        level=level,
        seed=seed,
        resamples=resamples,
    )
    return {
        "mean": float(out["mean"][0]),
        "low": float(out["low"][0]),
        "high": float(out["high"][0]),
        "n": int(out["n"][0]),
    }


def difference_range(range_: Range) -> Range:
    """The range of ``A - B`` for A and B in ``range_ = (lo, hi)``: ``(lo - hi, hi - lo)``."""
    lo, hi = range_
    return (lo - hi, hi - lo)


def interval_bands(
    values: ArrayLike,
    range_: Range = (-np.inf, np.inf),
    *,
    level: float = LEVEL,
    seed: int = 0,
    resamples: int = BAND_RESAMPLES,
):
    """Mean and interval over axis 0 of ``values`` (runs, frames), per frame, nan-aware.

    The same interval as the summaries' (:func:`intervals`) with ``resamples`` resamples;
    returns ``(mean, low, high)``, each of shape (frames,).
    """
    out = intervals(values, range_, level=level, seed=seed, resamples=resamples)
    return out["mean"], out["low"], out["high"]


def summarize(
    values: dict[str, dict[str, list[float]]],
    strategies: list[str],
    metrics: list[str],
    ranges: dict[str, Range] | None = None,
    *,
    seed: int = 0,
    resamples: int = RESAMPLES,
) -> dict[str, Any]:
    """Per strategy and metric the interval; per pair of strategies the paired difference.

    ``values[strategy][metric]`` lists the run values in run order; ``ranges[metric]`` is the
    metric's range (unbounded where not given). Pairs are (A, B) with A before B in
    ``strategies``; the difference is A - B, run by run.
    """
    ranges = ranges or {}
    unbounded: Range = (-np.inf, np.inf)
    cols, col_ranges = [], []
    for s in strategies:
        for m in metrics:
            cols.append(np.asarray(values[s][m], float))
            col_ranges.append(ranges.get(m, unbounded))
    pairs = [(a, b) for i, a in enumerate(strategies) for b in strategies[i + 1 :]]
    for a, b in pairs:
        for m in metrics:
            cols.append(np.asarray(values[a][m], float) - np.asarray(values[b][m], float))
            col_ranges.append(difference_range(ranges.get(m, unbounded)))
    if not cols:
        return {"strategies": {s: {} for s in strategies}, "differences": []}
    out = intervals(np.stack(cols, axis=1), col_ranges, seed=seed, resamples=resamples)

    def entry(j: int) -> dict[str, Any]:
        return {
            "mean": float(out["mean"][j]),
            "low": float(out["low"][j]),
            "high": float(out["high"][j]),
            "n": int(out["n"][j]),
        }

    per: dict[str, dict[str, Any]] = {}
    j = 0
    for s in strategies:
        per[s] = {}
        for m in metrics:
            per[s][m] = entry(j)
            j += 1
    diffs = []
    for a, b in pairs:
        d = {}
        for m in metrics:
            d[m] = entry(j)
            j += 1
        diffs.append({"a": a, "b": b, "metrics": d})
    return {"strategies": per, "differences": diffs}
