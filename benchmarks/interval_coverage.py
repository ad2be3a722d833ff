"""Coverage of the 95 % intervals of ``tracker compare`` by simulation (docs/comparison.md,
"Intervals").

    python benchmarks/interval_coverage.py --studies 2000 --seed 1

For each distribution of per-run values (Poisson counts as ID switches, Binomial rates as a
correct association rate, exponential and normal values as GOSPA-like means) and each number of
runs m (10, 30, 100), it simulates ``--studies`` studies, computes four intervals for the mean of
each and prints the share that contains the true mean, and the share whose bounds leave the
metric's range:

- ``t``: the t-interval mean +- t_{0.975, m-1} s / sqrt(m) (before the bootstrap);
- ``percentile``: the bootstrap percentile interval (2.5 % and 97.5 % of the resample means);
- ``BCa``: the BCa bootstrap interval at z = 1.96;
- ``BCa expanded``: BCa at the expanded z = sqrt(m / (m - 1)) t_{0.975, m-1}, the interval of
  ``tracker compare`` (tracker/experiments/compare/stats.py).

The bootstraps use the comparison's resampling (10 000 resamples, the same seeded Generator).
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np
from scipy import stats

from tracker.experiments.compare.stats import (
    RESAMPLES,
    bca_bounds,
    expanded_z,
    intervals,
    resample_counts,
)

INF = math.inf
BATCH = 250
CASES = (
    ("Poisson(0.5) counts", lambda rng, s: rng.poisson(0.5, s), 0.5, (0.0, INF)),
    ("Poisson(5) counts", lambda rng, s: rng.poisson(5.0, s), 5.0, (0.0, INF)),
    ("Binomial(50, 0.98)/50 rates", lambda rng, s: rng.binomial(50, 0.98, s) / 50, 0.98, (0, 1)),
    ("exponential(1)", lambda rng, s: rng.exponential(1.0, s), 1.0, (0.0, INF)),
    ("normal(0, 1)", lambda rng, s: rng.normal(0.0, 1.0, s), 0.0, (-INF, INF)),
)


def four_intervals(v: np.ndarray, range_, seed: int) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The four intervals of every column of ``v`` (m, studies)."""
    m = v.shape[0]
    mean = v.mean(axis=0)
    half = stats.t.ppf(0.975, m - 1) * v.std(axis=0, ddof=1) / math.sqrt(m)
    out = {"t": (mean - half, mean + half)}
    w = resample_counts(m, RESAMPLES, seed)
    vary = np.ptp(v, axis=0) > 0
    boot = w @ v[:, vary] / m
    lo, hi = mean.copy(), mean.copy()
    lo[vary], hi[vary] = np.quantile(boot, [0.025, 0.975], axis=0)
    out["percentile"] = (lo, hi)
    lo, hi = mean.copy(), mean.copy()
    lo[vary], hi[vary] = bca_bounds(boot, v[:, vary], float(stats.norm.ppf(0.975)))
    out["BCa"] = (lo, hi)
    r = intervals(v, range_, seed=seed)
    assert abs(expanded_z(m) - math.sqrt(m / (m - 1)) * stats.t.ppf(0.975, m - 1)) < 1e-12
    out["BCa expanded"] = (r["low"], r["high"])
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--studies", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--runs", default="10,30,100", help="comma-separated numbers of runs")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    names = ("t", "percentile", "BCa", "BCa expanded")
    print(
        f"coverage of 95 % intervals, {args.studies} simulated studies per row"
        f" (standard error {math.sqrt(0.95 * 0.05 / args.studies):.3f});"
        " in parentheses the share of intervals leaving the range"
    )
    print("| values | runs | " + " | ".join(names) + " |")
    print("|---|---|" + "---|" * len(names))
    for m in (int(x) for x in args.runs.split(",")):
        for label, draw, truth, range_ in CASES:
            v = draw(rng, (m, args.studies)).astype(float)
            cov = dict.fromkeys(names, 0.0)
            out = dict.fromkeys(names, 0.0)
            for j in range(0, args.studies, BATCH):  # bounded memory: B x BATCH resample means
                for name, (lo, hi) in four_intervals(
                    v[:, j : j + BATCH], range_, args.seed
                ).items():
                    cov[name] += np.sum((lo <= truth) & (truth <= hi)) / args.studies
                    out[name] += np.sum((lo < range_[0]) | (hi > range_[1])) / args.studies
            cells = [f"{cov[k]:.3f}" + (f" ({out[k]:.3f})" if out[k] > 0 else "") for k in names]
            print(f"| {label} | {m} | " + " | ".join(cells) + " |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
