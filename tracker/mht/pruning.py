"""Pruning of a cluster's children, taken best first (docs/strategies.md, "Pruning"): at most
K per cluster and ``children`` per parent, none less probable than ``ratio`` times the best,
and N-scan pruning (a child whose ancestor N scans back is not the best child's is dropped;
N = 0 keeps the best child only)."""

from __future__ import annotations

from tracker.mht.options import MhtOptions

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
