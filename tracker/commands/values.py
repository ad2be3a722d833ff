"""Command-line values checked before any work starts: a bad one is a one-line error naming the
flag (InputError, exit status 2), and nothing has been computed or written."""

from __future__ import annotations

from tracker.errors import InputError

#: Seeds are non-negative integers below 2^128 (numpy's SeedSequence entropy; the scenario file's
#: ``seed`` has the same range).
MAX_SEED = 2**128 - 1


def whole(text: str | None, option: str, low: int, high: int | None = None) -> int | None:
    """``text`` as a whole number in [low, high] (None stays None); InputError naming ``option``."""
    if text is None:
        return None
    try:
        v = int(str(text).strip())
    except ValueError:
        raise InputError(f"expected a whole number, got {text!r}", option) from None
    if v < low:
        raise InputError(f"must be >= {low}, got {v}", option)
    if high is not None and v > high:
        raise InputError(f"must be <= {high:,}, got {v:,}", option)
    return v


def seed(text: str | None, option: str = "--seed") -> int | None:
    """A seed: a whole number in [0, 2^128)."""
    return whole(text, option, 0, MAX_SEED)
