"""The scan's graph between the clusters and the detections: a cluster and a detection are
joined when a track of some hypothesis of the cluster gates the detection. Its connected
components say which clusters a detection joins (clusters that share a detection merge) and
which clusters have no detection in any gate (every track missed)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from tracker.association.graph import component_labels
from tracker.association.pairs import ScanPairs
from tracker.mht.runs import sorted_unique
from tracker.mht.table import ClusterTable


class Grouped(NamedTuple):
    """Items grouped by a label: the items in order of their label (stable) and where the run
    of each label starts (``starts[g]`` to ``starts[g + 1]``)."""

    order: NDArray[np.intp]
    starts: NDArray[np.intp]

    @classmethod
    def by(cls, labels: NDArray[np.intp], n_groups: int) -> Grouped:
        """The items ``0 ... labels.size - 1`` grouped by ``labels`` (each below ``n_groups``)."""
        order = np.argsort(labels, kind="stable")
        return cls(order, np.searchsorted(labels[order], np.arange(n_groups + 1)))

    def of(self, g: int) -> NDArray[np.intp]:
        """The items of label ``g``, in increasing order."""
        return self.order[self.starts[g] : self.starts[g + 1]]


@dataclass(frozen=True)
class ScanGraph:
    """The components of the graph whose nodes are the clusters (``0 ... n_clusters - 1``),
    then the detections: ``comp`` per node; per component its number of detections
    (``dets_in``), and its cluster and its detection where it has one only (``comp_cluster``,
    ``comp_det``; -1 where it has none or several)."""

    n_clusters: int
    comp: NDArray[np.intp]
    dets_in: NDArray[np.intp]
    comp_cluster: NDArray[np.intp]
    comp_det: NDArray[np.intp]

    @property
    def cluster_comp(self) -> NDArray[np.intp]:
        """The component of every cluster."""
        return self.comp[: self.n_clusters]

    @property
    def det_comp(self) -> NDArray[np.intp]:
        """The component of every detection."""
        return self.comp[self.n_clusters :]

    @property
    def with_dets(self) -> NDArray[np.intp]:
        """The components with a detection in some gate, in order."""
        cl_comp = self.cluster_comp
        return sorted_unique(cl_comp[self.dets_in[cl_comp] > 0])

    @property
    def quiet(self) -> NDArray[np.intp]:
        """The clusters with no detection in any gate, in order."""
        return np.flatnonzero(self.dets_in[self.cluster_comp] == 0)

    def members(self) -> Grouped:
        """The nodes of every component (clusters ``< n_clusters``, then detections)."""
        return Grouped.by(self.comp, self.dets_in.size)


def scan_graph(clusters: ClusterTable, pairs: ScanPairs) -> ScanGraph:
    """The scan's graph of ``clusters`` and detections from the gated ``pairs`` of the pool
    rows (every row belongs to one cluster)."""
    n_c, n_d = len(clusters), pairs.n_dets
    row_cluster = np.full(pairs.n_tracks, -1, np.intp)
    row_cluster[clusters.rows] = np.repeat(clusters.hyp_cluster(), clusters.lengths)
    comp = component_labels(n_c + n_d, row_cluster[pairs.track], n_c + pairs.det)
    n_comp = int(comp.max()) + 1
    cl_comp, det_comp = comp[:n_c], comp[n_c:]
    dets_in = np.bincount(det_comp, minlength=n_comp)
    comp_cluster = np.full(n_comp, -1, np.intp)
    comp_cluster[cl_comp] = np.arange(n_c)
    comp_cluster[np.bincount(cl_comp, minlength=n_comp) > 1] = -1
    comp_det = np.full(n_comp, -1, np.intp)
    comp_det[det_comp] = np.arange(n_d)
    comp_det[dets_in > 1] = -1
    return ScanGraph(n_c, comp, dets_in, comp_cluster, comp_det)
