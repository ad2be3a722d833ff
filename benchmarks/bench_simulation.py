"""Simulation benchmark: 1,000 targets x 1,000 frames with clutter.

    python benchmarks/bench_simulation.py [--repeats 3] [--random-r] [--write]
        [--json FILE]

The load: a random group of 1,000 targets uniform in [-1000, 1000]^2 m with speeds uniform in
[-10, 10] m/s per axis, q = 0.05 m^2/s^3, 1,000 frames at dt = 1 s; one H1 sensor with P_D 0.9,
R = 25 I (or, with ``--random-r``, the paper's random rotated-diagonal R per detection, variances
in [0.01, 12]) and Poisson clutter with mean 20 per scan: about 920,000 detections.

Reported (medians of ``--repeats`` runs, after one warm-up):

1. ``simulate``: truth and detections as arrays (``SensorScan``), the generation itself;
2. building the ``Detection`` objects of every scan (``SensorScan.detections``), what the tracker
   takes today, and per object;
3. for scale, the bare cost of a frozen-dataclass instance without ``__post_init__``;
4. with ``--write``: writing ``truth.jsonl`` and ``detections.jsonl`` (and their size).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
from common import median_time, write_json

from tracker.simulation.recorded import write_recording
from tracker.simulation.scenario import scenario_from_text
from tracker.simulation.simulate import simulate
from tracker.types import Detection

SCENARIO = """\
name: bench
seed: 1
timing: {{frames: {frames}, dt: 1.0}}
region: {{x: [-1000, 1000], y: [-1000, 1000]}}
targets:
  - group:
      count: {targets}
      box: {{x: [-1000, 1000], y: [-1000, 1000], vx: [-10, 10], vy: [-10, 10]}}
      motion: {{q: 0.05}}
sensors:
  - name: radar
    model: H1
    p_d: 0.9
    clutter: {{rate: 20}}
    noise: {{R: {R}}}
"""


def load(targets: int, frames: int, random_r: bool):
    R = "{random: {variances: [0.01, 12]}}" if random_r else "[[25, 0], [0, 25]]"
    return scenario_from_text(SCENARIO.format(targets=targets, frames=frames, R=R), "bench.yaml")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--targets", type=int, default=1000)
    ap.add_argument("--frames", type=int, default=1000)
    ap.add_argument("--random-r", action="store_true")
    ap.add_argument("--write", action="store_true", help="also time writing the JSON Lines files")
    ap.add_argument("--json", help="save the figures to this file")
    args = ap.parse_args()
    s = load(args.targets, args.frames, args.random_r)

    t_sim, _ = median_time(lambda: simulate(s), args.repeats)
    frames = simulate(s)
    n_det = sum(f.n_detections for f in frames)

    def build_objects():
        fresh = simulate(s)
        t0 = time.perf_counter()
        n = sum(len(sc.detections) for f in fresh for sc in f.scans)
        return time.perf_counter() - t0, n

    build_objects()
    t_obj = float(np.median([build_objects()[0] for _ in range(args.repeats)]))

    z = np.zeros((n_det, 2))
    R = np.broadcast_to(25.0 * np.eye(2), (n_det, 2, 2))

    def bare():
        new = object.__new__
        for k in range(n_det):
            d = new(Detection)
            d.__dict__.update(z=z[k], R=R[k], time=0.0, sensor="radar", origin=-1)

    t_bare, _ = median_time(bare, args.repeats)

    out = {
        "targets": args.targets,
        "frames": args.frames,
        "random_r": args.random_r,
        "detections": n_det,
        "simulate_s": t_sim,
        "detection_objects_s": t_obj,
        "detection_object_us": 1e6 * t_obj / n_det,
        "bare_object_s": t_bare,
    }
    if args.write:
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            write_recording(frames, d)
            out["write_s"] = time.perf_counter() - t0
            out["write_mb"] = sum(p.stat().st_size for p in Path(d).iterdir()) / 1e6

    print(
        f"{args.targets} targets x {args.frames} frames, clutter 20/scan, "
        f"{'random' if args.random_r else 'fixed'} R: {n_det} detections"
    )
    print(f"  simulate (arrays)             {t_sim:8.3f} s")
    per = out["detection_object_us"]
    print(f"  Detection objects             {t_obj:8.3f} s  ({per:.2f} us each)")
    print(f"  bare object, no __post_init__ {t_bare:8.3f} s")
    if args.write:
        print(
            f"  write JSON Lines              {out['write_s']:8.3f} s  ({out['write_mb']:.0f} MB)"
        )
    write_json(args.json, out)


if __name__ == "__main__":
    main()
