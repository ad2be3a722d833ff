"""The ``tracker`` command line: ``tracker run | simulate | compare | paper``.

Errors a user can cause print one line (``tracker: error: <where>: <what>``) on stderr and exit
with status 2; no traceback reaches the user. Ctrl-C prints ``tracker: interrupted`` and exits
with 130 (raised once no module is being imported: :mod:`tracker.commands.interrupts`). A closed
standard output (``tracker run ... | head -1``) ends the command quietly with status 141
(128 + SIGPIPE, what a Unix tool killed by SIGPIPE gives); the commands write their result
files before they print, so nothing is lost.
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
from collections.abc import Sequence

from tracker.commands import COMMAND_MODULES
from tracker.commands.interrupts import interrupt_after_imports, restore
from tracker.errors import TrackerError
from tracker.version import __version__


def build_parser() -> argparse.ArgumentParser:
    """The ``tracker`` argument parser with every sub-command (run, simulate, compare, paper)."""
    parser = argparse.ArgumentParser(
        prog="tracker",
        description="Multi-object tracking with the association log-likelihood distance.",
    )
    parser.add_argument("--version", action="version", version=f"tracker {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:  # that sub-command is not part of this build
                continue
            raise
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``tracker`` command with ``argv`` (default: sys.argv); the exit status (2 for bad
    input, printed in one line without a traceback)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    previous = interrupt_after_imports([signal.SIGINT])
    try:
        status = int(args.func(args))
        sys.stdout.flush()  # a closed pipe shows here, not at the interpreter's exit
        return status
    except BrokenPipeError:
        return _closed_stdout()
    except TrackerError as exc:
        print(f"tracker: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"tracker: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("tracker: interrupted", file=sys.stderr)
        return 130
    except MemoryError:
        print(
            "tracker: error: out of memory (a scan too dense for the strategy's settings, e.g."
            " mht with a large max_hypotheses: try smaller options or gnn-assoll)",
            file=sys.stderr,
        )
        return 2
    finally:
        restore(previous)


#: The exit status when standard output is closed under the command (128 + SIGPIPE).
EXIT_CLOSED_PIPE = 128 + getattr(signal, "SIGPIPE", 13)


def _closed_stdout() -> int:
    """Standard output was closed by its reader: point it at /dev/null, so that the
    interpreter's final flush does not fail again, and return :data:`EXIT_CLOSED_PIPE`."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):  # no file descriptor (a test's stream)
        pass
    return EXIT_CLOSED_PIPE


if __name__ == "__main__":
    sys.exit(main())
