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


def _fmt(x: float) -> str:
    if not math.isfinite(x):
        return "n/a"
    return f"{x:.4g}"


def _interval(d: dict[str, Any]) -> str:
    if not math.isfinite(d["low"]):
        return _fmt(d["mean"])
    return f"{_fmt(d['mean'])} [{_fmt(d['low'])}, {_fmt(d['high'])}]"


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
    differences between strategies, as markdown tables."""
    names = summary["strategies_compared"]
    metrics = list(summary["metrics"])
    lines = [
        f"# Comparison on {Path(summary['scenario']).name}",
        "",
        f"{summary['runs']} runs, seed {summary['seed']}; {summary['interval']}.",
        "",
        "| metric | " + " | ".join(names) + " |",
        "|---|" + "---|" * len(names),
    ]
    for m in metrics:
        cells = [_interval(summary["strategies"][s][m]) for s in names]
        lines.append(f"| {summary['metrics'][m]} | " + " | ".join(cells) + " |")
    if summary["differences"]:
        pairs = [f"{d['a']} - {d['b']}" for d in summary["differences"]]
        lines += ["", "Paired differences (by run):", ""]
        lines += ["| metric | " + " | ".join(pairs) + " |", "|---|" + "---|" * len(pairs)]
        for m in metrics:
            cells = [_interval(d["metrics"][m]) for d in summary["differences"]]
            lines.append(f"| {summary['metrics'][m]} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_summary(out: Path, settings: CompareSettings, results: list[dict[str, Any]]) -> dict:
    """Write ``summary.json`` and ``summary.md`` atomically, as a set; return the summary."""
    summary = build_summary(settings, results)
    with atomic_open_all(out / "summary.json", out / "summary.md") as (f_json, f_md):
        f_json.write(json.dumps(_clean(summary), indent=2) + "\n")
        f_md.write(summary_markdown(summary))
    return summary
