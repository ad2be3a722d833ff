"""Hypothesis-oriented multiple hypothesis tracking (strategy ``mht``).

* :mod:`tracker.mht.options` -- the options of ``mht`` (K, children, N-scan, ratio).
* :mod:`tracker.mht.strategy` -- the ``mht`` strategy object.
* :mod:`tracker.mht.hypotheses` -- a cluster's hypotheses and links.
* :mod:`tracker.mht.table` -- clusters in flat form (rows, offsets, log scores, paths as one
  int array, links), as the mht keeps them between scans.
* :mod:`tracker.mht.children` -- one hypothesis's children: independent clusters of the gating
  graph, the k best of each cluster, and the lazy best-first merge of their products.
* :mod:`tracker.mht.scan_graph` -- the scan's graph of clusters and detections, its components.
* :mod:`tracker.mht.merge` -- clusters that share a detection merge: the K best products.
* :mod:`tracker.mht.merge_arrays` -- the scan's merges together, with array operations.
* :mod:`tracker.mht.sources` -- a component's children, best first, by kind of component
  (enumerated, each parent's best above ``max_cluster``, lazily ranked).
* :mod:`tracker.mht.pruning` -- K / children / ratio / N-scan pruning of a cluster's children.
* :mod:`tracker.mht.batch` -- the children of a scan's components of at most one detection, in
  one batch.
* :mod:`tracker.mht.scan_plan` -- the plan of the scan from every component's kept children.
* :mod:`tracker.mht.split` -- the clusters after the lifecycle: merged and split.
* :mod:`tracker.mht.settle_arrays` -- the clusters of several targets settled with array
  operations.
* :mod:`tracker.mht.clusters` -- :class:`~tracker.mht.clusters.ClusterHypotheses`, the
  confirmed tracks' hypotheses per cluster, which :class:`tracker.core.Tracker` runs for
  ``mht`` with K > 1.

docs/strategies.md describes the method.
"""
