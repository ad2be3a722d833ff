"""Reliability, results on disk (docs/reliability.md): every result file is replaced atomically.
An interruption while writing (simulated by making the write fail half-way, or by SIGINT to a
running command) leaves the previous complete file byte for byte, and no temporary file."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import tracker.io
from tracker.cli import main
from tracker.io import atomic_open, atomic_write_text

ROOT = Path(__file__).resolve().parents[1]
CROSSING = ROOT / "scenarios" / "crossing.yaml"


def listing(d: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(d.iterdir()) if p.is_file()}


def no_temp_files(d: Path) -> None:
    assert not [p for p in d.rglob("*") if p.name.endswith(".tmp")], list(d.rglob("*"))


@pytest.mark.parametrize("error", [OSError("disk full"), KeyboardInterrupt()])
def test_atomic_open_keeps_the_old_file_when_the_writer_fails(tmp_path, error):
    p = tmp_path / "r.csv"
    p.write_text("old complete file\n")
    with pytest.raises(type(error)), atomic_open(p) as f:
        f.write("half of the new")
        f.flush()
        raise error
    assert p.read_text() == "old complete file\n"
    no_temp_files(tmp_path)
    with atomic_open(p) as f:
        f.write("new\n")
    assert p.read_text() == "new\n"
    no_temp_files(tmp_path)


class HalfWrite:
    """Makes the n-th atomic write fail after part of its content reached the temporary file."""

    def __init__(self, monkeypatch, fail_at: int = 1) -> None:
        self.count = 0
        self.fail_at = fail_at
        real = os.fsync

        def fsync(fd):
            self.count += 1
            if self.count == self.fail_at:
                raise OSError(28, "No space left on device")
            return real(fd)

        monkeypatch.setattr(tracker.io.os, "fsync", fsync)


def run_cli(*argv: str) -> int:
    return main(list(argv))


@pytest.mark.parametrize("fail_at", [1, 2])
def test_run_out_keeps_previous_results(tmp_path, monkeypatch, capsys, fail_at):
    out = tmp_path / "out"
    assert run_cli("run", str(CROSSING), "--out", str(out)) == 0
    before = listing(out)
    assert set(before) == {"tracks.csv", "summary.json"}
    HalfWrite(monkeypatch, fail_at)
    assert run_cli("run", str(CROSSING), "--out", str(out), "--seed", "5") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == "tracker: error: No space left on device"
    assert listing(out) == before  # both renamed only when both are complete
    no_temp_files(tmp_path)


@pytest.mark.parametrize("fail_at", [1, 2])
def test_simulate_out_keeps_previous_recording(tmp_path, monkeypatch, capsys, fail_at):
    out = tmp_path / "rec"
    assert run_cli("simulate", str(CROSSING), "--out", str(out)) == 0
    before = listing(out)
    HalfWrite(monkeypatch, fail_at)
    assert run_cli("simulate", str(CROSSING), "--out", str(out), "--seed", "9") == 2
    # both files are streamed and renamed only when both are complete
    assert listing(out) == before
    no_temp_files(tmp_path)


def test_paper_json_keeps_previous_file(tmp_path, monkeypatch, capsys):
    out = tmp_path / "paper.json"
    out.write_text('{"previous": "complete"}\n')
    HalfWrite(monkeypatch, 1)
    argv = ["paper", "--batches", "1", "--scenarios-per-batch", "20", "--n-tracks", "2"]
    argv += ["--workers", "1"]
    assert run_cli(*argv, "--json", str(out), "--quiet") == 2
    assert out.read_text() == '{"previous": "complete"}\n'
    no_temp_files(tmp_path)


@pytest.mark.parametrize("fail_at", [1, 2, 3, 4])
def test_compare_failing_merge_keeps_previous_results_and_resumes(tmp_path, monkeypatch, fail_at):
    out = tmp_path / "cmp"
    args = ["compare", str(CROSSING), "--strategies", "gnn-maha", "--runs", "2", "--out", str(out)]
    assert run_cli(*args, "--no-plots", "--quiet") == 0
    before = listing(out)
    runs_before = listing(out / "runs")
    # the writes of a resumed comparison: metrics.csv + runs.csv (a set), summary.json + .md
    HalfWrite(monkeypatch, fail_at)
    assert run_cli(*args, "--no-plots", "--quiet", "--resume") == 2
    assert listing(out) == before and listing(out / "runs") == runs_before
    no_temp_files(tmp_path)
    monkeypatch.undo()
    assert run_cli(*args, "--no-plots", "--quiet", "--resume") == 0
    assert listing(out) == before


def _signal_masks(pid: int) -> dict[str, int]:
    """SigIgn and SigCgt of a process (Linux /proc; empty elsewhere)."""
    path = Path(f"/proc/{pid}/status")
    try:
        lines = path.read_text().splitlines()
    except OSError:
        return {}
    return {
        k: int(v.strip(), 16)
        for k, v in (line.split(":", 1) for line in lines if line.startswith(("SigIgn", "SigCgt")))
    }


def _catches_sigint(masks: dict[str, int]) -> bool:
    if not masks:  # no /proc: wait as long as a start-up takes
        time.sleep(4.0)
        return True
    return bool(masks.get("SigCgt", 0) & (1 << (signal.SIGINT - 1)))


@pytest.mark.slow
def test_sigint_during_run_leaves_the_previous_files(tmp_path):
    """A real interruption: SIGINT to `tracker run` on a long scenario, mid-way."""
    text = CROSSING.read_text()
    long_text = text.replace("frames: 60", "frames: 20000")
    assert long_text != text
    scen = tmp_path / "long.yaml"
    scen.write_text(long_text)
    out = tmp_path / "out"
    out.mkdir()
    atomic_write_text(out / "tracks.csv", "frame,time\n0,0.0\n")
    atomic_write_text(out / "summary.json", '{"old": true}\n')
    before = listing(out)
    # the package is imported before the command's main() begins: a signal in that first half
    # second ends Python's way (a traceback); the child says when main() is about to run
    start = "import sys, tracker.cli; print('ready', flush=True); sys.exit(tracker.cli.main())"
    proc = subprocess.Popen(
        [sys.executable, "-c", start, "run", str(scen), "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # the default SIGINT disposition, whatever the test runner inherited (a shell's
        # background job ignores SIGINT, and an ignored signal stays ignored across exec)
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    assert proc.stdout is not None and proc.stdout.readline() == "ready\n"
    masks = _signal_masks(proc.pid)
    assert _catches_sigint(masks), masks
    # a moment into the run: the commands' first imports (scipy, filterpy, numba), where an
    # interruption waits for the import to end (tracker.commands.interrupts), or the tracking
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, (err, masks)
    assert err.strip().splitlines()[-1] == "tracker: interrupted"
    assert listing(out) == before
    no_temp_files(tmp_path)


@pytest.mark.parametrize("mask", [0o022, 0o077, 0o002])
def test_result_files_honour_the_umask(tmp_path, mask):
    """Every atomically written file gets the mode open() would give it: 0666 less the umask
    (mkstemp's own 0600 would hide results from colleagues on a shared machine)."""
    import os
    import stat

    from tracker.io import atomic_open_all, atomic_write_bytes, atomic_write_text

    old = os.umask(mask)
    try:
        atomic_write_text(tmp_path / "a.txt", "x")
        atomic_write_bytes(tmp_path / "b.png", b"y")
        with atomic_open_all(tmp_path / "c.csv", tmp_path / "d.json") as (fc, fd):
            fc.write("c")
            fd.write("d")
        with open(tmp_path / "reference", "w") as f:
            f.write("r")
    finally:
        os.umask(old)
    expected = stat.S_IMODE((tmp_path / "reference").stat().st_mode)
    assert expected == 0o666 & ~mask
    for name in ("a.txt", "b.png", "c.csv", "d.json"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == expected, name


def _children(pid: int) -> list[int]:
    path = Path(f"/proc/{pid}/task/{pid}/children")
    return [int(c) for c in path.read_text().split()] if path.exists() else []


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="reads /proc for the workers")
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_sigterm_or_sighup_to_compare_stops_its_workers(tmp_path, sig):
    """The signal reaches the main process only (as from kill or a closed terminal): its two
    workers end too, the pipe of a `| tee` closes, and the finished runs resume."""
    out = tmp_path / "study"
    cmd = [sys.executable, "-m", "tracker.cli", "compare", str(CROSSING), "--strategies"]
    cmd += ["gnn-maha,mht", "--runs", "400", "--workers", "2", "--out", str(out), "--quiet"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not (
        len(_children(proc.pid)) >= 2 and len(list((out / "runs").glob("*.json"))) >= 2
    ):
        time.sleep(0.2)
    workers = _children(proc.pid)
    assert len(workers) >= 2, "the workers did not start"
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)  # returns once every holder of the pipes is gone
    assert proc.returncode == 128 + sig, err
    assert f"interrupted ({signal.Signals(sig).name})" in err and "--resume" in err
    time.sleep(0.5)
    for w in workers:
        assert not Path(f"/proc/{w}").exists() or "zombie" in Path(f"/proc/{w}/status").read_text()
    done = len(list((out / "runs").glob("*.json")))
    assert 0 < done < 400
    assert not list((out / "runs").glob(".*.tmp"))  # no half-written run file
