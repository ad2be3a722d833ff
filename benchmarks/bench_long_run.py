"""Long run: a tracker over 100,000 scans of a births/deaths load, tracks streamed to disk.

    python benchmarks/bench_long_run.py                       # 100,000 scans, gnn-maha
    python benchmarks/bench_long_run.py --scans 20000 --strategy mht --out long.csv

The load is generated scan by scan (never held in memory): targets are born at ``--birth-rate``
per scan uniformly in [-1000, 1000]^2 m with speeds uniform in [-10, 10] m/s per axis, survive
each scan with probability ``--survival`` (a few alive at a time: birth rate / (1 - survival) on
average), move with continuous white-noise acceleration q = 0.05 m^2/s^3, are detected with
P_D 0.9 and R = diag(25, 25) m^2; Poisson clutter (mean ``--clutter`` per scan) is uniform over
the area. Every scan is one ``Tracker.step`` with an array scan; the live tracks after it go to
``--out`` as ``tracks.csv`` rows (``tracker.runner.track_rows``) through
``tracker.io.atomic_open``, so the file appears complete at the end or not at all.

Printed at each checkpoint (1k, 10k, 100k scans by default): the peak resident set size of the
process (``resource.getrusage``), its current RSS (/proc/self/statm), the live tracks and the
tracks started so far. Memory that does not grow with the scans shows as equal figures at the
checkpoints. ``--tracemalloc`` also reports the Python heap traced by tracemalloc (slower).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import resource
import sys
import tempfile
import time
import tracemalloc
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tracker.association.strategy import AssociationParams
from tracker.core import Tracker
from tracker.filters.measurement import H1, MeasurementModel
from tracker.filters.motion import ConstantVelocity
from tracker.io import atomic_open
from tracker.runner import TRACK_COLUMNS, track_rows


@dataclass(frozen=True)
class ArrayScanData:
    """An array scan (``tracker.scan.ArrayScan``): one model, ``z (m, 2)``, ``R (m, 2, 2)``."""

    model: MeasurementModel
    z: np.ndarray
    R: np.ndarray


def births_deaths_scans(
    n_scans: int,
    seed: int = 0,
    birth_rate: float = 0.05,
    survival: float = 0.99,
    clutter: float = 1.0,
    p_d: float = 0.9,
    dt: float = 1.0,
    q: float = 0.05,
    r_var: float = 25.0,
    half_width: float = 1000.0,
) -> Iterator[tuple[float, ArrayScanData, int]]:
    """(time, scan, targets alive) of every scan, generated on the fly from one seeded Generator.

    Draw order per scan: deaths, births (count, state), motion noise, detection, measurement
    noise, clutter count, clutter positions.
    """
    rng = np.random.default_rng(seed)
    motion = ConstantVelocity(q=q)
    F, LQ = motion.F(dt), np.linalg.cholesky(motion.Q(dt))
    sd = np.sqrt(r_var)
    x = np.zeros((0, 4))
    for k in range(n_scans):
        x = x[rng.random(len(x)) < survival]
        n_new = rng.poisson(birth_rate)
        born = np.concatenate(
            [rng.uniform(-half_width, half_width, (n_new, 2)), rng.uniform(-10, 10, (n_new, 2))],
            axis=1,
        )
        x = x @ F.T + rng.standard_normal(x.shape) @ LQ.T
        x = np.concatenate([x, born])
        seen = rng.random(len(x)) < p_d
        z = x[seen, :2] + sd * rng.standard_normal((int(seen.sum()), 2))
        zc = rng.uniform(-half_width, half_width, (rng.poisson(clutter), 2))
        zs = np.concatenate([z, zc])
        R = np.broadcast_to(r_var * np.eye(2), (len(zs), 2, 2))
        yield k * dt, ArrayScanData(H1, zs, R), len(x)


def current_rss_mb() -> float:
    """Resident set size now [MiB] (Linux /proc; nan elsewhere)."""
    try:
        pages = int(Path("/proc/self/statm").read_text().split()[1])
    except (OSError, ValueError, IndexError):
        return float("nan")
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


def peak_rss_mb() -> float:
    """Peak resident set size of the process so far [MiB] (ru_maxrss is in KiB on Linux)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def long_run(
    n_scans: int,
    out: str | Path,
    strategy: str = "gnn-maha",
    checkpoints: tuple[int, ...] = (1_000, 10_000, 100_000),
    seed: int = 0,
    clutter: float = 1.0,
    trace: bool = False,
    report=print,
) -> list[dict]:
    """Run the load through a tracker, streaming ``tracks.csv`` rows to ``out``; return one
    record per checkpoint (scans, peak and current RSS [MiB], traced heap [MiB], live tracks,
    tracks started)."""
    tracker = Tracker(strategy=strategy, params=AssociationParams(p_d=0.9, beta_fd=1e-7))
    marks = sorted(c for c in checkpoints if c <= n_scans)
    if trace:
        tracemalloc.start()
    records = []
    t0 = time.perf_counter()
    with atomic_open(out) as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(TRACK_COLUMNS)
        for k, (t, scan, _alive) in enumerate(births_deaths_scans(n_scans, seed, clutter=clutter)):
            tracks = tracker.step(t, scan)
            w.writerows(track_rows(k, t, tracks))
            if marks and k + 1 == marks[0]:
                marks.pop(0)
                rec = {
                    "scans": k + 1,
                    "seconds": round(time.perf_counter() - t0, 1),
                    "peak_rss_mib": round(peak_rss_mb(), 1),
                    "rss_mib": round(current_rss_mb(), 1),
                    "traced_mib": round(tracemalloc.get_traced_memory()[0] / 2**20, 3)
                    if trace
                    else None,
                    "live_tracks": len(tracks),
                    "tracks_started": tracker._next_id,
                }
                records.append(rec)
                report(json.dumps(rec))
    if trace:
        tracemalloc.stop()
    return records


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scans", type=int, default=100_000)
    p.add_argument("--strategy", default="gnn-maha")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--clutter", type=float, default=1.0, help="mean clutter per scan")
    p.add_argument("--out", help="tracks CSV (default: a temporary file, removed at the end)")
    p.add_argument("--tracemalloc", action="store_true", help="also trace the Python heap")
    p.add_argument("--json", help="write the checkpoint records here")
    args = p.parse_args(argv)
    checkpoints = tuple(c for c in (1_000, 10_000, 100_000) if c < args.scans) + (args.scans,)
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out or os.path.join(tmp, "tracks.csv")
        print(f"{args.scans} scans, {args.strategy}, tracks streamed to {out}", file=sys.stderr)
        records = long_run(
            args.scans, out, args.strategy, checkpoints, args.seed, args.clutter, args.tracemalloc
        )
        size = os.path.getsize(out)
        print(f"wrote {size / 1e6:.1f} MB of tracks", file=sys.stderr)
    if args.json:
        Path(args.json).write_text(json.dumps(records, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
