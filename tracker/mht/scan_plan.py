"""The plan of an mht scan (:class:`~tracker.association.plan.ScanPlan`) from the kept children
of every slot (a component with a detection in some gate, or a cluster with none): the new
pool, one row per distinct (old pool row, detection) among the children, the children as
hypotheses over it (the new clusters), and the labels of the best children."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tracker.arrays import take_rows
from tracker.association.plan import ScanPlan
from tracker.association.strategy import FALSE_TRACK
from tracker.mht.children import ScanInput
from tracker.mht.hypotheses import Links
from tracker.mht.runs import ranges, sorted_unique
from tracker.mht.table import ClusterTable, joined_paths


@dataclass(frozen=True)
class KeptChildren:
    """Kept children, best first per slot.

    rows, dets : the old pool rows of every child (its parent's, in order) and the detection
        each takes (-1: missed), concatenated; lengths the rows per child.
    scores, paths : per child (paths: a path array, :func:`tracker.mht.table.path_array`).
    first, count : per slot, its first child and how many.
    """

    rows: NDArray[np.intp]
    dets: NDArray[np.intp]
    lengths: NDArray[np.intp]
    scores: list[float]
    paths: NDArray[np.int64]
    first: NDArray[np.intp]
    count: NDArray[np.intp]


def plan_clusters(
    new_rows: NDArray[np.intp], kept: KeptChildren, links: list[Links]
) -> ClusterTable:
    """The clusters of the slots' kept children (``new_rows``: their rows over the new pool,
    as ``kept.rows``), one per slot."""
    n = kept.count
    order = ranges(kept.first, n)
    lengths = kept.lengths[order]
    idx = ranges((np.cumsum(kept.lengths) - kept.lengths)[order], lengths)
    return ClusterTable(
        new_rows[idx],
        lengths,
        n,
        np.array(kept.scores, np.float64)[order],
        take_rows(kept.paths, order),
        links,
    )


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
        joined_paths([batch.paths, other.paths]),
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
    keys = sorted_unique(child_keys)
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
    clusters = plan_clusters(new_rows, kept, links)  # type: ignore[arg-type]
    return ScanPlan(src, det.astype(np.intp), det_label, clusters, best, s.ids[src])
