"""Throughput of ``tracker compare``: Monte-Carlo runs per minute on a scenario, per strategy.

    python benchmarks/bench_compare.py --runs 20 --workers 1 2

For each strategy (default: every registered one of gnn-maha, gnn-assoll, mht) and each worker
count, times one ``compare`` of ``--runs`` runs (simulation, tracking and every metric, without
plots; ``--mot`` adds motmetrics) into a temporary directory and prints runs per minute.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from common import write_json

from tracker.experiments.compare import compare
from tracker.strategies import strategy_names

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "crossing.yaml"))
    ap.add_argument("--strategies", help="comma-separated (default: the registered study ones)")
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--workers", type=int, nargs="+", default=[1])
    ap.add_argument("--mot", action="store_true", help="include MOTA/MOTP/IDF1 (motmetrics)")
    ap.add_argument("--json", help="save the figures to this file")
    args = ap.parse_args()
    names = (
        args.strategies.split(",")
        if args.strategies
        else [s for s in ("gnn-maha", "gnn-assoll", "mht") if s in strategy_names()]
    )
    figures = []
    print(f"{Path(args.scenario).name}, {args.runs} runs per measurement" + (" (+ MOT)" * args.mot))
    print(f"{'strategy':<12} {'workers':>7} {'seconds':>8} {'runs/min':>9}")
    for name in names:
        for w in args.workers:
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.perf_counter()
                compare(
                    args.scenario,
                    [name],
                    args.runs,
                    Path(tmp) / "out",
                    workers=w,
                    mot=args.mot,
                    plots=False,
                    quiet=True,
                )
                dt = time.perf_counter() - t0
            rpm = 60.0 * args.runs / dt
            figures.append({"strategy": name, "workers": w, "seconds": dt, "runs_per_minute": rpm})
            print(f"{name:<12} {w:>7} {dt:>8.2f} {rpm:>9.1f}")
    write_json(args.json, {"scenario": args.scenario, "runs": args.runs, "figures": figures})


if __name__ == "__main__":
    main()
