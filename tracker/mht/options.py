"""The options of the ``mht`` strategy: its pruning parameters (docs/strategies.md, "mht")."""

from __future__ import annotations

import math
from dataclasses import dataclass

from tracker.association.options import check_bool, check_int, check_number


@dataclass(frozen=True)
class MhtOptions:
    """Pruning parameters of the MHT.

    max_hypotheses : K, the most hypotheses a cluster keeps after a scan.
    children : most children one parent spawns per scan (default: K).
    n_scan : N of N-scan pruning: associations more than N scans old are fixed to the best
        hypothesis's (0: every scan is decided at once, a single hypothesis).
    ratio : a hypothesis is dropped when its probability is below ``ratio`` times the best's
        (0 keeps all).
    log_det, dim_term : include ln|S| and n ln 2pi in the hit entries (default True, the
        paper's distance; False is an ablation, as for ``gnn-assoll``).
    max_cluster : the most detections of one cluster's scan whose children are ranked (the k
        best per hypothesis); a larger one gives each hypothesis only its best child, the
        optimal assignment from a sparse solver
        (:func:`tracker.association.sparse_assignment.sparse_best_assignment`), and warns
        (:class:`~tracker.errors.ClusterSizeWarning`), so that memory and work stay bounded.
    """

    max_hypotheses: int = 10
    children: int | None = None
    n_scan: int = 3
    ratio: float = 1e-4
    log_det: bool = True
    dim_term: bool = True
    max_cluster: int = 100

    def __post_init__(self) -> None:
        check_int(self, "max_hypotheses", 1)
        check_int(self, "children", 1, optional=True)
        check_int(self, "n_scan", 0)
        check_number(self, "ratio", 0.0, 1.0, high_open=True)
        check_bool(self, "log_det")
        check_bool(self, "dim_term")
        check_int(self, "max_cluster", 1)

    @property
    def children_per_parent(self) -> int:
        """The most children one hypothesis may have (``children``, default K)."""
        return self.max_hypotheses if self.children is None else self.children

    @property
    def log_ratio(self) -> float:
        """ln of ``ratio`` (the pruning threshold relative to the best hypothesis), -inf for 0."""
        return math.log(self.ratio) if self.ratio > 0 else -math.inf
