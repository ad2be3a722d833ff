"""Means with 95 % t-intervals over runs, and paired differences between strategies.

Each run contributes one value per (strategy, metric) (its run value); the interval is
``mean +- t_{0.975, n-1} s / sqrt(n)`` over the n runs where the value is defined (not nan).
A difference between strategies A and B is paired by run: the interval of the per-run
``A - B`` over the runs where both are defined. With one run the interval is undefined (nan).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats


def t_interval(values: ArrayLike, level: float = 0.95) -> dict[str, Any]:
    """``{"mean", "low", "high", "n"}`` of the finite values (nan where undefined)."""
    v = np.asarray(values, float).reshape(-1)
    v = v[np.isfinite(v)]
    n = int(v.size)
    if n == 0:
        return {"mean": float("nan"), "low": float("nan"), "high": float("nan"), "n": 0}
    mean = float(np.mean(v))
    if n < 2:
        return {"mean": mean, "low": float("nan"), "high": float("nan"), "n": n}
    half = float(stats.t.ppf(0.5 + level / 2, n - 1) * np.std(v, ddof=1) / np.sqrt(n))
    return {"mean": mean, "low": mean - half, "high": mean + half, "n": n}


def interval_bands(values: ArrayLike, level: float = 0.95):
    """Mean and t-interval over axis 0 of ``values`` (runs, frames), nan-aware, vectorised.

    Returns ``(mean, low, high)``, each of shape (frames,).
    """
    v = np.asarray(values, float)
    ok = np.isfinite(v)
    n = ok.sum(axis=0)
    s = np.where(ok, v, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = s.sum(axis=0) / n
        dev = np.where(ok, v - mean, 0.0)
        sd = np.sqrt((dev * dev).sum(axis=0) / (n - 1))
        t = stats.t.ppf(0.5 + level / 2, np.maximum(n - 1, 1))
        half = np.where(n >= 2, t * sd / np.sqrt(n), np.nan)
    mean = np.where(n >= 1, mean, np.nan)
    return mean, mean - half, mean + half


def summarize(
    values: dict[str, dict[str, list[float]]], strategies: list[str], metrics: list[str]
) -> dict[str, Any]:
    """Per strategy and metric the t-interval; per pair of strategies the paired difference.

    ``values[strategy][metric]`` lists the run values in run order. Pairs are (A, B) with A
    before B in ``strategies``; the difference is A - B.
    """
    per = {s: {m: t_interval(values[s][m]) for m in metrics} for s in strategies}
    diffs = []
    for i, a in enumerate(strategies):
        for b in strategies[i + 1 :]:
            d = {
                m: t_interval(np.asarray(values[a][m], float) - np.asarray(values[b][m], float))
                for m in metrics
            }
            diffs.append({"a": a, "b": b, "metrics": d})
    return {"strategies": per, "differences": diffs}
