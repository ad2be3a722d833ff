"""Reliability, workers that end with their parent (docs/reliability.md, "tracker compare and
its workers"): SIGKILL of ``tracker compare --workers 2`` cannot be caught, so the workers
watch the main process and exit when it is gone; 5 s later none is alive."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tracker.experiments.compare import backends

ROOT = Path(__file__).resolve().parents[1]
CROSSING = ROOT / "scenarios" / "crossing.yaml"


def children(pid: int) -> list[int]:
    """The pids whose parent is ``pid`` (from /proc)."""
    out = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
        except OSError:
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        if ppid == pid:
            out.append(int(entry))
    return out


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc")
def test_no_worker_outlives_a_sigkill_of_compare(tmp_path):
    proc = subprocess.Popen(
        [sys.executable, "-m", "tracker", "compare", str(CROSSING), "--strategies",
         "gnn-maha,mht", "--runs", "200", "--workers", "2", "--out", str(tmp_path / "o"),
         "--no-plots", "--quiet"],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        workers: list[int] = []
        while time.monotonic() < deadline and len(workers) < 2:
            time.sleep(0.1)
            workers = children(proc.pid)
        assert len(workers) >= 2, "the workers did not start"
        # a run has finished: the workers are busy computing, not starting up
        while time.monotonic() < deadline and not list((tmp_path / "o" / "runs").glob("*.json")):
            time.sleep(0.1)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()  # reaped, as a shell would
        t0 = time.monotonic()
        while time.monotonic() - t0 < 5 and any(alive(w) for w in workers):
            time.sleep(0.05)
        left = [w for w in workers if alive(w)]
        assert not left, f"workers {left} alive 5 s after SIGKILL of their parent"
    finally:
        for w in children(proc.pid):
            os.kill(w, signal.SIGKILL)
        if proc.poll() is None:
            proc.kill()


def test_parent_alive_by_ppid_and_by_pid():
    me = os.getpid()
    assert backends.parent_alive(os.getppid(), os.getppid())
    assert backends.parent_alive(me, os.getppid())  # a pid that exists
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()  # reaped: its pid no longer exists
    assert not backends.parent_alive(child.pid, os.getppid())


def test_watcher_ends_a_process_whose_parent_is_gone(tmp_path):
    """A grandchild watches its parent (the middle process); SIGKILL of the middle process
    ends the grandchild within a poll or two."""
    code = (
        "import os, sys, time\n"
        "from tracker.experiments.compare.backends import watch_parent\n"
        "ready_r, ready_w = os.pipe()\n"
        "pid = os.fork()\n"
        "if pid == 0:\n"
        "    watch_parent(os.getppid(), poll=0.05)\n"
        "    os.write(ready_w, b'1')\n"  # watching: the middle process may go now
        "    time.sleep(60)\n"
        "    os._exit(0)\n"
        "os.read(ready_r, 1)\n"
        "print(pid, flush=True)\n"
        "time.sleep(60)\n"
    )
    middle = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, cwd=ROOT)
    grandchild = None
    try:
        grandchild = int(middle.stdout.readline())  # type: ignore[union-attr]
        assert alive(grandchild)
        middle.kill()
        middle.wait()
        t0 = time.monotonic()
        while alive(grandchild) and time.monotonic() - t0 < 5:
            time.sleep(0.02)
        assert not alive(grandchild)
        assert time.monotonic() - t0 < 2
    finally:
        if middle.poll() is None:
            middle.kill()
        if grandchild is not None and alive(grandchild):
            os.kill(grandchild, signal.SIGKILL)
