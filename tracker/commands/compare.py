"""``tracker compare SCENARIO --strategies A,B --runs M --out DIR``: Monte-Carlo comparison of
association strategies on the same detections (see :mod:`tracker.experiments.compare`)."""

from __future__ import annotations

import argparse
import signal
import sys
from typing import Any

from tracker.commands.interrupts import interrupt_after_imports, restore
from tracker.commands.values import seed as seed_value
from tracker.commands.values import whole
from tracker.errors import InputError

#: Most runs of one comparison (one file per run; a million runs of a small scenario is about
#: a day on two cores).
MAX_RUNS = 1_000_000
#: Most local worker processes.
MAX_WORKERS = 256


_HANGUP = (signal.SIGHUP,) if hasattr(signal, "SIGHUP") else ()


class Interrupted(KeyboardInterrupt):
    """SIGTERM or SIGHUP to ``tracker compare``: handled as Ctrl-C is (the workers stop, the
    finished runs stay resumable), with the signal's exit status 128 + signum."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


def _seconds(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise InputError(f"expected a number of seconds, got {text!r}", "--dask-timeout") from None


def _with_interval(d: dict[str, Any], digits: int) -> str:
    """``mean [low, high]`` of a summary entry, ``mean`` where the interval is undefined."""
    text = f"{d['mean']:.{digits}f}"
    if d["low"] == d["low"]:  # not nan
        text += f" [{d['low']:.{digits}f}, {d['high']:.{digits}f}]"
    return text


def _note(text: str) -> None:
    """A file found wrong and mended (a run of another study, computed again), on stderr."""
    print(f"tracker: note: {text}", file=sys.stderr, flush=True)


def run(args: argparse.Namespace) -> int:
    """``tracker compare``: check the arguments, run (or resume) the study and print its summary;
    the exit status (2 for bad input, 128 + signal number when interrupted)."""
    from tracker.experiments.compare import compare

    runs = whole(args.runs, "--runs", 1, MAX_RUNS)
    if runs is None:
        raise InputError("the number of runs is required", "--runs")
    seed = seed_value(args.seed)
    workers = whole(args.workers, "--workers", 1, MAX_WORKERS)
    if args.dask and workers is not None:
        raise InputError("give --workers (local processes) or --dask (a cluster), not both")
    previous = interrupt_after_imports((signal.SIGTERM, *_HANGUP), Interrupted)
    try:
        outcome = compare(
            args.scenario,
            args.strategies,
            runs,
            args.out,
            seed=seed,
            workers=workers or 1,
            dask=args.dask,
            dask_timeout=_seconds(args.dask_timeout),
            resume=args.resume,
            force=args.force,
            mot=args.mot,
            plots=args.plots,
            plots_for=args.plots_for,
            quiet=args.quiet,
            on_notice=_note,
        )
    except KeyboardInterrupt as exc:
        name = signal.Signals(exc.signum).name if isinstance(exc, Interrupted) else "SIGINT"
        print(
            f"tracker: interrupted ({name}); finished runs are kept in {args.out}/runs,"
            " run again with --resume to continue",
            file=sys.stderr,
        )
        return 128 + (exc.signum if isinstance(exc, Interrupted) else signal.SIGINT)
    finally:
        restore(previous)
    if not args.quiet:
        s = outcome.settings
        print(
            f"compared {', '.join(s.strategies)} on {args.scenario}: {s.runs} runs"
            f" ({outcome.resumed_runs} resumed, {outcome.computed_runs} computed)"
        )
        for name in s.strategies:
            g = outcome.summary["strategies"][name]["gospa"]
            car = outcome.summary["strategies"][name]["correct_association_rate"]
            print(
                f"  {name}: mean GOSPA {_with_interval(g, 3)} m,"
                f" correct association rate {_with_interval(car, 4)}"
            )
        if s.runs > 1:
            print("  [95 % bootstrap intervals over runs, inside each metric's range]")
        print(f"  wrote {args.out}/metrics.csv, runs.csv, summary.json, summary.md", end="")
        print(f", {len(outcome.plots)} plots in {args.out}/plots" if outcome.plots else "")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``compare`` sub-command to the parser."""
    p = sub.add_parser(
        "compare",
        help="compare association strategies over Monte-Carlo runs on the same detections",
        description=(
            "Simulate SCENARIO once per run (seeded from --seed and the run index), track the"
            " frames with every strategy, and write per-frame metrics (metrics.csv), per-run"
            " values (runs.csv), means with 95 % intervals (bootstrap, inside each metric's range)"
            " and paired differences"
            " (summary.json, summary.md) and plots into --out."
        ),
    )
    p.add_argument("scenario", help="scenario YAML file")
    p.add_argument(
        "--strategies",
        required=True,
        help=(
            "comma-separated strategy names, or variants NAME:KEY=VALUE,... with options, e.g."
            " gnn-maha,gnn-assoll,gnn-assoll:log_det=false,mht (an item KEY=VALUE continues"
            " the options of the variant before it)"
        ),
    )
    p.add_argument("--runs", required=True, help="number of Monte-Carlo runs")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--seed", help="comparison seed (default: the file's)")
    p.add_argument("--workers", help="local worker processes (default 1: this process)")
    p.add_argument("--dask", metavar="ADDRESS", help="run on the Dask scheduler at ADDRESS")
    p.add_argument(
        "--dask-timeout",
        default="30",
        metavar="SECONDS",
        help="how long to wait for the Dask scheduler (default 30)",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="continue an interrupted comparison in --out, or add runs to it (a larger --runs)",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="replace a previous comparison in --out (its own files; others are left alone)",
    )
    p.add_argument("--mot", action="store_true", help="also MOTA, MOTP and IDF1 (needs motmetrics)")
    p.add_argument(
        "--plots",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="write PNG plots (default: when matplotlib is installed)",
    )
    p.add_argument(
        "--plots-for",
        metavar="LABELS",
        help="draw only these strategies (comma-separated labels of --strategies) in the plots",
    )
    p.add_argument("--quiet", action="store_true", help="no progress and no report")
    p.set_defaults(func=run)
