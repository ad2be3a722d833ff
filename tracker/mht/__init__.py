"""Hypothesis-oriented multiple hypothesis tracking (strategy ``mht``).

* :mod:`tracker.mht.options` -- the options of ``mht`` (K, children, N-scan, ratio).
* :mod:`tracker.mht.strategy` -- the ``mht`` strategy object.
* :mod:`tracker.mht.children` -- one hypothesis's children: independent clusters of the gating
  graph, the k best of each cluster, and the lazy best-first merge of their products.
* :mod:`tracker.mht.clusters` -- :class:`~tracker.mht.clusters.ClusterHypotheses`, the
  confirmed tracks' hypotheses per cluster (merge, split, pruning), which
  :class:`tracker.core.Tracker` runs for ``mht`` with K > 1.

docs/strategies.md describes the method.
"""
