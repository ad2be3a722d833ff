"""Shared helpers for the benchmarks: the standard multi-target load and timing."""

from __future__ import annotations

import json
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from tracker.filters.motion import ConstantVelocity
from tracker.types import CLUTTER, Detection


def standard_load(
    n_targets: int,
    frames: int = 100,
    seed: int = 0,
    dt: float = 1.0,
    q: float = 0.05,
    r_var: float = 25.0,
    p_d: float = 0.9,
    clutter_mean: float = 20.0,
    half_width: float = 1000.0,
) -> list[tuple[float, list[Detection]]]:
    """The benchmark load of the foundation issue: targets uniform in [-1000, 1000]^2 m with
    speeds uniform in [-10, 10] m/s per axis, continuous white-noise acceleration q per axis,
    position measurements with R = r_var I, P_D, Poisson clutter uniform over the area."""
    frames_out, _ = standard_load_with_truth(
        n_targets, frames, seed, dt, q, r_var, p_d, clutter_mean, half_width
    )
    return frames_out


def standard_load_with_truth(
    n_targets: int,
    frames: int = 100,
    seed: int = 0,
    dt: float = 1.0,
    q: float = 0.05,
    r_var: float = 25.0,
    p_d: float = 0.9,
    clutter_mean: float = 20.0,
    half_width: float = 1000.0,
) -> tuple[list[tuple[float, list[Detection]]], list[np.ndarray]]:
    """:func:`standard_load` and the true states per frame, ``(n_targets, 4)`` arrays (row i is
    the target of origin i). The same arguments give the same detections as ``standard_load``."""
    rng = np.random.default_rng(seed)
    x = np.concatenate(
        [
            rng.uniform(-half_width, half_width, (n_targets, 2)),
            rng.uniform(-10, 10, (n_targets, 2)),
        ],
        axis=1,
    )
    motion = ConstantVelocity(q=q)
    F, Q = motion.F(dt), motion.Q(dt)
    LQ = np.linalg.cholesky(Q)
    R = r_var * np.eye(2)
    out = []
    truth = []
    for k in range(frames):
        if k:
            x = x @ F.T + rng.standard_normal(x.shape) @ LQ.T
        truth.append(x.copy())
        seen = rng.random(n_targets) < p_d
        z = x[seen, :2] + rng.normal(scale=np.sqrt(r_var), size=(int(seen.sum()), 2))
        n_c = rng.poisson(clutter_mean)
        zc = rng.uniform(-half_width, half_width, (n_c, 2))
        origin = np.concatenate([np.flatnonzero(seen), np.full(n_c, CLUTTER)])
        zs = np.concatenate([z, zc])
        order = rng.permutation(len(zs))
        dets = [Detection(zs[i], R, time=k * dt, origin=int(origin[i])) for i in order]
        out.append((k * dt, dets))
    return out, truth


def median_time(fn: Callable[[], object], repeats: int) -> tuple[float, list[float]]:
    """Median wall time [s] of ``repeats`` calls (after one warm-up call)."""
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), times


def write_json(path: str | None, payload: dict) -> None:
    if path:
        Path(path).write_text(json.dumps(payload, indent=2) + "\n")
