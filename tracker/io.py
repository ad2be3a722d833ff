"""Atomic result files: write to a temporary file in the same directory, then rename.

A reader of ``path`` sees either the previous complete file (or none) or the whole new one,
never a truncated one: an exception, a KeyboardInterrupt or a killed process before the rename
leaves the previous file as it was. An exception removes the temporary file; a process killed
outright (SIGKILL, power loss) may leave one behind, named ``.NAME.*.tmp`` beside the target.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO


def _umask() -> int:
    """The process's file-mode creation mask (read by setting it and restoring it)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _temporary(path: Path) -> tuple[int, str]:
    """A temporary file beside ``path`` with the mode ``open()`` would give a new file
    (0666 less the umask), not mkstemp's 0600: result files stay readable by whoever the
    user's umask lets read them."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.fchmod(fd, 0o666 & ~_umask())
    return fd, tmp


@contextlib.contextmanager
def atomic_open(path: str | Path, mode: str = "w") -> Iterator[IO]:
    """Stream a file to ``path`` atomically: ``with atomic_open(p) as f: f.write(...)``.

    The lines go to a temporary file beside ``path`` as they are written (nothing is held in
    memory); on a normal exit of the block the file is flushed, fsynced and renamed over
    ``path``; if the block raises, the temporary file is removed and ``path`` is untouched.
    ``mode`` is ``"w"`` (text, UTF-8, no newline translation) or ``"wb"``.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode must be 'w' or 'wb', got {mode!r}")
    path = Path(path)
    fd, tmp = _temporary(path)
    try:
        f: IO = (
            os.fdopen(fd, "w", encoding="utf-8", newline="") if mode == "w" else os.fdopen(fd, "wb")
        )
        with f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def atomic_open_all(*paths: str | Path) -> Iterator[list[IO]]:
    """Stream several text files atomically as a set: ``with atomic_open_all(a, b) as (fa, fb)``.

    Every file is written, flushed and fsynced to its temporary file before the first rename,
    so an error while writing any of them leaves all of the previous files untouched (only an
    interruption between the renames themselves, microseconds, can mix old and new).
    """
    files: list[IO] = []
    temps: list[str] = []
    try:
        for p in map(Path, paths):
            fd, tmp = _temporary(p)
            temps.append(tmp)
            files.append(os.fdopen(fd, "w", encoding="utf-8", newline=""))
        yield files
        for f in files:
            f.flush()
            os.fsync(f.fileno())
            f.close()
        for tmp, target in zip(temps, paths, strict=True):
            os.replace(tmp, target)
    except BaseException:
        for f in files:
            with contextlib.suppress(OSError):
                f.close()
        for tmp in temps:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` so that readers see the old file or the whole new one."""
    with atomic_open(path) as f:
        f.write(text)


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers see the old file or the whole new one."""
    with atomic_open(path, "wb") as f:
        f.write(data)


# -- bounded reading ---------------------------------------------------------------------------
#: How much is read at a time by :func:`read_bounded`.
CHUNK = 1 << 20


def read_bounded(path: str | Path, limit: int) -> bytes | None:
    """The bytes of ``path``, read once (a pipe, a FIFO or a character device such as
    ``/dev/zero`` can be read only once, and some never end), or None when it holds more than
    ``limit`` bytes: a regular file is refused by its size before anything is read, any other
    file after ``limit + 1`` bytes, so memory stays within ``limit`` plus one chunk.

    Raises OSError as ``open`` and ``read`` do (FileNotFoundError, IsADirectoryError, ...).
    """
    with open(path, "rb") as f:
        if is_regular(f) and os.fstat(f.fileno()).st_size > limit:
            return None
        return read_at_most(f, limit)


def read_at_most(f: IO[bytes], limit: int) -> bytes | None:
    """The rest of the open binary file ``f``, or None once it has given more than ``limit``
    bytes (at most ``limit + 1`` are read)."""
    parts: list[bytes] = []
    total = 0
    while True:
        chunk = f.read(min(CHUNK, limit + 1 - total))
        if not chunk:
            break
        parts.append(chunk)
        total += len(chunk)
        if total > limit:
            return None
    return b"".join(parts)


def is_regular(f: IO[bytes]) -> bool:
    """Whether the open file ``f`` is a regular file (not a pipe, FIFO, socket or device)."""
    try:
        return stat.S_ISREG(os.fstat(f.fileno()).st_mode)
    except (OSError, ValueError):
        return False


def is_regular_file(path: str | Path) -> bool:
    """Whether ``path`` is a regular file (not a pipe, FIFO, device or directory); False when
    it cannot be examined (examining does not open it: a FIFO is not consumed)."""
    try:
        return stat.S_ISREG(os.stat(path).st_mode)
    except OSError:
        return False
