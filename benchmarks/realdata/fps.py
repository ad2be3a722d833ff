"""Frames per second of the project's ``tracker track`` and of AB3DMOT on the training half of
KITTI tracking, on the same machine in the same run.

    python benchmarks/realdata/fps.py [--rounds 3] [--seqs 0000 0002 ...] [--config FILE]
        [--data DIR] [--json FILE] [--keep DIR] [--blas-threads N|default]

One invocation runs ``--rounds`` rounds (default 3), each of (a), (b), (a) again: the project's
two runs bracket AB3DMOT's in time, and the round's project figures are their mean times, so
that a change of the machine's other load during the round weighs on both sides alike.

(a) **the project**, on the PointRCNN Car detections with ``--config`` (default
    scenarios/realdata/kitti_pointrcnn_car.yaml), twice:

    1. through its Python API in a fresh interpreter (this file with ``--project-worker``):
       the calls of ``tracker track`` (``load_sequence_config``, ``build_sequence_tracker``,
       ``track_directory``), with the process CPU time (``time.process_time``) of its
       ``track_sequence`` calls over all sequences (the tracking loop: each frame's scan built
       from its boxes, ``Tracker.step``, the result boxes collected and chosen) and, inside
       them, of the ``Tracker.step`` calls alone; interpreter start, imports, reading the
       files (``read_sequence``) and writing the results are outside both;
    2. as the command ``tracker track DETECTIONS --config FILE --out DIR --seqs ... --quiet``
       (docs/realdata.md) in a subprocess: the wall time of the whole command (interpreter
       start, imports, reading, tracking, writing). Its result files must be byte-identical
       to those of 1.

(b) **AB3DMOT** in the benchmark environment, as run_ab3dmot.py runs it (its main.py through
    ab3dmot_driver.py, without the confidence filter): the process CPU time inside its
    ``track()`` calls (each frame's detections are extracted before the call and its results
    written after it, outside the time), and its own figure, the wall time inside the same
    calls.

The headline ratio is the project's frames per second by the CPU time of its tracking loop
over AB3DMOT's by the CPU time inside ``track()``: the project's loop does more than its
tracker's step (the scans and the result boxes), AB3DMOT's measured part only its tracker's.
The table also gives the ratio with the project's ``Tracker.step`` calls alone, and the wall
time figures; then the median of each ratio over the rounds. Each side divides by the frames
it tracked (every frame 0 .. a sequence's last: 4,100 on the whole training half).

Every process timed runs with numpy's BLAS on one thread (``--blas-threads``, default 1;
``OPENBLAS_NUM_THREADS`` and the like): a process CPU time counts every thread's, and
AB3DMOT's numpy (OpenBLAS, a thread per core by default) spends CPU time in idle worker
threads, the more the busier the machine, which would be charged to AB3DMOT's tracking.
``--json FILE`` writes every figure of every round.
"""

from __future__ import annotations

import argparse
import datetime
import filecmp
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from kitti_common import REPO, data_root, sequences

DEFAULT_CONFIG = REPO / "scenarios" / "realdata" / "kitti_pointrcnn_car.yaml"
#: The variables that set the thread count of numpy's BLAS (OpenBLAS in both environments).
BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


# -- (a) the project ----------------------------------------------------------------------------
def project_worker(config_path: Path, det_dir: Path, seqs: list[str], out: Path) -> dict:
    """``tracker track``'s own calls (``track_command``'s: the configuration, the tracker,
    ``track_directory``), with the CPU time of its ``read_sequence``, ``track_sequence`` and
    ``Tracker.step`` calls measured apart (run in a fresh interpreter)."""
    sys.path.insert(0, str(REPO))
    import tracker.runner.sequences as runner
    from tracker.config.sequences import load_sequence_config

    cpu0 = time.process_time()
    config = load_sequence_config(config_path)
    tracker = runner.build_sequence_tracker(config)
    cpu_build = time.process_time() - cpu0
    spent = dict.fromkeys(("read", "track", "step", "wall_track"), 0.0)

    def timed(function, key):
        def call(*args, **kwargs):
            start, wall = time.process_time(), time.perf_counter()
            try:
                return function(*args, **kwargs)
            finally:
                spent[key] += time.process_time() - start
                if key == "track":
                    spent["wall_track"] += time.perf_counter() - wall

        return call

    runner.read_sequence = timed(runner.read_sequence, "read")
    runner.track_sequence = timed(runner.track_sequence, "track")
    tracker.step = timed(tracker.step, "step")  # type: ignore[method-assign]
    cpu1 = time.process_time()
    results = runner.track_directory(tracker, config, det_dir, out, seqs)
    cpu_directory = time.process_time() - cpu1
    return {
        "frames": sum(r.frames for r in results.values()),
        "result_boxes": sum(len(r.boxes) for r in results.values()),
        "strategy": tracker.strategy.name,
        "cpu_seconds_track": spent["track"],
        "cpu_seconds_step": spent["step"],
        "wall_seconds_track": spent["wall_track"],
        "cpu_seconds_read": spent["read"],
        "cpu_seconds_config": cpu_build,
        "cpu_seconds_write": cpu_directory - spent["read"] - spent["track"],
    }


def tracker_command() -> list[str]:
    """The ``tracker`` console script of this interpreter's environment."""
    script = Path(sys.executable).parent / "tracker"
    return [str(script)] if script.exists() else [sys.executable, "-m", "tracker"]


def children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run_project(config: Path, det_dir: Path, seqs: list[str], work: Path) -> dict:
    """(a): the API run in a fresh interpreter, then the ``tracker track`` command."""
    work.mkdir(parents=True)
    api_out, cli_out, timing = work / "api", work / "cli", work / "project_timing.json"
    worker = [sys.executable, str(Path(__file__).resolve()), "--project-worker", str(timing)]
    args = ["--config", str(config), "--det-dir", str(det_dir), "--out", str(api_out)]
    done = subprocess.run([*worker, *args, "--seqs", *seqs], capture_output=True, text=True)
    if done.returncode:
        raise SystemExit(f"the project's timing run failed:\n{done.stdout}{done.stderr}")
    record = json.loads(timing.read_text())
    cmd = [*tracker_command(), "track", str(det_dir), "--config", str(config)]
    cmd += ["--out", str(cli_out), "--seqs", *seqs, "--quiet"]
    cpu, wall = children_cpu(), time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True)
    wall, cpu = time.perf_counter() - wall, children_cpu() - cpu
    if done.returncode:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{done.stdout}{done.stderr}")
    names = [f"{s}.txt" for s in seqs]
    _, mismatch, errors = filecmp.cmpfiles(api_out / "data", cli_out / "data", names, False)
    if mismatch or errors:
        raise SystemExit(f"tracker track's results differ from the API run's: {mismatch + errors}")
    frames = record["frames"]
    record.update(
        command=" ".join(["tracker", *cmd[len(tracker_command()) :]]),
        wall_seconds_command=wall,
        cpu_seconds_command=cpu,
        fps_cpu_track=frames / record["cpu_seconds_track"],
        fps_cpu_step=frames / record["cpu_seconds_step"],
        fps_wall_track=frames / record["wall_seconds_track"],
        fps_wall_command=frames / wall,
    )
    return record


# -- (b) AB3DMOT --------------------------------------------------------------------------------
def run_peer(data: Path, seqs: list[str], work: Path) -> dict:
    from run_ab3dmot import run_ab3dmot

    record = run_ab3dmot(work / "ab3dmot", seqs, data, confidence_filter=False)
    frames = record["own_timing"]["frames"]
    return {
        "frames": frames,
        "cpu_seconds_track": record["cpu_seconds_track"],
        "wall_seconds_track_own": record["own_timing"]["seconds"],
        "wall_seconds_main": record["wall_seconds_main"],
        "fps_cpu_track": frames / record["cpu_seconds_track"],
        "fps_own_timing": record["own_timing"]["fps"],
        "fps_wall_main": frames / record["wall_seconds_main"],
        "ab3dmot_commit": record["ab3dmot_commit"],
        "python": record["python"],
    }


# -- the rounds and the table ---------------------------------------------------------------------
def one_round(index: int, opts, data: Path, seqs: list[str], work: Path) -> dict:
    """Round ``index``: the project, AB3DMOT, the project again; the project's figures of the
    round are the mean times of its two runs, which bracket AB3DMOT's in time."""
    work.mkdir(parents=True)
    det_dir = data / "det_pointrcnn_Car"
    before = run_project(opts.config, det_dir, seqs, work / "project_before")
    print(f"  round {index + 1}: project done ({summary('project', before)})", flush=True)
    peer = run_peer(data, seqs, work)
    print(f"  round {index + 1}: AB3DMOT done ({summary('ab3dmot', peer)})", flush=True)
    after = run_project(opts.config, det_dir, seqs, work / "project_after")
    print(f"  round {index + 1}: project done ({summary('project', after)})", flush=True)
    frames = before["frames"]
    if after["frames"] != frames or after["result_boxes"] != before["result_boxes"]:
        raise SystemExit("the project's two runs of the round tracked differently")
    mean = {
        k: (before[k] + after[k]) / 2
        for k in ("cpu_seconds_track", "cpu_seconds_step", "wall_seconds_command")
    }
    project = {
        "frames": frames,
        **mean,
        "fps_cpu_track": frames / mean["cpu_seconds_track"],
        "fps_cpu_step": frames / mean["cpu_seconds_step"],
        "fps_wall_command": frames / mean["wall_seconds_command"],
        "runs": [before, after],
    }
    return {
        "round": index + 1,
        "load_average_after": os.getloadavg()[0],
        "project": project,
        "ab3dmot": peer,
        "ratio": project["fps_cpu_track"] / peer["fps_cpu_track"],
        "ratio_step": project["fps_cpu_step"] / peer["fps_cpu_track"],
    }


def summary(side: str, r: dict) -> str:
    if side == "project":
        return (
            f"{r['frames']} frames, {r['cpu_seconds_track']:.2f} s CPU tracking,"
            f" {r['wall_seconds_command']:.2f} s the whole command"
        )
    return f"{r['frames']} frames, {r['cpu_seconds_track']:.2f} s CPU in track()"


def table(rounds: list[dict]) -> str:
    head = (
        f"{'':6}| {'project frames/s':^29} | {'AB3DMOT frames/s':^17} | {'ratio':^20}\n"
        f"{'round':6}| {'CPU loop':>9} {'CPU step':>9} {'command':>9} |"
        f" {'CPU':>8} {'own':>8} | {'CPU loop':>9} {'CPU step':>9}  (load)"
    )
    lines = [head, "-" * len(head.splitlines()[1])]
    for r in rounds:
        p, a = r["project"], r["ab3dmot"]
        lines.append(
            f"{r['round']:<6}| {p['fps_cpu_track']:9.1f} {p['fps_cpu_step']:9.1f}"
            f" {p['fps_wall_command']:9.1f} | {a['fps_cpu_track']:8.1f}"
            f" {a['fps_own_timing']:8.1f} | {r['ratio']:9.1f} {r['ratio_step']:9.1f}"
            f"  ({r['load_average_after']:.1f})"
        )
    median = statistics.median(r["ratio"] for r in rounds)
    median_step = statistics.median(r["ratio_step"] for r in rounds)
    frames = rounds[0]["project"]["frames"], rounds[0]["ab3dmot"]["frames"]
    lines.append(
        f"median ratio (CPU loop / AB3DMOT's CPU in track()): {median:.1f}"
        f"   (Tracker.step alone: {median_step:.1f})"
    )
    lines.append(
        f"frames: project {frames[0]}, AB3DMOT {frames[1]}. CPU loop: process CPU time of"
        " track_sequence; CPU step: of Tracker.step alone; command: wall time of the whole"
        " `tracker track`; AB3DMOT CPU: process CPU time inside track(); own: its own figure"
        " (wall time inside track()); load: 1-minute load average after the round"
    )
    return "\n".join(lines)


def source_state() -> dict:
    """The repository's commit and whether the tracker, its configurations or this directory
    differ from it (what the project's figures were measured on)."""

    def git(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run(["git", "-C", str(REPO), *args], capture_output=True, text=True)

    changed = git("status", "--porcelain", "--", "tracker", "scenarios", "benchmarks/realdata")
    return {
        "commit": git("rev-parse", "HEAD").stdout.strip() or None,
        "uncommitted": [line[3:] for line in changed.stdout.splitlines()],
    }


def main(argv: list[str] | None = None) -> dict | None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=3, help="rounds (default 3)")
    parser.add_argument("--seqs", nargs="+", help="training sequences (default: all ten)")
    parser.add_argument("--data", help="the KITTI data (default ../shared/realdata/kitti)")
    parser.add_argument("--config", type=Path, default=DEFAULT_CONFIG, help="tracker track's")
    parser.add_argument("--json", type=Path, help="write every figure to this file")
    parser.add_argument("--keep", type=Path, help="keep each round's results under this folder")
    parser.add_argument(
        "--blas-threads",
        type=lambda v: None if v == "default" else int(v),
        default=1,
        metavar="N|default",
        help="threads of numpy's BLAS in every process timed (default 1; 'default': as the"
        " libraries choose)",
    )
    parser.add_argument("--project-worker", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--det-dir", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--out", type=Path, help=argparse.SUPPRESS)
    opts = parser.parse_args(argv)
    seqs = sequences(opts.seqs)
    if opts.project_worker is not None:
        record = project_worker(opts.config, opts.det_dir, seqs, opts.out)
        opts.project_worker.write_text(json.dumps(record, indent=2) + "\n")
        return None
    if opts.rounds < 1:
        parser.error("--rounds must be at least 1")
    data = data_root(opts.data)
    opts.config = opts.config.resolve()
    if opts.blas_threads is not None:
        for name in BLAS_THREADS:
            os.environ[name] = str(opts.blas_threads)
    state = source_state()
    work = Path(tempfile.mkdtemp(prefix="kitti-fps-"))
    rounds = []
    try:
        for i in range(opts.rounds):
            rounds.append(one_round(i, opts, data, seqs, work / f"round{i + 1}"))
        if opts.keep is not None:
            shutil.copytree(work, opts.keep, dirs_exist_ok=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(table(rounds))
    record = {
        "date": datetime.date.today().isoformat(),
        "sequences": seqs,
        "config": str(opts.config),
        "source": state,
        "source_after": source_state(),
        "rounds": rounds,
        "median_ratio": statistics.median(r["ratio"] for r in rounds),
        "median_ratio_step": statistics.median(r["ratio_step"] for r in rounds),
        "cpu_count": os.cpu_count(),
        "blas_threads": {name: os.environ.get(name) for name in BLAS_THREADS},
    }
    if opts.json:
        opts.json.write_text(json.dumps(record, indent=2) + "\n")
    return record


if __name__ == "__main__":
    main()
