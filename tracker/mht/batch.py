"""The children of a scan's components of at most one detection in one batch of array
operations (nearly every component of a sparse scan): a parent's tracks are all missed (and the
detection, if any, unexplained: false), or the detection hits one of the parent's tracks in its
gate (the others missed). Pruned as :class:`tracker.mht.pruning.Pruning` prunes every
component's children."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tracker.arrays import take_rows
from tracker.mht.children import ScanInput
from tracker.mht.hypotheses import Links, links_with, scan_link_keys
from tracker.mht.options import MhtOptions
from tracker.mht.pruning import kept_in_order
from tracker.mht.runs import ranges, sorted_unique
from tracker.mht.scan_plan import KeptChildren
from tracker.mht.table import ClusterTable, ancestors, child_paths


@dataclass(frozen=True)
class SimpleSlots:
    """The components of the batch: per slot the hypotheses of its (merged) clusters, best
    first (``parents``: one cluster per slot), its clusters' links (``links``) and its
    detection (``det``, -1: none)."""

    parents: ClusterTable
    links: list[tuple[Links, ...]]
    det: NDArray[np.intp]


@dataclass(frozen=True)
class _Parents:
    """The batch's hypotheses (parents) flattened, in slot order: per parent its path, log
    score, number of rows, first row in ``rows``, slot and node N scans back."""

    paths: NDArray[np.int64]
    score: NDArray[np.float64]
    length: NDArray[np.intp]
    rows: NDArray[np.intp]
    start: NDArray[np.intp]
    slot: NDArray[np.intp]
    anc: NDArray[np.int64]


def _parents(table: ClusterTable, n_scan: int) -> _Parents:
    """The hypotheses of the slots (``table``: one cluster per slot) flattened
    (:class:`_Parents`); ``n_scan`` is N."""
    return _Parents(
        table.paths,
        table.scores,
        table.lengths,
        table.rows,
        table.r_first[:-1],
        table.hyp_cluster(),
        ancestors(table.paths, n_scan),
    )


def _children(
    par: _Parents, has_det: NDArray[np.bool_], row_pair: NDArray[np.intp], s: ScanInput
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64]]:
    """Every possible child, best first per slot (ties in the order the children are listed:
    parent, miss, pairs): its parent, its pair (-1: every track missed) and its log score. A
    parent's tracks are all missed (and the detection false), or the detection hits one of the
    parent's tracks in its gate (the others missed)."""
    half_miss = 0.5 * s.costs.miss
    with np.errstate(invalid="ignore"):
        misses = np.where(par.length > 0, half_miss * par.length, 0.0)
        false = np.where(has_det[par.slot], 0.5 * s.costs.false, 0.0)
    miss_score = (par.score - misses) - false
    e_h = np.repeat(np.arange(len(par.score)), par.length)
    e_pair = row_pair[par.rows]
    got = e_pair >= 0
    e_h, e_pair = e_h[got], e_pair[got]
    e_len = par.length[e_h] - 1
    with np.errstate(invalid="ignore"):
        e_misses = np.where(e_len > 0, half_miss * e_len, 0.0)
    hit_score = (par.score[e_h] - e_misses) - 0.5 * s.hit[e_pair]
    c_h = np.concatenate([np.arange(len(par.score)), e_h])
    c_pair = np.concatenate([np.full(len(par.score), -1, np.intp), e_pair])
    c_score = np.concatenate([miss_score, hit_score])
    possible = np.flatnonzero(c_score > -math.inf)  # impossible children (P_D 1, beta 0)
    c_h, c_pair, c_score = c_h[possible], c_pair[possible], c_score[possible]
    order = np.lexsort((c_pair, c_h, -c_score, par.slot[c_h]))
    return c_h[order], c_pair[order], c_score[order]


def _kept(
    c_h: NDArray[np.intp], c_score: NDArray[np.float64], par: _Parents, options: MhtOptions
) -> NDArray[np.intp]:
    """The children that :class:`Pruning` keeps, slot by slot
    (:func:`~tracker.mht.pruning.kept_in_order`)."""
    return kept_in_order(par.slot[c_h], c_h, c_score, par.anc[c_h], options)


def _batch_links(
    slots: SimpleSlots, pair_slot: NDArray[np.intp], s: ScanInput, scan: int
) -> list[Links]:
    """The slots' links: their clusters', with those of ``scan`` where a detection gates several
    targets (``pair_slot``: the slot of every pair's detection, -1: none)."""
    m = slots.det.size
    mine = np.flatnonzero(pair_slot >= 0)
    several = np.zeros(m, bool)
    if mine.size:
        pair_ids, slot_of = s.ids[s.pairs.track[mine]], pair_slot[mine]
        last_id = np.full(m, -1, np.int64)
        last_id[slot_of] = pair_ids
        several[slot_of[pair_ids != last_id[slot_of]]] = True
    # the pairs of every slot, in pair order
    by_slot = mine[np.argsort(pair_slot[mine], kind="stable")]
    # links are never changed in place: a slot keeps its cluster's own unless its detection
    # gates several targets or joins several clusters
    links = [old[0] for old in slots.links]
    n_old = np.fromiter(map(len, slots.links), np.intp, m)
    redo = (slots.det >= 0) & (several | (n_old > 1))
    # the keys that the detections of those slots add, for all of them at once
    sel = by_slot[redo[pair_slot[by_slot]]]
    keys, k_start = scan_link_keys(pair_slot[sel], s.ids[s.pairs.track[sel]], s.pairs.det[sel], m)
    for j in np.flatnonzero(redo).tolist():
        links[j] = links_with(slots.links[j], keys[k_start[j] : k_start[j + 1]], scan)
    return links


def simple_children(
    slots: SimpleSlots, s: ScanInput, options: MhtOptions, next_node: int, scan: int
) -> tuple[KeptChildren, list[Links]] | None:
    """The kept children of the ``slots`` (their path nodes numbered from ``next_node``, one
    per child) and the slots' links. None when one of them has no possible child."""
    m = slots.det.size
    n = options.n_scan
    none = np.zeros(0, np.intp)
    if m == 0:
        return KeptChildren(none, none, none, [], np.zeros((0, 0), np.int64), none, none), []
    par = _parents(slots.parents, n)
    # the pair of each row with its component's detection (one at most: one detection)
    det_slot = np.full(s.pairs.n_dets, -1, np.intp)
    has_det = slots.det >= 0
    det_slot[slots.det[has_det]] = np.flatnonzero(has_det)
    pair_slot = det_slot[s.pairs.det]
    mine = np.flatnonzero(pair_slot >= 0)
    row_pair = np.full(s.pairs.n_tracks, -1, np.intp)
    row_pair[s.pairs.track[mine]] = mine
    c_h, c_pair, c_score = _children(par, has_det, row_pair, s)
    if sorted_unique(par.slot[c_h]).size < m:
        return None
    keep = _kept(c_h, c_score, par, options)
    k_h, k_pair, k_score = c_h[keep], c_pair[keep], c_score[keep]
    # the kept children's rows (their parents') and the detection of each (-1: missed)
    lengths = par.length[k_h]
    c_rows = par.rows[ranges(par.start[k_h], lengths)]
    hit_row = np.full(n_kept := k_h.size, -1, np.intp)
    hit_det = np.full(n_kept, -1, np.intp)
    hits = np.flatnonzero(k_pair >= 0)
    hit_row[hits], hit_det[hits] = s.pairs.track[k_pair[hits]], s.pairs.det[k_pair[hits]]
    c_dets = np.where(c_rows == np.repeat(hit_row, lengths), np.repeat(hit_det, lengths), -1)
    paths = child_paths(take_rows(par.paths, k_h), np.arange(next_node, next_node + n_kept), n)
    k_slot = par.slot[k_h]
    kept = KeptChildren(
        c_rows,
        c_dets.astype(np.intp),
        lengths,
        k_score.tolist(),
        paths,
        np.searchsorted(k_slot, np.arange(m)),
        np.bincount(k_slot, minlength=m),
    )
    return kept, _batch_links(slots, pair_slot, s, scan)
