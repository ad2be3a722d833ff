"""What the confirmed tracks become in one scan: the plan that a hypothesis management hands to
the engine (docs/architecture.md, "One scan"), and the :class:`HypothesisManagement` protocol.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from tracker.association.pairs import ScanPairs
from tracker.association.params import AssociationParams


@dataclass(frozen=True)
class SoftUpdate:
    """A soft update of the confirmed tracks (``jpda``): every track's state is the moments of
    the mixture of its alternatives (:func:`tracker.filters.pda.mixture_moments`).

    pairs : the alternatives, the gated pairs of the pool rows with their factors of S.
    beta : (M,) the probability of every pair (beta_ij).
    miss : (R,) the probability that the row's track is missed (beta_i0), per new pool row
        (the plan's rows are the pool rows in order, ``src = arange``).
    """

    pairs: ScanPairs
    beta: NDArray[np.float64]
    miss: NDArray[np.float64]


@dataclass(frozen=True)
class ScanPlan:
    """What the confirmed tracks become in one scan.

    src, det : (R,) the new pool: row ``r`` is pool row ``src[r]`` updated with detection
        ``det[r]`` (-1: missed).
    det_label : (N_D,) per detection the new row it updates in the best hypothesis of its
        cluster, or ``FALSE_TRACK`` (explained by no confirmed track).
    clusters : what the hypothesis management keeps of the scan (the mht's clusters, their
        hypotheses' rows indexing the new pool); empty for a single hypothesis.
    best : (R,) the new rows that the best hypothesis of their cluster holds.
    ids : (R,) the track id of every new row.
    claimed : (N_D,) or None: detections that no row takes in the best hypothesis but that
        still belong to a confirmed track with high probability (``jpda``), so that no
        tentative track takes or starts from them.
    soft : a soft update of the rows instead of the hard one with ``det`` (``jpda``).
    """

    src: NDArray[np.intp]
    det: NDArray[np.intp]
    det_label: NDArray[np.intp]
    clusters: Sequence[Any]
    best: NDArray[np.bool_]
    ids: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, np.int64))
    claimed: NDArray[np.bool_] | None = None
    soft: SoftUpdate | None = None

    def free(self) -> NDArray[np.intp]:
        """The detections left to the tentative tracks and births."""
        free = self.det_label < 0
        if self.claimed is not None:
            free &= ~self.claimed
        return free.nonzero()[0]


class HypothesisManagement(Protocol):
    """The hypotheses of the confirmed tracks (a pool of distinct track rows) over the scans.

    ``plan(pairs, params, ids)``: the scan's :class:`ScanPlan` for the gated pairs of the pool
    rows (``ids`` their track ids); raises :class:`~tracker.errors.NoHypothesisError` when no
    hypothesis is possible. ``apply(plan, alive, n_new)`` keeps the plan's rows that survived
    the lifecycle (``alive``) and ``n_new`` tracks confirmed in the scan; ``best_rows(n_pool)``
    the pool rows of the best hypothesis.
    """

    def plan(self, pairs: ScanPairs, params: AssociationParams, ids: NDArray[np.int64]) -> ScanPlan:
        """The scan's plan for the gated pairs of the pool rows."""

    def apply(self, plan: ScanPlan, alive: NDArray[np.bool_], n_new: int) -> None:
        """Keep the plan's rows that survived the lifecycle and the ``n_new`` tracks confirmed in
        the scan."""

    def best_rows(self, n_pool: int) -> NDArray[np.intp]:
        """The pool rows of the best hypothesis, in pool order."""
