"""summary.json and summary.md of a comparison.

Each metric's entry is its mean over the runs with the 95 % interval of
:mod:`~tracker.experiments.compare.stats` (expanded BCa bootstrap over the runs, seeded by the
study's seed, inside the metric's range); ``interval`` names the method, ``interval_method``
gives its settings and ``ranges`` each metric's range (``null`` for an unbounded side).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from tracker.experiments.compare.metrics import METRIC_RANGES, MOT_METRICS, RUN_METRICS
from tracker.experiments.compare.stats import (
    BOOTSTRAP_STREAM,
    INTERVAL_DESCRIPTION,
    LEVEL,
    MAX_BOOTSTRAP_RUNS,
    RESAMPLES,
    summarize,
)
from tracker.experiments.compare.store import CompareSettings
from tracker.io import atomic_open_all


def _clean(x: Any) -> Any:
    """nan / inf -> None, so that summary.json is standard JSON."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_clean(v) for v in x]
    return x


#: Significant digits of the largest mean of a metric in summary.md (:func:`metric_decimals`).
SIGNIFICANT = 3
#: The most decimals summary.md gives any metric.
MAX_DECIMALS = 6


def metric_decimals(means: list[float]) -> int:
    """The decimals of one metric in summary.md: enough for :data:`SIGNIFICANT` digits of the
    largest |mean| among the strategies (at most :data:`MAX_DECIMALS`), the same for every
    strategy's mean and interval and for the paired differences, so that a column reads at
    one precision (12.70 [11.81, 13.64], 0.119 [0.068, 0.203])."""
    finite = [abs(m) for m in means if math.isfinite(m) and m != 0.0]
    if not finite:
        return 0
    top = max(finite)
    return max(0, min(MAX_DECIMALS, SIGNIFICANT - 1 - math.floor(math.log10(top))))


def _fmt(x: float, decimals: int) -> str:
    if not math.isfinite(x):
        return "n/a"
    return f"{x:.{decimals}f}"


def _interval(d: dict[str, Any], decimals: int, mark: bool = False) -> str:
    """A mean with its interval; with ``mark``, " *" when the interval excludes 0."""
    if not math.isfinite(d["low"]):
        return _fmt(d["mean"], decimals)
    text = f"{_fmt(d['mean'], decimals)} [{_fmt(d['low'], decimals)}, {_fmt(d['high'], decimals)}]"
    if mark and (d["low"] > 0.0 or d["high"] < 0.0):
        text += " *"
    return text


def build_summary(settings: CompareSettings, results: list[dict[str, Any]]) -> dict[str, Any]:
    """The summary of the run values of every finished run (``results`` in run order)."""
    metrics = settings.run_metrics
    values = {
        s: {m: [float(r["strategies"][s]["values"][m]) for r in results] for m in metrics}
        for s in settings.strategies
    }
    out = summarize(values, list(settings.strategies), metrics, METRIC_RANGES, seed=settings.seed)
    described = {**RUN_METRICS, **MOT_METRICS}
    return {
        "scenario": settings.scenario,
        "runs": len(results),
        "seed": settings.seed,
        "strategies_compared": list(settings.strategies),
        "interval": INTERVAL_DESCRIPTION,
        "interval_method": {
            "name": "bca-expanded",
            "level": LEVEL,
            "resamples": RESAMPLES,
            "generator": (
                f"numpy default_rng(SeedSequence({settings.seed},"
                f" spawn_key=({BOOTSTRAP_STREAM}, m))), m = defined runs"
            ),
            "t_interval_above_runs": MAX_BOOTSTRAP_RUNS,
        },
        "metrics": {m: described[m][1] for m in metrics},
        "ranges": {m: list(METRIC_RANGES[m]) for m in metrics},
        **out,
    }


def summary_markdown(summary: dict[str, Any]) -> str:
    """summary.md: per strategy and metric the mean with its 95 % interval, and the paired
    differences between strategies, as markdown tables; one precision per metric
    (:func:`metric_decimals`), and a difference whose interval excludes 0 marked *."""
    names = summary["strategies_compared"]
    metrics = list(summary["metrics"])
    decimals = {
        m: metric_decimals([float(summary["strategies"][s][m]["mean"]) for s in names])
        for m in metrics
    }
    lines = [
        f"# Comparison on {Path(summary['scenario']).name}",
        "",
        f"{summary['runs']} runs, seed {summary['seed']}; {summary['interval']}.",
        "",
        "| metric | " + " | ".join(names) + " |",
        "|---|" + "---|" * len(names),
    ]
    for m in metrics:
        cells = [_interval(summary["strategies"][s][m], decimals[m]) for s in names]
        lines.append(f"| {summary['metrics'][m]} | " + " | ".join(cells) + " |")
    if summary["differences"]:
        pairs = [f"{d['a']} - {d['b']}" for d in summary["differences"]]
        lines += ["", "Paired differences (by run; * the interval excludes 0):", ""]
        lines += ["| metric | " + " | ".join(pairs) + " |", "|---|" + "---|" * len(pairs)]
        for m in metrics:
            cells = [
                _interval(d["metrics"][m], decimals[m], mark=True) for d in summary["differences"]
            ]
            lines.append(f"| {summary['metrics'][m]} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_summary(out: Path, settings: CompareSettings, results: list[dict[str, Any]]) -> dict:
    """Write ``summary.json`` and ``summary.md`` atomically, as a set; return the summary."""
    summary = build_summary(settings, results)
    with atomic_open_all(out / "summary.json", out / "summary.md") as (f_json, f_md):
        f_json.write(json.dumps(_clean(summary), indent=2) + "\n")
        f_md.write(summary_markdown(summary))
    return summary
