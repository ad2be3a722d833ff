"""A cluster's hypotheses: :class:`Hypothesis` (pool rows, log score, recent ancestors) and
:class:`Cluster` (ranked hypotheses and the links that hold its targets together)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray


class Hypothesis(NamedTuple):
    """One hypothesis of a cluster: its pool rows (sorted), its log score (the sum over scans of
    ln P of its association events), and the node ids of its last N ancestors (``path[-1]`` is
    itself) for N-scan pruning. The mht keeps its hypotheses in flat form
    (:class:`tracker.mht.table.ClusterTable`) and makes these when one is asked for."""

    rows: NDArray[np.intp]
    log_score: float
    path: tuple[int, ...]


def ancestor(path: tuple[int, ...], n_scan: int) -> int:
    """The node N scans back of a hypothesis whose ancestors are ``path`` (-1: none, when
    N = 0 or the path is shorter)."""
    return path[-n_scan] if n_scan and len(path) >= n_scan else -1


Links = dict[tuple[int, int], int]


@dataclass(slots=True)
class Cluster:
    """Ranked hypotheses (best first) over one set of targets.

    ``links`` maps a pair of track ids (smaller first) to the last scan in which some
    hypothesis's tracks of both gated one detection: what holds the cluster together.
    """

    hypotheses: list[Hypothesis]
    links: Links = field(default_factory=dict)

    @property
    def rows(self) -> NDArray[np.intp]:
        """Every pool row that some hypothesis holds."""
        return np.unique(np.concatenate([h.rows for h in self.hypotheses]))


def scan_links(
    old: Sequence[Links], pair_ids: NDArray[np.int64], pair_dets: NDArray[np.intp], scan: int
) -> Links:
    """The links of merged clusters (``old``, theirs), with those of ``scan``: the ids whose
    tracks gate one detection (``pair_ids``, ``pair_dets``: the component's pairs)."""
    out: Links = {}
    for links in old:
        out.update(links)
    ids = pair_ids.tolist()
    if len(set(ids)) > 1:
        by_det: dict[int, set[int]] = {}
        for d, i in zip(pair_dets.tolist(), ids, strict=True):
            by_det.setdefault(d, set()).add(i)
        for held in by_det.values():
            srt = sorted(held)
            for a, b in zip(srt, srt[1:], strict=False):
                out[(a, b)] = scan
    return out


def scan_link_keys(
    group: NDArray[np.intp], pair_ids: NDArray[np.int64], pair_dets: NDArray[np.intp], n_groups: int
) -> tuple[list[tuple[int, int]], list[int]]:
    """The keys that :func:`scan_links` adds for each of ``n_groups`` groups of pairs at once:
    ``group`` the group of every pair (non-decreasing: the pairs in order of their group, each
    group's in its order), ``pair_ids`` and ``pair_dets`` theirs. Returns ``(keys, starts)``,
    group g's keys ``keys[starts[g]:starts[g + 1]]`` in scan_links's order: its detections in
    the order they first occur, each one's distinct ids sorted, the neighbours linked."""
    n = pair_ids.size
    if n == 0:
        return [], [0] * (n_groups + 1)
    # (group, detection, position) as one key (unique): each run of a (group, detection)
    gd = group.astype(np.int64) * (int(pair_dets.max()) + 1) + pair_dets
    order = np.argsort(gd * n + np.arange(n))
    sorted_gd = gd[order]
    head = np.r_[True, sorted_gd[1:] != sorted_gd[:-1]]
    first = np.empty(n, np.int64)  # per pair, where the pairs of its (group, detection) start
    first[order] = order[head][np.cumsum(head) - 1]
    # by first (which orders the groups too: they are in order), then id; equal keys are
    # equal in both, so their order does not matter
    ids = pair_ids.astype(np.int64)
    low = int(ids.min())
    o2 = np.argsort(first * (int(ids.max()) - low + 1) + (ids - low))
    f2, i2 = first[o2], pair_ids[o2]
    link = (f2[1:] == f2[:-1]) & (i2[1:] != i2[:-1])
    a, b = i2[:-1][link], i2[1:][link]
    starts = np.searchsorted(group[o2][1:][link], np.arange(n_groups + 1))
    return list(zip(a.tolist(), b.tolist(), strict=True)), starts.tolist()


def links_with(old: Sequence[Links], keys: Sequence[tuple[int, int]], scan: int) -> Links:
    """:func:`scan_links` from the keys it adds (:func:`scan_link_keys`): the links of the
    clusters ``old`` with every key at ``scan``."""
    out: Links = {}
    for links in old:
        out.update(links)
    for key in keys:
        out[key] = scan
    return out
