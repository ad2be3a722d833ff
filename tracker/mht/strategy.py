"""The ``mht`` strategy: its single-scan ranking and its hypothesis management.

``Tracker(strategy="mht", strategy_options={...})`` (or ``tracker: {strategy: mht, options:
{...}}`` in a scenario file, or ``--strategy mht``) builds an :class:`MhtStrategy`; its
``make_hypotheses`` gives the Tracker the per-cluster hypotheses of
:class:`~tracker.mht.clusters.ClusterHypotheses` for its confirmed tracks.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from tracker.association.assoll import GnnAssoLL
from tracker.association.pairs import ScanPairs
from tracker.association.strategy import Assignment, AssociationParams
from tracker.mht.clusters import ClusterHypotheses
from tracker.mht.options import MhtOptions


@dataclass(frozen=True)
class MhtStrategy(MhtOptions):
    """Hypothesis-oriented MHT on the truncated association-LL matrix (Reid; Cox & Hingorani).

    Its fields are the options of :class:`~tracker.mht.options.MhtOptions`. ``assign`` ranks
    the k best distinct hypotheses of one scan (Murty on the truncated matrix, as
    ``gnn-assoll``; the Tracker uses it for the tentative tracks); ``make_hypotheses`` gives the
    per-cluster hypothesis management of the confirmed tracks.
    """

    name: ClassVar[str] = "mht"

    @property
    def options(self) -> MhtOptions:
        """The strategy's options (the strategy is its options)."""
        return self

    def assign(self, pairs: ScanPairs, params: AssociationParams, k: int = 1) -> list[Assignment]:
        """The k best hypotheses of a scan by gnn-assoll with the same ln|S| and n ln 2pi terms
        (the Tracker uses it for the tentative tracks)."""
        return GnnAssoLL(log_det=self.log_det, dim_term=self.dim_term).assign(pairs, params, k)

    def make_hypotheses(self) -> ClusterHypotheses | None:
        """Per-cluster hypotheses for K > 1; None (the Tracker's single hypothesis) for K = 1."""
        if self.max_hypotheses == 1:
            return None
        return ClusterHypotheses(self, self.log_det, self.dim_term)
