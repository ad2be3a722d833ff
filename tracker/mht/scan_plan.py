"""The plan of an mht scan (:class:`~tracker.association.plan.ScanPlan`) from the kept children
of every slot (a component with a detection in some gate, or a cluster with none): the new
pool, one row per distinct (old pool row, detection) among the children, the children as
hypotheses over it (the new clusters), and the labels of the best children."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import overload

import numpy as np
from numpy.typing import NDArray

from tracker.association.plan import ScanPlan
from tracker.association.strategy import FALSE_TRACK
from tracker.mht.children import ScanInput
from tracker.mht.hypotheses import Cluster, Hypothesis, Links
from tracker.mht.runs import ranges


@dataclass(frozen=True)
class KeptChildren:
    """Kept children, best first per slot.

    rows, dets : the old pool rows of every child (its parent's, in order) and the detection
        each takes (-1: missed), concatenated; lengths the rows per child.
    scores, paths : per child. first, count : per slot, its first child and how many.
    """

    rows: NDArray[np.intp]
    dets: NDArray[np.intp]
    lengths: NDArray[np.intp]
    scores: list[float]
    paths: list[tuple[int, ...]]
    first: NDArray[np.intp]
    count: NDArray[np.intp]


@dataclass(frozen=True)
class PlanClusters(Sequence[Cluster]):
    """The plan's clusters (one per slot) in flat form: their hypotheses cluster after
    cluster (``n_hyp`` per cluster), per hypothesis its number of rows, log score and path,
    the rows of all of them concatenated (``rows``, over the new pool), and per cluster its
    links. A sequence of :class:`~tracker.mht.hypotheses.Cluster`, each made when asked for
    (:func:`tracker.mht.split.settle` reads the flat form)."""

    rows: NDArray[np.intp]
    lengths: NDArray[np.intp]
    n_hyp: NDArray[np.intp]
    scores: list[float]
    paths: list[tuple[int, ...]]
    links: list[Links]

    @classmethod
    def of_children(
        cls, new_rows: NDArray[np.intp], kept: KeptChildren, links: list[Links]
    ) -> PlanClusters:
        """The clusters of the slots' kept children (``new_rows``: their rows over the new
        pool, as ``kept.rows``)."""
        n = kept.count
        order = ranges(kept.first, n)
        lengths = kept.lengths[order]
        idx = ranges((np.cumsum(kept.lengths) - kept.lengths)[order], lengths)
        scores, paths = kept.scores, kept.paths
        at = order.tolist()
        return cls(
            new_rows[idx],
            lengths,
            n,
            list(map(scores.__getitem__, at)),
            list(map(paths.__getitem__, at)),
            links,
        )

    @classmethod
    def of(cls, clusters: Sequence[Cluster]) -> PlanClusters:
        """The flat form of ``clusters``."""
        hyps = [h for c in clusters for h in c.hypotheses]
        return cls(
            np.concatenate([np.zeros(0, np.intp)] + [h.rows for h in hyps]).astype(np.intp),
            np.array([h.rows.size for h in hyps], np.intp),
            np.array([len(c.hypotheses) for c in clusters], np.intp),
            [h.log_score for h in hyps],
            [h.path for h in hyps],
            [c.links for c in clusters],
        )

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
        h0 = int(self.n_hyp[:c].sum())
        r0 = int(self.lengths[:h0].sum())
        hyps = []
        for i in range(h0, h0 + int(self.n_hyp[c])):
            n = int(self.lengths[i])
            hyps.append(Hypothesis(self.rows[r0 : r0 + n], self.scores[i], self.paths[i]))
            r0 += n
        return Cluster(hyps, self.links[c])

    def __iter__(self) -> Iterator[Cluster]:
        return (self[c] for c in range(len(self)))


def _all_children(
    batch: KeptChildren,
    batch_slot: NDArray[np.intp],
    other: KeptChildren,
    other_slot: NDArray[np.intp],
    n_slots: int,
) -> KeptChildren:
    """The children of every slot: the batch's (of the slots ``batch_slot``), then the others'
    (of the slots ``other_slot``) after them."""
    first = np.zeros(n_slots, np.intp)
    count = np.zeros(n_slots, np.intp)
    first[batch_slot], count[batch_slot] = batch.first, batch.count
    first[other_slot], count[other_slot] = other.first + len(batch.scores), other.count
    return KeptChildren(
        np.concatenate([batch.rows, other.rows]).astype(np.intp, copy=False),
        np.concatenate([batch.dets, other.dets]).astype(np.intp, copy=False),
        np.concatenate([batch.lengths, other.lengths]).astype(np.intp, copy=False),
        batch.scores + other.scores,
        batch.paths + other.paths,
        first,
        count,
    )


def scan_plan(
    batch: KeptChildren,
    batch_slot: NDArray[np.intp],
    other: KeptChildren,
    other_slot: NDArray[np.intp],
    links: list[Links | None],
    s: ScanInput,
) -> ScanPlan:
    """The plan of the scan: every slot's kept children (the batch's of the slots
    ``batch_slot``, then the others' of ``other_slot``) over the new pool, one row per
    distinct (pool row, detection), and the best child's labels; ``links`` are the slots' new
    clusters' links."""
    n_slots = len(links)
    kept = _all_children(batch, batch_slot, other, other_slot, n_slots)
    base = s.pairs.n_dets + 1
    child_keys = kept.rows * base + kept.dets + 1
    keys = np.unique(child_keys)
    src, det = keys // base, keys % base - 1
    new_rows = np.searchsorted(keys, child_keys)  # sorted per child, as its old rows are
    # the best child of every slot
    best_child = np.zeros(len(kept.scores), bool)
    best_child[kept.first] = True
    best_rows = new_rows[np.repeat(best_child, kept.lengths)]
    best = np.zeros(len(keys), bool)
    best[best_rows] = True
    hit_rows = best_rows[det[best_rows] >= 0]
    det_label = np.full(s.pairs.n_dets, FALSE_TRACK, np.intp)
    det_label[det[hit_rows]] = hit_rows
    src = src.astype(np.intp)
    clusters = PlanClusters.of_children(new_rows, kept, links)  # type: ignore[arg-type]
    return ScanPlan(src, det.astype(np.intp), det_label, clusters, best, s.ids[src])
