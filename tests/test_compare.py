"""``tracker compare``: complete outputs, the same results for any worker count or a Dask
cluster, resume after an interruption, bad options (one line, exit status 2), and the
comparison's statistics and progress display."""

import csv
import io
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from tracker.cli import main
from tracker.errors import InputError
from tracker.experiments.compare import backends, compare
from tracker.experiments.compare.job import run_seed
from tracker.experiments.compare.metrics import FRAME_COLUMNS
from tracker.experiments.compare.progress import Progress
from tracker.strategies import strategy_names

ROOT = Path(__file__).resolve().parents[1]
CROSSING = ROOT / "scenarios" / "crossing.yaml"
#: The strategies of the study that are registered in this build (gnn-maha always is).
STRATEGIES = [s for s in ("gnn-maha", "gnn-assoll", "mht", "jpda") if s in strategy_names()]
FRAMES = 60  # crossing.yaml

REQUIRED_COLUMNS = {
    "strategy",
    "run",
    "frame",
    "time",
    "gospa",
    "gospa_localisation",
    "gospa_missed",
    "gospa_false",
    "ospa",
    "correct_association_rate",
    "confirmed_tracks",
    "truth_objects",
    "false_tracks",
    "missed_targets",
    "duplicate_tracks",
    "id_switches",
}


def cli(*args: str) -> int:
    return main(["compare", *map(str, args)])


def rows(path: Path) -> list[dict[str, str]]:
    with path.open() as f:
        return list(csv.DictReader(f))


@pytest.mark.slow
def test_compare_writes_complete_outputs(tmp_path):
    out = tmp_path / "out"
    runs = 2
    rc = cli(CROSSING, "--strategies", ",".join(STRATEGIES), "--runs", runs, "--out", out, "--mot")
    assert rc == 0
    for name in ("settings.json", "metrics.csv", "runs.csv", "summary.json", "summary.md"):
        assert (out / name).is_file(), name
    table = rows(out / "metrics.csv")
    assert REQUIRED_COLUMNS <= set(table[0])
    assert set(FRAME_COLUMNS) <= set(table[0])
    assert len(table) == len(STRATEGIES) * runs * FRAMES
    keys = [(r["strategy"], int(r["run"]), int(r["frame"])) for r in table]
    assert keys == sorted(keys)
    assert {k[0] for k in keys} == set(STRATEGIES)
    assert all(int(r["truth_objects"]) == 4 for r in table)
    # the columns are consistent with each other
    for r in table:
        assert int(r["confirmed_tracks"]) - int(r["false_tracks"]) == 4 - int(r["missed_targets"])
        g = float(r["gospa"]) ** 2
        parts = sum(float(r[k]) for k in ("gospa_localisation", "gospa_missed", "gospa_false"))
        assert g == pytest.approx(parts)
        # c = 20, p = 2: each missed target or false track costs c^2 / 2 = 200
        assert float(r["gospa_missed"]) == 200.0 * int(r["missed_targets"])
        assert float(r["gospa_false"]) == 200.0 * int(r["false_tracks"])
        # the duplicates are some of the false tracks
        assert 0 <= int(r["duplicate_tracks"]) <= int(r["false_tracks"])

    summary = json.loads((out / "summary.json").read_text())
    assert summary["runs"] == runs
    assert "BCa bootstrap" in summary["interval"]
    assert summary["interval_method"]["resamples"] == 10_000
    # every interval inside its metric's range (null: unbounded), differences in [lo-hi, hi-lo]
    for m, (lo, hi) in summary["ranges"].items():
        lo = -math.inf if lo is None else lo
        hi = math.inf if hi is None else hi
        for s in STRATEGIES:
            e = summary["strategies"][s][m]
            if e["low"] is not None:
                assert lo <= e["low"] <= e["high"] <= hi, (s, m)
        for d in summary["differences"]:
            e = d["metrics"][m]
            if e["low"] is not None:
                assert lo - hi <= e["low"] <= e["high"] <= hi - lo, (d["a"], d["b"], m)
    assert summary["ranges"]["correct_association_rate"] == [0.0, 1.0]
    assert summary["ranges"]["id_switches"] == [0.0, None]
    for s in STRATEGIES:
        # the summary mean of GOSPA is the mean over runs of each run's mean over frames
        per_run = [
            np.mean([float(r["gospa"]) for r in table if r["strategy"] == s and r["run"] == str(k)])
            for k in range(runs)
        ]
        got = summary["strategies"][s]["gospa"]
        assert got["mean"] == pytest.approx(np.mean(per_run))
        # two runs: the bootstrap interval spans the two run values (tests/test_compare_stats.py)
        assert (got["low"], got["high"]) == pytest.approx((min(per_run), max(per_run)))
        # duplicate tracks: a mean over frames like the other counts, with an interval
        per_run_dup = [
            np.mean(
                [
                    int(r["duplicate_tracks"])
                    for r in table
                    if r["strategy"] == s and r["run"] == str(k)
                ]
            )
            for k in range(runs)
        ]
        dup = summary["strategies"][s]["duplicate_tracks"]
        assert dup["mean"] == pytest.approx(np.mean(per_run_dup))
        assert dup["n"] == runs
        for m in ("mota", "idf1"):  # MOTP is undefined (null) for a run without a match
            assert summary["strategies"][s][m]["n"] == runs
        assert "motp" in summary["strategies"][s]
    n = len(STRATEGIES)
    assert len(summary["differences"]) == n * (n - 1) // 2
    runs_table = rows(out / "runs.csv")
    assert len(runs_table) == n * runs
    assert {"mota", "motp", "idf1", "time_to_confirm", "fragmentations"} <= set(runs_table[0])
    md = (out / "summary.md").read_text()
    assert "| metric |" in md
    assert "| duplicate confirmed tracks, mean over frames |" in md
    if shutil.which("true") and _have("matplotlib"):
        pngs = sorted((out / "plots").glob("*.png"))
        assert {p.stem for p in pngs} >= {
            "gospa",
            "ospa",
            "correct_association_rate",
            "duplicate_tracks",
        }
        for p in pngs:
            assert_drawn(p)


def assert_drawn(path) -> None:
    """The PNG decodes to an image of a readable size with a plot in it: many distinct colours
    (lines, bands, text), not a blank canvas."""
    import matplotlib.image as mpimg

    img = mpimg.imread(path)
    assert img.ndim == 3 and img.shape[0] >= 300 and img.shape[1] >= 400
    colours = np.unique((img[..., :3] * 255).astype(np.uint8).reshape(-1, 3), axis=0)
    assert len(colours) > 20
    ink = np.mean(np.any(img[..., :3] < 0.9, axis=-1))
    assert 0.01 < ink < 0.9


def _have(module: str) -> bool:
    try:
        __import__(module)
    except ImportError:
        return False
    return True


@pytest.mark.slow
def test_same_metrics_for_any_worker_count(tmp_path):
    names = ",".join(STRATEGIES)
    for w in ("1", "2"):
        rc = cli(
            CROSSING,
            "--strategies",
            names,
            "--runs",
            3,
            "--out",
            tmp_path / w,
            "--workers",
            w,
            "--no-plots",
            "--quiet",
        )
        assert rc == 0
    assert (tmp_path / "1" / "metrics.csv").read_bytes() == (
        tmp_path / "2" / "metrics.csv"
    ).read_bytes()
    assert (tmp_path / "1" / "summary.json").read_text() == (
        tmp_path / "2" / "summary.json"
    ).read_text()


@pytest.mark.slow
def test_same_metrics_on_a_dask_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    names = ",".join(STRATEGIES)
    assert (
        cli(
            CROSSING,
            "--strategies",
            names,
            "--runs",
            2,
            "--out",
            tmp_path / "local",
            "--no-plots",
            "--quiet",
        )
        == 0
    )
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        rc = cli(
            CROSSING,
            "--strategies",
            names,
            "--runs",
            2,
            "--out",
            tmp_path / "dask",
            "--dask",
            cluster.scheduler_address,
            "--no-plots",
            "--quiet",
        )
    assert rc == 0
    assert (tmp_path / "local" / "metrics.csv").read_bytes() == (
        tmp_path / "dask" / "metrics.csv"
    ).read_bytes()


@pytest.mark.slow
def test_resume_after_an_interruption_gives_the_uninterrupted_result(tmp_path, monkeypatch):
    names = STRATEGIES
    full = compare(CROSSING, names, 4, tmp_path / "full", plots=False, quiet=True)
    assert full.computed_runs == 4

    # interrupt at the third run: runs 0 and 1 are finished and kept
    real = backends.run_job

    def interrupted(scenario, strategies, seed, run, mot):
        if run == 2:
            raise KeyboardInterrupt
        return real(scenario, strategies, seed, run, mot)

    monkeypatch.setattr(backends, "run_job", interrupted)
    part = tmp_path / "part"
    with pytest.raises(KeyboardInterrupt):
        compare(CROSSING, names, 4, part, plots=False, quiet=True)
    assert sorted(p.name for p in (part / "runs").glob("*.json")) == [
        "run-00000.json",
        "run-00001.json",
    ]
    assert not (part / "metrics.csv").exists()
    monkeypatch.setattr(backends, "run_job", real)

    resumed = compare(CROSSING, names, 4, part, resume=True, plots=False, quiet=True)
    assert (resumed.resumed_runs, resumed.computed_runs) == (2, 2)
    assert (part / "metrics.csv").read_bytes() == (tmp_path / "full" / "metrics.csv").read_bytes()

    # a deleted run file and a damaged one are computed again
    (part / "runs" / "run-00003.json").unlink()
    (part / "runs" / "run-00000.json").write_text('{"run": 0, "strat')
    again = compare(CROSSING, names, 4, part, resume=True, plots=False, quiet=True)
    assert (again.resumed_runs, again.computed_runs) == (2, 2)
    assert (part / "metrics.csv").read_bytes() == (tmp_path / "full" / "metrics.csv").read_bytes()


def test_resume_with_more_runs_adds_runs_to_a_finished_study(tmp_path):
    """Run r is seeded from (seed, r), so a study of 2 runs resumed with 4 computes runs 2 and 3
    only and merges to the files of a study of 4 runs made at once."""
    four = compare(CROSSING, ["gnn-maha"], 4, tmp_path / "four", plots=False, quiet=True)
    assert four.computed_runs == 4
    grown = tmp_path / "grown"
    compare(CROSSING, ["gnn-maha"], 2, grown, plots=False, quiet=True)
    more = compare(CROSSING, ["gnn-maha"], 4, grown, resume=True, plots=False, quiet=True)
    assert (more.resumed_runs, more.computed_runs) == (2, 2)
    for name in ("metrics.csv", "runs.csv", "settings.json"):
        assert (grown / name).read_bytes() == (tmp_path / "four" / name).read_bytes(), name


def test_resume_computes_again_a_run_that_lacks_a_metric(tmp_path):
    """A run file written before a metric existed (here: own_track_rate removed from run 1) is
    not a finished run: a resume computes it again, to the files of a study made at once."""
    import json

    ref = tmp_path / "ref"
    compare(CROSSING, ["gnn-maha"], 2, ref, plots=False, quiet=True)
    old = tmp_path / "old"
    compare(CROSSING, ["gnn-maha"], 2, old, plots=False, quiet=True)
    path = old / "runs" / "run-00001.json"
    result = json.loads(path.read_text())
    del result["strategies"]["gnn-maha"]["values"]["own_track_rate"]
    path.write_text(json.dumps(result) + "\n")
    again = compare(CROSSING, ["gnn-maha"], 2, old, resume=True, plots=False, quiet=True)
    assert (again.resumed_runs, again.computed_runs) == (1, 1)
    for name in ("metrics.csv", "runs.csv"):
        assert (old / name).read_bytes() == (ref / name).read_bytes(), name


def test_resume_with_other_settings_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    assert (
        cli(
            CROSSING, "--strategies", "gnn-maha", "--runs", 1, "--out", out, "--no-plots", "--quiet"
        )
        == 0
    )
    capsys.readouterr()
    assert (
        cli(
            CROSSING,
            "--strategies",
            "gnn-maha",
            "--runs",
            1,
            "--out",
            out,
            "--seed",
            3,
            "--resume",
            "--no-plots",
            "--quiet",
        )
        == 2
    )
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "settings.json: --resume: seed differs (3 now, 7 there)" in err
    # the same directory without --resume
    assert cli(CROSSING, "--strategies", "gnn-maha", "--runs", 1, "--out", out, "--quiet") == 2
    assert "give --resume" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("args", "expect"),
    [
        (
            ["--strategies", "gnn-mahaa", "--runs", "1"],
            "--strategies: unknown strategy 'gnn-mahaa'",
        ),
        (["--strategies", "gnn-maha,gnn-maha", "--runs", "1"], "given more than once"),
        (["--strategies", " , ", "--runs", "1"], "--strategies: give at least one"),
        (["--strategies", "gnn-maha", "--runs", "0"], "--runs: must be >= 1, got 0"),
        (["--strategies", "gnn-maha", "--runs", "two"], "--runs: expected a whole number"),
        (["--strategies", "gnn-maha", "--runs", "1", "--workers", "0"], "--workers: must be >= 1"),
        (["--strategies", "gnn-maha", "--runs", "1", "--seed", "-1"], "--seed: must be >= 0"),
        (
            ["--strategies", "gnn-maha", "--runs", "1", "--workers", "2", "--dask", "x:1"],
            "not both",
        ),
    ],
)
def test_bad_options_exit_2_with_one_line(tmp_path, capsys, args, expect):
    assert cli(CROSSING, *args, "--out", tmp_path / "out") == 2
    err = capsys.readouterr().err
    assert err.startswith("tracker: error: ") and err.count("\n") == 1
    assert expect in err


def test_missing_scenario_and_unreachable_dask_exit_2(tmp_path, capsys):
    assert (
        cli(
            tmp_path / "nope.yaml", "--strategies", "gnn-maha", "--runs", 1, "--out", tmp_path / "o"
        )
        == 2
    )
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nope.yaml" in err
    if _have("distributed"):
        # nothing listens on port 1
        rc = cli(
            CROSSING,
            "--strategies",
            "gnn-maha",
            "--runs",
            1,
            "--out",
            tmp_path / "d",
            "--dask",
            "tcp://127.0.0.1:1",
            "--dask-timeout",
            "1",
            "--quiet",
        )
        err = capsys.readouterr().err
        assert rc == 2 and err.count("\n") == 1
        assert "--dask: cannot reach the Dask scheduler" in err


def test_mot_without_motmetrics_is_refused(tmp_path, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "motmetrics", None)
    with pytest.raises(InputError, match=r"--mot: .*tracker\[metrics\]"):
        compare(CROSSING, ["gnn-maha"], 1, tmp_path / "o", mot=True)


# --- a known answer end to end -----------------------------------------------------------------

ONE_TARGET = """
name: one
seed: 3
timing: {frames: 8, dt: 1.0}
region: {x: [-1000, 1000], y: [-1000, 1000]}
targets: [{state: [0, 0, 5, 0]}]
sensors:
SENSORS
tracker: {strategy: gnn-maha, motion: {q: 0.01}, lifecycle: {confirm: [2, 3], delete_misses: 3}}
metrics: {gospa: {c: 20, p: 2}}
"""
SENSOR = "  - {name: S, p_d: 1.0, noise: {R: [[1, 0], [0, 1]]}}"


@pytest.mark.parametrize("n_sensors", [1, 2])
def test_one_clean_target_known_answer(tmp_path, n_sensors):
    """One target, P_D = 1, no clutter, 1 m noise: every detection updates the one track.

    One sensor: the track starts at frame 0 and is confirmed (2 of 3) at frame 1, so time to
    confirm is 1 s and frames 1..7 have one eligible, correct detection each (7 in all).
    Two sensors: the second scan of frame 0 (dt = 0) is the track's second hit, so it is
    confirmed at frame 0 (time to confirm 0 s) and all 16 detections are eligible and correct.
    """
    sensors = "\n".join(SENSOR.replace("S", f"s{i}") for i in range(n_sensors))
    path = tmp_path / "one.yaml"
    path.write_text(ONE_TARGET.replace("SENSORS", sensors))
    res = compare(path, ["gnn-maha"], 2, tmp_path / "out", plots=False, quiet=True)
    table = rows(tmp_path / "out" / "metrics.csv")
    for run in ("0", "1"):
        t = [r for r in table if r["run"] == run]
        eligible = sum(int(r["eligible_associations"]) for r in t)
        correct = sum(int(r["correct_associations"]) for r in t)
        assert eligible == correct == (7 if n_sensors == 1 else 16)
        assert sum(int(r["id_switches"]) for r in t) == 0
        assert sum(int(r["false_tracks"]) for r in t) == 0
        assert sum(float(r["time_to_confirm_sum"]) for r in t) == (1.0 if n_sensors == 1 else 0.0)
    s = res.summary["strategies"]["gnn-maha"]
    assert s["correct_association_rate"]["mean"] == 1.0
    assert s["time_to_confirm"]["mean"] == (1.0 if n_sensors == 1 else 0.0)


# --- seeds, statistics, progress ---------------------------------------------------------------


def test_run_seeds_follow_seed_sequence():
    expect = np.random.SeedSequence(7, spawn_key=(3,)).generate_state(2, np.uint64)
    assert run_seed(7, 3) == int(expect[0]) + (int(expect[1]) << 64)
    assert len({run_seed(7, r) for r in range(50)}) == 50
    assert run_seed(7, 3) != run_seed(8, 3)


class FakeTTY(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_display():
    log = io.StringIO()
    p = Progress(20, stream=log)
    for _ in range(20):
        p.advance()
    p.close()
    lines = log.getvalue().splitlines()
    # not a terminal: a line at the start and one per tenth of the work
    assert len(lines) == 11
    assert lines[0].startswith("compare [") and "0/20 runs" in lines[0]
    assert "20/20 runs" in lines[-1] and "ETA 0:00" in lines[-1]

    quiet = io.StringIO()
    p = Progress(5, stream=quiet, quiet=True)
    p.advance(5)
    p.close()
    assert quiet.getvalue() == ""

    tty = FakeTTY()
    p = Progress(4, done=2, stream=tty)
    p.advance()
    p.close()
    text = tty.getvalue()
    assert text.count("\r") == 2 and text.endswith("\n") and "3/4 runs" in text


# -- strategy variants: NAME:KEY=VALUE,... -------------------------------------------------


def test_variant_labels_are_parsed_and_canonical():
    from tracker.experiments.compare import parse_strategies

    got = parse_strategies(
        "gnn-maha, gnn-assoll:log_det=False,dim_term=false ,gnn-assoll:form=full,mht:n_scan=2"
    )
    assert got == (
        "gnn-maha",
        "gnn-assoll:log_det=false,dim_term=false",
        "gnn-assoll:form=full",
        "mht:n_scan=2",
    )
    assert parse_strategies(["gnn-assoll", "gnn-assoll:log_det=true"]) == (
        "gnn-assoll",
        "gnn-assoll:log_det=true",
    )


@pytest.mark.parametrize(
    ("strategies", "expect"),
    [
        (
            "gnn-assoll:foo=1",
            "--strategies: 'gnn-assoll:foo=1': unknown option 'foo' for strategy 'gnn-assoll'"
            " (known: form, log_det, dim_term)",
        ),
        ("gnn-assoll:log_det=maybe", "log_det must be true or false, got 'maybe'"),
        ("gnn-assoll:log_det", "expected KEY=VALUE, got 'log_det'"),
        ("gnn-maha,log_det=false", "option 'log_det=false' follows no NAME:KEY=VALUE entry"),
        ("gnn-assoll:log_det=true,log_det=false", "option 'log_det' is given more than once"),
        ("gnn-assoll:dim_term=false,gnn-assoll:dim_term=False", "given more than once"),
        ("gnn-asoll:log_det=false", "unknown strategy 'gnn-asoll'"),
        ("mht:max_hypotheses=0", "max_hypotheses must be an integer >= 1, got 0"),
    ],
)
def test_bad_variants_exit_2_with_one_line(tmp_path, capsys, strategies, expect):
    rc = cli(CROSSING, "--strategies", strategies, "--runs", 1, "--out", tmp_path / "o", "--quiet")
    assert rc == 2
    err = capsys.readouterr().err
    assert err.startswith("tracker: error: ") and err.count("\n") == 1
    assert expect in err
    assert not (tmp_path / "o").exists()


def test_variant_equals_the_same_options_in_the_scenario_file(tmp_path):
    """``gnn-assoll:log_det=false`` on closely_spaced_mixed_r.yaml (covariances that differ per
    detection, so that ln|S| changes assignments) tracks exactly as that file with
    ``tracker: {strategy: gnn-assoll, options: {log_det: false}}`` compared as ``gnn-assoll``;
    ``gnn-assoll:log_det=true`` exactly as ``gnn-assoll``."""
    mixed = ROOT / "scenarios" / "closely_spaced_mixed_r.yaml"
    text = mixed.read_text()
    assert "\n  strategy: gnn-maha\n" in text
    edited = tmp_path / "mixed_no_logdet.yaml"
    edited.write_text(
        text.replace(
            "\n  strategy: gnn-maha\n",
            "\n  strategy: gnn-assoll\n  options: {log_det: false}\n",
        )
    )
    common = ("--runs", 2, "--seed", 5, "--no-plots", "--quiet")
    variants = "gnn-assoll,gnn-assoll:log_det=true,gnn-assoll:log_det=false"
    assert cli(mixed, "--strategies", variants, "--out", tmp_path / "a", *common) == 0
    assert cli(edited, "--strategies", "gnn-assoll", "--out", tmp_path / "b", *common) == 0

    def by_strategy(path):
        out: dict[str, list[list[str]]] = {}
        for r in rows(path / "metrics.csv"):
            out.setdefault(r.pop("strategy"), []).append(list(r.values()))
        return out

    a, b = by_strategy(tmp_path / "a"), by_strategy(tmp_path / "b")
    assert set(a) == {"gnn-assoll", "gnn-assoll:log_det=true", "gnn-assoll:log_det=false"}
    assert a["gnn-assoll:log_det=true"] == a["gnn-assoll"]
    assert a["gnn-assoll:log_det=false"] == b["gnn-assoll"]
    assert a["gnn-assoll:log_det=false"] != a["gnn-assoll"]  # the term changes the tracks
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert summary["strategies_compared"] == variants.split(",")


def test_variant_options_add_to_the_scenario_options(tmp_path):
    from tracker.runner import build_tracker
    from tracker.simulation.scenario import load_scenario

    path = tmp_path / "full.yaml"
    path.write_text(
        CROSSING.read_text().replace(
            "\n  strategy: gnn-maha\n", "\n  strategy: gnn-assoll\n  options: {form: full}\n"
        )
    )
    sc = load_scenario(path)
    s = build_tracker(sc, "gnn-assoll:dim_term=false").strategy
    assert (s.form, s.log_det, s.dim_term) == ("full", True, False)
    s = build_tracker(sc, "gnn-assoll").strategy
    assert (s.form, s.log_det, s.dim_term) == ("full", True, True)
    # another strategy's variant does not inherit the scenario's gnn-assoll options
    m = build_tracker(sc, "mht:max_hypotheses=3").strategy
    assert m.options.max_hypotheses == 3


def test_force_replaces_a_previous_comparison_and_nothing_else(tmp_path):
    """--force over a study of other settings: the result equals a study made in an empty
    directory, a file of the user's in the directory is kept, and --force --resume is refused."""
    out = tmp_path / "out"
    compare(CROSSING, ["gnn-maha"], 3, out, seed=5, plots=False, quiet=True)
    (out / "notes.txt").write_text("mine")
    fresh = tmp_path / "fresh"
    compare(CROSSING, ["gnn-assoll"], 2, fresh, seed=9, plots=False, quiet=True)
    again = compare(CROSSING, ["gnn-assoll"], 2, out, seed=9, force=True, plots=False, quiet=True)
    assert again.computed_runs == 2
    for name in ("settings.json", "metrics.csv", "runs.csv"):
        assert (out / name).read_bytes() == (fresh / name).read_bytes(), name
    assert sorted(p.name for p in (out / "runs").glob("run-*.json")) == [
        "run-00000.json",
        "run-00001.json",
    ]
    assert (out / "notes.txt").read_text() == "mine"
    with pytest.raises(InputError, match="not both"):
        compare(CROSSING, ["gnn-assoll"], 2, out, force=True, resume=True, plots=False, quiet=True)


def test_printed_report_quotes_the_summary_intervals(tmp_path, capsys):
    out = tmp_path / "out"
    rc = cli(CROSSING, "--strategies", "gnn-maha", "--runs", 3, "--out", out, "--no-plots")
    assert rc == 0
    printed = capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    g = summary["strategies"]["gnn-maha"]["gospa"]
    car = summary["strategies"]["gnn-maha"]["correct_association_rate"]
    assert 0.0 <= car["low"] <= car["high"] <= 1.0
    assert (
        f"gnn-maha: mean GOSPA {g['mean']:.3f} [{g['low']:.3f}, {g['high']:.3f}] m,"
        f" correct association rate {car['mean']:.4f} [{car['low']:.4f}, {car['high']:.4f}]"
    ) in printed
    assert "95 % bootstrap intervals" in printed


def test_summary_md_has_one_precision_per_metric_and_marks_resolved_differences():
    """Hand-made summary: GOSPA means 12.7 and 11.9 give 1 decimal (3 significant digits of
    12.7), a rate of 0.119 gives 3; a difference [-1.5, -0.2] is marked, [-0.1, 0.3] is not."""
    from tracker.experiments.compare.report import metric_decimals, summary_markdown

    assert metric_decimals([12.7, 11.9]) == 1
    assert metric_decimals([0.119, 0.05]) == 3
    assert metric_decimals([1234.5]) == 0
    assert metric_decimals([float("nan"), 0.0]) == 0

    def entry(mean, low, high):
        return {"mean": mean, "low": low, "high": high}

    summary = {
        "scenario": "x.yaml",
        "runs": 4,
        "seed": 1,
        "interval": "test",
        "strategies_compared": ["a", "b"],
        "metrics": {"gospa": "GOSPA", "rate": "rate"},
        "strategies": {
            "a": {"gospa": entry(12.7, 11.81, 13.64), "rate": entry(0.119, 0.06814, 0.203)},
            "b": {"gospa": entry(11.9, 11.0, 12.5), "rate": entry(0.05, 0.01, 0.1)},
        },
        "differences": [
            {
                "a": "a",
                "b": "b",
                "metrics": {"gospa": entry(-0.8, -1.5, -0.2), "rate": entry(0.069, -0.1, 0.3)},
            }
        ],
    }
    md = summary_markdown(summary)
    assert "| GOSPA | 12.7 [11.8, 13.6] | 11.9 [11.0, 12.5] |" in md
    assert "| rate | 0.119 [0.068, 0.203] | 0.050 [0.010, 0.100] |" in md
    assert "| GOSPA | -0.8 [-1.5, -0.2] * |" in md
    assert "| rate | 0.069 [-0.100, 0.300] |" in md


def test_smoothed_plot_lines_are_centred_moving_averages():
    """The smoothed view: for every frame the mean of the defined values within
    smoothing_window // 2 frames either side (a plain loop here), NaN where none is defined."""
    from tracker.experiments.compare.plot import moving_average, smoothing_window

    assert [smoothing_window(n) for n in (1, 2, 10, 40, 100, 101)] == [1, 1, 3, 5, 11, 11]
    rng = np.random.default_rng(2)
    v = rng.random((3, 40))
    v[0, 5:9] = np.nan
    v[1, :] = np.nan
    w = 5
    got = moving_average(v, w)
    for r in range(3):
        for k in range(40):
            window = v[r, max(0, k - w // 2) : k + w // 2 + 1]
            window = window[np.isfinite(window)]
            want = window.mean() if window.size else np.nan
            np.testing.assert_allclose(got[r, k], want, rtol=1e-12, equal_nan=True)


def test_plot_titles_say_what_a_line_is_and_plots_for_is_checked(tmp_path):
    from tracker.experiments.compare.plot import _title
    from tracker.experiments.compare.study import _plotted

    assert _title("s", 5, "smoothed", 40) == (
        "s: 5 runs, mean and 95 % interval; moving average over 5 frames"
    )
    assert _title("s", 1, "frame", 40) == "s: 1 run, no interval; per frame"
    assert _plotted("mht, gnn-maha", ["gnn-maha", "mht"]) == ["mht", "gnn-maha"]
    with pytest.raises(InputError) as err:
        _plotted("gnn-mahaa", ["gnn-maha", "mht"])
    assert err.value.where == "--plots-for" and "did you mean 'gnn-maha'" in str(err.value)
