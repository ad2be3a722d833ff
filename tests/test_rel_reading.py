"""Reliability, bounded reading (docs/reliability.md, "Bounded reading"): scenarios, recorded
detections and truth are read with size and count limits checked while reading, before values
are built; a huge file, ``/dev/zero`` and a FIFO are refused (or read) within 500 MiB and 10 s,
with a message naming the file and the limit."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from tracker.errors import DetectionError, ScenarioError
from tracker.simulation import recorded
from tracker.simulation.recorded import read_recording
from tracker.simulation.scenario import load_scenario
from tracker.yamlio import MAX_BYTES, MAX_NODES, load_yaml_text

ROOT = Path(__file__).resolve().parents[1]
CROSSING = ROOT / "scenarios" / "crossing.yaml"
MIB = 1 << 20


#: Runs the command in a child and reports the child's peak resident memory (VmHWM of
#: /proc/self/status: of this program only, not of the forking parent, as rusage would be).
_CHILD = """
import sys
from tracker.cli import main
try:
    status = main(sys.argv[1:])
finally:
    with open("/proc/self/status") as f:
        hwm = next(line for line in f if line.startswith("VmHWM"))
    sys.stderr.write("@@" + hwm.split()[1] + "\\n")
sys.exit(status)
"""


def run_bounded(*args: str) -> tuple[int, str, float, float]:
    """``tracker ARGS`` in a child: (status, stderr, seconds, peak resident memory in MiB)."""
    t0 = time.monotonic()
    r = subprocess.run(
        [sys.executable, "-c", _CHILD, *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    seconds = time.monotonic() - t0
    err, _, hwm = r.stderr.rpartition("@@")
    return r.returncode, err, seconds, int(hwm) / 1024  # kB


@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("rec")
    from tracker.cli import main

    assert main(["simulate", str(CROSSING), "--out", str(d)]) == 0
    return d


# -- scenarios ---------------------------------------------------------------------------------
def test_a_gigabyte_scenario_is_refused_by_its_size(tmp_path):
    big = tmp_path / "big.yaml"
    with open(big, "wb") as f:  # sparse: 1 GB long, no disk used
        f.truncate(1 << 30)
    status, err, seconds, rss = run_bounded("run", str(big))
    assert status == 2
    assert f"{big}: larger than {MAX_BYTES:,} bytes" in err
    assert seconds < 10 and rss < 500


@pytest.mark.slow
def test_a_ten_million_element_list_is_refused_before_it_is_built(tmp_path):
    """20 MB of YAML holding a list of 10^7 numbers: before, PyYAML composed it whole (1.7 GiB,
    over 60 s) ahead of the 200,000-value guard; now the parser's events are counted."""
    p = tmp_path / "list.yaml"
    p.write_text("name: x\ntimes: [" + ",".join(["1"] * 10_000_000) + "]\n")
    assert p.stat().st_size > 19 * MIB
    status, err, seconds, rss = run_bounded("run", str(p))
    assert status == 2
    assert f"{p}:2: more than {MAX_NODES} values (the limit of a scenario file)" in err
    assert seconds < 10 and rss < 500


def test_node_limit_counts_nodes_before_composing():
    text = "v: [" + ",".join(["1"] * (MAX_NODES + 10)) + "]\n"
    t0 = time.monotonic()
    with pytest.raises(ScenarioError, match=f"more than {MAX_NODES} values"):
        load_yaml_text(text, "t.yaml")
    assert time.monotonic() - t0 < 10
    # a document within the limit still loads (the counted nodes: mapping, key, list, items)
    data, _ = load_yaml_text("v: [" + ",".join(["2"] * (MAX_NODES - 3)) + "]\n")
    assert len(data["v"]) == MAX_NODES - 3


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="needs /dev/zero")
@pytest.mark.parametrize("command", ["run", "compare"])
def test_dev_zero_as_scenario_is_refused(tmp_path, command):
    args = [command, "/dev/zero"]
    if command == "compare":
        args += ["--strategies", "gnn-maha", "--runs", "1", "--out", str(tmp_path / "o")]
    status, err, seconds, rss = run_bounded(*args)
    assert status == 2, err
    assert f"/dev/zero: larger than {MAX_BYTES:,} bytes (the limit of a scenario file)" in err
    assert "mht" not in err  # not the out-of-memory message
    assert seconds < 10 and rss < 500


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_scenario_from_a_fifo_is_read_once(tmp_path):
    fifo = tmp_path / "s.fifo"
    os.mkfifo(fifo)
    data = CROSSING.read_bytes()
    t = threading.Thread(target=lambda: Path(fifo).write_bytes(data), daemon=True)
    t.start()
    s = load_scenario(fifo)
    t.join(5)
    assert s.name == load_scenario(CROSSING).name and s.frames == 60


# -- recordings --------------------------------------------------------------------------------
@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="needs /dev/zero")
@pytest.mark.parametrize("flag", ["--detections", "--truth"])
def test_dev_zero_as_recording_is_refused(recording, flag):
    args = ["run", str(CROSSING), "--detections", str(recording / "detections.jsonl")]
    if flag == "--detections":
        args[3] = "/dev/zero"
    else:
        args += ["--truth", "/dev/zero"]
    status, err, seconds, rss = run_bounded(*args)
    assert status == 2, err
    assert "/dev/zero" in err
    assert f"{recorded.MAX_RECORDING_BYTES:,} bytes (the limit of a recording file)" in err
    assert "mht" not in err
    assert seconds < 10 and rss < 500


@pytest.mark.parametrize("name", ["detections.jsonl", "truth.jsonl"])
def test_a_gigabyte_recording_is_refused_by_its_size(recording, tmp_path, name):
    big = tmp_path / name
    with open(big, "wb") as f:
        f.truncate(1 << 30)
    det = big if name == "detections.jsonl" else recording / "detections.jsonl"
    args = ["run", str(CROSSING), "--detections", str(det)]
    if name == "truth.jsonl":
        args += ["--truth", str(big)]
    status, err, seconds, rss = run_bounded(*args)
    assert status == 2
    assert f"{big}: larger than {recorded.MAX_RECORDING_BYTES:,} bytes" in err
    assert seconds < 10 and rss < 500


def test_a_line_beyond_the_line_limit_is_refused_with_its_line(recording, tmp_path, monkeypatch):
    monkeypatch.setattr(recorded, "MAX_LINE_BYTES", 4096)
    p = tmp_path / "detections.jsonl"
    lines = (recording / "detections.jsonl").read_text().splitlines(keepends=True)
    p.write_text("".join(lines[:2]) + " " * 5000 + lines[2])
    with pytest.raises(DetectionError) as exc:
        read_recording(load_scenario(CROSSING), p)
    assert str(exc.value).startswith(f"{p}:3: line longer than 4,096 bytes")


def test_a_recording_beyond_the_file_limit_is_refused(recording, tmp_path, monkeypatch):
    p = recording / "detections.jsonl"
    monkeypatch.setattr(recorded, "MAX_RECORDING_BYTES", p.stat().st_size - 1)
    with pytest.raises(DetectionError, match="larger than .* bytes .the limit of a recording"):
        read_recording(load_scenario(CROSSING), p)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_recording_from_fifos_is_read_once_and_equals_the_file(recording, tmp_path):
    scenario = load_scenario(CROSSING)
    fifo_d, fifo_t = tmp_path / "d.fifo", tmp_path / "t.fifo"
    os.mkfifo(fifo_d)
    os.mkfifo(fifo_t)
    feeds = [
        threading.Thread(target=lambda s=s, f=f: Path(f).write_bytes(s.read_bytes()), daemon=True)
        for s, f in (
            (recording / "detections.jsonl", fifo_d),
            (recording / "truth.jsonl", fifo_t),
        )
    ]
    for t in feeds:
        t.start()
    frames = read_recording(scenario, fifo_d, fifo_t)
    ref = read_recording(scenario, recording / "detections.jsonl", recording / "truth.jsonl")
    assert len(frames) == len(ref)
    for a, b in zip(frames, ref, strict=True):
        assert (a.truth_ids == b.truth_ids).all()
        assert (a.truth_states == b.truth_states).all()
        for sa, sb in zip(a.scans, b.scans, strict=True):
            assert (sa.z == sb.z).all() and (sa.R == sb.R).all()
