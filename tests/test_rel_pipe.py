"""Reliability, output to a closed pipe (docs/reliability.md, "Output to a pipe"): the commands
write their result files before they print; a standard output closed by its reader ends the
command quietly with status 141 (128 + SIGPIPE), and every result file is on disk, complete."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tracker.cli import EXIT_CLOSED_PIPE

ROOT = Path(__file__).resolve().parents[1]
CROSSING = ROOT / "scenarios" / "crossing.yaml"


def closed_stdout(*args: str) -> subprocess.CompletedProcess:
    """``python -m tracker ARGS`` with a standard output whose reader has already gone."""
    r, w = os.pipe()
    os.close(r)
    try:
        return subprocess.run(
            [sys.executable, "-m", "tracker", *args],
            stdout=w,
            stderr=subprocess.PIPE,
            text=True,
            timeout=300,
            cwd=ROOT,
        )
    finally:
        os.close(w)


def test_exit_status_is_128_plus_sigpipe():
    import signal

    assert EXIT_CLOSED_PIPE == 128 + signal.SIGPIPE == 141


def test_run_to_a_closed_pipe_writes_every_file_and_ends_quietly(tmp_path):
    ref = tmp_path / "ref"
    done = subprocess.run(
        [sys.executable, "-m", "tracker", "run", str(CROSSING), "--out", str(ref)],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
    )
    assert done.returncode == 0, done.stderr
    out = tmp_path / "out"
    r = closed_stdout("run", str(CROSSING), "--out", str(out))
    assert r.returncode == 141
    assert r.stderr == ""  # no "Broken pipe", no traceback, no "Exception ignored"
    for name in ("tracks.csv", "summary.json"):
        assert (out / name).read_bytes() == (ref / name).read_bytes(), name


def test_run_piped_into_head_keeps_its_files(tmp_path):
    """``tracker run ... | head -1``: head prints the first line and exits; the command exits 0
    (it had written everything into the pipe's buffer) or 141 (head had gone already), quietly,
    and the result files are complete in either case."""
    for k in range(3):
        out = tmp_path / f"o{k}"
        r = subprocess.run(
            [
                "bash",
                "-c",
                f'"{sys.executable}" -m tracker run "{CROSSING}" --out "{out}" | head -1;'
                " echo status ${PIPESTATUS[0]} >&2",
            ],
            capture_output=True,
            text=True,
            timeout=300,
            cwd=ROOT,
        )
        assert r.stdout == "crossing: 60 frames, strategy gnn-maha, seed 7\n"
        assert r.stderr.strip() in ("status 0", "status 141"), r.stderr
        assert json.loads((out / "summary.json").read_text())["scenario"] == "crossing"
        assert (out / "tracks.csv").read_text().count("\n") > 60


def test_compare_to_a_closed_pipe_writes_every_file(tmp_path):
    out = tmp_path / "study"
    r = closed_stdout(
        "compare", str(CROSSING), "--strategies", "gnn-maha", "--runs", "2", "--out", str(out),
        "--no-plots",
    )  # fmt: skip
    assert r.returncode == 141
    assert "Traceback" not in r.stderr and "Broken pipe" not in r.stderr
    for name in ("metrics.csv", "runs.csv", "summary.json", "summary.md"):
        assert (out / name).stat().st_size > 0, name


@pytest.mark.slow
def test_paper_to_a_closed_pipe_writes_its_json_first(tmp_path):
    out = tmp_path / "paper.json"
    r = closed_stdout(
        "paper", "--batches", "1", "--scenarios-per-batch", "20", "--workers", "1", "--quiet",
        "--json", str(out),
    )  # fmt: skip
    assert r.returncode == 141
    assert r.stderr == ""
    assert "settings" in json.loads(out.read_text())


@pytest.mark.parametrize("name", ["my_radar", "mY_Radar-2", "rADAR é"])
def test_the_printed_name_is_the_scenarios_byte_for_byte(tmp_path, name):
    """The first line printed names the scenario exactly as its file spells it (its case
    included), the same as summary.json, in every one of repeated runs read through a pipe
    whose reader stops after that line (``| head -1``)."""
    text = CROSSING.read_text(encoding="utf-8").replace("name: crossing", f"name: {name}", 1)
    assert f"name: {name}" in text
    scenario = tmp_path / "scenario.yaml"
    scenario.write_text(text, encoding="utf-8")
    for k in range(4):
        out = tmp_path / f"out{k}"
        run = subprocess.Popen(
            [sys.executable, "-m", "tracker", "run", str(scenario), "--out", str(out)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            cwd=ROOT,
        )
        assert run.stdout is not None and run.stderr is not None
        first = run.stdout.readline()
        run.stdout.close()  # the reader goes, as head's does
        stderr = run.stderr.read()
        run.wait(timeout=300)
        assert run.returncode in (0, 141), stderr
        assert first.decode("utf-8").split(": ", 1)[0] == name
        summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
        assert summary["scenario"] == name
