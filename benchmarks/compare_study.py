"""The strategy study of docs/comparison.md: ``tracker compare`` on the scenario library.

    python benchmarks/compare_study.py --runs 100 --workers 2 --seed 2026

For every scenario of the study (crossing, closely_spaced, closely_spaced_mixed_r,
heterogeneous_sensors, heavy_clutter, births_deaths) it runs

    tracker compare scenarios/NAME.yaml --runs 100 --seed 2026 --mot \\
        --strategies gnn-maha,gnn-assoll,mht,jpda,gnn-assoll:log_det=false,\\
                     gnn-assoll:dim_term=false,gnn-assoll:reacquire=false \\
        --out build/comparison/NAME

(the three last are gnn-assoll without ln|S|, without n ln 2pi and without re-acquisition,
docs/lifecycle.md), keeps the full outputs in
``--work/<scenario>`` (an interrupted study continues where it stopped), copies ``summary.md``
and the main plots to ``docs/figures/comparison/<scenario>/`` and writes
``docs/figures/comparison/tables.md``: per scenario the main metrics (mean [95 % interval])
and the paired differences that the study discusses. A scenario whose comparison fails is
reported and skipped; the others go on. The same command with the same seed gives the same
figures, for any worker count.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import sys
from pathlib import Path

from tracker.errors import TrackerError
from tracker.experiments.compare import compare
from tracker.io import atomic_write_text

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = (
    "crossing",
    "closely_spaced",
    "closely_spaced_mixed_r",
    "heterogeneous_sensors",
    "heavy_clutter",
    "births_deaths",
)
NO_LOGDET = "gnn-assoll:log_det=false"
NO_DIM = "gnn-assoll:dim_term=false"
NO_REACQ = "gnn-assoll:reacquire=false"
STRATEGIES = ("gnn-maha", "gnn-assoll", "mht", "jpda", NO_LOGDET, NO_DIM, NO_REACQ)
FIGURES = ("gospa", "correct_association_rate", "false_tracks", "missed_targets", "id_switches")
#: Columns of the tables: run metric -> (header, digits after the point).
TABLE = {
    "gospa": ("GOSPA [m]", 2),
    "correct_association_rate": ("CAR", 4),
    "false_tracks": ("false tracks", 3),
    "duplicate_tracks": ("duplicates", 3),
    "missed_targets": ("missed", 3),
    "id_switches": ("ID sw./run", 2),
    "time_to_confirm": ("confirm [s]", 2),
    "mota": ("MOTA", 3),
    "idf1": ("IDF1", 3),
}
#: Paired differences of the tables (A - B).
PAIRS = (
    ("mht", "gnn-assoll"),
    ("jpda", "gnn-assoll"),
    ("gnn-assoll", "gnn-maha"),
    ("gnn-assoll", NO_LOGDET),
    ("gnn-assoll", NO_DIM),
    (NO_LOGDET, "gnn-maha"),
    ("gnn-assoll", NO_REACQ),
)


def _cell(d: dict, digits: int) -> str:
    mean, low, high = d["mean"], d["low"], d["high"]
    if mean is None or not math.isfinite(mean):
        return "n/a"
    if low is None:
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"


def _diff_cell(d: dict, digits: int) -> str:
    if d["mean"] is None:
        return "n/a"
    if d["low"] is None:
        return f"{d['mean']:+.{digits}f}"
    mark = "" if d["low"] <= 0.0 <= d["high"] else " *"
    return f"{d['mean']:+.{digits}f} [{d['low']:+.{digits}f}, {d['high']:+.{digits}f}]{mark}"


def tables(summary: dict, scenario: str) -> str:
    """Markdown: the strategies' main metrics, then the paired differences of :data:`PAIRS`."""
    names = summary["strategies_compared"]
    cols = [m for m in TABLE if m in summary["metrics"]]
    out = [f"**{scenario}** ({summary['runs']} runs, seed {summary['seed']})", ""]
    out.append("| strategy | " + " | ".join(TABLE[m][0] for m in cols) + " |")
    out.append("|---|" + "---|" * len(cols))
    for s in names:
        row = [_cell(summary["strategies"][s][m], TABLE[m][1]) for m in cols]
        out.append(f"| {s} | " + " | ".join(row) + " |")
    diffs = {(d["a"], d["b"]): (d["metrics"], 1) for d in summary["differences"]}
    diffs.update({(d["b"], d["a"]): (d["metrics"], -1) for d in summary["differences"]})
    out += ["", "| paired difference | " + " | ".join(TABLE[m][0] for m in cols) + " |"]
    out.append("|---|" + "---|" * len(cols))
    for a, b in PAIRS:
        if (a, b) not in diffs:
            continue
        metrics, sign = diffs[(a, b)]
        row = []
        for m in cols:
            d = metrics[m]
            if d["mean"] is not None and sign < 0:
                lo, hi = d["low"], d["high"]
                d = {
                    "mean": -d["mean"],
                    "low": None if hi is None else -hi,
                    "high": None if lo is None else -lo,
                }
            row.append(_diff_cell(d, TABLE[m][1]))
        out.append(f"| {a} - {b} | " + " | ".join(row) + " |")
    return "\n".join(out) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--work", default=str(ROOT / "build" / "comparison"))
    ap.add_argument("--figures", default=str(ROOT / "docs" / "figures" / "comparison"))
    ap.add_argument("--scenarios", help="comma-separated subset of the study's scenarios")
    args = ap.parse_args()
    wanted = args.scenarios.split(",") if args.scenarios else SCENARIOS
    status = 0
    parts = [
        "Tables of `python benchmarks/compare_study.py"
        f" --runs {args.runs} --workers {args.workers} --seed {args.seed}`: mean [95 % interval]"
        " over runs, the expanded BCa bootstrap interval of `tracker compare` (inside each"
        " metric's range); paired differences (by run) likewise, * where the interval"
        " excludes 0.",
        "",
    ]
    for sc in wanted:
        path = ROOT / "scenarios" / f"{sc}.yaml"
        work = Path(args.work) / sc
        try:
            res = compare(
                path,
                list(STRATEGIES),
                args.runs,
                work,
                seed=args.seed,
                workers=args.workers,
                resume=(work / "settings.json").exists(),
                mot=True,
                plots=True,
            )
        except (TrackerError, Exception) as exc:  # report and go on with the other scenarios
            print(f"{sc}: comparison failed: {type(exc).__name__}: {exc}", file=sys.stderr)
            status = 1
            continue
        fig = Path(args.figures) / sc
        if fig.exists():
            shutil.rmtree(fig)
        fig.mkdir(parents=True)
        shutil.copyfile(work / "summary.md", fig / "summary.md")
        for name in FIGURES:
            shutil.copyfile(work / "plots" / f"{name}.png", fig / f"{name}.png")
        summary = json.loads((work / "summary.json").read_text(encoding="utf-8"))
        parts.append(tables(summary, sc))
        print(f"{sc}: {res.settings.runs} runs ({res.resumed_runs} resumed); figures in {fig}")
    atomic_write_text(Path(args.figures) / "tables.md", "\n".join(parts))
    return status


if __name__ == "__main__":
    sys.exit(main())
