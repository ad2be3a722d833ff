"""Motion models on the same detections: position error in the turns and on the straight legs.

    cd benchmarks && python bench_motion.py [--scenario ../scenarios/maneuvering.yaml]
        [--runs 10] [--seed 0] [--variants LABEL ...] [--json FILE]

Each run simulates the scenario once (seed, seed + 1, ...) and tracks the same frames with every
variant (``NAME:motion=M,filter=F`` labels of ``tracker compare``: the models of the scenario's
``tracker.motions``). Per frame the confirmed tracks are assigned to the truth by GOSPA
(the scenario's c and p, as ``tracker run`` scores them); every assigned pair's position error
is counted in the turns when its target's heading turns faster than ``--turning`` rad/s at
that frame (central difference of the truth's velocity headings), on the straight legs
otherwise. Reported per variant: position RMSE in the turns and on the straight legs (metres,
over all runs' assigned pairs, with the standard error over runs), the targets missed per
frame in each, mean GOSPA, and ms per frame. The study is for choosing a motion model: a
lower RMSE in the turns at a similar RMSE on the straight legs is what a turn model buys.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time
from pathlib import Path

import numpy as np

from tracker.metrics import gospa, gospa_assignment
from tracker.runner.build import build_tracker
from tracker.runner.loop import track_frames
from tracker.simulation.scenario import load_scenario
from tracker.simulation.simulate import simulate

HERE = Path(__file__).resolve().parent
DEFAULT_VARIANTS = (
    "gnn-assoll:motion=cv",
    "gnn-assoll:motion=ct,filter=ekf",
    "gnn-assoll:motion=ct,filter=ukf",
)


def turning(frames: list, threshold: float) -> list[dict[int, bool]]:
    """Per frame, for every truth id alive, whether its heading turns faster than
    ``threshold`` rad/s (central difference over the neighbouring frames it is alive in)."""
    heading: list[dict[int, float]] = []
    for f in frames:
        vel = f.truth_states[:, list(f.truth_state.velocity)][:, :2]
        heading.append(
            {int(i): math.atan2(v[1], v[0]) for i, v in zip(f.truth_ids, vel, strict=True)}
        )
    out = []
    for k in range(len(frames)):
        flags = {}
        for i in heading[k]:
            lo = k - 1 if k > 0 and i in heading[k - 1] else k
            hi = k + 1 if k + 1 < len(frames) and i in heading[k + 1] else k
            if hi == lo:
                flags[i] = False
                continue
            turn = (heading[hi][i] - heading[lo][i] + math.pi) % (2 * math.pi) - math.pi
            flags[i] = abs(turn) / (frames[hi].time - frames[lo].time) > threshold
        out.append(flags)
    return out


def score_run(scenario, frames, label: str, turns: list[dict[int, bool]]) -> dict:
    """One variant over one run's frames: squared errors and misses in turns / straight."""
    tracker = build_tracker(scenario, label)
    c, p = scenario.gospa_c, scenario.gospa_p
    sq = {True: 0.0, False: 0.0}
    n = {True: 0, False: 0}
    missed = {True: 0, False: 0}
    alive = {True: 0, False: 0}
    gospas = []
    t0 = time.perf_counter()
    for tf in track_frames(tracker, scenario, frames):
        f = tf.frame
        truth = f.truth_states[:, list(f.truth_state.position)]
        conf = [t for t in tf.tracks if t.confirmed]
        est = np.array([t.position for t in conf]).reshape(-1, truth.shape[1])
        pairs = gospa_assignment(truth, est, c=c, p=p)
        gospas.append(gospa(truth, est, c, p).total)
        held = set()
        for a, b in pairs:
            flag = turns[f.index][int(f.truth_ids[a])]
            d = truth[a] - est[b]
            sq[flag] += float(d @ d)
            n[flag] += 1
            held.add(int(a))
        for a, i in enumerate(f.truth_ids):
            flag = turns[f.index][int(i)]
            alive[flag] += 1
            missed[flag] += a not in held
    ms = 1e3 * (time.perf_counter() - t0) / max(len(frames), 1)
    return {"sq": sq, "n": n, "missed": missed, "alive": alive, "gospa": gospas, "ms": ms}


def summarise(label: str, runs: list[dict]) -> dict:
    """RMSE over all runs' pairs with the standard error of the per-run RMSE."""
    row: dict = {"variant": label}
    for flag, name in ((True, "turn"), (False, "straight")):
        sq = sum(r["sq"][flag] for r in runs)
        n = sum(r["n"][flag] for r in runs)
        per_run = [math.sqrt(r["sq"][flag] / r["n"][flag]) for r in runs if r["n"][flag]]
        se = statistics.stdev(per_run) / math.sqrt(len(per_run)) if len(per_run) > 1 else math.nan
        row[f"rmse_{name}"] = math.sqrt(sq / n) if n else math.nan
        row[f"rmse_{name}_se"] = se
        row[f"missed_{name}"] = sum(r["missed"][flag] for r in runs) / max(
            sum(r["alive"][flag] for r in runs), 1
        )
        row[f"pairs_{name}"] = n
    row["gospa"] = float(np.mean([g for r in runs for g in r["gospa"]]))
    row["ms_per_frame"] = statistics.median(r["ms"] for r in runs)
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default=str(HERE.parent / "scenarios" / "maneuvering.yaml"))
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--variants", nargs="+", default=list(DEFAULT_VARIANTS))
    ap.add_argument("--turning", type=float, default=0.02, help="rad/s: a target in a turn")
    ap.add_argument("--json")
    args = ap.parse_args()
    scenario = load_scenario(args.scenario)
    results: dict[str, list[dict]] = {v: [] for v in args.variants}
    for run in range(args.runs):
        frames = simulate(scenario, args.seed + run)
        turns = turning(frames, args.turning)
        for label in args.variants:
            results[label].append(score_run(scenario, frames, label, turns))
    rows = [summarise(label, runs) for label, runs in results.items()]
    print(
        f"{Path(args.scenario).name}: {args.runs} runs (seeds {args.seed}-"
        f"{args.seed + args.runs - 1}), turning above {args.turning:g} rad/s"
    )
    print(
        "| variant | RMSE in turns m | RMSE straight m | missed in turns | missed straight "
        "| mean GOSPA m | ms / frame |"
    )
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['variant']} | {r['rmse_turn']:.2f} +- {r['rmse_turn_se']:.2f} | "
            f"{r['rmse_straight']:.2f} +- {r['rmse_straight_se']:.2f} | "
            f"{100 * r['missed_turn']:.1f} % | {100 * r['missed_straight']:.1f} % | "
            f"{r['gospa']:.2f} | {r['ms_per_frame']:.1f} |"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
