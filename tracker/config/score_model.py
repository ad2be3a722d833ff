"""A score model in a configuration file (``tracker.score_model``, and ``detections.score_model``
of a ``tracker track`` configuration): how a detection's confidence enters the likelihood
(:mod:`tracker.lifecycle.confidence`, docs/realdata.md)::

    score_model: {logistic: {slope: 0.63, intercept: -2.5}}       # l(s) = slope s + intercept
    score_model: {binned: {centres: [0, 2, 4, 6], values: [-3, -1, 1, 2.5]}}

``null`` (or no key) is no model. Every mistake is a ScenarioError with file:line and key.
"""

from __future__ import annotations

import numpy as np

from tracker.lifecycle.confidence import BinnedScore, LogisticScore, ScoreModel
from tracker.nodes import Node


def parse_score_model(node: Node) -> ScoreModel | None:
    """The score model of a ``score_model`` node (None for null)."""
    if node.value is None:
        return None
    node.mapping(("logistic", "binned"))
    if node.has("logistic") == node.has("binned"):
        raise node.error("give one of 'logistic' and 'binned'")
    if node.has("logistic"):
        lg = node.child("logistic").mapping(("slope", "intercept"))
        return LogisticScore(lg.child("slope").number(), lg.child("intercept").number())
    bn = node.child("binned").mapping(("centres", "values"))
    centres = bn.child("centres").array((None,))
    values = bn.child("values").array((centres.size,))
    if centres.size < 2 or not np.all(np.diff(centres) > 0):
        raise bn.error("needs at least two increasing centres", "centres")
    return BinnedScore(tuple(centres.tolist()), tuple(values.tolist()))
