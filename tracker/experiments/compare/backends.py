"""Where the runs of a comparison are computed: this process, local worker processes, or a Dask
distributed cluster. Each backend yields run results as they finish (in any order); the results
themselves do not depend on the backend (see :mod:`tracker.experiments.compare.job`)."""

from __future__ import annotations

import os
import signal
import threading
import time
from collections.abc import Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any

from tracker.errors import InputError
from tracker.experiments.compare.job import run_job
from tracker.simulation.scenario import Scenario


def run_local(
    scenario: Scenario,
    strategies: tuple[str, ...],
    seed: int,
    mot: bool,
    todo: list[int],
    workers: int,
) -> Iterator[dict[str, Any]]:
    """Runs ``todo`` in this process (``workers == 1``) or a pool of ``workers`` processes."""
    if workers <= 1 or len(todo) <= 1:
        for r in todo:
            yield run_job(scenario, strategies, seed, r, mot)
        return
    pool = ProcessPoolExecutor(
        max_workers=workers, initializer=_worker_signals, initargs=(os.getpid(),)
    )
    try:
        # At most 2 * workers runs in flight: an interruption loses little queued work.
        pending: set = set()
        queue = list(todo)
        while queue or pending:
            while queue and len(pending) < 2 * workers:
                pending.add(pool.submit(run_job, scenario, strategies, seed, queue.pop(0), mot))
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in done:
                yield f.result()
    except BaseException:
        # interrupted (SIGINT, SIGTERM, SIGHUP: see tracker.commands.compare) or failed: the
        # workers stop now, not after their current runs; finished runs are already on disk
        _stop_workers(pool)
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


#: How often a worker looks whether the main process is still there (seconds).
PARENT_POLL_SECONDS = 0.2


def _worker_signals(parent: int | None = None) -> None:
    """In a worker: the main process alone handles interruptions (it stops the workers), so a
    Ctrl-C reaching the whole process group does not end runs half-way with tracebacks, and
    SIGTERM ends a worker at once. With ``parent`` (the main process's pid) the worker also
    ends when the main process is gone (:func:`watch_parent`): SIGKILL cannot be caught, so
    the main process cannot stop its workers then."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if hasattr(signal, "SIGHUP"):
        signal.signal(signal.SIGHUP, signal.SIG_DFL)
    if parent is not None:
        watch_parent(parent)


def parent_alive(parent: int, ppid_at_start: int) -> bool:
    """Whether the process ``parent`` still runs: a worker forked or spawned by it is moved to
    another parent (init, a subreaper) the moment it dies, so ``os.getppid()`` changes, even
    while the dead parent is a zombie not yet reaped; a worker started by another process (a
    fork server) asks whether the pid still exists."""
    if ppid_at_start == parent:
        return os.getppid() == parent
    try:
        os.kill(parent, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # a pid that exists (reused by another user's process)
        return True
    return True


def watch_parent(parent: int, poll: float = PARENT_POLL_SECONDS) -> threading.Thread:
    """Start a daemon thread that ends this process (``os._exit(1)``: no cleanup of a pool
    whose owner is gone) within ``poll`` seconds of the process ``parent`` being gone."""
    ppid_at_start = os.getppid()

    def watch() -> None:
        while parent_alive(parent, ppid_at_start):
            time.sleep(poll)
        os._exit(1)

    thread = threading.Thread(target=watch, name="watch-parent", daemon=True)
    thread.start()
    return thread


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """Terminate the pool's worker processes and wait for them (ProcessPoolExecutor has no
    public terminate; its processes are in ``_processes``)."""
    procs = list(getattr(pool, "_processes", {}).values())
    for proc in procs:
        if proc.is_alive():
            proc.terminate()
    for proc in procs:
        proc.join(timeout=10)


def run_dask(
    scenario: Scenario,
    strategies: tuple[str, ...],
    seed: int,
    mot: bool,
    todo: list[int],
    address: str,
    timeout: float = 30.0,
) -> Iterator[dict[str, Any]]:
    """Runs ``todo`` on the Dask distributed scheduler at ``address`` (extra ``[dask]``),
    waiting at most ``timeout`` seconds for the connection."""
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise InputError("needs dask.distributed: pip install 'tracker[dask]'", "--dask") from None
    try:
        client = Client(address, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(
            f"cannot reach the Dask scheduler at {address!r}: {exc}", "--dask"
        ) from None
    futures = []
    try:
        [shared] = client.scatter([scenario], broadcast=True)
        futures = [
            client.submit(run_job, shared, strategies, seed, r, mot, pure=False) for r in todo
        ]
        for f in as_completed(futures, loop=client.loop):
            yield f.result()
    finally:
        if futures:
            client.cancel(futures)
        client.close()
