"""Progress of a comparison on stderr: runs done / total, elapsed time, ETA.

On a terminal one line is redrawn in place; otherwise (a log file, CI) a plain line is printed at
about every tenth of the work and at least every 30 s; ``quiet`` prints nothing. The ETA counts
only the runs computed in this session (resumed runs were free).
"""

from __future__ import annotations

import sys
import time
from typing import TextIO


def _clock(seconds: float) -> str:
    s = int(round(seconds))
    h, rem = divmod(s, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class Progress:
    """Counts finished runs; call :meth:`advance` once per run and :meth:`close` at the end."""

    def __init__(
        self, total: int, done: int = 0, stream: TextIO | None = None, quiet: bool = False
    ) -> None:
        self.total, self.done, self.start_done = total, done, done
        self.stream = stream if stream is not None else sys.stderr
        self.quiet = quiet
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.t0 = time.monotonic()
        self._last_line = self.t0
        self._last_step = -1
        self._show(force=True)

    def line(self) -> str:
        """The progress line: a bar, finished runs of the total, elapsed time and the estimated
        time left."""
        elapsed = time.monotonic() - self.t0
        new = self.done - self.start_done
        left = self.total - self.done
        eta = _clock(elapsed / new * left) if new and left else ("0:00" if not left else "?")
        width = 24
        filled = width * self.done // self.total if self.total else width
        bar = "#" * filled + "." * (width - filled)
        return (
            f"compare [{bar}] {self.done}/{self.total} runs  elapsed {_clock(elapsed)}  ETA {eta}"
        )

    def _show(self, force: bool = False) -> None:
        if self.quiet:
            return
        if self.tty:
            self.stream.write("\r" + self.line())
            self.stream.flush()
            return
        step = 10 * self.done // self.total if self.total else 10
        now = time.monotonic()
        if force or step != self._last_step or now - self._last_line >= 30.0:
            self.stream.write(self.line() + "\n")
            self.stream.flush()
            self._last_step, self._last_line = step, now

    def advance(self, n: int = 1) -> None:
        """Count ``n`` more finished runs and show the line (always at the last run)."""
        self.done += n
        self._show(force=self.done == self.total)

    def close(self) -> None:
        """End the line on a terminal (a newline); nothing when quiet or not a terminal."""
        if not self.quiet and self.tty:
            self.stream.write("\n")
            self.stream.flush()
