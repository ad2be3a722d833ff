"""``tracker paper``: reproduce the paper's four result tables (:mod:`tracker.experiments.paper`).

Bad options raise :class:`tracker.errors.InputError` naming the flag (the CLI prints it as one
line and exits with status 2); the experiment's own errors name its parameters, which
:func:`run` maps to the flags.

Examples::

    tracker paper                                   # paper scale: 10 batches x 10,000, all CPUs
    tracker paper --batches 2 --scenarios-per-batch 2000 --workers 2 --json out.json
    tracker paper --plots docs/figures --batches 2 --scenarios-per-batch 500
    tracker paper --breakdown --mixed-reading both  # which assignments go wrong, both readings
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Callable
from typing import TypeVar

from tracker.errors import InputError
from tracker.experiments.paper.settings import PaperSettings
from tracker.io import atomic_write_text

#: The solvers of :mod:`tracker.association.batch_assignment` (its SOLVERS; that module, with
#: numba, is imported when the command runs, not when ``tracker --help`` builds the parser).
SOLVERS = ("auto", "jv", "scipy")

_DEFAULTS = PaperSettings()

#: Parameter of the experiment -> the option that sets it.
FLAGS = {
    "batches": "--batches",
    "scenarios_per_batch": "--scenarios-per-batch",
    "seed": "--seed",
    "n_tracks": "--n-tracks",
    "dt": "--dt",
    "r_var": "--r-var",
    "v_var": "--v-var",
    "p_pos_var": "--p-pos-var",
    "p_vel_var": "--p-vel-var",
    "workers": "--workers",
    "solver": "--solver",
    "directory": "--plots",
    "mixed_reading": "--mixed-reading",
    "breakdown": "--breakdown",
}

T = TypeVar("T")


def _with_flags(call: Callable[[], T]) -> T:
    """``call()``, with an InputError naming a parameter re-raised naming its option."""
    try:
        return call()
    except InputError as exc:
        if exc.where in FLAGS:
            raise InputError(exc.detail, where=FLAGS[exc.where]) from None
        raise


def _number(flag: str) -> Callable[[str], float]:
    def parse(text: str) -> float:
        try:
            return float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag}: not a number: {text!r}") from None

    return parse


def usable_cpus() -> int:
    """The CPUs this process may run on (its affinity mask where the platform has one)."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``paper`` sub-command to the parser."""
    p = sub.add_parser(
        "paper",
        help="reproduce the paper's four correct-assignment-rate tables (single-scan Monte Carlo)",
        description=(
            "Single-scan association experiment of the paper's section 'Comparison of "
            "distances': N tracks and N measurements per scenario, optimal assignment on d2_Maha, "
            "d2_AssoLL and d2_AssoLL - n ln 2pi; prints the four tables next to the published "
            "values. Variance ranges are LOW HIGH of the uniform diagonal entries before the "
            "random rotation. See docs/paper.md."
        ),
    )
    d = _DEFAULTS
    p.add_argument("--batches", type=int, default=d.batches, help="batches (default %(default)s)")
    p.add_argument(
        "--scenarios-per-batch",
        type=int,
        default=d.scenarios_per_batch,
        help="scenarios per batch (default %(default)s)",
    )
    p.add_argument("--seed", type=int, default=d.seed, help="random seed (default %(default)s)")
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="worker processes; results do not depend on it (default: the CPUs this process "
        f"may use, {usable_cpus()} here)",
    )
    p.add_argument(
        "--n-tracks",
        type=int,
        nargs="+",
        default=list(d.n_tracks),
        metavar="N",
        help="numbers of tracks (default %(default)s)",
    )
    p.add_argument(
        "--solver",
        choices=SOLVERS,
        default="auto",
        help="assignment solver: jv (compiled, needs numba: the 'fast' extra), scipy "
        "(linear_sum_assignment), auto = jv if numba is installed; results do not depend on "
        "it (default %(default)s)",
    )
    p.add_argument("--dt", type=float, default=d.dt, help="time step [s] (default %(default)s)")
    for flag, attr, unit in (
        ("--r-var", "r_var", "m^2"),
        ("--v-var", "v_var", "(m/s^2)^2"),
        ("--p-pos-var", "p_pos_var", "m^2"),
        ("--p-vel-var", "p_vel_var", "(m/s)^2"),
    ):
        lo, hi = getattr(d, attr)
        p.add_argument(
            flag,
            type=_number(flag),
            nargs=2,
            default=[lo, hi],
            metavar=("LOW", "HIGH"),
            help=f"variance range [{unit}] (default {lo:g} {hi:g})",
        )
    p.add_argument(
        "--mixed-reading",
        default=d.mixed_reading,
        metavar="READING",
        help="which pairs of the mixed tables 3 and 4 are 1-D: per-pair (the paper's text: "
        "track and measurement both odd), per-measurement (every odd measurement, for every "
        "track) or both (the mixed tables of each, on the same draws) (default %(default)s)",
    )
    p.add_argument(
        "--breakdown",
        action="store_true",
        help="also break the wrong assignments of every cell down by pair dimension, parity "
        "and rank of the true measurement, and compare the distances track by track",
    )
    p.add_argument(
        "--json", metavar="FILE", help="write settings, the cell records and the breakdown"
    )
    p.add_argument("--plots", metavar="DIR", help="draw the paper's three figures into DIR")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=run)


def settings_from_args(args: argparse.Namespace) -> PaperSettings:
    """Validated :class:`PaperSettings` from parsed options (raises InputError naming a flag)."""
    s = PaperSettings(
        batches=args.batches,
        scenarios_per_batch=args.scenarios_per_batch,
        seed=args.seed,
        n_tracks=tuple(sorted(set(args.n_tracks))),
        dt=float(args.dt),
        r_var=(float(args.r_var[0]), float(args.r_var[1])),
        v_var=(float(args.v_var[0]), float(args.v_var[1])),
        p_pos_var=(float(args.p_pos_var[0]), float(args.p_pos_var[1])),
        p_vel_var=(float(args.p_vel_var[0]), float(args.p_vel_var[1])),
        mixed_reading=args.mixed_reading,
    )
    _with_flags(s.validate)
    return s


def _check_output_dir(path: str, flag: str, create: bool) -> None:
    directory = path if create else (os.path.dirname(os.path.abspath(path)) or ".")
    if create:
        parent = os.path.dirname(os.path.abspath(directory)) or "."
        if not os.path.isdir(parent):
            raise InputError(f"parent directory does not exist: {parent}", where=flag)
        if os.path.exists(directory) and not os.path.isdir(directory):
            raise InputError(f"not a directory: {directory}", where=flag)
        return
    if not os.path.isdir(directory):
        raise InputError(f"directory does not exist: {directory}", where=flag)
    if os.path.isdir(path):
        raise InputError(f"is a directory, need a file name: {path}", where=flag)
    if not os.access(directory, os.W_OK):
        raise InputError(f"directory is not writable: {directory}", where=flag)


def run(args: argparse.Namespace) -> int:
    """Run ``tracker paper``; returns the exit status (0). Raises InputError on bad options."""
    workers = usable_cpus() if args.workers is None else args.workers
    if not 1 <= workers <= 256:
        raise InputError(f"must be an integer in [1, 256], got {workers}", where="--workers")
    if args.json:
        _check_output_dir(args.json, "--json", create=False)
    if args.plots:
        _check_output_dir(args.plots, "--plots", create=True)
    settings = settings_from_args(args)
    from tracker.association.batch_assignment import SOLVERS as KNOWN
    from tracker.association.batch_assignment import resolve_solver
    from tracker.experiments.paper import format_tables, run_experiment
    from tracker.experiments.paper.plots import draw_all
    from tracker.experiments.paper.tables import format_breakdown

    assert KNOWN == SOLVERS
    solver = resolve_solver(args.solver, where="--solver")
    if args.plots:
        for path in _with_flags(lambda: draw_all(args.plots, settings)):
            if not args.quiet:
                print(f"wrote {path}", file=sys.stderr)

    def progress(done: int, total: int, elapsed: float) -> None:
        eta = elapsed / done * (total - done) if done else float("nan")
        left = f", about {eta:.0f} s left" if done < total else ""
        print(
            f"paper: batch {done}/{total} done, {elapsed:.1f} s{left}", file=sys.stderr, flush=True
        )

    results = _with_flags(
        lambda: run_experiment(
            settings,
            workers=workers,
            progress=None if args.quiet else progress,
            solver=solver,
            breakdown=args.breakdown,
        )
    )
    if args.json:  # the result file before the tables: a closed stdout loses nothing
        atomic_write_text(args.json, json.dumps(results.to_json(), indent=2) + "\n")
        if not args.quiet:
            print(f"wrote {args.json}", file=sys.stderr)
    print(format_tables(results))
    if args.breakdown:
        print()
        print(format_breakdown(results))
    print(
        f"\n{settings.batches} batches x {settings.scenarios_per_batch} scenarios, "
        f"{workers} worker(s), {solver} solver, {results.elapsed_s:.1f} s"
    )
    return 0
