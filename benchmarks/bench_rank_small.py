"""Ranking a small cluster's k best joint hypotheses: the array enumeration, the best-first
search and Murty's method, by the cluster's number of label vectors (what
``ENUMERATE_ARRAYS_MAX`` in tracker/mht/children.py and ``BEST_FIRST_NODES_PER_HYPOTHESIS`` in
tracker/association/best_first.py are chosen by).

    cd benchmarks && python bench_rank_small.py [--repeats 20] [--seed 0]

Each case draws ``--repeats`` clusters of n_d detections and n_t tracks: every pair inside the
gate with probability ``dens``, its cost d2_AssoLL uniform on [5, 25], false 30, no new-track
alternative (as the mht's clusters), miss 0.1. A detection's options are its gated tracks and
false, so a cluster has prod_j (gated_j + 1) label vectors (the median over the clusters is
printed). The three rank the same clusters in one process, in turn; the figures are ms per
cluster (mean over the repeats), whether they give the same costs, and how many clusters the
best-first search ranked within its budget of pushes (its time includes the attempts
that gave up; the mht then ranks those by Murty's method).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from tracker.association.assoll import AssoLLEntries, ranked_hypotheses
from tracker.association.best_first import best_first_hypotheses
from tracker.mht import children

CASES = [
    (3, 3, 1.0),
    (4, 4, 0.6),
    (4, 4, 1.0),
    (5, 5, 0.6),
    (5, 5, 1.0),
    (6, 6, 0.5),
    (6, 6, 1.0),
    (7, 7, 0.5),
    (8, 8, 0.5),
    (10, 10, 0.4),
    (14, 14, 0.3),
    (20, 20, 0.2),
]


#: Clusters with more label vectors are not enumerated (memory and minutes).
ENUMERATE_LIMIT = 200_000


def clusters(rng: np.random.Generator, n_d: int, n_t: int, dens: float, n: int) -> list:
    out = []
    for _ in range(n):
        hit = rng.uniform(5.0, 25.0, (n_d, n_t))
        hit[rng.random((n_d, n_t)) > dens] = np.inf
        out.append(AssoLLEntries(hit, 30.0, math.inf, 0.1))
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    saved = children.ENUMERATE_ARRAYS_MAX
    children.ENUMERATE_ARRAYS_MAX = 10**7  # enumerate every case
    print(
        "| k | n_d x n_t | density | label vectors | enumeration ms | best-first ms "
        "| ranked by best-first | Murty ms | same costs |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    try:
        for k in (10, 50):
            for n_d, n_t, dens in CASES:
                cs = clusters(rng, n_d, n_t, dens, args.repeats)
                sizes = [math.prod(int(np.isfinite(r).sum()) + 1 for r in e.hit) for e in cs]
                enumerate_all = max(sizes) <= ENUMERATE_LIMIT
                t0 = time.perf_counter()
                a = [children.enumerated_hypotheses(e, k) for e in cs] if enumerate_all else []
                t1 = time.perf_counter()
                f = [best_first_hypotheses(e, k) for e in cs]
                t2 = time.perf_counter()
                b = [ranked_hypotheses(e, k) for e in cs]
                t3 = time.perf_counter()
                same = all(
                    x is not None and np.allclose([c for c, _ in x], [c for c, _ in y])
                    for x, y in zip(a, b, strict=False)
                ) and all(
                    [c for c, _ in x] == [c for c, _ in y]
                    for x, y in zip(f, b, strict=True)
                    if x is not None
                )
                per = 1e3 / len(cs)
                enum_ms = f"{(t1 - t0) * per:.2f}" if enumerate_all else "-"
                print(
                    f"| {k} | {n_d} x {n_t} | {dens} | {int(np.median(sizes))} "
                    f"| {enum_ms} | {(t2 - t1) * per:.2f} "
                    f"| {sum(x is not None for x in f)} of {len(cs)} | {(t3 - t2) * per:.2f} "
                    f"| {same} |"
                )
    finally:
        children.ENUMERATE_ARRAYS_MAX = saved


if __name__ == "__main__":
    main()
