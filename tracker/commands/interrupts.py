"""Interruptions (Ctrl-C, SIGTERM) that wait until no module is being imported.

Python turns a signal into an exception at the next bytecode, wherever that is. Inside an import
(the commands import scipy, filterpy and numba on first use, a second or so into a run) that
breaks in ways no ``except`` can mend: the exception is swallowed by the import machinery
("Exception ignored in ... _get_module_lock"), turned into ``ImportError: initialization
failed``, or leaves the interpreter marked as killed by SIGINT, so that it exits with -SIGINT
although the command handled the interruption and returned 130 (docs/reliability.md).

:func:`interrupt_after_imports` installs handlers that raise the interruption at once when no
import is running, and otherwise look again every :data:`RETRY_SECONDS` (a SIGALRM timer) until
the import has finished. Where the platform has no interval timer the interruption is raised at
once, as Python's own handler would.
"""

from __future__ import annotations

import signal
from collections.abc import Callable, Iterable
from types import FrameType
from typing import Any

RETRY_SECONDS = 0.02
"""How often a deferred interruption looks again whether the import has finished."""

_IMPORT_CODE = frozenset(
    {"<frozen importlib._bootstrap>", "<frozen importlib._bootstrap_external>"}
)

Raise = Callable[[int], BaseException]
"""The exception an interruption raises, from its signal number."""


def importing(frame: FrameType | None) -> bool:
    """Whether ``frame`` or one of its callers is the import machinery's."""
    while frame is not None:
        if frame.f_code.co_filename in _IMPORT_CODE:
            return True
        frame = frame.f_back
    return False


def keyboard_interrupt(signum: int) -> BaseException:
    """What Ctrl-C raises: :class:`KeyboardInterrupt`."""
    return KeyboardInterrupt()


_pending: list[BaseException] = []
"""The interruption waiting for an import to finish (at most one: the latest)."""


def _retry(_signum: int, frame: FrameType | None) -> None:
    if _pending and importing(frame):
        signal.setitimer(signal.ITIMER_REAL, RETRY_SECONDS)
    elif _pending:
        raise _pending.pop()


def interrupt_after_imports(
    signums: Iterable[int], make: Raise = keyboard_interrupt
) -> dict[int, Any]:
    """Handle each of ``signums`` by raising ``make(signum)``, once no import is running; returns
    the previous handlers (give them to :func:`restore`). Nested calls share the one timer."""
    can_wait = hasattr(signal, "setitimer")

    def interrupt(signum: int, frame: FrameType | None) -> None:
        if not (can_wait and importing(frame)):
            raise make(signum)
        if not _pending:
            signal.setitimer(signal.ITIMER_REAL, RETRY_SECONDS)
        _pending[:] = [make(signum)]

    previous = {s: signal.signal(s, interrupt) for s in signums}
    if can_wait:
        previous[signal.SIGALRM] = signal.signal(signal.SIGALRM, _retry)
    return previous


def restore(previous: dict[int, Any]) -> None:
    """Put back the handlers :func:`interrupt_after_imports` replaced; the outermost call also
    drops a deferred interruption not yet raised."""
    alarm = getattr(signal, "SIGALRM", None)
    if alarm in previous and previous[alarm] is not _retry:
        signal.setitimer(signal.ITIMER_REAL, 0)
        _pending.clear()
    for signum, handler in previous.items():
        signal.signal(signum, signal.SIG_DFL if handler is None else handler)
