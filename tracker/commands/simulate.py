"""``tracker simulate SCENARIO --out DIR``: record a scenario's truth and detections.

Writes ``DIR/truth.jsonl`` and ``DIR/detections.jsonl`` (format: tracker.simulation.recorded,
docs/scenarios.md); ``tracker run SCENARIO --detections DIR/detections.jsonl`` replays them.
"""

from __future__ import annotations

import argparse

from tracker.commands.values import seed as seed_value


def simulate_command(args: argparse.Namespace) -> int:
    """``tracker simulate``: write a scenario's truth and detections (a recording to replay)
    without tracking; the exit status."""
    from tracker.simulation.recorded import INITIAL_TRACKS_FILE, write_recording
    from tracker.simulation.scenario import load_scenario
    from tracker.simulation.simulate import simulate

    given = seed_value(args.seed)
    scenario = load_scenario(args.scenario)
    seed = scenario.seed if given is None else given
    frames = simulate(scenario, seed)
    truth_path, det_path = write_recording(frames, args.out)
    n_det = sum(f.n_detections for f in frames)
    n_clutter = sum(int((s.origin < 0).sum()) for f in frames for s in f.scans)
    ids = {int(i) for f in frames for i in f.truth_ids}
    print(f"{scenario.name}: {len(frames)} frames, seed {seed}, {len(ids)} truth objects")
    print(f"  {n_det} detections ({n_det - n_clutter} from targets, {n_clutter} clutter)")
    initial = truth_path.with_name(INITIAL_TRACKS_FILE)
    if any(f.initial is not None for f in frames):
        print(f"  wrote {truth_path}, {det_path} and {initial}")
    else:
        print(f"  wrote {truth_path} and {det_path}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``simulate`` sub-command to the parser."""
    p = sub.add_parser("simulate", help="simulate a scenario file and record truth and detections")
    p.add_argument("scenario", help="scenario YAML file")
    p.add_argument("--out", required=True, help="directory for truth.jsonl and detections.jsonl")
    p.add_argument("--seed", help="simulation seed, 0 to 2^128 - 1 (default: the file's)")
    p.set_defaults(func=simulate_command)
