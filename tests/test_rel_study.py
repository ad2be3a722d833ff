"""Reliability, studies that identify themselves (docs/reliability.md, "Studies and resume"):
every run file of ``tracker compare`` carries its study's identity; ``--resume`` computes again
any run file of another study (seed, scenario, strategies, version) or a corrupt one, naming
it; a scenario read from a pipe or FIFO is read once and hashed as read; an interrupted and
resumed study gives the files of an uninterrupted one, byte for byte."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from tracker.cli import main
from tracker.experiments.compare import backends, compare
from tracker.experiments.compare.store import run_path
from tracker.version import __version__

ROOT = Path(__file__).resolve().parents[1]
CROSSING = ROOT / "scenarios" / "crossing.yaml"
NAMES = ("gnn-maha",)
MERGED = ("metrics.csv", "runs.csv", "summary.json", "summary.md", "settings.json")


def outputs(d: Path) -> dict[str, bytes]:
    """Every file a study wrote (merged files, settings and run files), by relative name."""
    return {
        str(p.relative_to(d)): p.read_bytes()
        for p in sorted(d.rglob("*"))
        if p.is_file() and p.suffix != ".png"
    }


def study(out: Path, runs: int = 3, **kw) -> object:
    return compare(CROSSING, NAMES, runs, out, plots=False, quiet=True, **kw)


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ref") / "study"
    study(out, 4)
    return out


def test_run_file_carries_the_study_identity(reference):
    rec = json.loads(run_path(reference, 2).read_text())
    sha = hashlib.sha256(CROSSING.read_bytes()).hexdigest()  # the file's bytes, independently
    assert rec["study"] == {
        "format": 2,
        "scenario_sha256": sha,
        "strategies": list(NAMES),
        "seed": 7,  # crossing.yaml's seed
        "mot": False,
        "run": 2,
        "version": __version__,
    }


def test_interrupted_and_resumed_many_times_is_byte_identical(tmp_path, monkeypatch, reference):
    """Interrupted at run 1, resumed and interrupted at run 3, resumed again: every file (the
    merged ones, settings.json and each run file) equals the uninterrupted study's."""
    real = backends.run_job
    part = tmp_path / "part"
    for stop in (1, 3):

        def interrupted(scenario, strategies, seed, run, mot, stop=stop):
            if run == stop:
                raise KeyboardInterrupt
            return real(scenario, strategies, seed, run, mot)

        monkeypatch.setattr(backends, "run_job", interrupted)
        with pytest.raises(KeyboardInterrupt):
            study(part, 4, resume=part.exists())
    monkeypatch.setattr(backends, "run_job", real)
    done = study(part, 4, resume=True)
    assert (done.resumed_runs, done.computed_runs) == (3, 1)
    ref = outputs(reference)
    got = outputs(part)
    assert sorted(got) == sorted(ref)
    # summary.json names the scenario path, the same in both; everything is equal byte for byte
    for name in ref:
        assert got[name] == ref[name], name


@pytest.mark.parametrize(
    "other",
    [
        {"seed": 3},  # another seed
        {"strategies": ("gnn-maha", "gnn-assoll")},  # another strategy set
    ],
)
def test_a_run_file_copied_from_another_study_is_computed_again(tmp_path, reference, other):
    foreign = tmp_path / "foreign"
    compare(
        CROSSING,
        other.get("strategies", NAMES),
        2,
        foreign,
        seed=other.get("seed"),
        plots=False,
        quiet=True,
    )
    mine = tmp_path / "mine"
    study(mine, 4)
    run_path(mine, 1).write_bytes(run_path(foreign, 1).read_bytes())
    notes: list[str] = []
    again = study(mine, 4, resume=True, on_notice=notes.append)
    assert (again.resumed_runs, again.computed_runs) == (3, 1)
    assert len(notes) == 1 and str(run_path(mine, 1)) in notes[0]
    assert "another study" in notes[0] and "computed again" in notes[0]
    for name in MERGED:
        assert (mine / name).read_bytes() == (reference / name).read_bytes(), name


def test_a_run_file_of_another_scenario_or_version_is_computed_again(tmp_path, reference):
    mine = tmp_path / "mine"
    study(mine, 4)
    for run, key, value in ((0, "scenario_sha256", "0" * 64), (3, "version", "0.0.1")):
        rec = json.loads(run_path(mine, run).read_text())
        rec["study"][key] = value
        run_path(mine, run).write_text(json.dumps(rec) + "\n")
    notes: list[str] = []
    again = study(mine, 4, resume=True, on_notice=notes.append)
    assert (again.resumed_runs, again.computed_runs) == (2, 2)
    assert any("scenario file content" in n for n in notes)
    assert any("version '0.0.1' there" in n for n in notes)
    for name in MERGED:
        assert (mine / name).read_bytes() == (reference / name).read_bytes(), name


@pytest.mark.parametrize(
    "content",
    [
        "null\n",
        "[]\n",
        '{"run": 1}\n',  # valid JSON without the fields
        '{"study": null, "run": 1, "strategies": {}}\n',
        "",  # empty
        '{"run": 1, "strat',  # truncated
    ],
)
def test_a_corrupt_run_file_is_named_and_computed_again(tmp_path, reference, content):
    mine = tmp_path / "mine"
    study(mine, 4)
    run_path(mine, 1).write_text(content)
    notes: list[str] = []
    again = study(mine, 4, resume=True, on_notice=notes.append)
    assert (again.resumed_runs, again.computed_runs) == (3, 1)
    assert len(notes) == 1 and notes[0].startswith(str(run_path(mine, 1)))
    for name in MERGED:
        assert (mine / name).read_bytes() == (reference / name).read_bytes(), name


def test_a_run_file_with_a_damaged_entry_is_computed_again(tmp_path, reference):
    """The study identity matches, but the frames or a value were damaged."""
    mine = tmp_path / "mine"
    study(mine, 4)
    rec = json.loads(run_path(mine, 2).read_text())
    rec["strategies"]["gnn-maha"]["values"]["gospa"] = "x"
    run_path(mine, 2).write_text(json.dumps(rec))
    rec = json.loads(run_path(mine, 3).read_text())
    del rec["strategies"]["gnn-maha"]["frames"]["time"]
    run_path(mine, 3).write_text(json.dumps(rec))
    again = study(mine, 4, resume=True)
    assert (again.resumed_runs, again.computed_runs) == (2, 2)
    for name in MERGED:
        assert (mine / name).read_bytes() == (reference / name).read_bytes(), name


@pytest.mark.parametrize("content", ["null\n", "{}\n", '{"seed": 7}\n', "not json", "[1, 2]\n"])
def test_a_corrupt_settings_file_is_named_and_written_anew(tmp_path, capsys, reference, content):
    mine = tmp_path / "mine"
    study(mine, 4)
    (mine / "settings.json").write_text(content)
    status = main(
        [
            "compare",
            str(CROSSING),
            "--strategies",
            "gnn-maha",
            "--runs",
            "4",
            "--out",
            str(mine),
            "--resume",
            "--no-plots",
            "--quiet",
        ]
    )
    err = capsys.readouterr().err
    assert status == 0, err
    assert f"{mine / 'settings.json'}: " in err and "written anew" in err
    assert "Traceback" not in err
    for name in MERGED:
        assert (mine / name).read_bytes() == (reference / name).read_bytes(), name


def _cli(*args: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "tracker", *args],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
        **kw,
    )


def test_scenario_from_a_pipe_is_read_once_and_hashed_as_read(tmp_path, reference):
    """Process substitution (/dev/fd/N): the study's hash is of the bytes read, not of empty
    input; a resume with another scenario through a pipe is refused."""
    out = tmp_path / "piped"
    text = CROSSING.read_bytes()
    r = subprocess.run(
        [
            "bash",
            "-c",
            f'"{sys.executable}" -m tracker compare <(cat "{CROSSING}") '
            f"--strategies gnn-maha --runs 2 --out {out} --no-plots --quiet",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
    )
    assert r.returncode == 0, r.stderr
    settings = json.loads((out / "settings.json").read_text())
    assert settings["scenario_sha256"] == hashlib.sha256(text).hexdigest()
    assert (out / "runs.csv").read_bytes() == _runs_of(reference, 2)
    other = tmp_path / "other.yaml"
    other.write_text(CROSSING.read_text().replace("seed: 7", "seed: 7\n# edited"))
    r = subprocess.run(
        [
            "bash",
            "-c",
            f'"{sys.executable}" -m tracker compare <(cat "{other}") '
            f"--strategies gnn-maha --runs 2 --out {out} --no-plots --quiet --resume",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
    )
    assert r.returncode == 2
    assert "scenario file content differs" in r.stderr and "settings.json" in r.stderr


def _runs_of(reference: Path, n: int) -> bytes:
    """runs.csv of the reference study cut to its first n runs (rows are sorted by run)."""
    lines = (reference / "runs.csv").read_text().splitlines(keepends=True)
    return "".join([lines[0]] + [ln for ln in lines[1:] if int(ln.split(",")[1]) < n]).encode()


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_compare_on_a_fifo_works_and_does_not_hang(tmp_path, reference):
    fifo = tmp_path / "scenario.fifo"
    os.mkfifo(fifo)
    data = CROSSING.read_bytes()

    def feed() -> None:
        with open(fifo, "wb") as f:  # one writer, once: a second open would block forever
            f.write(data)

    writer = threading.Thread(target=feed, daemon=True)
    writer.start()
    out = tmp_path / "fifo-study"
    r = _cli(
        "compare",
        str(fifo),
        "--strategies",
        "gnn-maha",
        "--runs",
        "2",
        "--out",
        str(out),
        "--no-plots",
        "--quiet",
    )
    writer.join(timeout=5)
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "settings.json").read_text())["scenario_sha256"] == (
        hashlib.sha256(data).hexdigest()
    )
    assert (out / "runs.csv").read_bytes() == _runs_of(reference, 2)


def test_resume_tells_a_changed_trajectory_file(tmp_path, capsys):
    """A scenario whose targets come from a trajectory file (``targets: {from: ...}``): the
    study's identity covers the truth read from that file, so ``--resume`` after the file has
    changed (the scenario file itself unchanged) is refused, and with the same file resumes."""
    header = "Time,MMSI,Latitude_degrees,Longitude_degrees,COG_degrees,SOG_knots"
    reports = [
        f"2016-01-12 13:00:{s:02d},235000001,50.8,{-1.1 + 1e-4 * s:.6f},90,5"
        for s in range(0, 60, 10)
    ]
    data = tmp_path / "ais.csv"
    data.write_text("\n".join([header, *reports]) + "\n")
    scenario = tmp_path / "s.yaml"
    scenario.write_text(
        "timing: {frames: 5, dt: 10.0}\n"
        "region: {x: [-2000, 2000], y: [-2000, 2000]}\n"
        "targets: {from: {file: ais.csv, format: ais-csv, origin: {lat: 50.8, lon: -1.1}}}\n"
        "sensors: [{name: s, model: H1, noise: {R: [25, 25]}}]\n"
    )
    out = tmp_path / "out"
    args = [str(scenario), "--strategies", "gnn-maha", "--runs", "2", "--out", str(out)]
    args += ["--no-plots", "--quiet"]
    assert main(["compare", *args]) == 0
    assert main(["compare", *args, "--resume"]) == 0  # the same file: resumed
    data.write_text(data.read_text().replace("50.8,", "50.81,"))  # the ship 1.1 km north
    capsys.readouterr()
    assert main(["compare", *args, "--resume"]) == 2
    assert "scenario file content differs" in capsys.readouterr().err
