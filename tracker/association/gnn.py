"""Global nearest neighbour on the gated Mahalanobis distance (strategy ``gnn-maha``).

The cost matrix has one row per detection and N_T + N_D columns: the established tracks with
d2_Maha for gated pairs (forbidden otherwise), then one "unassigned" column per detection,
allowed only on its diagonal, whose cost is the cost of leaving that detection unassigned (by
default the gate threshold of its dimension). Its minimum over complete assignments is the GNN
solution, found per connected component of the gated pairs
(:func:`tracker.association.sparse_assignment.assign_by_component`, the same optimum without
the dense matrix): every gated pair is preferred to
no assignment, and a detection left unassigned starts a tentative track (the lifecycle removes
the false ones).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from tracker.association.distances import gate_threshold
from tracker.association.options import check_number
from tracker.association.pairs import ScanPairs
from tracker.association.sparse_assignment import assign_by_component
from tracker.association.strategy import NEW_TRACK, Assignment, AssociationParams
from tracker.lazy import linear_sum_assignment

#: Non-assignment cost when the gate is infinite (gate probability 1): the solver needs a finite
#: diagonal to keep the problem feasible; any pair with d2 above it stays unassigned.
UNGATED_NON_ASSIGNMENT_COST = 1e6


def solve_rectangular(cost: np.ndarray) -> tuple[np.ndarray, float]:
    """Minimum-cost complete assignment of the rows of ``cost`` (rows <= columns, +inf forbidden).

    Returns (column of each row, total cost).
    """
    if cost.shape[0] == 0:
        return np.zeros(0, dtype=np.intp), 0.0
    rows, cols = linear_sum_assignment(cost)
    out = np.empty(cost.shape[0], dtype=np.intp)
    out[rows] = cols
    return out, float(cost[rows, cols].sum())


@dataclass(frozen=True)
class GnnMahalanobis:
    """Mahalanobis gate + GNN/Munkres (docs/strategies.md, ``gnn-maha``).

    non_assignment_cost : the cost of leaving a detection unassigned, > 0 (default: the gate
        threshold of the detection's dimension, so that every gated pair is preferred).
    """

    name: ClassVar[str] = "gnn-maha"
    non_assignment_cost: float | None = None

    def __post_init__(self) -> None:
        check_number(self, "non_assignment_cost", low=0.0, low_open=True, optional=True)

    def make_hypotheses(self) -> None:
        """One hypothesis: the best assignment of every scan."""
        return None

    def assign(self, pairs: ScanPairs, params: AssociationParams, k: int = 1) -> list[Assignment]:
        """The best assignment of the gated pairs by summed d2_Maha (eq_maha_distance), as a
        list of one whatever ``k``: an unassigned detection costs the gate threshold of its
        dimension (or ``non_assignment_cost``) and is labelled a new track."""
        n_t, n_d = pairs.n_tracks, pairs.n_dets
        if self.non_assignment_cost is not None:
            miss = np.full(n_d, float(self.non_assignment_cost))
        else:
            miss = np.asarray(gate_threshold(params.gate_probability, pairs.det_dim), float)
            miss = np.where(np.isfinite(miss), miss, UNGATED_NON_ASSIGNMENT_COST)
        # the optimum per connected component of the gated pairs (no N_D x N_T matrix)
        det_track, total = assign_by_component(
            n_d, n_t, pairs.det, pairs.track, pairs.d2_maha, miss
        )
        det_track[det_track < 0] = NEW_TRACK
        return [Assignment(det_track, total)]
