"""Fixed per-scan costs on small arrays: scan validation, the batched Kalman steps, one-point
initiation, and the CPU time of ``Tracker.step``, on bench_quality's load.

    python benchmarks/bench_small.py [--repeats 7] [--step jpda] [--targets 10]

At the sizes of a small scene (10 targets, about 20 clutter detections per scan) these functions
cost the number of numpy calls they make (each 0.5 to 2 us on a tiny array), not arithmetic.
Each function is timed with ``timeit`` on inputs of the load's shapes (a scan of 30 H1
detections; 10 track updates; 20 one-point initiations; 50 predictions): the best of
``--repeats`` samples of 2,000 calls, in us per call. ``--step STRATEGY`` also reports the CPU
time of ``Tracker.step`` per scan (``time.process_time``; the least of 5 passes over 3 seeds x
100 scans). The machine is shared and noisy: compare with another version of the package run in
turn (``PYTHONPATH=OLD python benchmarks/bench_small.py``), not with figures of another day.
"""

from __future__ import annotations

import argparse
import time
import timeit

import bench_quality as bq
import numpy as np

from tracker.filters import kalman
from tracker.filters.measurement import H1
from tracker.filters.motion import ConstantVelocity
from tracker.lifecycle.initiation import OnePointInitiation
from tracker.linalg import cholesky_lower, is_positive_definite, solve_lower
from tracker.runner.variants import parse_variants
from tracker.scan import make_scan


def spd(rng: np.random.Generator, N: int, n: int) -> np.ndarray:
    A = rng.standard_normal((N, n, n))
    return A @ np.swapaxes(A, -1, -2) + n * np.eye(n)


def cases(seed: int = 0) -> dict:
    """name -> zero-argument call, on inputs of the benchmark load's shapes."""
    load = bq.build_load(10, 5, seed, True)[0]
    t, dets = load[3]
    scan = make_scan(t, dets)
    rng = np.random.default_rng(seed)
    P50, x50 = spd(rng, 50, 4), rng.standard_normal((50, 4))
    motion = ConstantVelocity(q=bq.Q)
    F, Q = motion.F(1.0), motion.Q(1.0)
    P10, x10 = spd(rng, 10, 4), rng.standard_normal((10, 4))
    H10, R10 = np.broadcast_to(H1.H, (10, 2, 4)), spd(rng, 10, 2)
    L10 = cholesky_lower(H10 @ P10 @ np.swapaxes(H10, -1, -2) + R10)
    y10 = rng.standard_normal((10, 2))
    R30, R20 = spd(rng, 30, 2), spd(rng, 20, 2)
    L20, b20 = cholesky_lower(R20), rng.standard_normal((20, 2))
    init = OnePointInitiation(velocity_std=bq.VELOCITY_STD)
    det_index = np.arange(min(20, scan.size), dtype=np.intp)
    return {
        f"make_scan ({len(dets)} H1 detections)": lambda: make_scan(t, dets),
        "is_positive_definite (30, 2, 2)": lambda: is_positive_definite(R30),
        "cholesky_lower (20, 2, 2)": lambda: cholesky_lower(R20),
        "solve_lower (20, 2)": lambda: solve_lower(L20, b20),
        "kalman.predict (50 tracks)": lambda: kalman.predict(x50, P50, F, Q),
        "kalman.update_factored (10 tracks, n = 2)": lambda: kalman.update_factored(
            x10, P10, H10, R10, L10, y10
        ),
        f"OnePointInitiation.initiate ({len(det_index)})": lambda: init.initiate(scan, det_index),
    }


def step_ms(strategy: str, targets: int) -> float:
    """Least over 5 passes of the mean CPU ms of Tracker.step per scan (3 seeds x 100 scans)."""
    loads = [bq.build_load(targets, 100, s, True)[0] for s in range(3)]
    variant = parse_variants([strategy])[0]

    def one_pass() -> float:
        total, scans = 0.0, 0
        for load in loads:
            tracker = bq.make_tracker(variant, True)
            for t, dets in load:
                t0 = time.process_time()
                tracker.step(t, dets)
                total += time.process_time() - t0
                scans += 1
        return 1e3 * total / scans

    return min(one_pass() for _ in range(5))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--step", metavar="STRATEGY", help="also time Tracker.step per scan")
    parser.add_argument("--targets", type=int, default=10)
    args = parser.parse_args()
    number = 2000
    for name, fn in cases().items():
        best = min(timeit.repeat(fn, number=number, repeat=args.repeats)) / number
        print(f"{name:45s} {1e6 * best:8.2f} us")
    if args.step:
        ms = step_ms(args.step, args.targets)
        print(f"Tracker.step {args.step}, N = {args.targets}: {ms:.3f} ms CPU per scan")


if __name__ == "__main__":
    main()
