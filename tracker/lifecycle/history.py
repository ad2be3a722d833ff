"""History (M-of-N) track logic: confirm on M hits in the last N scans, delete on misses.

Every scan of a track is a hit (a detection updated it) or a miss; ``TrackSet.history`` holds
the last 64 of them (bit 0 = the latest scan; the scan that started the track is a hit). Only
scans since birth count: a window of the last n scans of a track of age a holds min(a, n) scans.

* **Confirmation**: a tentative track is confirmed when at least M of its last N scans were hits
  (``confirm_m``, ``confirm_n``; default 2 of 3).
* **Tentative deletion** (``tentative_misses``):

  - ``None`` (default, "window"): confirmation must happen within the track's first N scans. A
    tentative track is deleted as soon as M hits can no longer be reached within them
    (hits + scans left < M, scans left = N - age), or when it is still tentative at age N.
  - an integer k: a tentative track is deleted after k consecutive misses; until then it is
    confirmed whenever M of its last N scans are hits, at any age.

* **Confirmed deletion**: a confirmed track is deleted when at least K of its last L scans were
  misses (``delete_misses`` = K, ``delete_window`` = L; default L = K = 5, i.e. K consecutive
  misses).

Deleted is final: the tracker drops deleted tracks and never reuses their ids.

:class:`CovarianceLimit` composes with any track logic (this one or the score logic) and also
deletes a track whose position covariance has grown beyond a limit (a coasting track).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tracker.errors import InputError
from tracker.trackset import CONFIRMED, DELETED, TENTATIVE, TrackSet

#: The history bit field holds this many scans.
HISTORY_BITS = 64


#: numpy's population count (numpy >= 2.0); older numpy counts through a 16-bit table
_BITWISE_COUNT = getattr(np, "bitwise_count", None)


@functools.cache
def _popcount_16() -> NDArray[np.int64]:
    """Set bits of every 16-bit value (built on first use, for numpy < 2.0 only)."""
    v = np.arange(1 << 16, dtype=np.int64)
    count = np.zeros(v.shape, np.int64)
    for b in range(16):
        count += (v >> b) & 1
    return count


def popcount_last(history: NDArray[np.uint64], n: int) -> NDArray[np.int64]:
    """Number of set bits among the lowest ``n`` bits (the last n scans) of each history."""
    mask = np.uint64((1 << n) - 1) if n < 64 else np.uint64(0xFFFFFFFFFFFFFFFF)
    bits = history & mask
    if _BITWISE_COUNT is not None:
        return _BITWISE_COUNT(bits).astype(np.int64)
    count = np.zeros(history.shape, np.int64)
    for shift in range(0, n, 16):
        count += _popcount_16()[((bits >> np.uint64(shift)) & np.uint64(0xFFFF)).astype(np.intp)]
    return count


def misses_in_window(history: NDArray[np.uint64], age: NDArray[np.int64], n: int) -> NDArray:
    """Misses among the last min(age, n) scans: min(age, n) - hits (scans before birth excluded)."""
    return np.minimum(age, n) - popcount_last(history, n)


@dataclass(frozen=True)
class HistoryLogic:
    """M-of-N confirmation; window or consecutive-miss tentative deletion; K-of-L deletion.

    ``HistoryLogic(confirm_m, confirm_n, delete_misses)`` confirms on M of N and deletes a
    confirmed track after ``delete_misses`` consecutive misses.
    """

    confirm_m: int = 2
    confirm_n: int = 3
    delete_misses: int = 5
    delete_window: int | None = None
    tentative_misses: int | None = None

    def __post_init__(self) -> None:
        if not 1 <= self.confirm_m <= self.confirm_n <= HISTORY_BITS:
            raise InputError(
                f"need 1 <= M <= N <= {HISTORY_BITS}, got M={self.confirm_m}, N={self.confirm_n}",
                "confirm_m",
            )
        window = self.deletion_window
        if not 1 <= self.delete_misses <= window <= HISTORY_BITS:
            raise InputError(
                f"need 1 <= K <= L <= {HISTORY_BITS} for deletion on K misses of the last L "
                f"scans, got K={self.delete_misses}, L={window}",
                "delete_misses",
            )
        if self.tentative_misses is not None and self.tentative_misses < 1:
            raise InputError(
                f"tentative consecutive misses must be >= 1, got {self.tentative_misses}",
                "tentative_misses",
            )

    @property
    def deletion_window(self) -> int:
        """L of the K-of-L deletion rule (``delete_window``, default K)."""
        return self.delete_misses if self.delete_window is None else self.delete_window

    def update(
        self, tracks: TrackSet, log_likelihood: NDArray[np.float64], params: object = None
    ) -> None:
        """Set the status of every track after its counters were advanced for this scan.

        ``log_likelihood`` and ``params`` (unused here) are what score logics read: ln N(z;
        h(x^-), S) of each track's assigned pair (nan for a missed track) and the scan's
        association parameters.
        """
        status = tracks.status
        tentative = status == TENTATIVE
        confirmed = status == CONFIRMED
        hits = popcount_last(tracks.history, self.confirm_n)  # bits before birth are 0
        confirm = tentative & (hits >= self.confirm_m)
        if self.tentative_misses is None:
            # hits still reachable within the first N scans
            left = np.maximum(self.confirm_n - tracks.age, 0)
            dead_tentative = (
                tentative
                & ~confirm
                & ((hits + left < self.confirm_m) | (tracks.age >= self.confirm_n))
            )
        else:
            dead_tentative = (
                tentative & ~confirm & (tracks.consecutive_misses >= self.tentative_misses)
            )
        misses = misses_in_window(tracks.history, tracks.age, self.deletion_window)
        dead_confirmed = confirmed & (misses >= self.delete_misses)
        status[confirm] = CONFIRMED
        status[dead_tentative | dead_confirmed] = DELETED


def largest_position_variance(
    P: NDArray[np.float64], position: tuple[int, ...] = (0, 1)
) -> NDArray[np.float64]:
    """Largest eigenvalue of the position block (the entries ``position``) of each covariance
    ``P (N, d, d)``: the variance along the least certain direction [m^2].

    For two position entries lambda_max = (a + c) / 2 + sqrt(((a - c) / 2)^2 + b^2) of the block
    [[a, b], [b, c]]; for one its variance; for three the largest eigenvalue (eigvalsh).
    """
    if len(position) == 2:
        i, j = position
        a, b, c = P[:, i, i], 0.5 * (P[:, i, j] + P[:, j, i]), P[:, j, j]
        return 0.5 * (a + c) + np.hypot(0.5 * (a - c), b)
    block = P[:, np.ix_(position, position)[0], np.ix_(position, position)[1]]
    if len(position) == 1:
        return block[:, 0, 0]
    if block.shape[0] == 0:
        return np.zeros(0)
    largest = np.linalg.eigvalsh(0.5 * (block + np.swapaxes(block, -1, -2)))[:, -1]
    return np.asarray(largest, dtype=np.float64)


@dataclass(frozen=True)
class CovarianceLimit:
    """Wraps a track logic and also deletes every track whose position uncertainty is too large.

    After ``logic`` has set the statuses, a live track (tentative or confirmed) is deleted when
    the largest eigenvalue of its position covariance (the entries ``position``: 2 or 3 of
    them) exceeds ``max_position_variance``
    [m^2] (see :func:`largest_position_variance`): a coasting track whose prediction has grown
    too uncertain to be worth keeping.
    """

    logic: object
    max_position_variance: float
    #: the position entries of the tracks' state (x, y of the paper's state by default)
    position: tuple[int, ...] = (0, 1)

    def __post_init__(self) -> None:
        v = self.max_position_variance
        if not (np.isfinite(v) and v > 0):
            raise InputError(f"must be finite and > 0, got {v}", "max_position_variance")
        if not callable(getattr(self.logic, "update", None)):
            raise InputError(
                f"expected a track logic with an update method, got {type(self.logic).__name__}",
                "logic",
            )

    def update(
        self, tracks: TrackSet, log_likelihood: NDArray[np.float64], params: object = None
    ) -> None:
        """Run the wrapped logic, then the limit."""
        self.logic.update(tracks, log_likelihood, params)  # type: ignore[attr-defined]
        too_wide = largest_position_variance(tracks.P, self.position) > self.max_position_variance
        tracks.status[too_wide & (tracks.status != DELETED)] = DELETED
