"""The project's error types.

Every mistake a user can make (a bad scenario file, a detection with NaN, a covariance that is
not positive definite, an unknown strategy name) raises a :class:`TrackerError` whose message names
the place: a file and line, a key path, or a detection index. The CLI prints the message on one
line and exits with status 2.
"""

from __future__ import annotations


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
