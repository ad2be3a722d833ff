"""The kept children of the components outside the batch (more than one detection), from the
enumeration of many components at once (:mod:`tracker.mht.listing`) and from the sources that
hand out one component's children at a time (:mod:`tracker.mht.sources`), as
:class:`~tracker.mht.scan_plan.KeptChildren` with their path nodes.

The components' parents are merged first, one component after the other, and their merges take
path nodes from a counter; in the order the components are listed a component's merges come
before its kept children, so each component's merge nodes are moved up by the number of
children kept before it (:func:`numbered`), and every node is the one that handling the
components one at a time gives.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tracker.mht.runs import ranges
from tracker.mht.scan_plan import KeptChildren
from tracker.mht.table import child_paths, joined_paths


@dataclass(frozen=True)
class ComponentChildren:
    """Kept children, component after component (each's in the order kept): per child its
    component (``comp``), its parent's path (``paths``), log score and number of rows (its
    parent's); the rows of all of them and the detection of each (-1: missed),
    concatenated."""

    comp: NDArray[np.intp]
    paths: NDArray[np.int64]
    scores: NDArray[np.float64]
    lengths: NDArray[np.intp]
    rows: NDArray[np.intp]
    dets: NDArray[np.intp]

    @classmethod
    def none(cls) -> ComponentChildren:
        """No children."""
        empty = np.zeros(0, np.intp)
        return cls(empty, np.zeros((0, 0), np.int64), np.zeros(0), empty, empty, empty)

    @classmethod
    def joined(cls, parts: list[ComponentChildren]) -> ComponentChildren:
        """The children of ``parts`` (each over its own components) in component order
        (stable: a component's children keep their order)."""
        comp = np.concatenate([p.comp for p in parts])
        lengths = np.concatenate([p.lengths for p in parts])
        order = np.argsort(comp, kind="stable")
        n = lengths[order]
        idx = ranges((np.cumsum(lengths) - lengths)[order], n)
        return cls(
            comp[order],
            joined_paths([p.paths for p in parts])[order],
            np.concatenate([p.scores for p in parts])[order],
            n,
            np.concatenate([p.rows for p in parts])[idx],
            np.concatenate([p.dets for p in parts])[idx],
        )


def numbered(
    ch: ComponentChildren, merge_first: list[int], n_scan: int
) -> tuple[KeptChildren, int]:
    """The children as :class:`KeptChildren` over the components (slot ``i``: component ``i``)
    with their paths, and the next free node. ``merge_first[i]`` is the first node that the
    merges of component ``i`` took when every component was merged before any child was
    numbered (``merge_first[-1]``: the counter after the last); component ``i``'s merge nodes
    and children are numbered as if each component's children were numbered right after its
    merges."""
    n_comps = len(merge_first) - 1
    count = np.bincount(ch.comp, minlength=n_comps)
    first = np.cumsum(count) - count
    # child c of component i: node merge_first[i + 1] + c (its merges', then c children)
    node = np.asarray(merge_first[1:], np.intp)[ch.comp] + np.arange(ch.comp.size)
    paths = child_paths(ch.paths, node, n_scan)
    if n_scan:
        _move_merge_nodes(paths, ch.comp, first, merge_first)
    kept = KeptChildren(
        ch.rows, ch.dets, ch.lengths, ch.scores.tolist(), paths, first, count.astype(np.intp)
    )
    return kept, merge_first[-1] + int(ch.comp.size)


def _move_merge_nodes(
    paths: NDArray[np.int64],
    comp: NDArray[np.intp],
    first: NDArray[np.intp],
    merge_first: list[int],
) -> None:
    """Move up, in the children's ``paths`` (in place; ``comp``: each child's component, whose
    first child is ``first[comp]``), the merge nodes of every component (``merge_first[i]`` to
    ``merge_first[i + 1]``) by the number of children kept before it, ``first[i]``; a path's
    last node is the child's own."""
    bounds = np.asarray(merge_first, np.int64)
    low, high = bounds[:-1][comp, None], bounds[1:][comp, None]
    old = paths[:, :-1]
    moved = (old >= low) & (old < high)
    old += np.where(moved, first[comp, None].astype(np.int64), 0)
