"""The ``jpda`` strategy: joint probabilistic data association on the paper's joint association
probability (docs/strategies.md, "jpda").

Every confirmed track is updated with all detections in its gate at once, each weighted by the
marginal probability that it is the track's (:func:`tracker.association.jpda.jpda_marginals`,
eq_joint_association_probability normalised over the cluster's joint hypotheses, the false- and
new-track alternatives included), and by the probability that the track was missed: the state
is the moments of that mixture (PDA, :func:`tracker.filters.pda.mixture_moments`). The rest of
the scan is as for every strategy (docs/architecture.md, "One scan"):

* the *best* joint hypothesis (``gnn-assoll``'s assignment) says which tracks were hit for the
  track logic (M-of-N hits, the score's likelihood) and which detection each used in
  ``Tracker.last_decision``;
* a detection that the best hypothesis leaves unassigned starts or updates a tentative track
  only if its probability of belonging to no confirmed track is at least ``none_threshold``
  (the same no-duplicate rule as the other strategies: confirmed tracks first, then the birth
  gate).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from tracker.association.assoll import GnnAssoLL, neg2_log, pair_costs
from tracker.association.jpda import (
    EXACT_MAX,
    EXACT_MAX_LIMIT,
    K_BEST,
    MAX_CLUSTER,
    JpdaMarginals,
    jpda_marginals_from_pairs,
)
from tracker.association.options import check_int, check_number
from tracker.association.pairs import ScanPairs
from tracker.association.plan import ScanPlan, SoftUpdate
from tracker.association.sparse_assignment import star_optimum
from tracker.association.strategy import (
    FALSE_TRACK,
    NEW_TRACK,
    Assignment,
    AssociationParams,
    track_detection,
)
from tracker.errors import OptionError


@dataclass(frozen=True)
class JpdaStrategy:
    """JPDA with exact marginals up to a cluster width and k-best marginals beyond.

    exact_max : clusters of width W <= exact_max (the number of column slots of the exact
        method, at most min(tracks, detections)) get exact marginals, O(R 2^W W); wider ones
        the marginals of their ``k`` best hypotheses, renormalised.
    k : the number of hypotheses of a cluster wider than ``exact_max``.
    none_threshold : a detection that the best hypothesis leaves unassigned is left to the
        tentative tracks and births when P(no confirmed track) >= none_threshold.
    max_cluster : a cluster wider than ``exact_max`` with more detections than this takes the
        marginals of its best hypothesis alone, with a ClusterSizeWarning (bounded memory on a
        dense scan).
    """

    name: ClassVar[str] = "jpda"
    exact_max: int = EXACT_MAX
    k: int = K_BEST
    none_threshold: float = 0.5
    max_cluster: int = MAX_CLUSTER

    def __post_init__(self) -> None:
        check_int(self, "exact_max", 0)
        if self.exact_max > EXACT_MAX_LIMIT:
            raise OptionError(
                f"exact_max must be at most {EXACT_MAX_LIMIT} (2^exact_max states per row), "
                f"got {self.exact_max}",
                "exact_max",
            )
        check_int(self, "k", 1)
        check_number(self, "none_threshold", 0.0, 1.0, low_open=True)
        check_int(self, "max_cluster", 1)

    def assign(self, pairs: ScanPairs, params: AssociationParams, k: int = 1) -> list[Assignment]:
        """The k best hypotheses of a scan (``gnn-assoll``; the Tracker uses it for the
        tentative tracks)."""
        return GnnAssoLL().assign(pairs, params, k)

    def make_hypotheses(self) -> JpdaHypotheses:
        """The hypothesis management of the Tracker's confirmed tracks under JPDA
        (:class:`JpdaHypotheses`)."""
        return JpdaHypotheses(self)


@dataclass(frozen=True)
class JpdaHypotheses:
    """The confirmed tracks under JPDA: one pool, every row updated softly each scan."""

    strategy: JpdaStrategy

    def plan(self, pairs: ScanPairs, params: AssociationParams, ids: NDArray[np.int64]) -> ScanPlan:
        """The scan's plan: the best hypothesis for the track logic, and the marginals (``pair``,
        ``miss``) of every confirmed track's alternatives for its soft update; detections left
        unassigned are claimed when P(no confirmed track) < ``none_threshold``."""
        s = self.strategy
        m = jpda_marginals_from_pairs(
            pairs, params, exact_max=s.exact_max, k=s.k, max_cluster=s.max_cluster
        )
        labels = star_best_labels(pairs, params, m)
        if labels is None:  # GnnAssoLL raises when nothing is possible
            labels = GnnAssoLL().assign(pairs, params, k=1)[0].det_track
        m.check_possible()
        n = pairs.n_tracks
        claimed = (labels < 0) & (m.none < s.none_threshold)
        return ScanPlan(
            src=np.arange(n, dtype=np.intp),
            det=track_detection(labels, n),
            det_label=labels,
            clusters=[],
            best=np.ones(n, bool),
            ids=ids,
            claimed=claimed,
            soft=SoftUpdate(pairs, m.pair, m.miss),
        )

    def apply(self, plan: ScanPlan, alive: NDArray[np.bool_], n_new: int) -> None:
        """Nothing to keep: the pool is the one (soft) state of every track."""

    def best_rows(self, n_pool: int) -> NDArray[np.intp]:
        """Every pool row: under JPDA each track has one (soft) state."""
        return np.arange(n_pool, dtype=np.intp)


def star_best_labels(
    pairs: ScanPairs, params: AssociationParams, m: JpdaMarginals
) -> NDArray[np.intp] | None:
    """The labels of ``gnn-assoll``'s best hypothesis (:class:`GnnAssoLL`) when every cluster of
    the marginals ``m`` is a star or has no pair (width <= 1), else None (also for P_D = 1 or
    beta_FD = beta_NT = 0, where GnnAssoLL explains what is impossible, and with detection
    scores or a birth model, whose per-detection densities GnnAssoLL handles).

    A star's hypotheses are "no pair" and one per edge, so its best is the edge of least
    truncated-matrix cost d2_AssoLL - (-2 ln(1 - P_D)) (the first on a tie) if that is below an
    unassigned detection's cost min(-2 ln beta_FD, -2 ln beta_NT), else no pair; an unassigned
    detection is labelled false or new as GnnAssoLL labels it.
    """
    if (
        (m.width.size and int(m.width.max()) > 1)
        or pairs.log_false is not None
        or pairs.log_new is not None
    ):
        return None  # (per-detection densities: GnnAssoLL's own path)
    miss = neg2_log(1.0 - params.p_d)
    false, new = neg2_log(params.beta_fd), neg2_log(params.beta_nt)
    either = min(false, new)
    if not (math.isfinite(miss) and math.isfinite(either)):
        return None
    labels = np.full(pairs.n_dets, FALSE_TRACK if false <= new else NEW_TRACK, np.intp)
    if pairs.size == 0:
        return labels
    # gnn-assoll's gains: its pair costs against an unassigned detection's
    gain = (pair_costs(pairs, params.p_d) - miss) - either
    win = star_optimum(m.track_cluster[pairs.track], gain, m.log_norm.size)
    labels[pairs.det[win]] = pairs.track[win]
    return labels
