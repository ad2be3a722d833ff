"""Scale benchmark: ms per scan by stage and peak memory at 1,000 to 100,000 targets.

    cd benchmarks && python bench_scale.py [--sizes 1000 10000] [--strategies gnn-maha gnn-assoll]
        [--scans 10] [--seed 0] [--seeds 1] [--json FILE]
    cd benchmarks && python bench_scale.py --crossover [--repeats 7]
    cd benchmarks && python bench_scale.py --dense [--strategies mht] [--gap 9] [--max-gib G]

The load of the scale issue, N targets: positions uniform on a square of side
2000 sqrt(N / 200) m, speeds uniform in [-10, 10] m/s per axis, constant velocity with q = 0.05,
position detections (H1) with R = diag(25, 25) m^2, P_D 0.9, Poisson clutter of mean 20 N / 200
per scan uniform on the square (the same densities at every N as the 200-target standard load),
dt 1 s, drawn from one seeded numpy Generator; the scans are handed to the tracker as arrays.
Tracker settings of bench_quality.py (gate P_G = chi2.cdf(9, 2), birth gate 0.9999,
HistoryLogic(3, 4, 5), one-point initiation with velocity std 10 / sqrt(3) m/s,
beta_FD = clutter density, beta_NT = 1e-8, P_D 0.9).

``--state`` chooses the state space (default ``cv2``, the load above): ``cv3`` is the same
load in 3-D -- the targets also spread over 0-1,000 m in z with vz uniform in [-2, 2] m/s,
constant velocity in 3-D (``ConstantVelocity(q=0.05, axes="xyz")``, the 6-D state
[x, y, z, vx, vy, vz]) detected in 3-D (``XYZ``, R = 25 I m^2), the clutter as many per scan
uniform in the box (beta_FD its density per m^3); ``ct-ukf`` is the 2-D load tracked with the
coordinated turn with the turn rate in the state (``CoordinatedTurn(q=0.05, q_omega=1e-4)``,
[x, y, vx, vy, omega]) through the unscented Kalman filter (one-point initiation with a turn
rate std of 0.05 rad/s); ``imm`` is the 2-D load tracked with two-model IMM tracks
(tracker.filters.imm: constant velocity and the coordinated turn above, through the EKF, mean
sojourn times 20 s and 6 s, initial mode probabilities 0.9 / 0.1; stages of the IMM steps count
as "other").

Each (strategy, N) runs in its own process (so that ru_maxrss is its own peak) over ``--scans``
scans; the figures are medians over the scans after the first two (the first starts every
track, the second holds only tentative ones). The stages are timed by wrapping the engine's
functions in that process (nothing in the package is changed):

    pairs      tracker.core.scan_pairs: candidates, trace bound, Cholesky, exact gate
    assign     the hypotheses' plan (the confirmed tracks) and the strategy's assign (the
               tentative tracks)
    update     tracker.core.update_rows (every Kalman / UKF update of the scan and jpda's
               mixture moments; update_tracks, soft_update, pair_updates and mixture_moments
               of an older export)
    births     tracker.core.start_tracks (one-point initiation)
    lifecycle  the track logic's update (confirmation, deletion)
    other      the rest of Tracker.step: validation, prediction, selections, pair index

Each case's process may use at most 80 % of the memory available when it starts (RLIMIT_AS):
a case that needs more fails with MemoryError instead of pressing the machine. At 100,000
targets gnn-maha and gnn-assoll fail so today: their assignment builds dense
N_D x (N_T + N_D) cost matrices (about 10^5 x 2 10^5 doubles, 160 GB); ``--pairs-only`` runs
there.

Quality: after every scan, GOSPA (c = 50 m, p = 2, alpha = 2, as bench_quality.py) of the
confirmed tracks' positions against the true positions, computed exactly from the components of
the pairs closer than c (tracker.metrics.gospa_sparse; a dense N x N assignment would not fit).
Reported per target, over the second half of the scans (``--scans`` // 2 onwards):
GOSPA / sqrt(N) = sqrt(mean of GOSPA^2 / N) in metres (GOSPA^2 is a sum over targets and
tracks: c^2 / 2 per missed target or false track, d^2 per assigned pair, so GOSPA^2 / N is
comparable across N, with the standard error over the seeds), and the missed targets and false
tracks in % of N. ``--seeds K`` averages them over the seeds seed .. seed + K - 1 (one process
each; the times are the first seed's): a run of 200 targets has too few for one run to say.

Also: the number of tracks and gated pairs, the largest cluster of the last scan (tracks and
detections connected by pairs inside the assignment gate), and the peak RSS of the process and
its RSS once the load was drawn (MiB). The package is the one on the import path: run the same
command with PYTHONPATH pointing at another export of the package to compare.

``--pairs-only`` times scan_pairs alone (``--sizes``, up to 100,000 and beyond) on one scan of
the load against tracks at the targets' positions (plus noise of the steady-state spread) with
random covariances of the held tracks' size: the stage whose cost the k-d tree makes grow with
N, where the rest of the engine cannot run yet.

``--dense``: the scan that stresses mht's clusters and k-best ranking. 5,000 targets on the
2 km square of the 200-target load (25 times its density; otherwise the same load and
settings) for 5 scans, dt 1 s, then one scan of 5,000 detections uniform on the square 9 s
(``--gap``) later: the tracks' gates have grown so that they and the detections form one
cluster of thousands. Per strategy (its own process, the same memory limit, or ``--max-gib``
GiB if lower): ms, tracks, the
largest cluster and the peak RSS after every scan, and the ClusterSizeWarnings mht issued (a
cluster with more detections than its max_cluster option gets each hypothesis's best child
only; docs/strategies.md, "mht").

``--crossover`` times scan_pairs alone with the all-pairs and the k-d tree candidates for
N_T = N_D from 10 to 1,000 on the same load (one scan of held tracks), the measurement behind
tracker.association.pairs.TREE_MIN_PAIRS.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import resource
import statistics
import subprocess
import sys
import time
from collections import defaultdict
from dataclasses import dataclass

import numpy as np
from scipy.stats import chi2

from tracker import (
    AssociationParams,
    ConstantVelocity,
    HistoryLogic,
    OnePointInitiation,
    Tracker,
    TrackStatus,
)
from tracker.filters.measurement import H1
from tracker.simulation.frames import SensorScan

try:  # the state-space loads (absent from an older export of the package on PYTHONPATH)
    from tracker.filters.measurement import XYZ
    from tracker.filters.motion import CoordinatedTurn
except ImportError:
    XYZ = CoordinatedTurn = None

GATE = float(chi2.cdf(9.0, 2))
Q = 0.05
R_VAR = 25.0
P_D = 0.9
BETA_NT = 1e-8
CLUTTER_DENSITY = 20.0 / 2000.0**2  # per m^2, the 200-target load's
VELOCITY_STD = 10.0 / math.sqrt(3.0)
GOSPA_C, GOSPA_P = 50.0, 2.0  # bench_quality's
DENSE_TARGETS, DENSE_HELD_SCANS, DENSE_DETECTIONS, DENSE_GAP = 5000, 5, 5000, 9.0
STAGES = ("pairs", "assign", "update", "births", "lifecycle", "other")


STATES = ("cv2", "cv3", "ct-ukf", "imm")
DEPTH = 1000.0  # z extent of the cv3 load [m]


def scale_load(n_targets: int, scans: int, seed: int = 0) -> list[SensorScan]:
    """The scale load: ``scans`` array scans of ``n_targets`` targets (see the module's text)."""
    return scale_load_with_truth(n_targets, scans, seed)[0]


def scale_load_3d(
    n_targets: int, scans: int, seed: int = 0
) -> tuple[list[SensorScan], list[np.ndarray]]:
    """The cv3 load (module text) and the true positions (n_targets, 3) at every scan."""
    rng = np.random.default_rng(seed)
    side = 2000.0 * math.sqrt(n_targets / 200.0)
    clutter_mean = CLUTTER_DENSITY * side * side
    x = np.concatenate(
        [
            rng.uniform(0.0, side, (n_targets, 2)),
            rng.uniform(0.0, DEPTH, (n_targets, 1)),
            rng.uniform(-10.0, 10.0, (n_targets, 2)),
            rng.uniform(-2.0, 2.0, (n_targets, 1)),
        ],
        axis=1,
    )
    motion = ConstantVelocity(q=Q, axes="xyz")
    F, LQ = motion.F(1.0), np.linalg.cholesky(motion.Q(1.0))
    out, truth = [], []
    for k in range(scans):
        if k:
            x = x @ F.T + rng.standard_normal(x.shape) @ LQ.T
        truth.append(x[:, :3].copy())
        seen = np.flatnonzero(rng.random(n_targets) < P_D)
        z_t = x[seen, :3] + rng.normal(scale=math.sqrt(R_VAR), size=(seen.size, 3))
        z_c = rng.uniform([0.0, 0.0, 0.0], [side, side, DEPTH], (int(rng.poisson(clutter_mean)), 3))
        origin = np.concatenate([seen, np.full(len(z_c), -1)]).astype(np.int64)
        z = np.concatenate([z_t, z_c])
        order = rng.permutation(len(z))
        R = np.broadcast_to(R_VAR * np.eye(3), (len(z), 3, 3)).copy()
        out.append(SensorScan("radar", float(k), XYZ, z[order], R, origin[order]))
    return out, truth


def load_of_state(
    state: str, n_targets: int, scans: int, seed: int
) -> tuple[list[SensorScan], list[np.ndarray]]:
    """The load of ``--state`` with its true positions."""
    if state == "cv3":
        return scale_load_3d(n_targets, scans, seed)
    return scale_load_with_truth(n_targets, scans, seed)


def scale_load_with_truth(
    n_targets: int, scans: int, seed: int = 0, side: float | None = None
) -> tuple[list[SensorScan], list[np.ndarray]]:
    """The scale load and the true positions (n_targets, 2) at every scan; ``side`` of the
    square (default 2000 sqrt(N / 200) m, the 200-target density)."""
    rng = np.random.default_rng(seed)
    side = 2000.0 * math.sqrt(n_targets / 200.0) if side is None else side
    clutter_mean = CLUTTER_DENSITY * side * side
    x = np.concatenate(
        [rng.uniform(0.0, side, (n_targets, 2)), rng.uniform(-10.0, 10.0, (n_targets, 2))],
        axis=1,
    )
    motion = ConstantVelocity(q=Q)
    F, LQ = motion.F(1.0), np.linalg.cholesky(motion.Q(1.0))
    out, truth = [], []
    for k in range(scans):
        if k:
            x = x @ F.T + rng.standard_normal(x.shape) @ LQ.T
        truth.append(x[:, :2].copy())
        seen = np.flatnonzero(rng.random(n_targets) < P_D)
        z_t = x[seen, :2] + rng.normal(scale=math.sqrt(R_VAR), size=(seen.size, 2))
        z_c = rng.uniform(0.0, side, (int(rng.poisson(clutter_mean)), 2))
        origin = np.concatenate([seen, np.full(len(z_c), -1)]).astype(np.int64)
        z = np.concatenate([z_t, z_c])
        order = rng.permutation(len(z))
        R = np.broadcast_to(R_VAR * np.eye(2), (len(z), 2, 2)).copy()
        out.append(SensorScan("radar", float(k), H1, z[order], R, origin[order]))
    return out, truth


def make_tracker(strategy: str, state: str = "cv2") -> Tracker:
    """bench_quality's tracker settings on the state space ``state`` (module text)."""
    motion, beta_fd, gate, filt = ConstantVelocity(q=Q), CLUTTER_DENSITY, GATE, "ekf"
    init = OnePointInitiation(velocity_std=VELOCITY_STD)
    if state == "cv3":
        motion = ConstantVelocity(q=Q, axes="xyz")
        beta_fd = CLUTTER_DENSITY / DEPTH
        gate = float(chi2.cdf(9.0, 3))
    elif state == "ct-ukf":
        motion, filt = CoordinatedTurn(q=Q, q_omega=1e-4), "ukf"
        init = OnePointInitiation(velocity_std=VELOCITY_STD, turn_rate_std=0.05)
    elif state == "imm":
        from tracker.filters.imm import ImmModels

        motion = ImmModels(  # type: ignore[assignment]
            [ConstantVelocity(q=Q), CoordinatedTurn(q=Q, q_omega=1e-4)],
            sojourn=[20.0, 6.0],
            initial=[0.9, 0.1],
            fill={"omega": (0.0, 0.05**2)},
        )
        init = OnePointInitiation(velocity_std=VELOCITY_STD, turn_rate_std=0.05)
    extra = {} if filt == "ekf" else {"filter": filt}  # an older export has no filter
    return Tracker(
        motion=motion,
        strategy=strategy,
        params=AssociationParams(p_d=P_D, beta_fd=beta_fd, beta_nt=BETA_NT, gate_probability=gate),
        lifecycle=HistoryLogic(confirm_m=3, confirm_n=4, delete_misses=5),
        initiation=init,
        **extra,
    )


@dataclass
class StageClock:
    """Seconds per stage of the current scan; a stage entered inside itself counts once."""

    seconds: dict[str, float]
    active: set[str]

    def wrap(self, stage: str, fn):
        def timed(*args, **kwargs):
            if stage in self.active:
                return fn(*args, **kwargs)
            self.active.add(stage)
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                self.seconds[stage] += time.perf_counter() - t0
                self.active.discard(stage)

        return timed


@contextlib.contextmanager
def patched(obj, name: str, value):
    old = getattr(obj, name)
    setattr(obj, name, value)
    try:
        yield
    finally:
        setattr(obj, name, old)


def largest_cluster(tr: Tracker) -> int:
    """Tracks + detections of the largest connected component of the last scan's pairs inside
    the assignment gate."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    pairs = tr.last_pairs
    if pairs is None or pairs.size == 0:
        return 1
    in_gate = pairs.gated(tr.params.gate_probability)
    n = in_gate.n_tracks + in_gate.n_dets
    u, v = in_gate.track, in_gate.n_tracks + in_gate.det
    graph = coo_matrix((np.ones(u.size), (u, v)), shape=(n, n))
    labels = connected_components(graph, directed=False)[1]
    return int(np.bincount(labels).max())


def rss_mib() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def limit_memory(share: float = 0.8, most_gib: float | None = None) -> None:
    """At most ``share`` of the memory available now for this process's address space (and at
    most ``most_gib`` GiB)."""
    with open("/proc/meminfo") as f:
        avail = next(int(line.split()[1]) for line in f if line.startswith("MemAvailable:"))
    limit = int(share * avail * 1024)
    if most_gib is not None:
        limit = min(limit, int(most_gib * 2**30))
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))


def run_case(strategy: str, n_targets: int, scans: int, seed: int, state: str = "cv2") -> dict:
    """One (strategy, N) in this process: per-scan stage times, counts, memory."""
    import tracker.core as core

    load, truth = load_of_state(state, n_targets, scans, seed)
    rss_load = rss_mib()
    tr = make_tracker(strategy, state)
    clock = StageClock(defaultdict(float), set())
    hyp_cls, strat_cls, life_cls = type(tr.hypotheses), type(tr.strategy), type(tr.lifecycle)
    per_scan: list[dict] = []
    with contextlib.ExitStack() as stack:
        for obj, name, stage in (
            (core, "scan_pairs", "pairs"),
            (core, "update_rows", "update"),
            # the update of an older export of the package (PYTHONPATH)
            (core, "update_tracks", "update"),
            (core, "soft_update", "update"),
            (core, "pair_updates", "update"),
            (core, "mixture_moments", "update"),
            (core, "start_tracks", "births"),
            (hyp_cls, "plan", "assign"),
            (strat_cls, "assign", "assign"),
            (life_cls, "update", "lifecycle"),
        ):
            if hasattr(obj, name):
                stack.enter_context(patched(obj, name, clock.wrap(stage, getattr(obj, name))))
        for scan, true_xy in zip(load, truth, strict=True):
            clock.seconds.clear()
            n_tracks = len(tr.pool) + len(tr.tentative)
            t0 = time.perf_counter()
            tr.step(scan.time, scan)
            total = time.perf_counter() - t0
            g = scan_gospa(tr, true_xy)
            row = {s: 1e3 * clock.seconds.get(s, 0.0) for s in STAGES[:-1]}
            row["other"] = 1e3 * total - sum(row.values())
            row["total"] = 1e3 * total
            row["tracks"] = n_tracks
            row["dets"] = scan.size
            row["n_pairs"] = 0 if tr.last_pairs is None else tr.last_pairs.size
            row.update(g)
            per_scan.append(row)
    timed = per_scan[2:] if len(per_scan) > 2 else per_scan
    med = {k: statistics.median(r[k] for r in timed) for k in (*STAGES, "total")}
    scored = per_scan[scans // 2 :]  # the second half of the scans, as bench_quality
    gospa2 = statistics.fmean(r["gospa"] ** 2 / n_targets for r in scored)
    quality = {
        "gospa2_per_target": gospa2,
        "gospa_per_target": math.sqrt(gospa2),
        "missed_per_target": statistics.fmean(r["missed"] / n_targets for r in scored),
        "false_per_target": statistics.fmean(r["false"] / n_targets for r in scored),
        "localisation_per_target": statistics.fmean(r["loc"] / n_targets for r in scored),
    }
    return {
        "strategy": strategy,
        "n_targets": n_targets,
        "scans": scans,
        "median_ms": med,
        "tracks": timed[-1]["tracks"],
        "dets": timed[-1]["dets"],
        "gated_pairs": per_scan[-1]["n_pairs"],
        "largest_cluster": largest_cluster(tr),
        "rss_after_load_mib": rss_load,
        "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "per_scan_ms": [r["total"] for r in per_scan],
        "quality": quality,
    }


def scan_gospa(tr: Tracker, true_xy: np.ndarray) -> dict:
    """GOSPA (c = 50 m, p = 2, alpha = 2) of the confirmed tracks' positions after a scan:
    its value, missed and false counts, the localisation part (m^2); from the sparse exact
    computation (tracker.metrics.gospa_sparse), not timed with the step."""
    try:
        from tracker.metrics import gospa_sparse
    except ImportError:  # an older export of the package (PYTHONPATH): no quality figures
        return {"gospa": math.nan, "missed": math.nan, "false": math.nan, "loc": math.nan}
    state = tr.state
    layout = getattr(tr, "layout", None)
    position = [0, 1] if layout is None else list(layout.position)
    est = state.x[state.status == TrackStatus.CONFIRMED][:, position]
    r = gospa_sparse(true_xy, est, GOSPA_C, GOSPA_P)
    half = 0.5 * GOSPA_C**GOSPA_P
    return {
        "gospa": r.total,
        "missed": r.missed / half,
        "false": r.false / half,
        "loc": r.localisation,
    }


def crossover(repeats: int) -> list[dict]:
    """scan_pairs with the all-pairs and the tree candidates on one scan of held tracks."""
    from tracker.association.pairs import scan_pairs
    from tracker.scan import make_array_scan

    out = []
    for n in (10, 30, 50, 100, 150, 200, 300, 500, 1000):
        load = scale_load(n, 6, seed=1)
        tr = make_tracker("gnn-maha")
        for scan in load[:-1]:
            tr.step(scan.time, scan)
        scan = make_array_scan(load[-1].time, load[-1])
        x, P = tr.pool.x, tr.pool.P
        row: dict = {"n_tracks": int(x.shape[0]), "n_dets": scan.size}
        for how in ("all-pairs", "tree"):
            ts = []
            for _ in range(repeats + 1):
                t0 = time.perf_counter()
                scan_pairs(x, P, scan, 0.9999, candidates=how)
                ts.append(time.perf_counter() - t0)
            row[how] = 1e3 * statistics.median(ts[1:])
        out.append(row)
    return out


def pairs_only(sizes: list[int], repeats: int) -> list[dict]:
    """scan_pairs on one scan of the load, tracks at the targets (see the module's text)."""
    from tracker.association.pairs import scan_pairs
    from tracker.scan import make_array_scan

    out = []
    for n in sizes:
        rng = np.random.default_rng(n)
        side = 2000.0 * math.sqrt(n / 200.0)
        truth = np.concatenate(
            [rng.uniform(0.0, side, (n, 2)), rng.uniform(-10.0, 10.0, (n, 2))], axis=1
        )
        x = truth + rng.normal(size=(n, 4)) * np.array([3.0, 3.0, 1.0, 1.0])
        A = rng.normal(size=(n, 4, 4))
        P = A @ np.swapaxes(A, 1, 2) + np.diag([10.0, 10.0, 2.0, 2.0])
        seen = np.flatnonzero(rng.random(n) < P_D)
        z_t = truth[seen, :2] + rng.normal(scale=math.sqrt(R_VAR), size=(seen.size, 2))
        z_c = rng.uniform(0.0, side, (int(rng.poisson(CLUTTER_DENSITY * side * side)), 2))
        z = np.concatenate([z_t, z_c])
        R = np.broadcast_to(R_VAR * np.eye(2), (len(z), 2, 2)).copy()
        scan = make_array_scan(0.0, SensorScan("radar", 0.0, H1, z, R, np.zeros(len(z), np.int64)))
        ts = []
        for _ in range(repeats + 1):
            t0 = time.perf_counter()
            pairs = scan_pairs(x, P, scan, 0.9999)
            ts.append(time.perf_counter() - t0)
        out.append(
            {
                "n_tracks": n,
                "n_dets": scan.size,
                "pairs": pairs.size,
                "ms": 1e3 * statistics.median(ts[1:]),
            }
        )
    return out


def dense_case(strategy: str, n_targets: int, gap: float, seed: int) -> dict:
    """The dense scan (see the module's text) in this process: ms and peak RSS per scan,
    the largest cluster, the ClusterSizeWarnings."""
    import warnings

    try:
        from tracker.errors import ClusterSizeWarning
    except ImportError:  # an older export of the package
        ClusterSizeWarning = UserWarning  # noqa: N806

    load, _ = scale_load_with_truth(n_targets, DENSE_HELD_SCANS, seed, side=2000.0)
    rng = np.random.default_rng(seed + 1)
    z = rng.uniform(0.0, 2000.0, (DENSE_DETECTIONS, 2))
    R = np.broadcast_to(R_VAR * np.eye(2), (len(z), 2, 2)).copy()
    t_last = load[-1].time + gap
    load.append(SensorScan("radar", t_last, H1, z, R, np.full(len(z), -1, np.int64)))
    tr = make_tracker(strategy)
    rows = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ClusterSizeWarning)
        for scan in load:
            before = len(caught)
            t0 = time.perf_counter()
            tr.step(scan.time, scan)
            ms = 1e3 * (time.perf_counter() - t0)
            rows.append(
                {
                    "time": scan.time,
                    "dets": scan.size,
                    "tracks": len(tr.pool) + len(tr.tentative),
                    "ms": ms,
                    "largest_cluster": largest_cluster(tr),
                    "warnings": [str(w.message) for w in caught[before:]],
                    "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
                }
            )
    return {"strategy": strategy, "n_targets": n_targets, "gap": gap, "scans": rows}


def merge_seeds(runs: list[dict]) -> dict:
    """The first seed's run with the quality averaged over every seed's (and the standard error
    of GOSPA^2 / N over the seeds)."""
    out = dict(runs[0])
    keys = runs[0]["quality"].keys()
    quality = {k: statistics.fmean(r["quality"][k] for r in runs) for k in keys}
    quality["gospa_per_target"] = math.sqrt(quality["gospa2_per_target"])
    values = [r["quality"]["gospa2_per_target"] for r in runs]
    quality["gospa2_se"] = (
        statistics.stdev(values) / math.sqrt(len(values)) if len(runs) > 1 else 0.0
    )
    quality["seeds"] = len(runs)
    out["quality"] = quality
    return out


def table(results: list[dict]) -> str:
    head = (
        "| strategy | N | tracks | dets | " + " | ".join(STAGES) + " | total ms | gated pairs "
        "| largest cluster | RSS after load MiB | peak RSS MiB | GOSPA/sqrt(N) m "
        "| GOSPA^2/N m^2 (+- s.e.) | missed % | false % |"
    )
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in results:
        m, q = r["median_ms"], r["quality"]
        lines.append(
            f"| {r['strategy']} | {r['n_targets']:,} | {r['tracks']:,} | {r['dets']:,} | "
            + " | ".join(f"{m[s]:.1f}" for s in STAGES)
            + f" | {m['total']:.1f} | {r['gated_pairs']:,} | {r['largest_cluster']} | "
            f"{r['rss_after_load_mib']:.0f} | {r['peak_rss_mib']:.0f} | "
            f"{r['quality']['gospa_per_target']:.2f} | "
            f"{q['gospa2_per_target']:.1f} +- {q.get('gospa2_se', 0.0):.1f} | "
            f"{100 * r['quality']['missed_per_target']:.2f} | "
            f"{100 * r['quality']['false_per_target']:.2f} |"
        )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000])
    ap.add_argument("--strategies", nargs="+", default=["gnn-maha", "gnn-assoll"])
    ap.add_argument("--scans", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--seeds", type=int, default=1, help="quality averaged over this many seeds")
    ap.add_argument("--json")
    ap.add_argument("--crossover", action="store_true")
    ap.add_argument("--pairs-only", action="store_true")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--dense", action="store_true")
    ap.add_argument("--gap", type=float, default=DENSE_GAP)
    ap.add_argument("--max-gib", type=float, help="address-space limit of a --dense case")
    ap.add_argument("--case", nargs=2, metavar=("STRATEGY", "N"), help=argparse.SUPPRESS)
    ap.add_argument("--dense-case", nargs=2, metavar=("STRATEGY", "N"), help=argparse.SUPPRESS)
    ap.add_argument("--state", choices=STATES, default="cv2", help="the state space (module text)")
    args = ap.parse_args()
    if args.case:
        limit_memory()
        got = run_case(args.case[0], int(args.case[1]), args.scans, args.seed, args.state)
        print(json.dumps(got))
        return
    if args.dense_case:
        limit_memory(most_gib=args.max_gib)
        got = dense_case(args.dense_case[0], int(args.dense_case[1]), args.gap, args.seed)
        print(json.dumps(got))
        return
    if args.dense:
        dense_rows = []
        for s in args.strategies:
            cmd = [sys.executable, __file__, "--dense-case", s, str(DENSE_TARGETS)]
            cmd += ["--gap", str(args.gap), "--seed", str(args.seed)]
            if args.max_gib:
                cmd += ["--max-gib", str(args.max_gib)]
            done = subprocess.run(cmd, capture_output=True, text=True, check=False)
            if done.returncode:
                last = (done.stderr.strip().splitlines() or ["(no message)"])[-1]
                print(f"  {s} dense: failed: {last}", file=sys.stderr)
                continue
            dense_rows.append(json.loads(done.stdout.splitlines()[-1]))
        print(
            f"{DENSE_TARGETS:,} targets on the 2 km square, then {DENSE_DETECTIONS:,} uniform "
            f"detections {args.gap:g} s later:"
        )
        print(
            "| strategy | scan | time s | dets | tracks | ms | largest cluster | peak RSS MiB "
            "| ClusterSizeWarnings |"
        )
        print("|---|---|---|---|---|---|---|---|---|")
        for r in dense_rows:
            for k, row in enumerate(r["scans"]):
                print(
                    f"| {r['strategy']} | {k} | {row['time']:g} | {row['dets']:,} | "
                    f"{row['tracks']:,} | {row['ms']:.0f} | {row['largest_cluster']:,} | "
                    f"{row['peak_rss_mib']:.0f} | {len(row['warnings'])} |"
                )
            for row in r["scans"]:
                for w in row["warnings"]:
                    print(f"  {r['strategy']} t={row['time']:g}: {w}")
        if args.json:
            with open(args.json, "w") as f:
                json.dump(dense_rows, f, indent=2)
        return
    if args.pairs_only:
        rows = pairs_only(args.sizes, args.repeats)
        print(f"scan_pairs ms (median of {args.repeats}), gate 0.9999:")
        print("| tracks | dets | gated pairs | ms | us per track |")
        print("|---|---|---|---|---|")
        for r in rows:
            print(
                f"| {r['n_tracks']:,} | {r['n_dets']:,} | {r['pairs']:,} | {r['ms']:.1f} | "
                f"{1e3 * r['ms'] / r['n_tracks']:.2f} |"
            )
        return
    if args.crossover:
        rows = crossover(args.repeats)
        print(f"scan_pairs ms (median of {args.repeats}), one scan of held tracks:")
        print("| tracks | dets | all-pairs ms | tree ms | tree / all-pairs |")
        print("|---|---|---|---|---|")
        for r in rows:
            print(
                f"| {r['n_tracks']} | {r['n_dets']} | {r['all-pairs']:.3f} | {r['tree']:.3f} | "
                f"{r['tree'] / r['all-pairs']:.2f} |"
            )
        if args.json:
            with open(args.json, "w") as f:
                json.dump(rows, f, indent=2)
        return
    results = []
    for n in args.sizes:
        for s in args.strategies:
            t0 = time.time()
            runs = []
            for seed in range(args.seed, args.seed + args.seeds):
                cmd = [sys.executable, __file__, "--case", s, str(n), "--scans", str(args.scans)]
                cmd += ["--state", args.state]
                cmd += ["--seed", str(seed)]
                done = subprocess.run(cmd, capture_output=True, text=True, check=False)
                if done.returncode:
                    last = (done.stderr.strip().splitlines() or ["(no message)"])[-1]
                    print(f"  {s} N={n} seed {seed}: failed: {last}", file=sys.stderr)
                    break
                runs.append(json.loads(done.stdout.splitlines()[-1]))
            if len(runs) < args.seeds:
                continue
            results.append(merge_seeds(runs))
            print(f"  {s} N={n}: {time.time() - t0:.0f} s", file=sys.stderr)
    print(f"ms per scan, median over scans 3-{args.scans} (seed {args.seed}); quality: mean over")
    last_seed = args.seed + args.seeds - 1
    print(f"scans {args.scans // 2 + 1}-{args.scans} and seeds {args.seed}-{last_seed}:")
    print(table(results))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=2)


if __name__ == "__main__":
    main()
