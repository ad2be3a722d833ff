"""JPDA marginals benchmark: tracker.association.jpda.jpda_marginals, exact against k-best.

    python benchmarks/bench_jpda.py [--repeats 7] [--seed 0] [--k 200] [--json FILE]

Clusters (from a seeded numpy Generator), for growing numbers of tracks n:

* ``row``: n targets 20 m apart on a line, predicted position covariance P = 30 I m^2,
  detections with R = 25 I m^2 (S = 55 I, gate radius 27.6 m at P_G = 0.999), each target
  detected with P_D = 0.9, clutter of density 1e-4 per m^2 over the band around the row. The
  gates of neighbours overlap, so the scan is one chain-like cluster, as targets in formation.
* ``dense``: n tracks, n + 2 detections of mixed 1-D / 2-D, each pair gated with probability
  0.25, innovations of the order of S: an ambiguous cluster, the hard case for the k best.
* ``scan``: a whole scan of n targets uniform over a square of 1e4 n m^2 (the density of the
  standard load: 100 targets in 1 km^2), S = 55 I, P_D = 0.9, n / 5 clutter detections: many
  small clusters, timed in one call.

Every case reports the cluster's size, the median time of the exact marginals (the default
rescaled linear-domain passes) and of the k best (``--k``) over ``--repeats`` runs after a
warm-up, and the k-best error: the largest absolute difference of any marginal (pair, miss,
none) from the exact one, with the truncation bound 1 - W_k / Z. The exact method is timed up
to its limit min(N_T, N_D) = EXACT_MAX.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np
from common import write_json
from scipy.stats import chi2

from tracker.association.jpda import EXACT_MAX, jpda_marginals
from tracker.linalg import LOG_2PI


def median_ms(fn: Callable[[], object], repeats: int) -> float:
    fn()
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(samples)


def row_cluster(n: int, rng: np.random.Generator):
    """(n_t, n_d, track, det, log_lik) of a row of n targets (module docstring)."""
    spacing, p_var, r_var, p_d, clutter = 20.0, 30.0, 25.0, 0.9, 1e-4
    pred = np.stack([spacing * np.arange(n), np.zeros(n)], axis=1)
    truth = pred + rng.normal(0.0, np.sqrt(p_var), (n, 2))
    seen = rng.random(n) < p_d
    z_true = truth[seen] + rng.normal(0.0, np.sqrt(r_var), (int(seen.sum()), 2))
    lo, hi = pred.min(axis=0) - 30.0, pred.max(axis=0) + 30.0
    n_clutter = rng.poisson(clutter * float(np.prod(hi - lo)))
    z = np.concatenate([z_true, rng.uniform(lo, hi, (n_clutter, 2))])
    s = p_var + r_var
    d2 = np.sum((z[None, :, :] - pred[:, None, :]) ** 2, axis=-1) / s
    track, det = np.nonzero(d2 <= chi2.ppf(0.999, 2))
    log_lik = -0.5 * (d2[track, det] + 2 * np.log(s) + 2 * LOG_2PI)
    return n, len(z), track, det, log_lik


def dense_cluster(n: int, rng: np.random.Generator):
    """(n_t, n_d, track, det, log_lik) of an ambiguous cluster (module docstring)."""
    n_d = n + 2
    gate = rng.random((n, n_d)) < 0.25
    m = min(n, n_d)
    gate[np.arange(m), np.arange(m)] = True
    track, det = np.nonzero(gate)
    dims = rng.integers(1, 3, n_d)[det]
    # d2 ~ chi2(n) inside the gate and ln|S| of S ~ 1.5 I
    d2 = np.minimum(rng.chisquare(dims), chi2.ppf(0.999, dims))
    log_lik = -0.5 * (d2 + dims * np.log(1.5) + dims * LOG_2PI)
    return n, n_d, track, det, log_lik


def kb_run(params: tuple, k: int):
    return jpda_marginals(*params, exact_max=0, k=k)


def scan_clusters(n: int, rng: np.random.Generator):
    """(n_t, n_d, track, det, log_lik) of a whole scan of n targets (module docstring)."""
    half = 50.0 * np.sqrt(n)
    pred = rng.uniform(-half, half, (n, 2))
    seen = rng.random(n) < 0.9
    z_true = pred[seen] + rng.normal(0.0, np.sqrt(55.0), (int(seen.sum()), 2))
    z = np.concatenate([z_true, rng.uniform(-half, half, (n // 5, 2))])
    d2 = np.sum((z[None, :, :] - pred[:, None, :]) ** 2, axis=-1) / 55.0
    track, det = np.nonzero(d2 <= chi2.ppf(0.999, 2))
    log_lik = -0.5 * (d2[track, det] + 2 * np.log(55.0) + 2 * LOG_2PI)
    return n, len(z), track, det, log_lik


def max_error(a, b) -> float:
    return max(
        float(np.abs(a.pair - b.pair).max(initial=0.0)),
        float(np.abs(a.miss - b.miss).max(initial=0.0)),
        float(np.abs(a.none - b.none).max(initial=0.0)),
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--k", type=int, default=200)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    p_d, beta_fd, beta_nt = 0.9, 1e-4, 1e-5
    rows = []
    print(
        f"{'case':6} {'n_t':>4} {'n_d':>4} {'pairs':>5} {'C':>3} {'W':>3} {'exact ms':>9} "
        f"{'k-best ms':>9} {'k-best err':>10} {'bound':>8}"
    )
    sizes = {
        "row": (2, 4, 8, 12, 16, 24, 32, 64),
        "dense": (2, 4, 6, 8, 10, 12, 14, 16),
        "scan": (100, 1000),
    }
    for case, make in (("row", row_cluster), ("dense", dense_cluster), ("scan", scan_clusters)):
        for n in sizes[case]:
            rng = np.random.default_rng([args.seed, n, list(sizes).index(case)])
            n_t, n_d, track, det, ll = make(n, rng)
            params = (n_t, n_d, track, det, ll, p_d, beta_fd, beta_nt)
            exact = jpda_marginals(*params)
            n_clusters = exact.log_norm.size
            nt_c = np.bincount(exact.track_cluster, minlength=n_clusters)
            nd_c = np.bincount(exact.det_cluster, minlength=n_clusters)
            c_max = int(np.minimum(nt_c, nd_c).max(initial=0))
            width = int(exact.width.max(initial=0))
            kb = jpda_marginals(*params, exact_max=0, k=args.k)
            if not exact.exact.all():  # above the exact limit: the k-best time only
                t_kbest = median_ms(lambda p=params: kb_run(p, args.k), args.repeats)
                print(f"{case:6} {n_t:4d} {n_d:4d} {len(track):5d} {c_max:3d} {width:3d} {'-':>9} "
                      f"{t_kbest:9.2f} {'-':>10} {'-':>8}")  # fmt: skip
                continue
            t_exact = median_ms(lambda p=params: jpda_marginals(*p), args.repeats)
            t_kbest = median_ms(lambda p=params: kb_run(p, args.k), args.repeats)
            err = max_error(exact, kb)
            bound = 1.0 - float(np.exp(np.sum(kb.log_norm) - np.sum(exact.log_norm)))
            biggest = int(nt_c.max(initial=0))
            width = int(exact.width.max(initial=0))
            rows.append(
                dict(
                    case=case, n_tracks=n_t, n_dets=n_d, pairs=int(len(track)),
                    largest_cluster_tracks=biggest, min_side=c_max, width=width,
                    exact_ms=t_exact,
                    kbest_ms=t_kbest, k=args.k, kbest_max_error=err, kbest_bound=bound,
                )
            )  # fmt: skip
            print(
                f"{case:6} {n_t:4d} {n_d:4d} {len(track):5d} {c_max:3d} {width:3d} {t_exact:9.2f} "
                f"{t_kbest:9.2f} {err:10.2e} {bound:8.2e}"
            )
    write_json(
        args.json,
        dict(exact_max=EXACT_MAX, repeats=args.repeats, seed=args.seed, cases=rows),
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
