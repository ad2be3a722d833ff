"""Tracking quality of the association strategies on the benchmark load: GOSPA and its parts.

    python benchmarks/bench_quality.py [--strategies gnn-maha,gnn-assoll,mht,jpda]
        [--sizes 10,50,200] [--seeds 3] [--frames 100] [--clutter | --no-clutter] [--quick]
        [--json FILE]

The load is benchmarks/common.py ``standard_load_with_truth`` (100 frames, dt 1 s, targets
uniform in [-1000, 1000]^2 m, speeds U(-10, 10) m/s per axis, q = 0.05 m^2/s^3,
R = diag(25, 25) m^2), in two variants:

* clutter: P_D 0.9, Poisson clutter with mean 20 per frame uniform over the area;
* no clutter: P_D 1, no clutter.

Tracker settings (the same intent as the Stone Soup baseline of vs_stonesoup.py): constant
velocity q = 0.05, gate P_G = chi2.cdf(9, 2) (a Mahalanobis distance of 3), confirmation on 3 of
4 scans and deletion after 5 consecutive misses (``HistoryLogic(3, 4, 5)``), one-point
initiation with velocity std 10 / sqrt(3) m/s (the std of U(-10, 10)), beta_NT = 1e-8 m^-2,
beta_FD = clutter mean / area (20 / 4e6 m^-2) and tracker P_D = 0.9. For the no-clutter load
the tracker uses beta_FD = 1e-9 instead of 0 and P_D = 0.99 instead of 1, so that a false
detection and a missed detection remain possible in the model (gnn-assoll and mht have no
hypothesis at all for a track without a detection in its gate when P_D = 1).

Scored: the confirmed tracks after every frame of the second half of the frames
(``frames // 2`` onwards), against the true positions. Per (strategy, N, load) the mean over the
seeds of the per-frame means of

* GOSPA (c = 50 m, p = 2, alpha = 2) and its parts: the localisation part (sum of squared
  distances of the assigned pairs, m^2), missed targets and false tracks (counts per frame);
* duplicate tracks per frame (``tracker.metrics.duplicates.duplicate_tracks``: false tracks
  within c of a target another track holds);
* distinct confirmed track ids over the whole run (every frame; ideally N), and confirmed tracks
  at the last frame;
* the early window of the same run (the first 30 frames, which the second half does not see:
  tracks born in the first scans, confirmed with a velocity known from three detections): GOSPA
  over frames 15-29 (``gospa_early``) and the duplicate tracks summed over frames 10-29
  (``duplicates_early``: targets held twice after the tracks settled; ideally 0). The first 30
  frames of a longer load are the 30-frame load (the draws are made frame by frame), so these
  are also the figures of a 30-frame run. nan with fewer than 30 frames;
* ms per frame of ``Tracker.step`` over the whole run (median over the seeds).

Every strategy sees the same detections (same seed, same load). ``--strategies`` accepts the
variants of ``tracker compare`` (``NAME:KEY=VALUE,...``, e.g. ``mht:max_hypotheses=100`` or
``gnn-maha:reacquire=false``); ``--gate P`` sets the assignment gate of every tracker.
vs_stonesoup.py imports ``build_load``, ``score_run`` and ``measure`` from here, so that Stone
Soup's tracker is fed and scored identically.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from common import standard_load_with_truth, write_json
from scipy.stats import chi2

import tracker
from tracker import AssociationParams, ConstantVelocity, HistoryLogic, OnePointInitiation, Tracker
from tracker.metrics.duplicates import duplicate_tracks
from tracker.metrics.gospa import gospa
from tracker.runner.variants import Variant, parse_variants
from tracker.types import Detection

AREA = 2000.0 * 2000.0
CLUTTER_MEAN = 20.0  # clutter per frame of the clutter load (--clutter-mean)
P_D = 0.9  # detection probability of the clutter load (--p-d)
GOSPA_C, GOSPA_P, GOSPA_ALPHA = 50.0, 2.0, 2.0
GATE = float(chi2.cdf(9.0, 2))
VELOCITY_STD = 10.0 / math.sqrt(3.0)
BETA_NT = 1e-8
Q = 0.05
EARLY = (15, 30)  # the early window's scored frames (gospa_early), end excluded
EARLY_DUPLICATES = 10  # duplicates_early: frames 10 .. EARLY[1] - 1

Load = list[tuple[float, list[Detection]]]


@dataclass
class Run:
    """What a tracker reported after every frame: confirmed positions (m, 2) and ids (m,)."""

    positions: list[np.ndarray]
    ids: list[np.ndarray]
    seconds: float  # total time spent in the tracker's per-frame step


#: a tracker under test: runs over a load and reports its confirmed tracks per frame
Runner = Callable[[Load, bool], Run]


def build_load(n_targets: int, frames: int, seed: int, clutter: bool) -> tuple[Load, list]:
    """The benchmark load with or without clutter, and the true states per frame."""
    if clutter:
        return standard_load_with_truth(
            n_targets, frames=frames, seed=seed, p_d=P_D, clutter_mean=CLUTTER_MEAN
        )
    return standard_load_with_truth(n_targets, frames=frames, seed=seed, p_d=1.0, clutter_mean=0)


def tracker_params(clutter: bool) -> AssociationParams:
    if clutter:
        return AssociationParams(
            p_d=P_D, beta_fd=CLUTTER_MEAN / AREA, beta_nt=BETA_NT, gate_probability=GATE
        )
    return AssociationParams(p_d=0.99, beta_fd=1e-9, beta_nt=BETA_NT, gate_probability=GATE)


def make_tracker(variant: Variant, clutter: bool) -> Tracker:
    return Tracker(
        motion=ConstantVelocity(q=Q),
        strategy=variant.name,
        strategy_options=dict(variant.options),
        params=tracker_params(clutter),
        lifecycle=HistoryLogic(confirm_m=3, confirm_n=4, delete_misses=5),
        initiation=OnePointInitiation(velocity_std=VELOCITY_STD),
        reacquire=True if variant.reacquire is None else variant.reacquire,
    )


def ours(variant: Variant) -> Runner:
    def run(load: Load, clutter: bool) -> Run:
        tr = make_tracker(variant, clutter)
        positions, ids, seconds = [], [], 0.0
        for t, dets in load:
            t0 = time.perf_counter()
            tracks = tr.step(t, dets)
            seconds += time.perf_counter() - t0
            conf = [trk for trk in tracks if trk.confirmed]
            positions.append(np.array([trk.position for trk in conf]).reshape(-1, 2))
            ids.append(np.array([trk.id for trk in conf], dtype=np.int64))
        return Run(positions, ids, seconds)

    return run


def score_run(truth: Sequence[np.ndarray], run: Run, first_scored: int) -> dict:
    """The figures of one run (see the module docstring); frames ``first_scored`` onwards, and
    the early window when the run has at least ``EARLY[1]`` frames."""
    cost = GOSPA_C**GOSPA_P / 2.0
    n = len(truth)
    early = n >= EARLY[1]
    frames = set(range(first_scored, n)) | set(range(EARLY_DUPLICATES, EARLY[1]) if early else ())
    scores = {}
    for k in sorted(frames):
        x, y = truth[k][:, :2], run.positions[k]
        scores[k] = (
            gospa(x, y, GOSPA_C, GOSPA_P, GOSPA_ALPHA),
            duplicate_tracks(x, y, GOSPA_C, GOSPA_P),
        )
    scored = [scores[k] for k in range(first_scored, n)]
    all_ids = np.concatenate(run.ids) if run.ids else np.zeros(0, np.int64)
    return {
        "gospa": float(np.mean([r.total for r, _ in scored])),
        "localisation": float(np.mean([r.localisation for r, _ in scored])),
        "missed": float(np.mean([r.missed / cost for r, _ in scored])),
        "false": float(np.mean([r.false / cost for r, _ in scored])),
        "duplicates": float(np.mean([d for _, d in scored])),
        "distinct_ids": len(np.unique(all_ids)),
        "gospa_early": (
            float(np.mean([scores[k][0].total for k in range(*EARLY)])) if early else math.nan
        ),
        "duplicates_early": (
            float(sum(scores[k][1] for k in range(EARLY_DUPLICATES, EARLY[1])))
            if early
            else math.nan
        ),
        "confirmed_last": len(run.ids[-1]),
        "ms_per_frame": 1e3 * run.seconds / n,
    }


METRICS = (
    "gospa",
    "localisation",
    "missed",
    "false",
    "duplicates",
    "distinct_ids",
    "gospa_early",
    "duplicates_early",
)


def measure(
    trackers: Sequence[tuple[str, Runner]],
    sizes: Sequence[int],
    clutters: Sequence[bool],
    seeds: Sequence[int],
    frames_of: Callable[[int], int],
    progress: bool = True,
) -> list[dict]:
    """Rows (one per tracker, N and load) with the per-seed figures and their summaries.

    For every (N, load, seed) the load is built once and run through every tracker."""
    rows = []
    for n in sizes:
        frames = frames_of(n)
        for clutter in clutters:
            per: dict[str, list[dict]] = {label: [] for label, _ in trackers}
            for seed in seeds:
                load, truth = build_load(n, frames, seed, clutter)
                for label, runner in trackers:
                    res = score_run(truth, runner(load, clutter), frames // 2)
                    per[label].append(res)
                    if progress:
                        print(
                            f"  {label} N={n} {'clutter' if clutter else 'no clutter'} "
                            f"seed={seed}: GOSPA {res['gospa']:.1f}, "
                            f"{res['ms_per_frame']:.1f} ms/frame",
                            flush=True,
                        )
            for label, _ in trackers:
                runs = per[label]
                row = {
                    "tracker": label,
                    "n_targets": n,
                    "clutter": clutter,
                    "frames": frames,
                    "scored_frames": [frames // 2, frames - 1],
                    "seeds": list(seeds),
                    "per_seed": runs,
                }
                for key in (*METRICS, "confirmed_last"):
                    row[key] = statistics.fmean(r[key] for r in runs)
                row["ms_per_frame"] = statistics.median(r["ms_per_frame"] for r in runs)
                rows.append(row)
    return rows


def markdown(rows: Sequence[dict]) -> str:
    head = (
        "| tracker | N | load | GOSPA | localisation [m^2] | missed | false | duplicates "
        "| distinct ids | confirmed at last frame | GOSPA 15-29 | duplicates 10-29 | ms / frame |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    )
    lines = []
    for r in sorted(rows, key=lambda r: (r["n_targets"], not r["clutter"])):
        lines.append(
            f"| {r['tracker']} | {r['n_targets']} | {'clutter' if r['clutter'] else 'no clutter'} "
            f"| {r['gospa']:.1f} | {r['localisation']:.0f} | {r['missed']:.2f} | {r['false']:.2f} "
            f"| {r['duplicates']:.2f} | {r['distinct_ids']:.1f} | {r['confirmed_last']:.1f} "
            f"| {r['gospa_early']:.1f} | {r['duplicates_early']:.1f} | {r['ms_per_frame']:.1f} |"
        )
    return head + "\n".join(lines)


def int_list(text: str) -> list[int]:
    return [int(s) for s in text.split(",") if s.strip()]


def add_common_arguments(ap: argparse.ArgumentParser, sizes: str) -> None:
    ap.add_argument("--sizes", type=int_list, default=int_list(sizes), help="numbers of targets")
    ap.add_argument("--seeds", type=int, default=3, help="how many seeds (default 3)")
    ap.add_argument("--first-seed", type=int, default=0, help="seeds FIRST .. FIRST+SEEDS-1")
    ap.add_argument(
        "--clutter-mean", type=float, default=CLUTTER_MEAN, help="clutter per frame (default 20)"
    )
    ap.add_argument("--p-d", type=float, default=P_D, help="P_D of the clutter load (0.9)")
    ap.add_argument("--frames", type=int, default=100)
    ap.add_argument(
        "--clutter",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="only the clutter load (--clutter) or only the no-clutter load (--no-clutter); "
        "both by default",
    )
    ap.add_argument("--json", metavar="FILE", help="save the rows and the settings")


def load_options(args: argparse.Namespace) -> list[int]:
    """Apply ``--clutter-mean``, ``--p-d`` and ``--gate`` to the loads (and their tracker
    settings); return the seeds."""
    global CLUTTER_MEAN, P_D, GATE
    CLUTTER_MEAN, P_D = args.clutter_mean, args.p_d
    GATE = getattr(args, "gate", GATE)  # bench_quality's own option
    return list(range(args.first_seed, args.first_seed + args.seeds))


def clutter_options(flag: bool | None) -> list[bool]:
    return [True, False] if flag is None else [flag]


def settings() -> dict:
    return {
        "tracker_package": str(Path(tracker.__file__).parent),
        "gospa": {"c": GOSPA_C, "p": GOSPA_P, "alpha": GOSPA_ALPHA},
        "gate_probability": GATE,
        "lifecycle": "HistoryLogic(confirm_m=3, confirm_n=4, delete_misses=5)",
        "initiation": f"OnePointInitiation(velocity_std={VELOCITY_STD})",
        "motion_q": Q,
        "clutter_mean": CLUTTER_MEAN,
        "p_d": P_D,
        "params_clutter": vars(tracker_params(True)),
        "params_no_clutter": vars(tracker_params(False)),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--strategies", default="gnn-maha,gnn-assoll,mht,jpda")
    add_common_arguments(ap, "10,50,200")
    ap.add_argument("--quick", action="store_true", help="N = 10, 50, one seed, 40 frames")
    ap.add_argument(
        "--gate",
        type=float,
        default=GATE,
        help="assignment gate probability P_G (default chi2.cdf(9, 2); the birth gate is 0.9999)",
    )
    args = ap.parse_args()
    if args.quick:
        args.sizes, args.seeds, args.frames = [10, 50], 1, 40
    variants = parse_variants(args.strategies)
    trackers = [(v.label, ours(v)) for v in variants]
    seeds = load_options(args)
    t0 = time.perf_counter()
    rows = measure(
        trackers, args.sizes, clutter_options(args.clutter), seeds, lambda n: args.frames
    )
    print()
    print(
        f"{args.frames} frames, scored over frames {args.frames // 2}-{args.frames - 1}; "
        f"mean over seeds {seeds} (ms / frame: median); {time.perf_counter() - t0:.0f} s; "
        f"tracker package {settings()['tracker_package']}"
    )
    print()
    print(markdown(rows))
    write_json(args.json, {"settings": settings(), "rows": rows})


if __name__ == "__main__":
    main()
