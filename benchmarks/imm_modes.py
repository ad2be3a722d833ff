"""IMM mode probabilities against the truth's maneuvers, and the time to re-acquire a target.

    cd benchmarks && python imm_modes.py [--scenario ../scenarios/maneuvering_imm.yaml]
        [--runs 10] [--seed 0] [--strategies gnn-maha gnn-assoll mht jpda] [--turning 0.02]
        [--plot ../docs/figures/imm_mode_probabilities.png] [--plot-strategy S] [--json FILE]

Each run simulates the scenario once (seed, seed + 1, ...) and tracks the same frames with every
strategy under the scenario's IMM tracks. Per frame the confirmed tracks are assigned to the
truth by GOSPA (the scenario's c and p, as ``tracker run`` scores them); an assigned track's
probability of the turn model (the IMM's second model: ``motion.imm.models`` [cv, ct]) is
counted in the turns when its target's heading turns faster than ``--turning`` rad/s at that
frame (bench_motion.turning), on the straight legs otherwise. Reported per strategy:

- the mean turn-model probability in the turns and on the straight legs;
- the delay from a turn's first frame to the first frame (within the turn) at which the track
  holding the target gives the turn model a probability above 0.5, median over turns that are
  held at their start ("never" when the probability stays below 0.5 through the turn);
- the time to re-acquire: for every interval in which a target alive is held by no confirmed
  track after having been held, its length, mean and maximum over all such gaps, and their
  number per run.

A strategy label may name a single motion model of the scenario's ``tracker.motions``
(``gnn-assoll:motion=cv``): its rows have the times to re-acquire and no probabilities.

``--plot`` draws the first run's turn-model probability over time for each target (the track
holding it, frame by frame) under ``--plot-strategy`` (default: the first), with the target's
turns shaded.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
from pathlib import Path

import numpy as np
from bench_motion import turning

from tracker.metrics import gospa_assignment
from tracker.runner.build import build_tracker
from tracker.runner.loop import track_frames
from tracker.simulation.scenario import load_scenario
from tracker.simulation.simulate import simulate

HERE = Path(__file__).resolve().parent
TURN_MODEL = 1  # the index of the coordinated turn in the scenario's IMM models


def track_run(scenario, frames, strategy: str) -> list[dict[int, float]]:
    """Per frame, for every truth id alive: the held track's turn-model probability (nan:
    not held by a confirmed track; inf: held by a single-model track)."""
    tracker = build_tracker(scenario, strategy)
    c, p = scenario.gospa_c, scenario.gospa_p
    mu: list[dict[int, float]] = []
    for tf in track_frames(tracker, scenario, frames):
        f = tf.frame
        truth = f.truth_states[:, list(f.truth_state.position)]
        conf = [t for t in tf.tracks if t.confirmed]
        est = np.array([t.position for t in conf]).reshape(-1, truth.shape[1])
        row = {int(i): math.nan for i in f.truth_ids}
        for a, b in gospa_assignment(truth, est, c=c, p=p):
            probs = conf[b].mode_probabilities  # None: a single-model track (held: inf)
            row[int(f.truth_ids[a])] = math.inf if probs is None else float(probs[TURN_MODEL])
        mu.append(row)
    return mu


def turn_segments(flags: list[bool]) -> list[tuple[int, int]]:
    """(first, last + 1) of every run of True in ``flags``."""
    out, start = [], None
    for k, f in enumerate([*flags, False]):
        if f and start is None:
            start = k
        elif not f and start is not None:
            out.append((start, k))
            start = None
    return out


def score(frames, turns: list[dict[int, bool]], mu: list[dict[int, float]]) -> dict:
    """Probabilities in turns and on straight legs, delays, re-acquisition gaps of one run."""
    dt = frames[1].time - frames[0].time if len(frames) > 1 else 1.0
    in_turn: list[float] = []
    straight: list[float] = []
    delays: list[float] = []
    never = 0
    gaps: list[float] = []
    ids = sorted({i for row in mu for i in row})
    for i in ids:
        alive = [k for k in range(len(frames)) if i in mu[k]]
        flags = [turns[k].get(i, False) for k in alive]
        values = [mu[k][i] for k in alive]
        for v, f in zip(values, flags, strict=True):
            if math.isfinite(v):
                (in_turn if f else straight).append(v)
        for a, b in turn_segments(flags):
            if not math.isfinite(values[a]):
                continue  # not held at the turn's start
            above = [k for k in range(a, b) if values[k] > 0.5]
            if above:
                delays.append((above[0] - a) * dt)
            else:
                never += 1
        held = [not math.isnan(v) for v in values]
        seen, start = False, None
        for k, h in enumerate(held):
            if h:
                if start is not None:
                    gaps.append((k - start) * dt)
                    start = None
                seen = True
            elif seen and start is None:
                start = k
    return {
        "in_turn": in_turn,
        "straight": straight,
        "delays": delays,
        "never": never,
        "gaps": gaps,
    }


def plot(path: Path, frames, turns, mu, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    ids = sorted({i for row in mu for i in row})
    fig, axes = plt.subplots(len(ids), 1, figsize=(8, 1.3 * len(ids) + 0.8), sharex=True)
    times = np.array([f.time for f in frames])
    for ax, i in zip(np.atleast_1d(axes), ids, strict=True):
        alive = [k for k in range(len(frames)) if i in mu[k]]
        flags = [turns[k].get(i, False) for k in alive]
        for a, b in turn_segments(flags):
            ax.axvspan(times[alive[a]], times[alive[b - 1]], color="0.85", lw=0)
        ax.plot(times[alive], [mu[k][i] for k in alive], color="C3", lw=1.4)
        ax.set_ylim(-0.05, 1.05)
        ax.set_yticks([0, 0.5, 1])
        ax.set_ylabel(f"target {i}", fontsize=8)
        ax.grid(True, alpha=0.3)
    np.atleast_1d(axes)[-1].set_xlabel("time [s]")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100, metadata={"Software": None})
    plt.close(fig)


def _shown(value: float, fmt: str) -> str:
    """A table entry: n/a for a figure a single-model strategy does not have."""
    return "n/a" if math.isnan(value) else format(value, fmt)


def _turns(row: dict) -> str:
    """Turns detected / never (n/a for a single-model strategy)."""
    if math.isnan(row["mu_turn"]):
        return "n/a"
    return f"{row['turns_detected']} / {row['turns_never']}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default=str(HERE.parent / "scenarios" / "maneuvering_imm.yaml"))
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--strategies", nargs="+", default=["gnn-maha", "gnn-assoll", "mht", "jpda"])
    ap.add_argument("--turning", type=float, default=0.02, help="rad/s: a target in a turn")
    ap.add_argument("--plot", type=Path)
    ap.add_argument("--plot-strategy", help="the strategy drawn (default: the first)")
    ap.add_argument("--json")
    args = ap.parse_args()
    scenario = load_scenario(args.scenario)
    results: dict[str, list[dict]] = {s: [] for s in args.strategies}
    for run in range(args.runs):
        frames = simulate(scenario, args.seed + run)
        turns = turning(frames, args.turning)
        for s in args.strategies:
            mu = track_run(scenario, frames, s)
            results[s].append(score(frames, turns, mu))
            if run == 0 and s == (args.plot_strategy or args.strategies[0]) and args.plot:
                title = (
                    f"{scenario.name}, seed {args.seed}, {s}: the turn model's probability\n"
                    "in the track holding each target (its turns shaded; gaps: held by none)"
                )
                plot(args.plot, frames, turns, mu, title)
    rows = []
    for s, runs in results.items():
        in_turn = [v for r in runs for v in r["in_turn"]]
        straight = [v for r in runs for v in r["straight"]]
        delays = [v for r in runs for v in r["delays"]]
        gaps = [v for r in runs for v in r["gaps"]]
        rows.append(
            {
                "strategy": s,
                "mu_turn": float(np.mean(in_turn)) if in_turn else math.nan,
                "mu_straight": float(np.mean(straight)) if straight else math.nan,
                "delay_median": statistics.median(delays) if delays else math.nan,
                "turns_detected": len(delays),
                "turns_never": sum(r["never"] for r in runs),
                "gaps_per_run": len(gaps) / len(runs),
                "reacquire_mean": float(np.mean(gaps)) if gaps else math.nan,
                "reacquire_max": max(gaps) if gaps else math.nan,
            }
        )
    print(
        "| strategy | turn-model probability in turns | on straight legs | delay to > 0.5 s"
        " (median) | turns detected / never | gaps per run | time to re-acquire s (mean, max) |"
    )
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['strategy']} | {_shown(r['mu_turn'], '.3f')} |"
            f" {_shown(r['mu_straight'], '.3f')} |"
            f" {_shown(r['delay_median'], '.1f')} | {_turns(r)} |"
            f" {r['gaps_per_run']:.1f} | {r['reacquire_mean']:.1f}, {r['reacquire_max']:.0f} |"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")


if __name__ == "__main__":
    main()
