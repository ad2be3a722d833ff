"""The pluggable association strategy: its Protocol, the hypothesis it returns, and the
hypothesis management of a strategy that keeps one hypothesis.

A strategy turns the gated pairs of a scan (:class:`~tracker.association.pairs.ScanPairs`) into
ranked joint hypotheses. Each hypothesis labels every detection with the index of the track it
updates, or with ``FALSE_TRACK`` (declared clutter) or ``NEW_TRACK`` (starts a tentative track);
a track that no detection names is missed. Single-hypothesis strategies return one hypothesis;
the k-best machinery asks for more (docs/strategies.md: strategies are points on one axis).
The registry of named strategies is :mod:`tracker.strategies`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from tracker.arrays import filled
from tracker.association.pairs import ScanPairs
from tracker.association.params import AssociationParams
from tracker.association.plan import HypothesisManagement, ScanPlan

__all__ = [
    "FALSE_TRACK",
    "NEW_TRACK",
    "AssociationParams",
    "AssociationStrategy",
    "Assignment",
    "OneHypothesis",
    "track_detection",
]

#: Label of a detection declared a false detection (clutter) by the hypothesis.
FALSE_TRACK = -1
#: Label of a detection that starts a new (tentative) track.
NEW_TRACK = -2


@dataclass(frozen=True)
class Assignment:
    """One joint association hypothesis of a scan.

    det_track : int array (N_D,)
        For each detection: the track index it updates, ``FALSE_TRACK`` or ``NEW_TRACK``.
    cost : float
        The quantity the strategy minimised (lower is better); comparable within one strategy.
    """

    det_track: NDArray[np.intp]
    cost: float

    def track_detection(self, n_tracks: int) -> NDArray[np.intp]:
        """For each track the detection that updates it, -1 for a missed track."""
        return track_detection(self.det_track, n_tracks)


def track_detection(det_track: NDArray[np.intp], n_tracks: int) -> NDArray[np.intp]:
    """The inverse of a hypothesis's labels ``det_track`` (N_D,): for each of ``n_tracks``
    tracks the detection that updates it, -1 for a missed track."""
    out = filled(n_tracks, -1, np.intp)
    assigned = (det_track >= 0).nonzero()[0]
    out[det_track[assigned]] = assigned
    return out


@runtime_checkable
class AssociationStrategy(Protocol):
    """Ranks the joint hypotheses of a scan; ``k`` asks for up to the k best."""

    @property
    def name(self) -> str:
        """The name it is selected by (``tracker.strategies``)."""

    def assign(self, pairs: ScanPairs, params: AssociationParams, k: int = 1) -> list[Assignment]:
        """Up to ``k`` joint hypotheses of the scan's gated ``pairs``, best first (at least one, or
        InputError when none is possible)."""

    def make_hypotheses(self) -> HypothesisManagement | None:
        """How the confirmed tracks' hypotheses are kept over the scans: None for one
        hypothesis, the best assignment of every scan (:class:`OneHypothesis`); the mht's
        per-cluster hypotheses, jpda's soft plan."""


@dataclass(frozen=True)
class OneHypothesis:
    """One hypothesis for all confirmed tracks: the strategy's best assignment of a scan (the
    hypothesis management of a strategy whose ``make_hypotheses`` gives None).

    The best joint hypothesis of independent clusters is the union of their best ones, so one
    assignment over the whole scan is the per-cluster K = 1 case of hypothesis management
    (:mod:`tracker.mht.clusters`), solved in one call. Every confirmed track is its own cluster.
    """

    strategy: AssociationStrategy

    def plan(self, pairs: ScanPairs, params: AssociationParams, ids: NDArray[np.int64]) -> ScanPlan:
        """The plan of the strategy's best assignment of the scan (every pool row kept, in
        order)."""
        best = self.strategy.assign(pairs, params, k=1)[0]
        src = np.arange(pairs.n_tracks, dtype=np.intp)
        best_mask = np.ones(pairs.n_tracks, bool)
        return ScanPlan(src, best.track_detection(pairs.n_tracks), best.det_track, [], best_mask)

    def apply(self, plan: ScanPlan, alive: NDArray[np.bool_], n_new: int) -> None:
        """Nothing to keep: the pool is the one hypothesis."""

    def best_rows(self, n_pool: int) -> NDArray[np.intp]:
        """Every pool row: the pool is the one hypothesis."""
        return np.arange(n_pool, dtype=np.intp)


def hypotheses_of(strategy: AssociationStrategy) -> HypothesisManagement:
    """The hypothesis management ``strategy`` declares (:class:`OneHypothesis` for None)."""
    made = strategy.make_hypotheses()
    return OneHypothesis(strategy) if made is None else made
