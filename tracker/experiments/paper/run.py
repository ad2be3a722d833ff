"""The Monte-Carlo driver: random blocks, batches, worker processes.

Reproducibility: block b of batch k draws from ``default_rng(SeedSequence(seed,
spawn_key=(k, b)))``, so results depend on the settings only, never on the worker count.

Common random numbers: one scenario draw (ground truth, R, V, arbitrary P^-, noise) serves all
tables and distances, and the N = 10 and N = 30 scenarios are the first N tracks of the N = 50
scenario; every cell is still an unbiased estimate, and differences between cells are paired.

Speed: the assignment is the run's largest stage (42 problems per scenario, 4.2 million at
paper scale; shares: benchmarks/README.md, "bench_paper.py"), solved one chunk of scenarios per
call by the compiled batch solver;
:func:`run_block` computes and solves the matrices chunk by chunk into reused buffers.

With ``breakdown``, the same solver returns the assignments themselves, which
:mod:`tracker.experiments.paper.breakdown` counts by class once per block; the correct counts
are the same.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tracker.association.batch_assignment import resolve_solver
from tracker.errors import InputError
from tracker.experiments.paper.breakdown import (
    CONFUSION,
    N_COUNTS,
    confusion_counts,
    confusion_pairs,
    pair_dimensions,
    true_ranks,
    wrong_counts,
)
from tracker.experiments.paper.cells import Cell, table_cells
from tracker.experiments.paper.counting import assign, count_correct
from tracker.experiments.paper.draws import draw_scenarios
from tracker.experiments.paper.inputs import block_inputs
from tracker.experiments.paper.matrices import PAIR_CHUNK_SCENARIOS, chunk_matrices, matrix_keys
from tracker.experiments.paper.results import PaperResults, summarise, with_breakdown
from tracker.experiments.paper.settings import PaperSettings


def block_rng(settings: PaperSettings, batch: int, block: int) -> np.random.Generator:
    """The random stream of block ``block`` of batch ``batch``."""
    return np.random.default_rng(np.random.SeedSequence(settings.seed, spawn_key=(batch, block)))


@dataclass
class BlockCounts:
    """Counts of one block (or a sum of blocks): ``correct (cells,)``; with the breakdown,
    ``wrong (cells, N_COUNTS)`` (:func:`tracker.experiments.paper.breakdown.wrong_counts`) and
    ``confusion (pairs, 3)`` for the cell pairs of
    :func:`tracker.experiments.paper.breakdown.confusion_pairs`."""

    correct: NDArray[np.int64]
    wrong: NDArray[np.int64] | None = None
    confusion: NDArray[np.int64] | None = None

    def __iadd__(self, other: BlockCounts) -> BlockCounts:
        self.correct += other.correct
        if self.wrong is not None and other.wrong is not None:
            self.wrong += other.wrong
        if self.confusion is not None and other.confusion is not None:
            self.confusion += other.confusion
        return self


def empty_counts(cells: Sequence[Cell], breakdown: bool) -> BlockCounts:
    """Zero counts of ``cells`` (with the breakdown arrays if ``breakdown``)."""
    if not breakdown:
        return BlockCounts(np.zeros(len(cells), dtype=np.int64))
    return BlockCounts(
        np.zeros(len(cells), dtype=np.int64),
        np.zeros((len(cells), N_COUNTS), dtype=np.int64),
        np.zeros((len(confusion_pairs(cells)), len(CONFUSION)), dtype=np.int64),
    )


def run_block(
    settings: PaperSettings,
    batch: int,
    block: int,
    cells: Sequence[Cell] | None = None,
    solver: str = "auto",
) -> NDArray[np.int64]:
    """Correct-assignment counts of every cell for one random block of a batch.

    The distance matrices are computed and solved chunk by chunk (``PAIR_CHUNK_SCENARIOS``
    scenarios), so that they stay in the cache and no large array is allocated per block.
    ``solver``: see :func:`tracker.experiments.paper.counting.count_correct`; the counts do
    not depend on it.
    """
    return run_block_counts(settings, batch, block, cells, solver).correct


def run_block_counts(
    settings: PaperSettings,
    batch: int,
    block: int,
    cells: Sequence[Cell] | None = None,
    solver: str = "auto",
    breakdown: bool = False,
) -> BlockCounts:
    """The counts of every cell for one random block of a batch (see :func:`run_block`); with
    ``breakdown``, also the classes of the wrong assignments and the confusion of the cell
    pairs (:mod:`tracker.experiments.paper.breakdown`), from the same solver's assignments."""
    solver = resolve_solver(solver)
    cells = table_cells(settings.n_tracks, settings.readings) if cells is None else cells
    start = block * settings.rng_block
    count = min(settings.rng_block, settings.scenarios_per_batch - start)
    n_max = max(settings.n_tracks)
    draw = draw_scenarios(block_rng(settings, batch, block), settings, count, n_max)
    wanted = sorted({(c.key[0], c.key[1]) for c in cells})
    inputs = block_inputs(settings, draw, wanted)
    chunk = PAIR_CHUNK_SCENARIOS
    bufs = {key: np.empty((chunk, n_max, n_max)) for key in matrix_keys(inputs)}
    work = [np.empty((chunk, n_max, n_max)) for _ in range(6)]
    out = empty_counts(cells, breakdown)
    totals = out.correct
    if breakdown:
        cols = [np.empty((count, c.n_tracks), dtype=np.int64) for c in cells]
        ranks = [np.empty((count, c.n_tracks), dtype=np.int64) for c in cells]
    for first in range(0, count, chunk):
        sl = slice(first, min(first + chunk, count))
        chunk_matrices(inputs, sl, bufs, work)
        m = sl.stop - sl.start
        for k, cell in enumerate(cells):
            mat = bufs[cell.key][:m]
            if breakdown:
                cols[k][sl] = assign(mat, cell.n_tracks, solver)
                ranks[k][sl] = true_ranks(mat, cell.n_tracks)
            else:
                totals[k] += count_correct(mat, cell.n_tracks, solver)
    if breakdown:
        assert out.wrong is not None and out.confusion is not None
        for k, cell in enumerate(cells):
            totals[k] = np.count_nonzero(cols[k] == np.arange(cell.n_tracks))
            dims = pair_dimensions(cell.n_tracks, cell.measurement, cell.reading)
            out.wrong[k] = wrong_counts(cols[k], ranks[k], dims)
        for p, (a, b) in enumerate(confusion_pairs(cells)):
            out.confusion[p] = confusion_counts(cols[a], cols[b])
    return out


def _run_task(
    settings: PaperSettings, batch: int, blocks: range, solver: str, breakdown: bool
) -> tuple[int, BlockCounts]:
    cells = table_cells(settings.n_tracks, settings.readings)
    total = empty_counts(cells, breakdown)
    for block in blocks:
        total += run_block_counts(settings, batch, block, cells, solver, breakdown)
    return batch, total


def _tasks(settings: PaperSettings, blocks_per_task: int) -> list[tuple[int, range]]:
    n_blocks = -(-settings.scenarios_per_batch // settings.rng_block)
    tasks = []
    for batch in range(settings.batches):
        for first in range(0, n_blocks, blocks_per_task):
            tasks.append((batch, range(first, min(first + blocks_per_task, n_blocks))))
    return tasks


ProgressFn = Callable[[int, int, float], None]


#: Most worker processes of one run (each holds a copy of the solver and its blocks).
MAX_WORKERS = 256


def run_experiment(
    settings: PaperSettings,
    workers: int = 1,
    progress: ProgressFn | None = None,
    blocks_per_task: int = 5,
    solver: str = "auto",
    breakdown: bool = False,
) -> PaperResults:
    """Run all batches; ``progress(batches_done, batches_total, elapsed_s)`` after each batch.

    ``workers > 1`` runs tasks (a few random blocks each) in a process pool. The result depends
    on ``settings`` only, not on ``workers``, ``blocks_per_task`` or ``solver`` ("auto", "jv"
    or "scipy"). ``breakdown``: also count the wrong assignments by class
    (:mod:`tracker.experiments.paper.breakdown`; the cells are the same). Bad arguments raise
    :class:`InputError` naming the parameter.
    """
    settings.validate()
    solver = resolve_solver(solver)
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= MAX_WORKERS:
        raise InputError(f"must be an integer in [1, {MAX_WORKERS}], got {workers!r}", "workers")
    if blocks_per_task < 1:
        raise InputError(f"must be >= 1, got {blocks_per_task}", where="blocks_per_task")
    if not isinstance(breakdown, bool):
        raise InputError(f"must be True or False, got {breakdown!r}", where="breakdown")
    cells = table_cells(settings.n_tracks, settings.readings)
    t0 = time.perf_counter()
    tasks = _tasks(settings, blocks_per_task)
    remaining = {b: 0 for b in range(settings.batches)}
    for batch, _ in tasks:
        remaining[batch] += 1
    counts = [empty_counts(cells, breakdown) for _ in range(settings.batches)]
    done = 0

    def finish(batch: int, total: BlockCounts) -> None:
        nonlocal done
        counts[batch] += total
        remaining[batch] -= 1
        if remaining[batch] == 0:
            done += 1
            if progress is not None:
                progress(done, settings.batches, time.perf_counter() - t0)

    if workers == 1:
        for batch, blocks in tasks:
            finish(*_run_task(settings, batch, blocks, solver, breakdown))
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = [
                pool.submit(_run_task, settings, b, blk, solver, breakdown) for b, blk in tasks
            ]
            for fut in as_completed(futures):
                finish(*fut.result())
    elapsed = time.perf_counter() - t0
    correct = np.stack([c.correct for c in counts])
    results = summarise(settings, cells, correct, elapsed, workers, solver)
    if not breakdown:
        return results
    wrong = sum(c.wrong for c in counts if c.wrong is not None)
    confusion = sum(c.confusion for c in counts if c.confusion is not None)
    return with_breakdown(results, correct.sum(axis=0), np.asarray(wrong), np.asarray(confusion))
