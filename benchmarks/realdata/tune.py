"""A grid over `tracker track` configuration values on KITTI's training half, each scored by
the bird's-eye evaluation of kitti_eval.py: how every value of
scenarios/realdata/kitti_pointrcnn_car.yaml was chosen.

    python benchmarks/realdata/tune.py --set tracker.lifecycle.delete_drop=4,6,8 \
        --set tracker.motion.q=2,4 [--config FILE] [--strategy NAME] [--seqs ...] [--csv FILE]

Every combination of the ``--set`` values (dotted keys into the configuration file, each value
read as YAML) is tracked on the training half in this process and scored; the table is sorted by
MOTA. Only the training half is read (kitti_common.sequences refuses the held-out sequences).
"""

from __future__ import annotations

import argparse
import copy
import itertools
import sys
import tempfile
import time
from pathlib import Path

import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))

from kitti_common import REPO, data_root, sequences  # noqa: E402
from kitti_eval import bev_scores  # noqa: E402

from tracker.config.sequences import parse_sequence_config  # noqa: E402
from tracker.formats.kitti import write_kitti_tracking  # noqa: E402
from tracker.runner.sequences import (  # noqa: E402
    build_sequence_tracker,
    read_sequence,
    track_sequence,
)
from tracker.yamlio import load_yaml  # noqa: E402

DEFAULT_CONFIG = REPO / "scenarios" / "realdata" / "kitti_pointrcnn_car.yaml"


def parse_set(text: str) -> tuple[list[str], list[object]]:
    """``a.b.c=v1,v2``: the key path and its values (each parsed as YAML; a value with commas
    inside brackets, such as ``[0,-5]``, is kept whole)."""
    key, _, values = text.partition("=")
    if not values:
        raise SystemExit(f"--set {text!r}: give KEY=VALUE[,VALUE...]")
    parts, depth, cur = [], 0, ""
    for ch in values:
        if ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
            continue
        depth += ch in "[{"
        depth -= ch in "]}"
        cur += ch
    parts.append(cur)
    return key.split("."), [_value(p) for p in parts]


def _value(text: str) -> object:
    """A YAML value, with 1e-3 read as a number (YAML 1.1 wants 1.0e-3)."""
    try:
        return float(text) if "e" in text.lower() else yaml.safe_load(text)
    except ValueError:
        return yaml.safe_load(text)


def with_value(data: dict, path: list[str], value: object) -> None:
    node = data
    for k in path[:-1]:
        node = node.setdefault(k, {})
    if value is None and path[-1] in node:
        del node[path[-1]]
    else:
        node[path[-1]] = value


def score(data: dict, marks: dict, source: str, det_dir: Path, seqs, strategy, opts) -> dict:
    config = parse_sequence_config(data, marks, source)
    tracker = build_sequence_tracker(config, strategy)
    boxes, seconds, frames = {}, 0.0, 0
    for s in seqs:
        result = track_sequence(tracker, read_sequence(config, det_dir / f"{s}.txt"), config)
        boxes[s] = result.boxes
        seconds += result.seconds
        frames += result.frames
    with tempfile.TemporaryDirectory() as tmp:
        write_kitti_tracking(tmp, boxes)
        files = {s: Path(tmp) / "data" / f"{s}.txt" for s in seqs}
        bev = bev_scores(opts.data_root, files, opts)["overall"]
    return {
        "mota": 100 * bev["mota"],
        "idf1": 100 * bev["idf1"],
        "ids": int(bev["num_switches"]),
        "fp": int(bev["num_false_positives"]),
        "fn": int(bev["num_misses"]),
        "fps": frames / seconds,
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--config", type=Path, default=DEFAULT_CONFIG)
    parser.add_argument("--set", action="append", default=[], help="KEY=V1,V2,... (YAML)")
    parser.add_argument("--strategy", action="append", help="strategy names (default: config's)")
    parser.add_argument("--seqs", nargs="+")
    parser.add_argument("--data")
    parser.add_argument("--csv", type=Path, help="append the rows to this file")
    opts = parser.parse_args(argv)
    opts.data_root = data_root(opts.data)
    opts.bev_threshold, opts.max_truncation, opts.max_occlusion, opts.min_height = 2.0, 0, 2, 25.0
    seqs = sequences(opts.seqs)
    det_dir = opts.data_root / "det_pointrcnn_Car"
    base, marks = load_yaml(opts.config)
    grid = [parse_set(s) for s in opts.set]
    rows = []
    for strategy in opts.strategy or [None]:
        for combo in itertools.product(*(values for _, values in grid)):
            data = copy.deepcopy(base)
            for (path, _), value in zip(grid, combo, strict=True):
                with_value(data, path, value)
            pairs = zip(grid, combo, strict=True)
            label = " ".join(f"{'.'.join(p[-2:])}={v}" for (p, _), v in pairs)
            label = f"{strategy or '-'} {label}"
            t0 = time.perf_counter()
            r = score(data, marks, str(opts.config), det_dir, seqs, strategy, opts)
            r["label"] = label
            rows.append(r)
            print(
                f"{label:70} MOTA {r['mota']:6.2f} IDF1 {r['idf1']:6.2f} IDS {r['ids']:4d} "
                f"FP {r['fp']:5d} FN {r['fn']:5d} ({time.perf_counter() - t0:.0f} s)",
                flush=True,
            )
            if opts.csv:
                with opts.csv.open("a") as f:
                    f.write(
                        f"{label},{r['mota']:.3f},{r['idf1']:.3f},{r['ids']},{r['fp']},{r['fn']}\n"
                    )
    print("\nby MOTA:")
    for r in sorted(rows, key=lambda r: -r["mota"])[:15]:
        print(
            f"{r['label']:70} MOTA {r['mota']:6.2f} IDF1 {r['idf1']:6.2f} IDS {r['ids']:4d} "
            f"FP {r['fp']:5d} FN {r['fn']:5d}"
        )


if __name__ == "__main__":
    main()
