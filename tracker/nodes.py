"""Typed access to parsed YAML with errors that name file:line and the key path."""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tracker.errors import ScenarioError, did_you_mean, shown
from tracker.linalg import PD_RTOL, is_positive_definite
from tracker.yamlio import KeyPath, format_path

_MISSING = object()


class Node:
    """A value of a parsed YAML document with its key path, for validated reads."""

    def __init__(self, value: Any, path: KeyPath, marks: dict[KeyPath, int], file: str) -> None:
        self.value = value
        self.path = path
        self.marks = marks
        self.file = file

    # -- locations and errors ---------------------------------------------------------------
    def where(self, key: Any = None) -> str:
        """ "file:line: key.path" of this value (or of its child ``key``), the line of the nearest
        key that has one."""
        path = self.path if key is None else self.path + (key,)
        probe = path
        while probe not in self.marks and probe:
            probe = probe[:-1]
        line = self.marks.get(probe)
        loc = f"{self.file}:{line}" if line is not None else self.file
        return f"{loc}: {format_path(path)}"

    def error(self, message: str, key: Any = None) -> ScenarioError:
        """A ScenarioError with ``message`` at this value (or at its child ``key``)."""
        return ScenarioError(message, self.where(key))

    # -- structure ----------------------------------------------------------------------------
    def mapping(self, allowed: Iterable[str]) -> Node:
        """Require a mapping whose keys are all in ``allowed`` (did-you-mean on a typo)."""
        if not isinstance(self.value, dict):
            raise self.error(f"expected a mapping, got {_kind(self.value)}")
        allowed = list(allowed)
        for key in self.value:
            if key not in allowed:
                hint = did_you_mean(str(key), allowed)
                raise self.error(
                    f"unknown key {shown(key)}{hint} (allowed: {', '.join(allowed)})", key
                )
        return self

    def has(self, key: str) -> bool:
        """Whether this value is a mapping with ``key``."""
        return isinstance(self.value, dict) and key in self.value

    def child(self, key: Any, default: Any = _MISSING) -> Node:
        """The value at ``key`` as a Node; ``default`` (wrapped) when it is missing, else a
        "missing required key" error."""
        if isinstance(self.value, dict) and key in self.value:
            return Node(self.value[key], self.path + (key,), self.marks, self.file)
        if default is _MISSING:
            raise self.error(f"missing required key {key!r}")
        return Node(default, self.path + (key,), self.marks, self.file)

    def items(self) -> list[Node]:
        """The entries of a list as Nodes; an error if the value is not a list."""
        if not isinstance(self.value, list):
            raise self.error(f"expected a list, got {_kind(self.value)}")
        return [Node(v, self.path + (i,), self.marks, self.file) for i, v in enumerate(self.value)]

    # -- scalars ------------------------------------------------------------------------------
    def string(self, choices: Iterable[str] | None = None) -> str:
        """The value as a string, one of ``choices`` if given (with a did-you-mean); an error
        otherwise."""
        if not isinstance(self.value, str):
            raise self.error(f"expected a string, got {_kind(self.value)}")
        if choices is not None:
            choices = list(choices)
            if self.value not in choices:
                hint = did_you_mean(self.value, choices)
                raise self.error(
                    f"unknown value {shown(self.value)}{hint} (known: {', '.join(choices)})"
                )
        return self.value

    def number(
        self,
        low: float | None = None,
        high: float | None = None,
        low_open: bool = False,
        high_open: bool = False,
    ) -> float:
        """The value as a finite float within [low, high] (open ends where asked); an error naming
        the bound otherwise."""
        v = self.value
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self.error(f"expected a number, got {_kind(v)}")
        try:
            v = float(v)
        except OverflowError:
            raise self.error("number too large") from None
        if not math.isfinite(v):
            raise self.error(f"must be finite, got {v}")
        if low is not None and (v < low or (low_open and v == low)):
            raise self.error(f"must be {'>' if low_open else '>='} {low:g}, got {v:g}")
        if high is not None and (v > high or (high_open and v == high)):
            raise self.error(f"must be {'<' if high_open else '<='} {high:g}, got {v:g}")
        return v

    def probability(self, open_low: bool = False) -> float:
        """The value as a number in [0, 1] ((0, 1] with ``open_low``)."""
        return self.number(0.0, 1.0, low_open=open_low)

    def boolean(self) -> bool:
        """The value as true or false; an error otherwise (a number is not a bool)."""
        if not isinstance(self.value, bool):
            raise self.error(f"expected true or false, got {_kind(self.value)}")
        return self.value

    def integer(self, low: int | None = None, high: int | None = None) -> int:
        """The value as an integer (not a bool) within [low, high]; an error otherwise."""
        v = self.value
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.error(f"expected an integer, got {_kind(v)}")
        if low is not None and v < low:
            raise self.error(f"must be >= {low}, got {_short(v)}")
        if high is not None and v > high:
            raise self.error(f"must be <= {high}, got {_short(v)}")
        return int(v)

    def array(self, shape: tuple[int | None, ...]) -> NDArray[np.float64]:
        """A numeric vector or matrix of the given shape (None = any length)."""
        v = self.value
        try:
            arr = np.asarray(v, dtype=float)
        except (TypeError, ValueError, OverflowError):
            raise self.error(f"expected a numeric array of shape {_shape(shape)}") from None
        if (
            not _all_numbers(v)
            or arr.ndim != len(shape)
            or any(s is not None and s != a for s, a in zip(shape, arr.shape, strict=True))
        ):
            raise self.error(
                f"expected a numeric array of shape {_shape(shape)}, got {_describe(v, arr)}"
            )
        if not np.all(np.isfinite(arr)):
            raise self.error("must be finite (no NaN or inf)")
        return arr

    def covariance(self, n: int) -> NDArray[np.float64]:
        """A symmetric positive-definite n x n matrix (a list of n variances is a diagonal)."""
        v = self.value
        if isinstance(v, list) and v and all(not isinstance(e, list) for e in v):
            diag = self.array((n,))
            if np.any(diag <= 0):
                raise self.error("variances must be > 0")
            return np.diag(diag)
        M = self.array((n, n))
        if np.max(np.abs(M - M.T)) > 1e-9 * max(np.max(np.abs(M)), 1e-300):
            raise self.error("matrix is not symmetric")
        if np.any(np.diag(M) < 0):
            raise self.error("negative variance on the diagonal")
        if not is_positive_definite(M):
            raise self.error(
                f"matrix is not positive definite (singular to within {PD_RTOL:g}: "
                "e.g. a correlation of +-1)"
            )
        return M

    def interval(
        self, low: float | None = None, positive_width: bool = True
    ) -> tuple[float, float]:
        """A ``[min, max]`` pair of numbers with max > min (max >= min if not positive_width)."""
        lo, hi = (float(v) for v in self.array((2,)))
        if low is not None and lo < low:
            raise self.error(f"needs [min, max] with min >= {low:g}, got [{lo:g}, {hi:g}]")
        if hi < lo or (positive_width and hi == lo):
            rel = ">" if positive_width else ">="
            raise self.error(f"needs [min, max] with max {rel} min, got [{lo:g}, {hi:g}]")
        return lo, hi

    def mapping_keys(self) -> list[Any]:
        """The keys of a mapping value (error if it is not a mapping)."""
        if not isinstance(self.value, dict):
            raise self.error(f"expected a mapping, got {_kind(self.value)}")
        return list(self.value)


def _short(v: int) -> str:
    """An integer for a message; very long ones abbreviated."""
    if abs(v) < 10**30:
        return str(v)
    return f"an integer of about {int(abs(v).bit_length() * 0.30103) + 1} digits"


def _all_numbers(v: Any) -> bool:
    if isinstance(v, list):
        return all(_all_numbers(e) for e in v)
    return isinstance(v, int | float) and not isinstance(v, bool)


def _shape(shape: tuple[int | None, ...]) -> str:
    return "(" + ", ".join("n" if s is None else str(s) for s in shape) + ")"


def _describe(v: Any, arr: NDArray) -> str:
    if not _all_numbers(v):
        return f"{_kind(v)} with non-numeric entries"
    return f"shape {arr.shape}"


def _kind(v: Any) -> str:
    if v is None:
        return "nothing (null)"
    return {dict: "a mapping", list: "a list", str: "a string", bool: "a boolean"}.get(
        type(v), type(v).__name__
    )
