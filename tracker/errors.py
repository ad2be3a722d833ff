"""The project's error types.

Every mistake a user can make (a bad scenario file, a detection with NaN, a covariance that is
not positive definite, an unknown strategy name) raises a :class:`TrackerError` whose message names
the place: a file and line, a key path, or a detection index. The CLI prints the message on one
line and exits with status 2.
"""

from __future__ import annotations

import copy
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

    def relocated(self, where: str, detail: str | None = None) -> InputError:
        """The same error (same type and attributes) placed at ``where``, e.g. a library
        argument's scenario key path; ``detail`` replaces the message."""
        moved = copy.copy(self)
        moved.where = where
        moved.detail = self.detail if detail is None else detail
        moved.args = (f"{where}: {moved.detail}",)
        return moved


class ScenarioError(InputError):
    """A scenario file that cannot be loaded or does not validate."""


class DetectionError(InputError):
    """A detection handed to the tracker that cannot be used (NaN, wrong shape, R not PD)."""


class NoHypothesisError(InputError):
    """A scan in which every joint association hypothesis has probability zero.

    ``impossible_miss`` tells which events the parameters rule out: a missed track (P_D = 1,
    and some track has no detection of its own inside its gate), else a detection that is
    neither false nor a new track (beta_FD = beta_NT = 0, and some detection lies in no gate).
    ``tracks`` names the tracks involved (``{n}`` is their number); ``where`` is the parameter
    to change.
    """

    def __init__(
        self, impossible_miss: bool, n_tracks: int, n_dets: int, tracks: str = "its {n} tracks"
    ) -> None:
        if impossible_miss:
            reason = (
                "p_d = 1 makes a missed track impossible, and this scan cannot give every one of "
                f"{tracks.format(n=n_tracks)} its own detection inside the gate ({n_dets}"
                " detections); use p_d < 1"
            )
            where = "p_d"
        else:
            reason = (
                "beta_fd = beta_nt = 0 makes false and new-track detections impossible, and a"
                " detection of this scan lies in no track's gate; use beta_fd > 0 or beta_nt > 0"
            )
            where = "beta_fd"
        super().__init__(reason, where)
        self.impossible_miss = impossible_miss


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
