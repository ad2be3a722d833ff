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

from tracker.arrays import take_rows
from tracker.mht.hypotheses import Cluster, Hypothesis, Links
from tracker.mht.runs import ranges


def path_array(paths: Sequence[tuple[int, ...]], width: int | None = None) -> NDArray[np.int64]:
    """The ``paths`` (node ids, each's last its own) right-aligned in ``width`` columns
    (default: the longest path's), -1 before a shorter path."""
    if width is None:
        width = max(map(len, paths), default=0)
    pad = (-1,) * width
    padded = [pad[len(p) :] + tuple(p) for p in paths]
    return np.array(padded, np.int64).reshape(len(paths), width)


def path_tuples(paths: NDArray[np.int64]) -> list[tuple[int, ...]]:
    """The paths of the rows of a path array (:func:`path_array`) as tuples."""
    absent = (paths < 0).sum(axis=1).tolist()
    return [tuple(p[a:]) for p, a in zip(paths.tolist(), absent, strict=True)]


def widened(paths: NDArray[np.int64], width: int) -> NDArray[np.int64]:
    """A path array in ``width`` columns (at least its own): -1 columns added on the left."""
    extra = width - paths.shape[1]
    if extra <= 0:
        return paths
    return np.concatenate([np.full((paths.shape[0], extra), -1, np.int64), paths], axis=1)


def joined_paths(parts: Sequence[NDArray[np.int64]]) -> NDArray[np.int64]:
    """The rows of the path arrays ``parts``, one after the other, in the widest's columns."""
    width = max((p.shape[1] for p in parts), default=0)
    return np.concatenate([np.zeros((0, width), np.int64)] + [widened(p, width) for p in parts])


def ancestors(paths: NDArray[np.int64], n_scan: int) -> NDArray[np.int64]:
    """Per path of a path array the node N = ``n_scan`` scans back (``path[-N]``; -1 when the
    path is shorter or N = 0), as :func:`tracker.mht.hypotheses.ancestor` gives it."""
    width = paths.shape[1]
    if n_scan == 0 or width < n_scan:
        return np.full(paths.shape[0], -1, np.int64)
    return paths[:, width - n_scan]


def child_paths(
    parents: NDArray[np.int64], nodes: NDArray[np.intp], n_scan: int
) -> NDArray[np.int64]:
    """The paths of children whose parents' paths are the rows ``parents`` and whose own
    nodes are ``nodes``: the parent's path and the node, its last N = ``n_scan`` (none for
    N = 0), in N columns."""
    if n_scan == 0:
        return np.zeros((nodes.size, 0), np.int64)
    wide = widened(parents, n_scan - 1)
    keep = wide[:, wide.shape[1] - (n_scan - 1) :]
    return np.concatenate([keep, np.asarray(nodes, np.int64)[:, None]], axis=1)


@dataclass(frozen=True)
class ClusterTable(Sequence[Cluster]):
    """Clusters (a sequence of :class:`~tracker.mht.hypotheses.Cluster`, each made when asked
    for) in flat form.

    rows : the pool rows of every hypothesis (each's sorted), hypothesis after hypothesis.
    lengths : (H,) the number of rows of every hypothesis, cluster after cluster (each
        cluster's best first).
    n_hyp : (C,) the number of hypotheses of every cluster.
    scores : (H,) the log score of every hypothesis.
    paths : (H, W) per hypothesis the node ids of its last ancestors (its path, at most W),
        right-aligned: the last column is the hypothesis itself, -1 before a shorter path
        (:func:`path_array`).
    links : per cluster its links (:class:`~tracker.mht.hypotheses.Cluster`); never changed in
        place.
    """

    rows: NDArray[np.intp]
    lengths: NDArray[np.intp]
    n_hyp: NDArray[np.intp]
    scores: NDArray[np.float64]
    paths: NDArray[np.int64]
    links: list[Links]

    @classmethod
    def empty(cls) -> ClusterTable:
        """No cluster."""
        none = np.zeros(0, np.intp)
        return cls(none, none, none, np.zeros(0), np.zeros((0, 0), np.int64), [])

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
            path_array([h.path for h in hyps]),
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
        rows, scores, paths = self.rows, self.scores, path_tuples(self.paths[h0:h1])
        return [
            Hypothesis(rows[r[i] : r[i + 1]], float(scores[h0 + i]), paths[i])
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
            take_rows(self.paths, hyps),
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
            joined_paths([t.paths for t in tables]),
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
        return Hypothesis(t.rows[r0:r1], float(t.scores[h]), path_tuples(t.paths[h : h + 1])[0])

    def __iter__(self) -> Iterator[Hypothesis]:
        return iter(self.table.hypotheses(self.c))
