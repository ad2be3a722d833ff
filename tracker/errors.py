"""The project's error types.

Every mistake a user can make (a bad scenario file, a detection with NaN, a covariance that is
not positive definite, an unknown strategy name) raises a :class:`TrackerError` whose message names
the place: a file and line, a key path, or a detection index. The CLI prints the message on one
line and exits with status 2.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class TrackerError(Exception):
    """Base class of every error the project raises on purpose."""


class InputError(TrackerError, ValueError):
    """Bad input: the message names where it is (file:line, key path or detection index)."""

    def __init__(self, message: str, where: str | None = None) -> None:
        self.where = where
        self.detail = message
        super().__init__(f"{where}: {message}" if where else message)


class ScenarioError(InputError):
    """A scenario file that cannot be loaded or does not validate."""


class DetectionError(InputError):
    """A detection handed to the tracker that cannot be used (NaN, wrong shape, R not PD)."""


class OptionError(InputError):
    """A strategy option with a bad value or an unknown name; ``key`` is the option's name, so
    that a scenario file can point at its line."""

    def __init__(self, message: str, key: str) -> None:
        self.key = key
        super().__init__(message, f"options.{key}")


#: Longest value for which an error suggests a close match: the search is quadratic in the
#: length, so a huge string in a file (64 MiB in one field) must not drive it.
MAX_HINT_LENGTH = 64


def shown(value: object, limit: int = 60) -> str:
    """``repr(value)`` for a message, cut to about ``limit`` characters with the full length."""
    text = value if isinstance(value, str) else repr(value)
    if len(text) <= limit:
        return repr(value)
    return f"{text[:limit]!r}... ({len(text):,} characters)"


def did_you_mean(value: object, choices: Iterable[str]) -> str:
    """``"; did you mean 'x'?"`` for the closest of ``choices`` to a short ``value``, else
    ``""``."""
    text = str(value)
    if len(text) > MAX_HINT_LENGTH:
        return ""
    close = difflib.get_close_matches(text, list(choices), n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


class TrackerWarning(UserWarning):
    """Base class of the warnings the project issues: the tracker went on, but did something
    other than its options ask for (the message says what and why)."""


class ClusterSizeWarning(TrackerWarning):
    """A cluster too large for the k-best ranking (more detections than the strategy's option
    ``max_cluster``): under ``mht`` each of its hypotheses kept only its best child in that
    scan, under ``jpda`` its marginals are those of its best hypothesis alone
    (docs/strategies.md, "mht" and "jpda")."""
