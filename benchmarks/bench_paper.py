"""Wall time of the paper-scale run of ``tracker paper`` (all 42 cells), and its solver.

    python benchmarks/bench_paper.py --workers 2 --repeat 3
    python benchmarks/bench_paper.py --workers 2 --batches 2 --scenarios 2000 --solver scipy
    python benchmarks/bench_paper.py --skip-full            # the per-problem figures only

Prints, measured in this process on the paper's own matrices (three blocks of 100
scenarios, the 14 N x N problems of each cell group):

* the solve time per problem at N = 10, 30 and 50 for the compiled Jonker-Volgenant batch
  solver (jv) and for ``scipy.optimize.linear_sum_assignment`` called per problem (the
  previous method, with column reduction), medians of ``--problem-repeats`` timings;
* the time per scenario (all 42 cells) and the share spent solving, per solver;
* the time per scenario of each stage of ``run_block`` (draws, inputs, matrices, solving);

then the wall time of each full run (``run_experiment``) and their median.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np
from common import write_json

from tracker.association.batch_assignment import HAVE_NUMBA, resolve_solver
from tracker.experiments.paper import PaperSettings, run_experiment, table_cells
from tracker.experiments.paper.counting import count_correct
from tracker.experiments.paper.draws import draw_scenarios
from tracker.experiments.paper.inputs import block_inputs
from tracker.experiments.paper.matrices import (
    PAIR_CHUNK_SCENARIOS,
    block_cost_matrices,
    chunk_matrices,
    matrix_keys,
)


def _blocks(settings: PaperSettings, blocks: int = 3):
    for block in range(blocks):
        rng = np.random.default_rng(np.random.SeedSequence(settings.seed, spawn_key=(99, block)))
        draw = draw_scenarios(rng, settings, settings.rng_block, max(settings.n_tracks))
        yield block_cost_matrices(settings, draw)


def per_problem_times(
    settings: PaperSettings, solvers: list[str], repeats: int
) -> dict[str, dict[int, float]]:
    """Median microseconds per problem, per solver and N, over the blocks' matrices."""
    mats = list(_blocks(settings))
    out: dict[str, dict[int, float]] = {s: {} for s in solvers}
    for n in settings.n_tracks:
        problems = np.concatenate(
            [np.ascontiguousarray(m[:, :n, :n]) for costs in mats for m in costs.values()]
        )
        for solver in solvers:
            count_correct(problems[:2], n, solver)  # compile / warm up
            times = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                count_correct(problems, n, solver)
                times.append(time.perf_counter() - t0)
            out[solver][n] = 1e6 * statistics.median(times) / len(problems)
    return out


def solve_share(settings: PaperSettings, solver: str) -> tuple[float, float]:
    """(seconds per scenario solving, seconds per scenario in total) on three blocks."""
    cells = table_cells(settings.n_tracks)
    solve = 0.0
    t0 = time.perf_counter()
    n_scenarios = 0
    for costs in _blocks(settings):
        t1 = time.perf_counter()
        for c in cells:
            count_correct(costs[(c.covariance, c.measurement, c.distance)], c.n_tracks, solver)
        solve += time.perf_counter() - t1
        n_scenarios += settings.rng_block
    return solve / n_scenarios, (time.perf_counter() - t0) / n_scenarios


def stage_times(settings: PaperSettings, solver: str, blocks: int = 5) -> dict[str, float]:
    """Milliseconds per scenario of each stage of ``run_block``: draws, inputs (steady-state
    DARE, predicted states, measurements), distance matrices, solving."""
    cells = table_cells(settings.n_tracks)
    keys = [(c.covariance, c.measurement, c.distance) for c in cells]
    wanted = sorted({(c.covariance, c.measurement) for c in cells})
    n_max, chunk = max(settings.n_tracks), PAIR_CHUNK_SCENARIOS
    t = dict.fromkeys(("draw", "inputs", "matrices", "solve"), 0.0)
    for block in range(blocks):
        t0 = time.perf_counter()
        rng = np.random.default_rng(np.random.SeedSequence(settings.seed, spawn_key=(98, block)))
        draw = draw_scenarios(rng, settings, settings.rng_block, n_max)
        t1 = time.perf_counter()
        inputs = block_inputs(settings, draw, wanted)
        t2 = time.perf_counter()
        t["draw"] += t1 - t0
        t["inputs"] += t2 - t1
        bufs = {key: np.empty((chunk, n_max, n_max)) for key in matrix_keys(inputs)}
        work = [np.empty((chunk, n_max, n_max)) for _ in range(6)]
        for first in range(0, settings.rng_block, chunk):
            t3 = time.perf_counter()
            chunk_matrices(inputs, slice(first, first + chunk), bufs, work)
            t4 = time.perf_counter()
            for c, key in zip(cells, keys, strict=True):
                count_correct(bufs[key], c.n_tracks, solver)
            t["matrices"] += t4 - t3
            t["solve"] += time.perf_counter() - t4
    return {k: 1e3 * v / (blocks * settings.rng_block) for k, v in t.items()}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--batches", type=int, default=10)
    ap.add_argument("--scenarios", type=int, default=10_000)
    ap.add_argument("--repeat", type=int, default=1, help="full runs (default 1)")
    ap.add_argument("--problem-repeats", type=int, default=5)
    ap.add_argument("--solver", default="auto", help="solver of the full runs (default auto)")
    ap.add_argument("--skip-full", action="store_true", help="per-problem figures only")
    ap.add_argument("--json", metavar="FILE", help="write the figures to FILE")
    a = ap.parse_args(argv)
    s = PaperSettings(batches=a.batches, scenarios_per_batch=a.scenarios)
    solvers = ["jv", "scipy"] if HAVE_NUMBA else ["scipy"]
    figures: dict = {"per_problem_us": per_problem_times(s, solvers, a.problem_repeats)}
    for n in s.n_tracks:
        row = ", ".join(f"{sv} {figures['per_problem_us'][sv][n]:.1f} us" for sv in solvers)
        print(f"N = {n}: {row} per problem")
    for sv in solvers:
        solve, total = solve_share(s, sv)
        figures[f"{sv}_ms_per_scenario"] = 1e3 * total
        print(
            f"{sv}: one process {1e3 * total:.2f} ms per scenario, of which solving "
            f"{1e3 * solve:.2f} ms ({100 * solve / total:.0f} %)"
        )
    stages = stage_times(s, solvers[0])
    figures["stages_ms_per_scenario"] = stages
    print(
        f"{solvers[0]}: stages per scenario: "
        + ", ".join(f"{k} {v:.3f} ms" for k, v in stages.items())
    )
    if not a.skip_full:
        solver = resolve_solver(a.solver)
        times = []
        for _ in range(a.repeat):
            r = run_experiment(s, workers=a.workers, solver=solver)
            times.append(r.elapsed_s)
            print(
                f"{a.batches} x {a.scenarios} scenarios, {a.workers} workers, {solver}: "
                f"{r.elapsed_s:.1f} s"
            )
        figures["full_run_s"] = times
        print(f"median wall time: {statistics.median(times):.1f} s")
    write_json(a.json, figures)
    return 0


if __name__ == "__main__":
    sys.exit(main())
