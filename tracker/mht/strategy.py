"""The ``mht`` strategy: its options, its single-scan ranking and its hypothesis management.

``Tracker(strategy="mht", strategy_options={...})`` (or ``tracker: {strategy: mht, options:
{...}}`` in a scenario file, or ``--strategy mht``) builds an :class:`MhtStrategy`; its
``make_hypotheses`` gives the Tracker the per-cluster hypotheses of
:class:`~tracker.mht.clusters.ClusterHypotheses` for its confirmed tracks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from tracker.association.assoll import GnnAssoLL
from tracker.association.pairs import ScanPairs
from tracker.association.strategy import Assignment, AssociationParams, register_strategy
from tracker.errors import InputError

if TYPE_CHECKING:
    from tracker.mht.clusters import ClusterHypotheses


@dataclass(frozen=True)
class MhtOptions:
    """Pruning parameters of the MHT.

    max_hypotheses : K, the most global hypotheses kept after a scan.
    children : most children one parent spawns per scan (default: K).
    n_scan : N of N-scan pruning: associations more than N scans old are fixed to the best
        hypothesis's (0: every scan is decided at once, a single hypothesis).
    ratio : a hypothesis is dropped when its probability is below ``ratio`` times the best's
        (0 keeps all).
    log_det, dim_term : include ln|S| and n ln 2pi in the hit entries (default True, the
        paper's distance; False is an ablation, as for ``gnn-assoll``).
    """

    max_hypotheses: int = 10
    children: int | None = None
    n_scan: int = 3
    ratio: float = 1e-4
    log_det: bool = True
    dim_term: bool = True

    def __post_init__(self) -> None:
        where = "tracker.options"

        def integer(key: str, low: int) -> None:
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, int) or v < low:
                raise InputError(f"{key} must be an integer >= {low}, got {v!r}", f"{where}.{key}")

        integer("max_hypotheses", 1)
        integer("n_scan", 0)
        if self.children is not None:
            integer("children", 1)
        r = self.ratio
        if isinstance(r, bool) or not isinstance(r, int | float) or not 0.0 <= r < 1.0:
            raise InputError(f"ratio must be a number in [0, 1), got {r!r}", f"{where}.ratio")
        for key in ("log_det", "dim_term"):
            if not isinstance(getattr(self, key), bool):
                raise InputError(
                    f"{key} must be true or false, got {getattr(self, key)!r}", f"{where}.{key}"
                )

    @property
    def children_per_parent(self) -> int:
        return self.max_hypotheses if self.children is None else self.children

    @property
    def log_ratio(self) -> float:
        return math.log(self.ratio) if self.ratio > 0 else -math.inf


class MhtStrategy:
    """Hypothesis-oriented MHT on the truncated association-LL matrix (Reid; Cox & Hingorani).

    ``assign`` ranks the k best distinct hypotheses of one scan (Murty on the truncated matrix,
    as ``gnn-assoll``; the Tracker uses it for the tentative tracks); ``make_hypotheses`` gives
    the per-cluster hypothesis management of the confirmed tracks.
    """

    name = "mht"

    def __init__(
        self,
        max_hypotheses: int = 10,
        children: int | None = None,
        n_scan: int = 3,
        ratio: float = 1e-4,
        log_det: bool = True,
        dim_term: bool = True,
    ) -> None:
        self.options = MhtOptions(max_hypotheses, children, n_scan, ratio, log_det, dim_term)

    def assign(self, pairs: ScanPairs, params: AssociationParams, k: int = 1) -> list[Assignment]:
        o = self.options
        return GnnAssoLL(log_det=o.log_det, dim_term=o.dim_term).assign(pairs, params, k)

    def make_hypotheses(self) -> ClusterHypotheses | None:
        """Per-cluster hypotheses for K > 1; None (the Tracker's single hypothesis) for K = 1."""
        from tracker.mht.clusters import ClusterHypotheses

        o = self.options
        if o.max_hypotheses == 1:
            return None
        return ClusterHypotheses(o, o.log_det, o.dim_term)


register_strategy("mht", MhtStrategy)
