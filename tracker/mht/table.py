"""Clusters in flat form (:class:`ClusterTable`): the hypotheses of many clusters as a few
arrays and lists, cluster after cluster, instead of one Python object per hypothesis. The mht
keeps its clusters so between scans (a handful of objects for the collector to trace, whatever
the number of hypotheses), reads them with array operations, and makes
:class:`~tracker.mht.hypotheses.Cluster` objects only when one is asked for."""

from __future__ import annotations

import functools
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import overload

import numpy as np
from numpy.typing import NDArray

from tracker.mht.hypotheses import Cluster, Hypothesis, Links
from tracker.mht.runs import ranges


@dataclass(frozen=True)
class ClusterTable(Sequence[Cluster]):
    """Clusters (a sequence of :class:`~tracker.mht.hypotheses.Cluster`, each made when asked
    for) in flat form.

    rows : the pool rows of every hypothesis (each's sorted), hypothesis after hypothesis.
    lengths : (H,) the number of rows of every hypothesis, cluster after cluster (each
        cluster's best first).
    n_hyp : (C,) the number of hypotheses of every cluster.
    scores : (H,) the log score of every hypothesis.
    paths : per hypothesis its last N ancestors' node ids (``path[-1]`` itself).
    links : per cluster its links (:class:`~tracker.mht.hypotheses.Cluster`); never changed in
        place.
    """

    rows: NDArray[np.intp]
    lengths: NDArray[np.intp]
    n_hyp: NDArray[np.intp]
    scores: NDArray[np.float64]
    paths: list[tuple[int, ...]]
    links: list[Links]

    @classmethod
    def empty(cls) -> ClusterTable:
        """No cluster."""
        none = np.zeros(0, np.intp)
        return cls(none, none, none, np.zeros(0), [], [])

    @classmethod
    def of(cls, clusters: Sequence[Cluster]) -> ClusterTable:
        """The flat form of ``clusters``."""
        if isinstance(clusters, ClusterTable):
            return clusters
        hyps = [h for c in clusters for h in c.hypotheses]
        return cls(
            np.concatenate([np.zeros(0, np.intp)] + [h.rows for h in hyps]).astype(np.intp),
            np.array([h.rows.size for h in hyps], np.intp),
            np.array([len(c.hypotheses) for c in clusters], np.intp),
            np.array([h.log_score for h in hyps], np.float64),
            [h.path for h in hyps],
            [c.links for c in clusters],
        )

    @classmethod
    def of_hypotheses(cls, hyps: list[list[Hypothesis]], links: list[Links]) -> ClusterTable:
        """The clusters of the hypotheses ``hyps`` (per cluster, best first) and ``links``."""
        return cls.of([Cluster(h, lk) for h, lk in zip(hyps, links, strict=True)])

    # -- offsets ----------------------------------------------------------------------------
    @functools.cached_property
    def h_first(self) -> NDArray[np.intp]:
        """(C + 1,) the first hypothesis of every cluster (and the number of hypotheses)."""
        return np.concatenate([[0], np.cumsum(self.n_hyp)]).astype(np.intp)

    @functools.cached_property
    def r_first(self) -> NDArray[np.intp]:
        """(H + 1,) the first row of every hypothesis in ``rows`` (and the number of rows)."""
        return np.concatenate([[0], np.cumsum(self.lengths)]).astype(np.intp)

    @property
    def best(self) -> NDArray[np.intp]:
        """(C,) the best hypothesis of every cluster."""
        return self.h_first[:-1]

    def best_rows(self) -> NDArray[np.intp]:
        """The rows of every cluster's best hypothesis, cluster after cluster."""
        best = self.best
        return self.rows[ranges(self.r_first[best], self.lengths[best])]

    def hyp_cluster(self) -> NDArray[np.intp]:
        """(H,) the cluster of every hypothesis."""
        return np.repeat(np.arange(len(self)), self.n_hyp)

    def hypotheses(self, c: int) -> list[Hypothesis]:
        """The hypotheses of cluster ``c`` (0 <= c < C), best first."""
        h0, h1 = int(self.h_first[c]), int(self.h_first[c + 1])
        r = self.r_first[h0 : h1 + 1].tolist()
        rows, scores, paths = self.rows, self.scores, self.paths
        return [
            Hypothesis(rows[r[i] : r[i + 1]], float(scores[h0 + i]), paths[h0 + i])
            for i in range(h1 - h0)
        ]

    # -- new tables -------------------------------------------------------------------------
    def take(self, clusters: NDArray[np.intp]) -> ClusterTable:
        """The table of the ``clusters`` (indices, in that order; repeats allowed)."""
        hyps = ranges(self.h_first[clusters], self.n_hyp[clusters])
        lengths = self.lengths[hyps]
        links = self.links
        return ClusterTable(
            self.rows[ranges(self.r_first[hyps], lengths)],
            lengths,
            self.n_hyp[clusters],
            self.scores[hyps],
            list(map(self.paths.__getitem__, hyps.tolist())),
            list(map(links.__getitem__, clusters.tolist())),
        )

    @classmethod
    def joined(cls, tables: list[ClusterTable]) -> ClusterTable:
        """The clusters of the ``tables``, one table after the other."""
        if len(tables) == 1:
            return tables[0]
        return cls(
            np.concatenate([t.rows for t in tables]).astype(np.intp, copy=False),
            np.concatenate([t.lengths for t in tables]).astype(np.intp, copy=False),
            np.concatenate([t.n_hyp for t in tables]).astype(np.intp, copy=False),
            np.concatenate([t.scores for t in tables]).astype(np.float64, copy=False),
            [p for t in tables for p in t.paths],
            [lk for t in tables for lk in t.links],
        )

    # -- the sequence of clusters -------------------------------------------------------------
    def __len__(self) -> int:
        return len(self.links)

    @overload
    def __getitem__(self, c: int) -> Cluster: ...

    @overload
    def __getitem__(self, c: slice) -> list[Cluster]: ...

    def __getitem__(self, c: int | slice) -> Cluster | list[Cluster]:
        """Cluster ``c`` (a list of them for a slice)."""
        if isinstance(c, slice):
            return [self[i] for i in range(len(self))[c]]
        if not -len(self) <= c < len(self):
            raise IndexError(c)
        c %= len(self)
        return Cluster(self.hypotheses(c), self.links[c])

    def __iter__(self) -> Iterator[Cluster]:
        return (self[c] for c in range(len(self)))


@dataclass(frozen=True)
class ClusterView(Sequence[Hypothesis]):
    """The hypotheses of cluster ``c`` of ``table``, best first, each made when asked for."""

    table: ClusterTable
    c: int

    def __len__(self) -> int:
        return int(self.table.n_hyp[self.c])

    @overload
    def __getitem__(self, i: int) -> Hypothesis: ...

    @overload
    def __getitem__(self, i: slice) -> list[Hypothesis]: ...

    def __getitem__(self, i: int | slice) -> Hypothesis | list[Hypothesis]:
        """Hypothesis ``i`` of the cluster (a list of them for a slice)."""
        if isinstance(i, slice):
            return self.table.hypotheses(self.c)[i]
        n = len(self)
        if not -n <= i < n:
            raise IndexError(i)
        h = int(self.table.h_first[self.c]) + i % n
        t = self.table
        r0, r1 = int(t.r_first[h]), int(t.r_first[h + 1])
        return Hypothesis(t.rows[r0:r1], float(t.scores[h]), t.paths[h])

    def __iter__(self) -> Iterator[Hypothesis]:
        return iter(self.table.hypotheses(self.c))
