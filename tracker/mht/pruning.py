"""Pruning of a cluster's children, taken best first (docs/strategies.md, "Pruning"): at most
K per cluster and ``children`` per parent, none less probable than ``ratio`` times the best,
and N-scan pruning (a child whose ancestor N scans back is not the best child's is dropped;
N = 0 keeps the best child only)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from tracker.mht.options import MhtOptions
from tracker.mht.runs import rank_in_group, rank_in_run, run_starts

#: The verdicts of :meth:`Pruning.offer`.
KEEP, SKIP, STOP = 0, 1, 2


class Pruning:
    """The pruning of one cluster's children, offered one at a time in non-increasing log
    score."""

    __slots__ = ("cap", "per_parent", "log_ratio", "count", "n_kept", "floor", "best_ancestor")

    def __init__(self, options: MhtOptions) -> None:
        self.cap = options.max_hypotheses if options.n_scan else 1
        self.per_parent = options.children_per_parent
        self.log_ratio = options.log_ratio
        self.count: dict[int, int] = {}
        self.n_kept = 0
        self.floor = 0.0
        self.best_ancestor = -1

    @property
    def full(self) -> bool:
        """K children are kept (one when N = 0): every later one is dropped."""
        return self.n_kept >= self.cap

    def offer(self, log_score: float, parent: int, ancestor: int) -> int:
        """KEEP the child of ``parent`` (whose node N scans back is ``ancestor``), SKIP it, or
        STOP: it and every later child are dropped."""
        if self.n_kept >= self.cap:
            return STOP
        n = self.count.get(parent, 0)
        if n >= self.per_parent:
            return SKIP
        if not self.n_kept:
            self.best_ancestor = ancestor
            self.floor = log_score + self.log_ratio
        elif log_score < self.floor:
            return STOP
        elif ancestor != self.best_ancestor:
            return SKIP  # N-scan pruning: its association N scans back is not the best's
        self.count[parent] = n + 1
        self.n_kept += 1
        return KEEP

    def wants_more(self, parent: int) -> bool:
        """Whether a later child of ``parent`` could still be kept."""
        return self.n_kept < self.cap and self.count.get(parent, 0) < self.per_parent


def kept_in_order(
    slot: NDArray[np.intp],
    parent: NDArray[np.intp],
    score: NDArray[np.float64],
    anc: NDArray[np.int64],
    options: MhtOptions,
) -> NDArray[np.intp]:
    """The children that :class:`Pruning` keeps when every slot's children are offered to a
    pruning of its own in the order given (the slots' runs contiguous, scores non-increasing
    within a run): their indices, in order. ``parent`` (unique across the slots) and ``anc``
    (its node N scans back) are per child.

    The same verdicts as :meth:`Pruning.offer` in one pass of array operations: a run's first
    child is kept; a later one is a candidate when its score is at least the first's plus
    ``log_ratio`` and its ancestor is the first's; a parent keeps its first ``children``
    candidates, and a run the first ``K`` (one when N = 0) of those."""
    n = slot.size
    if n == 0:
        return np.zeros(0, np.intp)
    start = run_starts(slot)
    run = np.repeat(np.arange(start.size), np.diff(np.r_[start, n]))
    with np.errstate(invalid="ignore"):
        floor = score[start] + options.log_ratio
    ok = (score >= floor[run]) & (anc == anc[start][run])
    ok[start] = True
    idx = np.flatnonzero(ok)
    idx = idx[rank_in_group(parent[idx]) < options.children_per_parent]
    cap = options.max_hypotheses if options.n_scan else 1
    kept_slot = slot[idx]
    return idx[rank_in_run(kept_slot) < cap]
