"""``tracker track DETECTIONS_DIR --config FILE --out DIR``: track a directory of recorded
detection sequences (KITTI's layout, one ``NNNN.txt`` per sequence, or MOTChallenge's,
``SEQ/det/det.txt``) and write the results in the format's results layout, ``DIR/data/NAME.txt``
(:mod:`tracker.runner.sequences`; docs/realdata.md).
"""

from __future__ import annotations

import argparse
from dataclasses import replace


def track_command(args: argparse.Namespace) -> int:
    """``tracker track``: track every sequence and write the results; the exit status."""
    from tracker.config.sequences import load_sequence_config
    from tracker.runner.sequences import build_sequence_tracker, track_directory

    config = load_sequence_config(args.config)
    if args.format is not None:
        config = replace(config, format=args.format)
    tracker = build_sequence_tracker(config, args.strategy)
    results = track_directory(tracker, config, args.detections, args.out, args.seqs)
    frames = sum(r.frames for r in results.values())
    seconds = sum(r.seconds for r in results.values())
    boxes = sum(len(r.boxes) for r in results.values())
    if not args.quiet:
        rate = f", {frames / seconds:,.0f} frames/s" if seconds > 0 else ""
        print(
            f"{config.name}: {len(results)} sequences, {frames} frames, {boxes} result boxes"
            f" ({tracker.strategy.name}{rate})"
        )
        print(f"  wrote {args.out}/data/{{{','.join(results)}}}.txt")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``track`` sub-command to the parser."""
    p = sub.add_parser(
        "track",
        help="track recorded detection sequences (KITTI's or MOTChallenge's) with a configuration",
        description=(
            "Track every sequence of DETECTIONS (NNNN.txt files, or MOTChallenge's"
            " SEQ/det/det.txt; or those of --seqs) with the tracker of --config, and write the"
            " confirmed tracks' boxes in the format's results layout to OUT/data/NAME.txt"
            " (docs/realdata.md)."
        ),
    )
    p.add_argument("detections", metavar="DETECTIONS", help="directory of sequences")
    p.add_argument("--config", required=True, metavar="FILE", help="configuration YAML file")
    p.add_argument("--out", required=True, help="directory for data/NAME.txt")
    p.add_argument(
        "--format",
        choices=("ab3dmot", "kitti", "motchallenge"),
        default=None,
        help="layout of the detection files (default: the configuration's)",
    )
    p.add_argument("--seqs", nargs="+", metavar="NAME", help="only these sequences")
    p.add_argument(
        "--strategy",
        metavar="NAME[:KEY=VALUE,...]",
        help="association strategy, optionally with options (default: the configuration's)",
    )
    p.add_argument("--quiet", action="store_true", help="print nothing")
    p.set_defaults(func=track_command)
