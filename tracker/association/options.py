"""Checks for the options of a strategy: each strategy is a frozen dataclass whose fields are its
options, and whose ``__post_init__`` calls these checks. A bad value raises
:class:`~tracker.errors.OptionError` naming the option, in the API, in scenario files (with the
file and line) and in ``tracker compare --strategies`` alike.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import numpy as np

from tracker.errors import OptionError


def _value(obj: Any, key: str) -> Any:
    return getattr(obj, key)


def check_bool(obj: Any, key: str) -> None:
    """``obj.key`` is true or false (not 0, 1 or a string); a numpy bool becomes a bool."""
    v = _value(obj, key)
    if isinstance(v, np.bool_):
        object.__setattr__(obj, key, bool(v))
    elif not isinstance(v, bool):
        raise OptionError(f"{key} must be true or false, got {v!r}", key)


def check_int(obj: Any, key: str, low: int, optional: bool = False) -> None:
    """``obj.key`` is an integer >= ``low`` (None too, when ``optional``)."""
    v = _value(obj, key)
    if optional and v is None:
        return
    if isinstance(v, bool) or not isinstance(v, int) or v < low:
        raise OptionError(f"{key} must be an integer >= {low}, got {v!r}", key)


def check_number(
    obj: Any,
    key: str,
    low: float = -math.inf,
    high: float = math.inf,
    low_open: bool = False,
    high_open: bool = False,
    optional: bool = False,
) -> None:
    """``obj.key`` is a finite number in the interval (None too, when ``optional``)."""
    v = _value(obj, key)
    if optional and v is None:
        return
    left, right = "(" if low_open else "[", ")" if high_open else "]"
    interval = f"{left}{low:g}, {high:g}{right}"
    ok = isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
    if ok:
        ok = (v > low if low_open else v >= low) and (v < high if high_open else v <= high)
    if not ok:
        raise OptionError(f"{key} must be a finite number in {interval}, got {v!r}", key)


def check_choice(obj: Any, key: str, choices: Iterable[str]) -> None:
    """``obj.key`` is one of ``choices``."""
    v = _value(obj, key)
    known = list(choices)
    if v not in known:
        raise OptionError(f"{key} must be one of {', '.join(known)}, got {v!r}", key)
