"""Compare association strategies over time: Monte-Carlo runs of several strategies on the
same detections, metrics per frame, a summary with intervals, and plots.

``compare(...)`` is the job behind ``tracker compare``:

1. :func:`~tracker.experiments.compare.store.prepare` the output directory (``settings.json``;
   with ``resume`` the settings must match it);
2. compute the runs that have no finished run file, here, in local processes or on a Dask
   cluster (:mod:`~tracker.experiments.compare.backends`); each finished run is written at once
   (``runs/run-NNNNN.json``, atomically), so an interruption keeps it;
3. merge the run files into ``metrics.csv`` and ``runs.csv`` (sorted by strategy, run, frame),
   write ``summary.json`` / ``summary.md`` (:mod:`~tracker.experiments.compare.report`) and the
   plots (``plots/*.png``, :mod:`~tracker.experiments.compare.plot`).

Run r simulates with the seed derived from ``(seed, r)`` and every strategy tracks those same
frames (:mod:`~tracker.experiments.compare.job`): results are the same for any worker count and
backend.

A compared tracker is a strategy name or a variant with options, ``NAME:KEY=VALUE,...``
(:mod:`~tracker.runner.variants`), e.g. ``gnn-assoll:log_det=false``; its label
names it in every output.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tracker.errors import InputError, did_you_mean
from tracker.experiments.compare.backends import run_dask, run_local
from tracker.experiments.compare.plot import _pyplot, have_matplotlib, write_plots
from tracker.experiments.compare.progress import Progress
from tracker.experiments.compare.report import write_summary
from tracker.experiments.compare.store import (
    CompareSettings,
    bytes_sha256,
    finished_runs,
    merge,
    prepare,
    write_run,
)
from tracker.io import is_regular_file
from tracker.metrics.mot import require_motmetrics
from tracker.runner.variants import parse_variants
from tracker.simulation.scenario import Scenario, read_scenario

__all__ = ["CompareOutcome", "compare", "parse_strategies"]


@dataclass(frozen=True)
class CompareOutcome:
    """What a finished comparison wrote and computed."""

    out: Path
    settings: CompareSettings
    resumed_runs: int
    computed_runs: int
    summary: dict[str, Any]
    plots: list[Path]
    #: what was found wrong and mended: each file named with its problem (a run file of another
    #: study or corrupt, computed again; a corrupt settings.json, written anew)
    notices: tuple[str, ...] = ()


def parse_strategies(text: str | list[str] | tuple[str, ...]) -> tuple[str, ...]:
    """The labels of the compared trackers from ``"a,b,c"`` (or a list), checked against the
    registry: strategy names, or variants ``NAME:KEY=VALUE,...`` with options
    (:mod:`~tracker.runner.variants`)."""
    return tuple(v.label for v in parse_variants(text))


def compare(
    scenario_path: str | Path,
    strategies: str | list[str] | tuple[str, ...],
    runs: int,
    out: str | Path,
    *,
    seed: int | None = None,
    workers: int = 1,
    dask: str | None = None,
    dask_timeout: float = 30.0,
    resume: bool = False,
    force: bool = False,
    mot: bool = False,
    plots: bool | None = None,
    plots_for: str | None = None,
    quiet: bool = False,
    progress_stream: Any = None,
    on_notice: Callable[[str], None] | None = None,
) -> CompareOutcome:
    """Run (or resume) a comparison into ``out``; see the module docstring.

    ``plots``: True writes plots (matplotlib required), False writes none, None writes them when
    matplotlib is installed; ``plots_for`` (comma-separated labels of ``strategies``) draws
    only those, in that order (default: every strategy). ``mot`` adds MOTA, MOTP and IDF1
    (motmetrics required).
    ``force`` replaces a previous comparison in ``out`` (its own files only). ``on_notice``
    is called with each file found wrong and mended (a run file of another study or corrupt,
    computed again; a corrupt settings.json, written anew) before any run is computed; the
    outcome lists them as well.
    """
    if force and resume:
        raise InputError("give --resume (continue) or --force (start afresh), not both", "--force")
    names = parse_strategies(strategies)
    drawn = list(names) if plots_for is None else _plotted(plots_for, list(names))
    if not isinstance(runs, int) or runs < 1:
        raise InputError(f"must be a whole number >= 1, got {runs!r}", "--runs")
    if not isinstance(workers, int) or workers < 1:
        raise InputError(f"must be a whole number >= 1, got {workers!r}", "--workers")
    if not dask_timeout > 0:
        raise InputError(f"must be > 0 seconds, got {dask_timeout!r}", "--dask-timeout")
    if seed is not None and (not isinstance(seed, int) or seed < 0):
        raise InputError(f"must be a whole number >= 0, got {seed!r}", "--seed")
    if mot:
        require_motmetrics()
    if plots:
        _pyplot()
    # read once: a pipe or FIFO cannot be read a second time for the hash
    scenario, raw = read_scenario(scenario_path)
    settings = CompareSettings(
        scenario=str(
            Path(scenario_path).resolve()
            if is_regular_file(scenario_path)
            else Path(scenario_path).absolute()
        ),
        scenario_sha256=bytes_sha256(raw + _recorded_bytes(scenario)),
        strategies=names,
        runs=runs,
        seed=scenario.seed if seed is None else seed,
        mot=mot,
    )
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError("exists and is not a directory", str(out))
    notices = prepare(out, settings, resume, force)

    done = finished_runs(out, settings, notices) if resume else set()
    if on_notice is not None:
        for notice in notices:
            on_notice(notice)
    todo = [r for r in range(runs) if r not in done]
    progress = Progress(runs, len(done), stream=progress_stream, quiet=quiet)
    try:
        if dask:
            results = run_dask(scenario, names, settings.seed, mot, todo, dask, dask_timeout)
        else:
            results = run_local(scenario, names, settings.seed, mot, todo, workers)
        for result in results:
            write_run(out, result, settings)
            progress.advance()
    finally:
        progress.close()

    merged = merge(out, settings)
    summary = write_summary(out, settings, merged)
    paths: list[Path] = []
    if plots or (plots is None and have_matplotlib()):
        paths = write_plots(out / "plots", merged, drawn, scenario.name, seed=settings.seed)
    return CompareOutcome(out, settings, len(done), len(todo), summary, paths, tuple(notices))


def _plotted(plots_for: str, names: list[str]) -> list[str]:
    """The labels of ``--plots-for``, each one of the compared strategies (did-you-mean)."""
    wanted = [w.strip() for w in plots_for.split(",") if w.strip()]
    if not wanted:
        raise InputError("needs at least one strategy label", "--plots-for")
    for w in wanted:
        if w not in names:
            hint = did_you_mean(w, names)
            raise InputError(
                f"{w!r} is not one of --strategies ({', '.join(names)}){hint}", "--plots-for"
            )
    return wanted


def _recorded_bytes(scenario: Scenario) -> bytes:
    """The truth a scenario takes from a trajectory file (``targets: {from: ...}``) as bytes,
    part of the study's identity so that ``--resume`` tells a changed trajectory file from the
    same one; nothing for a scenario whose targets are simulated."""
    recorded = getattr(scenario, "recorded", None)
    if recorded is None:
        return b""
    return b"".join(np.ascontiguousarray(a).tobytes() for a in recorded.arrays())
