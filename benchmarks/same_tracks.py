"""Whether two versions of the package give the same tracks on bench_quality's loads.

    PYTHONPATH=OLD python benchmarks/same_tracks.py dump old.npz
    PYTHONPATH=. python benchmarks/same_tracks.py dump new.npz
    python benchmarks/same_tracks.py compare old.npz new.npz

``dump`` steps every strategy (``--strategies``, default gnn-maha, gnn-assoll, jpda, mht) over
the benchmark load at N = 10, 50, 200 targets, seeds 0 and 1, with and without clutter
(``--frames`` frames, default 60), and over the IMM scenarios of the library (:data:`IMM_SCENARIOS`,
each simulated with its own seed: two-model and three-model IMM tracks in 2-D and 3-D), and
saves the ids, states and covariances that every ``Tracker.step`` returned (an IMM track's
mode probabilities too). ``compare`` names every run whose ids differ at some frame and prints
the largest absolute difference of the states and covariances of the others (0.0: bitwise the
same). A speed change that should change no result is checked with it before its timings mean
anything.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import bench_quality as bq
import numpy as np

from tracker.runner.run import run_frames
from tracker.runner.variants import parse_variants
from tracker.simulation.scenario import load_scenario
from tracker.simulation.simulate import simulate

SIZES = (10, 50, 200)
SEEDS = (0, 1)
#: The scenario library's IMM scenarios (paths from the repository's root).
IMM_SCENARIOS = (
    "scenarios/maneuvering_imm.yaml",
    "scenarios/maneuvering_crossing_imm.yaml",
    "scenarios/air_3d_imm.yaml",
)
REPO = Path(__file__).resolve().parents[1]


def dump(path: str, strategies: list[str], frames: int) -> None:
    """Save every frame's ids, states and covariances of every run (one npz entry per array)."""
    out: dict[str, np.ndarray] = {}
    for strategy in strategies:
        variant = parse_variants([strategy])[0]
        for n in SIZES:
            for seed in SEEDS:
                for clutter in (True, False):
                    load, _ = bq.build_load(n, frames, seed, clutter)
                    tracker = bq.make_tracker(variant, clutter)
                    run = f"{strategy}|{n}|{seed}|{'clutter' if clutter else 'no-clutter'}"
                    for k, (t, dets) in enumerate(load):
                        tracks = tracker.step(t, dets)
                        out[f"{run}|{k}|ids"] = np.array(tracks.ids)
                        out[f"{run}|{k}|x"] = np.array(tracks.states)
                        out[f"{run}|{k}|P"] = np.array(tracks.covariances)
    for name in IMM_SCENARIOS:
        scenario = load_scenario(REPO / name)
        frames_of = simulate(scenario, scenario.seed)
        for strategy in strategies:
            result = run_frames(scenario, frames_of, strategy)
            run = f"{strategy}|{Path(name).stem}"
            for k, tracks in enumerate(result.tracks):
                out[f"{run}|{k}|ids"] = np.array([t.id for t in tracks], np.int64)
                out[f"{run}|{k}|x"] = np.array([t.state for t in tracks])
                out[f"{run}|{k}|P"] = np.array([t.covariance for t in tracks])
                modes = [t.mode_probabilities for t in tracks if t.mode_probabilities is not None]
                out[f"{run}|{k}|mu"] = np.array(modes)
    np.savez_compressed(path, **out)


def compare(path_a: str, path_b: str) -> int:
    """Print the runs whose ids differ and the largest state/covariance difference; 1 if some
    run's ids differ or the files hold different runs, else 0."""
    a, b = np.load(path_a), np.load(path_b)
    if set(a.files) != set(b.files):
        print("the files hold different runs or frames")
        return 1
    runs = sorted({key.rsplit("|", 2)[0] for key in a.files})
    differ, worst = [], 0.0
    for run in runs:
        frames = sorted(
            {int(key.rsplit("|", 2)[1]) for key in a.files if key.startswith(run + "|")}
        )
        for k in frames:
            ids_a, ids_b = a[f"{run}|{k}|ids"], b[f"{run}|{k}|ids"]
            if ids_a.shape != ids_b.shape or np.any(ids_a != ids_b):
                differ.append(f"{run} (frame {k})")
                break
            for name in ("x", "P", "mu"):
                if f"{run}|{k}|{name}" not in a.files:
                    continue
                va, vb = a[f"{run}|{k}|{name}"], b[f"{run}|{k}|{name}"]
                if va.size:
                    worst = max(worst, float(np.max(np.abs(va - vb))))
    print(f"runs: {len(runs)}; runs with different ids: {len(differ)}")
    for name in differ:
        print(f"  {name}")
    print(f"largest |state, covariance or mode probability difference| of the others: {worst:.3g}")
    return 1 if differ else 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    d = sub.add_parser("dump", help="step every strategy over the loads and save the tracks")
    d.add_argument("out")
    d.add_argument("--strategies", default="gnn-maha,gnn-assoll,jpda,mht")
    d.add_argument("--frames", type=int, default=60)
    c = sub.add_parser("compare", help="compare two dumps")
    c.add_argument("a")
    c.add_argument("b")
    args = parser.parse_args()
    if args.command == "dump":
        dump(args.out, args.strategies.split(","), args.frames)
        return 0
    return compare(args.a, args.b)


if __name__ == "__main__":
    raise SystemExit(main())
