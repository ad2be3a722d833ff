"""Run AB3DMOT (Weng et al., IROS 2020) on the training half of KITTI tracking with the
PointRCNN Car detections, as its docs run it, and write its results in KITTI tracking format.

    python benchmarks/realdata/run_ab3dmot.py OUT [--seqs 0000 0002 ...] [--data DIR] [--keep]
        [--timing-only]

AB3DMOT is no dependency of the project: it runs in the benchmark environment
(/work/benchvenv-kitti, README.md beside this file), from its fetched sources, copied into a
temporary directory laid out as AB3DMOT expects (nothing is written into the shared data or
the sources):

    AB3DMOT/configs/KITTI.yml                          its own, two lines changed (below)
    AB3DMOT/data/KITTI/detection/pointrcnn_Car_train/NNNN.txt   the shared det_pointrcnn_Car
    AB3DMOT/data/KITTI/tracking/training/calib/NNNN.txt        the shared calib
    AB3DMOT/data/KITTI/tracking/training/image_02/NNNN/FFFFFF.png  empty files: main.py takes
                                                       a sequence's frames from the image names

Then, in that copy, as docs/KITTI.md and the README's quick demo run it:

1. ``main.py --dataset KITTI --split train --det_name pointrcnn`` (through ab3dmot_driver.py,
   which supplies the split "train" and the missing ego poses): the default Car configuration
   of its PointRCNN set-up (Hungarian matching on 3-D GIoU > -0.2, min_hits 3, max_age 2, no
   score threshold). Changed in configs/KITTI.yml: ``cat_list: ['Car']`` (only Car detections
   are here) and ``ego_com: false`` (this data has no GPS/IMU poses, so there is no ego motion
   to compensate; AB3DMOT's published figures use it).
2. ``scripts/post_processing/trk_conf_threshold.py --dataset KITTI --result_sha
   pointrcnn_train_H1``: its confidence filter, which drops every track whose mean detection
   score is below a per-class threshold (Car 3.240738 for PointRCNN, chosen by its authors as
   the threshold of highest MOTA on the val half, ``get_threshold`` in AB3DMOT_libs/utils.py).

Writes ``OUT/ab3dmot/data/NNNN.txt`` (step 1) and ``OUT/ab3dmot_conf/data/NNNN.txt`` (step 2,
left out with ``--timing-only``), the devkit's layout, and ``OUT/ab3dmot_run.json``: frames per
second by AB3DMOT's own timing (the wall time inside its ``track()`` calls, from its log), by
the CPU time inside those calls (what another load on the shared machine changes least), and
by the wall time of main() (reading, tracking, writing its result, log and affinity files); the
commands, the versions. fps.py beside this file calls :func:`run_ab3dmot` for its timing.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from kitti_common import (
    FRAMES,
    HERE,
    ab3dmot_src,
    bench_python,
    data_root,
    sequences,
    toolbox_src,
)

CONFIG_CHANGES = (
    (r"^cat_list(\s*):.*$", r"cat_list\1: ['Car']"),
    (r"^ego_com(\s*):.*$", r"ego_com\1: false       # no GPS/IMU poses in this data"),
)
RESULT = "pointrcnn_train_H1"
CONF = f"{RESULT}_thres"


def lay_out(work: Path, data: Path, seqs: list[str]) -> Path:
    """A copy of AB3DMOT in ``work`` with the data where it looks for it."""
    copy = work / "AB3DMOT"
    shutil.copytree(ab3dmot_src(), copy, ignore=shutil.ignore_patterns("data", "results"))
    config = copy / "configs" / "KITTI.yml"
    text = config.read_text()
    for pattern, replacement in CONFIG_CHANGES:
        text, n = re.subn(pattern, replacement, text, count=1, flags=re.MULTILINE)
        if n != 1:
            raise SystemExit(f"AB3DMOT's configs/KITTI.yml has no line {pattern!r}")
    config.write_text(text)
    det = copy / "data/KITTI/detection/pointrcnn_Car_train"
    training = copy / "data/KITTI/tracking/training"
    for d in (det, training / "calib"):
        d.mkdir(parents=True)
    for s in seqs:
        shutil.copyfile(data / "det_pointrcnn_Car" / f"{s}.txt", det / f"{s}.txt")
        shutil.copyfile(data / "calib" / f"{s}.txt", training / "calib" / f"{s}.txt")
        images = training / "image_02" / s
        images.mkdir(parents=True)
        for f in range(FRAMES[s]):
            (images / f"{f:06d}.png").touch()
    return copy


def ab3dmot_env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    env["PYTHONPATH"] = f".{os.pathsep}{toolbox_src()}"
    env["MPLBACKEND"] = "Agg"
    return env


def run(cmd: list[str], cwd: Path, log: Path) -> float:
    """Run ``cmd`` in ``cwd`` with AB3DMOT's environment, output to ``log``; its wall time."""
    start = time.perf_counter()
    with log.open("w") as f:
        done = subprocess.run(cmd, cwd=cwd, env=ab3dmot_env(), stdout=f, stderr=subprocess.STDOUT)
    if done.returncode:
        tail = "".join(log.read_text().splitlines(keepends=True)[-20:])
        raise SystemExit(f"{' '.join(cmd)} failed ({done.returncode}); {log}:\n{tail}")
    return time.perf_counter() - start


def own_timing(copy: Path) -> dict[str, float]:
    """AB3DMOT's own figure: 'KITTI, pointrcnn_Car_train: S seconds for N frames or F FPS'."""
    logs = sorted((copy / "results/KITTI/log").glob("log_*.txt"))
    pattern = re.compile(
        r"pointrcnn_Car_train:\s*([\d.]+) seconds for\s*(\d+) frames or\s*([\d.]+)"
    )
    for line in logs[-1].read_text().splitlines() if logs else []:
        if m := pattern.search(line):
            seconds, frames = float(m.group(1)), int(m.group(2))
            return {"seconds": seconds, "frames": frames, "fps": float(m.group(3))}
    raise SystemExit(f"no timing line in AB3DMOT's log under {copy / 'results/KITTI/log'}")


def collect(src: Path, dest: Path, seqs: list[str]) -> None:
    (dest / "data").mkdir(parents=True, exist_ok=True)
    for s in seqs:
        shutil.copyfile(src / f"{s}.txt", dest / "data" / f"{s}.txt")


def commit_of(path: Path) -> str | None:
    stamp = path.parent / f"{path.name}.commit"
    return stamp.read_text().strip() if stamp.exists() else None


def run_ab3dmot(
    out: Path,
    seqs: list[str],
    data: Path,
    *,
    confidence_filter: bool = True,
    keep: bool = False,
) -> dict:
    """AB3DMOT on ``seqs``: its results in ``out`` (``ab3dmot/``, and ``ab3dmot_conf/`` with
    ``confidence_filter``) and ``out/ab3dmot_run.json``; the record written there."""
    python = bench_python()
    out.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix="ab3dmot-"))
    try:
        copy = lay_out(work, data, seqs)
        shutil.copyfile(HERE / "ab3dmot_driver.py", copy / "ab3dmot_driver.py")
        timing_json = work / "timing.json"
        track_cmd = [str(python), "ab3dmot_driver.py", ",".join(seqs), str(timing_json)]
        wall_track = run(track_cmd, copy, out / "ab3dmot_main.log")
        timing = json.loads(timing_json.read_text())
        wall_main = timing["wall_seconds_main"]
        own = own_timing(copy)
        conf_cmd = [
            str(python),
            "scripts/post_processing/trk_conf_threshold.py",
            "--dataset",
            "KITTI",
            "--result_sha",
            RESULT,
        ]
        results = copy / "results/KITTI"
        collect(results / RESULT / "data_0", out / "ab3dmot", seqs)
        if confidence_filter:
            run(conf_cmd, copy, out / "ab3dmot_conf.log")
            collect(results / CONF / "data_0", out / "ab3dmot_conf", seqs)
        frames = sum(FRAMES[s] for s in seqs)
        record = {
            "date": datetime.date.today().isoformat(),
            "sequences": seqs,
            "frames": frames,
            "ab3dmot_commit": commit_of(ab3dmot_src()),
            "toolbox_commit": commit_of(toolbox_src()),
            "python": subprocess.run(
                [str(python), "--version"], capture_output=True, text=True
            ).stdout.strip(),
            "config_changes": [r for _, r in CONFIG_CHANGES],
            "fps_own_timing": own["fps"],
            "own_timing": own,
            "fps_wall_main": frames / wall_main,
            "wall_seconds_main": wall_main,
            "fps_cpu_track": frames / timing["cpu_seconds_track"],
            "cpu_seconds_track": timing["cpu_seconds_track"],
            "cpu_seconds_main": timing["cpu_seconds_main"],
            "load_average_after": os.getloadavg()[0],
            "wall_seconds_process": wall_track,
            "commands": {
                "track": "python3 main.py --dataset KITTI --split train --det_name pointrcnn"
                " (through ab3dmot_driver.py)",
            },
            "results": {"ab3dmot": str(out / "ab3dmot")},
        }
        if confidence_filter:
            record["commands"]["confidence_filter"] = " ".join(conf_cmd[1:])
            record["results"]["ab3dmot_conf"] = str(out / "ab3dmot_conf")
        (out / "ab3dmot_run.json").write_text(json.dumps(record, indent=2) + "\n")
        return record
    finally:
        if keep:
            print(f"kept {work}", file=sys.stderr)
        else:
            shutil.rmtree(work, ignore_errors=True)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out", type=Path, help="output directory")
    parser.add_argument("--seqs", nargs="+", help="training sequences (default: all ten)")
    parser.add_argument("--data", help="the KITTI data (default ../shared/realdata/kitti)")
    parser.add_argument("--keep", action="store_true", help="keep the temporary AB3DMOT copy")
    parser.add_argument(
        "--timing-only",
        action="store_true",
        help="main.py only (its results and timing), without the confidence filter",
    )
    args = parser.parse_args(argv)
    seqs = sequences(args.seqs)
    record = run_ab3dmot(
        args.out,
        seqs,
        data_root(args.data),
        confidence_filter=not args.timing_only,
        keep=args.keep,
    )
    own, frames = record["own_timing"], record["frames"]
    print(
        f"AB3DMOT on {len(seqs)} sequences, {frames} frames: {own['fps']:.1f} FPS by its own"
        f" timing ({own['seconds']:.2f} s in track()), {record['fps_wall_main']:.1f} FPS by the"
        f" wall time of main() ({record['wall_seconds_main']:.2f} s),"
        f" {record['fps_cpu_track']:.1f} FPS by the CPU time inside track()"
        f" ({record['cpu_seconds_track']:.2f} s)"
    )
    print("results: " + ", ".join(record["results"].values()))


if __name__ == "__main__":
    main()
