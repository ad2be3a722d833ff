"""Score KITTI tracking-format results (Car) on the training half of KITTI tracking, two ways.

    python benchmarks/realdata/kitti_eval.py RESULTS_DIR [--seqs 0000 0002 ...] [--json FILE]

RESULTS_DIR holds one tracking-format file per sequence, ``NNNN.txt``, in ``data/`` (the
devkit's layout, what :func:`tracker.formats.write_kitti_tracking` writes), ``data_0/``
(AB3DMOT's) or RESULTS_DIR itself. Every file is read with :mod:`tracker.formats` first, so a
bad line stops the run with its file:line.

(a) **KITTI's CLEAR MOT at 3-D IoU 0.25 and sAMOTA, AMOTA, AMOTP** by AB3DMOT's own
    ``scripts/KITTI/evaluate.py`` (the KITTI devkit's evaluate_tracking.py with AB3DMOT's 3-D
    IoU and its recall-averaged metrics), run as a subprocess in the benchmark environment
    (/work/benchvenv-kitti) from the fetched copy, exactly as its docs/KITTI.md runs it
    (``evaluate.py SHA 1 3D 0.25``), in a temporary directory laid out as it expects
    (``scripts/KITTI/evaluate_tracking.seqmap.val`` listing the chosen training sequences,
    ``scripts/KITTI/label/``, ``results/KITTI/SHA/data_0/``). Nothing of it is reimplemented
    here. Its headline CLEAR MOT figures (MOTA, MOTP, IDS, FRAG, FP, FN, the published style)
    are those at the single confidence threshold of highest MOTA among the (up to 40)
    thresholds of its recall sweep, a threshold on each track's mean score chosen on the very
    ground truth being scored; devkit_driver.py adds the same figures with every box (no
    threshold), from the same class. What evaluate.py ignores (class Car): ground-truth Van
    boxes, and Car boxes with truncation > 0 or occlusion > 2, are "don't care" (a result
    matched to one is neither TP nor FP, missing one is no FN); an unmatched result whose 2-D
    box is at most 25 px high, or lies more than half (of its own area) inside a DontCare
    region, is ignored too. Its TP and recall/precision count the ignored true positives as
    well (the devkit's convention); MOTA does not.

(b) **Bird's-eye centre distance < 2 m** (x, z of the camera frame) with py-motmetrics: MOTA,
    IDF1, ID switches, FP, FN, MOTP (mean distance of the matches, m), for Car, with the
    devkit's don't-care rules above, applied so (per frame):

    1. The ground truth of the frame is every Car and Van box (track id >= 0); the results are
       the result boxes of type Car or Van (others are not Car results; type Van counts as a
       neighbouring class, as in the devkit).
    2. Results and ground truth are matched one to one by the Hungarian method on the
       bird's-eye distance, pairs at >= 2 m excluded (as the devkit matches on IoU >= 0.25).
    3. A ground-truth box is don't-care if it is a Van, or truncated > 0, or occluded > 2. It
       leaves the frame, and so does the result matched to it in step 2 (neither TP nor FP).
    4. An unmatched result is don't-care, and leaves the frame, if its type is Van, its 2-D box
       is at most 25 px high, or more than half of its 2-D box's area lies inside one DontCare
       region (the devkit's boxoverlap(result, region, "a") > 0.5). A result without a 2-D box
       (-1 -1 -1 -1) is given the image box of its 3-D box (its 8 corners through the
       sequence's P2, clipped to the 1242 x 375 image); one that cannot be projected (a corner
       behind the camera) is never don't-care.
    5. The remaining Car truth and results go to motmetrics with their distance matrix (NaN at
       >= 2 m); motmetrics matches them itself (keeping last frame's matches where they still
       hold), which gives the TP, FP, FN and ID switches; IDF1 and MOTA from its events.

The table prints both; ``--json FILE`` writes everything (per sequence for (b)).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from kitti_common import (
    FRAMES,
    IMAGE_HEIGHT,
    IMAGE_WIDTH,
    REPO,
    ab3dmot_src,
    bench_python,
    data_root,
    seqmap_text,
    sequences,
    toolbox_src,
)

sys.path.insert(0, str(REPO))

from tracker.formats import (  # noqa: E402
    NO_2D_BOX,
    NO_3D_SIZE,
    KittiBoxes,
    read_kitti_labels,
    read_kitti_tracking,
)

SHA = "eval"
HERE = Path(__file__).resolve().parent


# -- the results ------------------------------------------------------------------------------
def result_files(results: Path, seqs: list[str]) -> dict[str, Path]:
    for folder in (results / "data", results / "data_0", results):
        if all((folder / f"{s}.txt").exists() for s in seqs):
            return {s: folder / f"{s}.txt" for s in seqs}
    missing = [s for s in seqs if not (results / "data" / f"{s}.txt").exists()]
    raise SystemExit(f"{results}: no results for sequences {missing} (in data/, data_0/ or .)")


# -- (a) AB3DMOT's evaluate.py ----------------------------------------------------------------
def devkit_layout(work: Path, data: Path, files: dict[str, Path]) -> None:
    kitti = work / "scripts" / "KITTI"
    (kitti / "label").mkdir(parents=True)
    (kitti / "evaluate_tracking.seqmap.val").write_text(seqmap_text(list(files)))
    out = work / "results" / "KITTI" / SHA / "data_0"
    out.mkdir(parents=True)
    for s, f in files.items():
        shutil.copyfile(data / "label_02" / f"{s}.txt", kitti / "label" / f"{s}.txt")
        shutil.copyfile(f, out / f"{s}.txt")


def bench_env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    env["PYTHONPATH"] = f"{ab3dmot_src()}{os.pathsep}{toolbox_src()}"
    env["MPLBACKEND"] = "Agg"
    return env


def parse_summary(text: str) -> dict[str, float]:
    """evaluate.py's summary_car_average_eval3D.txt: the threshold sweep, the CLEAR MOT block
    at the best threshold, sAMOTA / AMOTA / AMOTP."""
    sweep = re.findall(
        r"evaluation with confidence threshold ([-+\d.e]+), recall ([-+\d.e]+)=*\n.*\n(.*)\n", text
    )
    rows = [(float(t), float(r), [float(x) for x in line.split()]) for t, r, line in sweep]
    best_threshold, best_mota = -10000.0, 0.0
    for threshold, _, values in rows:  # evaluate(): the first threshold of highest MOTA > 0
        if values[1] > best_mota:
            best_threshold, best_mota = threshold, values[1]
    block = text.split("evaluation: best results with single threshold")[-1]
    entries = dict(re.findall(r"^(\S.*?)\s{2,}(-?[\d.]+|n/a)\s*$", block, flags=re.MULTILINE))
    averaged = re.search(r"sAMOTA\s+AMOTA\s+AMOTP\s*\n\s*(\S+)\s+(\S+)\s+(\S+)", text)
    if averaged is None or "Multiple Object Tracking Accuracy (MOTA)" not in entries:
        raise SystemExit("evaluate.py's summary has no CLEAR MOT block or no sAMOTA line")
    names = {
        "MOTA": "Multiple Object Tracking Accuracy (MOTA)",
        "MOTP": "Multiple Object Tracking Precision (MOTP)",
        "recall": "Recall",
        "precision": "Precision",
        "MT": "Mostly Tracked",
        "ML": "Mostly Lost",
        "TP": "True Positives",
        "ignored_TP": "Ignored True Positives",
        "FP": "False Positives",
        "FN": "False Negatives",
        "ignored_FN": "Ignored False Negatives",
        "IDS": "ID-switches",
        "FRAG": "Fragmentations",
        "gt_objects": "Ground Truth Objects (Total)",
        "ignored_gt_objects": "Ignored Ground Truth Objects",
        "gt_trajectories": "Ground Truth Trajectories",
        "tracker_objects": "Tracker Objects (Total)",
        "ignored_tracker_objects": "Ignored Tracker Objects",
        "tracker_trajectories": "Tracker Trajectories",
    }
    out = {k: float(entries[v]) for k, v in names.items()}
    out.update(
        sAMOTA=float(averaged.group(1)),
        AMOTA=float(averaged.group(2)),
        AMOTP=float(averaged.group(3)),
        best_threshold=best_threshold,
        thresholds=len(rows),
    )
    return out


def devkit_scores(data: Path, files: dict[str, Path], iou: float, log: Path | None) -> dict:
    """(a): AB3DMOT's evaluate.py as its docs run it, and devkit_driver.py (every box)."""
    python = bench_python()
    src = ab3dmot_src()
    with tempfile.TemporaryDirectory(prefix="kitti-devkit-") as tmp:
        work = Path(tmp)
        devkit_layout(work, data, files)
        cmd = [str(python), str(src / "scripts/KITTI/evaluate.py"), SHA, "1", "3D", str(iou)]
        done = subprocess.run(cmd, cwd=work, env=bench_env(), capture_output=True, text=True)
        if log is not None:
            log.write_text(done.stdout + done.stderr)
        summary = work / "results/KITTI" / SHA / "summary_car_average_eval3D.txt"
        if done.returncode or not summary.exists():
            tail = "\n".join((done.stdout + done.stderr).splitlines()[-15:])
            raise SystemExit(f"evaluate.py failed ({done.returncode}):\n{tail}")
        published = parse_summary(summary.read_text())
        every = work / "every_box.json"
        cmd2 = [str(python), str(HERE / "devkit_driver.py"), str(src), SHA, str(iou), str(every)]
        done = subprocess.run(cmd2, cwd=work, env=bench_env(), capture_output=True, text=True)
        if done.returncode:
            raise SystemExit(f"devkit_driver.py failed:\n{done.stdout}{done.stderr}")
        raw = json.loads(every.read_text())
    all_boxes = {
        "MOTA": raw["MOTA"],
        "MOTP": raw["MOTP"],
        "IDS": raw["id_switches"],
        "FRAG": raw["fragments"],
        "FP": raw["fp"],
        "FN": raw["fn"],
        "TP": raw["tp"],
        "ignored_TP": raw["itp"],
        "MT": raw["MT"],
        "ML": raw["ML"],
        "recall": raw["recall"],
        "precision": raw["precision"],
    }
    return {
        "evaluator": "AB3DMOT scripts/KITTI/evaluate.py",
        "iou_3d": iou,
        "published_style": published,
        "every_box": all_boxes,
    }


# -- (b) bird's-eye distance with motmetrics ---------------------------------------------------
def calib_p2(path: Path) -> np.ndarray:
    for line in path.read_text().splitlines():
        if line.startswith("P2:"):
            return np.array(line.split()[1:13], dtype=float).reshape(3, 4)
    raise SystemExit(f"{path}: no P2 line")


def projected_box(hwl: np.ndarray, xyz: np.ndarray, rot_y: float, p2: np.ndarray) -> np.ndarray:
    """The image box (x1 y1 x2 y2) of a 3-D box, or NaN where a corner is behind the camera."""
    h, w, length = hwl
    x = np.array([1, 1, -1, -1, 1, 1, -1, -1]) * length / 2
    y = np.array([0, 0, 0, 0, -1, -1, -1, -1]) * h
    z = np.array([1, -1, -1, 1, 1, -1, -1, 1]) * w / 2
    c, s = np.cos(rot_y), np.sin(rot_y)
    corners = np.array([c * x + s * z, y, -s * x + c * z]) + np.asarray(xyz)[:, None]
    image = p2 @ np.vstack([corners, np.ones(8)])
    if np.any(image[2] <= 0.1):
        return np.full(4, np.nan)
    u, v = image[0] / image[2], image[1] / image[2]
    return np.array(
        [
            np.clip(u.min(), 0, IMAGE_WIDTH - 1),
            np.clip(v.min(), 0, IMAGE_HEIGHT - 1),
            np.clip(u.max(), 0, IMAGE_WIDTH - 1),
            np.clip(v.max(), 0, IMAGE_HEIGHT - 1),
        ]
    )


def image_boxes(res: KittiBoxes, p2: np.ndarray) -> np.ndarray:
    boxes = res.box2d.copy()
    for i in np.flatnonzero(np.all(res.box2d == NO_2D_BOX, axis=1)):
        if np.all(res.hwl[i] == NO_3D_SIZE):
            boxes[i] = np.nan
        else:
            boxes[i] = projected_box(res.hwl[i], res.xyz[i], res.rot_y[i], p2)
    return boxes


def inside_fraction(box: np.ndarray, regions: np.ndarray) -> np.ndarray:
    """Area of ``box`` inside each region over the area of ``box`` (the devkit's criterion
    "a"), 0 for a box without area."""
    w = np.minimum(box[2], regions[:, 2]) - np.maximum(box[0], regions[:, 0])
    h = np.minimum(box[3], regions[:, 3]) - np.maximum(box[1], regions[:, 1])
    inter = np.where((w > 0) & (h > 0), w * h, 0.0)
    area = (box[2] - box[0]) * (box[3] - box[1])
    return inter / area if area > 0 else np.zeros(len(regions))


def bev_sequence(gt: KittiBoxes, res: KittiBoxes, frames: int, p2: np.ndarray, opts) -> tuple:
    """(b) for one sequence: a motmetrics accumulator and the don't-care counts."""
    import motmetrics as mm
    from scipy.optimize import linear_sum_assignment

    acc = mm.MOTAccumulator(auto_id=True)
    counts = dict.fromkeys(
        ("gt_van", "gt_truncated_occluded", "res_on_dontcare_gt", "res_small", "res_dontcare"), 0
    )
    gt_type = np.char.lower(gt.type)
    res_type = np.char.lower(res.type)
    keep_gt = np.isin(gt_type, ("car", "van")) & (gt.track_id >= 0)
    regions_all = gt.box2d[gt_type == "dontcare"]
    region_frames = gt.frame[gt_type == "dontcare"]
    keep_res = np.isin(res_type, ("car", "van")) & (res.track_id >= 0)
    res_boxes = image_boxes(res, p2)
    gt_groups = gt.take(keep_gt).frame_groups()
    gt_rows = np.flatnonzero(keep_gt)
    res_groups = res.take(keep_res).frame_groups()
    res_rows = np.flatnonzero(keep_res)
    empty = np.zeros(0, dtype=np.intp)
    for f in range(frames):
        g = gt_rows[gt_groups.get(f, empty)]
        t = res_rows[res_groups.get(f, empty)]
        d = np.hypot(
            gt.xyz[g, 0][:, None] - res.xyz[t, 0][None, :],
            gt.xyz[g, 2][:, None] - res.xyz[t, 2][None, :],
        )
        gated = d < opts.bev_threshold
        match_of_gt = np.full(len(g), -1)
        if gated.any():
            rows, cols = linear_sum_assignment(np.where(gated, d, 1e9))
            ok = gated[rows, cols]
            match_of_gt[rows[ok]] = cols[ok]
        van = gt_type[g] == "van"
        hidden = (gt.truncated[g] > opts.max_truncation) | (gt.occluded[g] > opts.max_occlusion)
        dontcare_gt = van | hidden
        counts["gt_van"] += int(van.sum())
        counts["gt_truncated_occluded"] += int((hidden & ~van).sum())
        drop_res = np.zeros(len(t), dtype=bool)
        matched = match_of_gt[dontcare_gt]
        drop_res[matched[matched >= 0]] = True
        counts["res_on_dontcare_gt"] += int((matched >= 0).sum())
        unmatched = np.ones(len(t), dtype=bool)
        unmatched[match_of_gt[match_of_gt >= 0]] = False
        regions = regions_all[region_frames == f]
        for j in np.flatnonzero(unmatched):
            box = res_boxes[t[j]]
            if res_type[t[j]] == "van":
                drop_res[j] = True
                counts["res_dontcare"] += 1
            elif np.isfinite(box).all() and box[3] - box[1] <= opts.min_height:
                drop_res[j] = True
                counts["res_small"] += 1
            elif np.isfinite(box).all() and len(regions):
                if np.any(inside_fraction(box, regions) > 0.5):
                    drop_res[j] = True
                    counts["res_dontcare"] += 1
        gi, tj = ~dontcare_gt, ~drop_res
        dist = np.where(gated, d, np.nan)[np.ix_(gi, tj)]
        acc.update(gt.track_id[g[gi]].tolist(), res.track_id[t[tj]].tolist(), dist)
    return acc, counts


BEV_METRICS = (
    "mota",
    "idf1",
    "num_switches",
    "num_false_positives",
    "num_misses",
    "motp",
    "num_matches",
    "num_objects",
    "precision",
    "recall",
    "mostly_tracked",
    "mostly_lost",
    "num_fragmentations",
    "num_unique_objects",
    "num_detections",
)


def bev_scores(data: Path, files: dict[str, Path], opts) -> dict:
    import motmetrics as mm

    accs, names, counts = [], [], {}
    for s, f in files.items():
        gt = read_kitti_labels(data / "label_02" / f"{s}.txt")
        res = read_kitti_tracking(f)
        acc, c = bev_sequence(gt, res, FRAMES[s], calib_p2(data / "calib" / f"{s}.txt"), opts)
        accs.append(acc)
        names.append(s)
        counts[s] = c
    summary = mm.metrics.create().compute_many(
        accs, metrics=list(BEV_METRICS), names=names, generate_overall=True
    )
    table = {
        str(name): {m: float(summary.loc[name, m]) for m in BEV_METRICS} for name in summary.index
    }
    total = {k: sum(c[k] for c in counts.values()) for k in next(iter(counts.values()))}
    overall = table.pop("OVERALL")
    # motmetrics' overall MOTP is NaN when a sequence has no match (0017: every Car is don't
    # care); the mean distance over all matches, as it is defined:
    matched = [v for v in table.values() if v["num_detections"] > 0]
    overall["motp"] = sum(v["motp"] * v["num_detections"] for v in matched) / max(
        1.0, sum(v["num_detections"] for v in matched)
    )
    return {
        "evaluator": "py-motmetrics " + mm.__version__,
        "threshold_m": opts.bev_threshold,
        "overall": overall,
        "per_sequence": table,
        "dontcare": total,
    }


# -- the table --------------------------------------------------------------------------------
def table(scores: dict) -> str:
    lines = []
    if "devkit" in scores:
        dk = scores["devkit"]
        p, e = dk["published_style"], dk["every_box"]
        lines.append(
            f"(a) KITTI CLEAR MOT, Car, 3-D IoU {dk['iou_3d']} ({dk['evaluator']})"
            f"\n    sAMOTA {100 * p['sAMOTA']:.2f}  AMOTA {100 * p['AMOTA']:.2f}  AMOTP "
            f"{100 * p['AMOTP']:.2f}"
        )
        head = f"    {'':34} {'MOTA':>6} {'MOTP':>6} {'IDS':>5} {'FRAG':>5} {'FP':>6} {'FN':>6}"
        lines.append(head)
        for label, r in (
            (f"best threshold ({p['best_threshold']:.4g}, published)", p),
            ("every box (no threshold)", e),
        ):
            lines.append(
                f"    {label:34} {100 * r['MOTA']:6.2f} {100 * r['MOTP']:6.2f} {r['IDS']:5.0f} "
                f"{r['FRAG']:5.0f} {r['FP']:6.0f} {r['FN']:6.0f}"
            )
    if "bev" in scores:
        b = scores["bev"]
        o = b["overall"]
        lines.append(
            f"(b) bird's-eye centre distance < {b['threshold_m']} m, Car ({b['evaluator']})"
            f"\n    MOTA {100 * o['mota']:.2f}  IDF1 {100 * o['idf1']:.2f}  IDS "
            f"{o['num_switches']:.0f}  FP {o['num_false_positives']:.0f}  FN "
            f"{o['num_misses']:.0f}  MOTP {o['motp']:.3f} m  (matches {o['num_matches']:.0f} "
            f"of {o['num_objects']:.0f} truth boxes; recall {100 * o['recall']:.2f}, precision "
            f"{100 * o['precision']:.2f})"
        )
        dc = b["dontcare"]
        lines.append(
            f"    don't care: {dc['gt_van']} Van and {dc['gt_truncated_occluded']} truncated/"
            f"occluded truth boxes ({dc['res_on_dontcare_gt']} results matched to them), "
            f"{dc['res_dontcare']} results in DontCare regions, {dc['res_small']} results "
            f"<= the minimum height"
        )
    return "\n".join(lines)


def finite(value):
    """``value`` with every non-finite float as None (JSON has no inf or NaN)."""
    if isinstance(value, dict):
        return {k: finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [finite(v) for v in value]
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("results", type=Path, help="directory of NNNN.txt (or data/NNNN.txt)")
    parser.add_argument("--seqs", nargs="+", help="training sequences (default: all ten)")
    parser.add_argument("--data", help="the KITTI data (default ../shared/realdata/kitti)")
    parser.add_argument("--json", type=Path, help="write the scores to this file")
    parser.add_argument("--iou", type=float, default=0.25, help="(a)'s 3-D IoU (0.25)")
    parser.add_argument("--bev-threshold", type=float, default=2.0, help="(b)'s distance, m")
    parser.add_argument("--max-truncation", type=int, default=0, help="devkit's, 0")
    parser.add_argument("--max-occlusion", type=int, default=2, help="devkit's, 2")
    parser.add_argument("--min-height", type=float, default=25.0, help="devkit's, 25 px")
    parser.add_argument("--only", choices=("devkit", "bev"), help="one of the two")
    parser.add_argument("--devkit-log", type=Path, help="evaluate.py's output to this file")
    opts = parser.parse_args(argv)
    seqs = sequences(opts.seqs)
    data = data_root(opts.data)
    files = result_files(opts.results, seqs)
    for f in files.values():
        read_kitti_tracking(f)  # a bad line stops here, with its file:line
    scores: dict = {"results": str(opts.results), "sequences": seqs}
    if opts.only in (None, "bev"):
        scores["bev"] = bev_scores(data, files, opts)
    if opts.only in (None, "devkit"):
        scores["devkit"] = devkit_scores(data, files, opts.iou, opts.devkit_log)
    print(table(scores))
    if opts.json:
        opts.json.write_text(json.dumps(finite(scores), indent=2) + "\n")
    return scores


if __name__ == "__main__":
    main()
