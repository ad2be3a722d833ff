"""``tracker run SCENARIO``: simulate a scenario file and track it.

``--detections FILE`` replays a recording of ``tracker simulate`` instead of simulating: the
sensors and the tracker come from the scenario file, the truth from ``truth.jsonl`` beside FILE
(or ``--truth``) when it exists.
"""

from __future__ import annotations

import argparse

from tracker.commands.values import seed as seed_value
from tracker.strategies import strategy_names


def run(args: argparse.Namespace) -> int:
    """``tracker run``: track a scenario file (simulated) or a recording, write the results and
    print the summary; the exit status."""
    from tracker.errors import InputError
    from tracker.runner import run_recorded, run_scenario
    from tracker.runner.variants import parse_variant
    from tracker.simulation.scenario import load_scenario

    seed = seed_value(args.seed)
    if args.truth and not args.detections:
        raise InputError("--truth needs --detections", "tracker run")
    if args.plot:
        import importlib.util

        if importlib.util.find_spec("matplotlib") is None:  # before any work is done
            raise InputError(
                "drawing needs matplotlib: pip install matplotlib (or the [plot] extra)", "--plot"
            )
        if not args.plot.lower().endswith(".png"):
            raise InputError(
                f"the picture is a PNG file: give a name ending in .png, got {args.plot!r}",
                "--plot",
            )
    if args.strategy is not None:  # a bad name or option before any work is done
        parse_variant(args.strategy, where="--strategy")
    scenario = load_scenario(args.scenario)
    if args.detections:
        result = run_recorded(
            scenario,
            args.detections,
            args.truth,
            strategy=args.strategy,
            filter_backend=args.filter_backend,
        )
    else:
        result = run_scenario(
            scenario, strategy=args.strategy, seed=seed, filter_backend=args.filter_backend
        )
    # every result file is written before the summary is printed: a closed stdout (``| head``)
    # ends the command quietly with nothing lost (docs/reliability.md, "Output to a pipe")
    if args.out:
        result.write(args.out)
    drawn = None
    if args.plot:
        from tracker.runner.picture import plot_run

        drawn = plot_run(result, args.plot)
    print_summary(result.summary())
    if args.out:
        *first, last = (f"{args.out}/{name}" for name in result.file_names())
        print(f"  wrote {', '.join(first)} and {last}")
    if drawn is not None:
        print(f"  drew {drawn}")
    return 0


def _na(value: float | None, fmt: str, unit: str = "") -> str:
    return "n/a" if value is None else f"{value:{fmt}}{unit}"


def print_summary(s: dict) -> None:
    """The run's summary in a few lines: what was tracked, what it cost, against the truth."""
    seed = "" if s["seed"] is None else f", seed {s['seed']}"
    print(f"{s['scenario']}: {s['frames']} frames, strategy {s['strategy']}{seed}")
    print(f"  tracker {s['version']}; settings in summary.json")
    truth = "no truth" if not s["truth"] else f"{s['truth_objects']} truth objects"
    print(f"  last frame: {truth}, {s['confirmed_tracks']} confirmed tracks")
    switches = "n/a" if s["id_switches"] is None else str(s["id_switches"])
    print(
        f"  over the run: {s['tracks_confirmed']} tracks confirmed, ID switches {switches}"
        f" ({s['tentative_tracks_started']} tentative tracks started,"
        " one per detection that no track explained)"
    )
    print(
        f"  position RMSE {_na(s['position_rmse'], '.2f', ' m')};"
        f" mean GOSPA {_na(s['mean_gospa'], '.2f', ' m')}"
        f" (c = {s['gospa_c']:g} m, p = {s['gospa_p']:g})"
    )
    if s["false_tracks_per_frame"] is not None:
        print(
            f"  per frame: {s['false_tracks_per_frame']:.2f} false tracks"
            f" ({s['duplicate_tracks_per_frame']:.2f} duplicates),"
            f" {s['missed_targets_per_frame']:.2f} missed targets"
        )


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``run`` sub-command to the parser."""
    p = sub.add_parser("run", help="simulate a scenario file and track it")
    p.add_argument("scenario", help="scenario YAML file")
    p.add_argument(
        "--strategy",
        metavar="NAME[:KEY=VALUE,...]",
        help=f"association strategy ({', '.join(strategy_names())}), optionally with its options"
        " and the tracker's motion=M (of the file's tracker.motions) and filter=ekf|ukf"
        " (default: the file's)",
    )
    source = p.add_mutually_exclusive_group()
    source.add_argument("--seed", help="simulation seed, 0 to 2^128 - 1 (default: the file's)")
    source.add_argument(
        "--detections",
        metavar="FILE",
        help="replay recorded detections (JSON Lines of 'tracker simulate') instead of simulating",
    )
    p.add_argument(
        "--truth", metavar="FILE", help="recorded truth (default: truth.jsonl beside --detections)"
    )
    p.add_argument("--out", help="directory for tracks.csv and summary.json")
    p.add_argument(
        "--plot",
        metavar="FILE.png",
        help="draw the tracks over the truth and the detections (needs matplotlib)",
    )
    p.add_argument(
        "--filter-backend",
        choices=("batched", "filterpy"),
        default="batched",
        help="batched numpy Kalman equations or filterpy's filter objects per track",
    )
    p.set_defaults(func=run)
