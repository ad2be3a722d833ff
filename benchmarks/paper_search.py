"""Parameter search for the paper reproduction (``tracker paper``), kept out of the package.

Scores settings at reduced scale against the published tables. Tables 1 and 3 depend on
(dt, V, R) only, tables 2 and 4 on (R, arbitrary P) only, so the two halves can be searched
separately for a given R range.

    python benchmarks/paper_search.py grid-steady --scenarios 2000
    python benchmarks/paper_search.py grid-arbitrary --scenarios 2000 --r-var 0.1 4
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace

import numpy as np

from tracker.experiments.paper import PaperSettings, run_block, table_cells


def evaluate(settings: PaperSettings, tables: tuple[int, ...], pool=None) -> dict:
    """Correct rates [%] of the cells of ``tables`` (one batch of settings.scenarios_per_batch)."""
    cells = [c for c in table_cells(settings.n_tracks) if c.table in tables]
    n_blocks = -(-settings.scenarios_per_batch // settings.rng_block)
    args = [(settings, b, blk, cells) for b in range(settings.batches) for blk in range(n_blocks)]
    if pool is None:
        parts = [run_block(*a) for a in args]
    else:
        parts = list(pool.map(_block, args))
    counts = np.sum(parts, axis=0)
    out = {}
    for k, c in enumerate(cells):
        rate = 100.0 * counts[k] / (settings.batches * settings.scenarios_per_batch * c.n_tracks)
        out[c] = (rate, rate - c.paper_percent)
    return out


def _block(a):
    return run_block(*a)


def score(res: dict) -> tuple[float, float]:
    d = np.array([v[1] for v in res.values()])
    return float(np.max(np.abs(d))), float(np.sqrt(np.mean(d * d)))


SHORT = {"maha": "M", "asso-ll": "A", "asso-ll-no-2pi": "A2"}


def show(res: dict) -> str:
    return " ".join(
        f"t{c.table}N{c.n_tracks}{c.measurement[:2]}{SHORT[c.distance]}={v[0]:.1f}({v[1]:+.1f})"
        for c, v in res.items()
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("mode", choices=["grid-steady", "grid-arbitrary", "one"])
    ap.add_argument("--scenarios", type=int, default=2000)
    ap.add_argument("--batches", type=int, default=1)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--dt", type=float, default=0.1)
    ap.add_argument("--r-var", type=float, nargs=2, default=(0.1, 4.0))
    ap.add_argument("--v-var", type=float, nargs=2, default=(1.0, 400.0))
    ap.add_argument("--p-pos-var", type=float, nargs=2, default=(0.1, 10.0))
    ap.add_argument("--grid", type=str, default="", help="JSON dict of field -> list of ranges")
    ap.add_argument("--tables", type=int, nargs="*", default=None)
    a = ap.parse_args(argv)
    base = PaperSettings(
        batches=a.batches,
        scenarios_per_batch=a.scenarios,
        dt=a.dt,
        r_var=tuple(a.r_var),
        v_var=tuple(a.v_var),
        p_pos_var=tuple(a.p_pos_var),
        seed=12345,
    )
    tables = {"grid-steady": (1, 3), "grid-arbitrary": (2, 4), "one": (1, 2, 3, 4)}[a.mode]
    if a.tables:
        tables = tuple(a.tables)
    grid = json.loads(a.grid) if a.grid else {}
    keys = list(grid)
    with ProcessPoolExecutor(a.workers) as pool:
        for combo in itertools.product(*(grid[k] for k in keys)) if keys else [()]:
            kw = {
                k: (tuple(v) if isinstance(v, list) else v)
                for k, v in zip(keys, combo, strict=True)
            }
            s = replace(base, **kw)
            res = evaluate(s, tables, pool)
            mx, rms = score(res)
            print(f"{kw} max={mx:.2f} rms={rms:.2f} :: {show(res)}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
