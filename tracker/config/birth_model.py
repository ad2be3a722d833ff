"""A birth model in a configuration file (``tracker.birth_model``): a new target's state prior,
which gives each detection its own new-target density (:mod:`tracker.lifecycle.birth`,
docs/lifecycle.md)::

    birth_model: {velocity_mixture: {velocity_volume: 900, weights: [0.25], stds: [0.1]}}
    birth_model: {velocity_mixture: {velocity_volume: 900, weights: [0.2, 0.3], stds: [0.1, 2.0],
                                     means: [[0, 0], [4, -3]]}}

``null`` (or no key) is no model. Every mistake is a ScenarioError with file:line and key.
"""

from __future__ import annotations

from tracker.errors import InputError
from tracker.lifecycle.birth import BirthModel, VelocityMixtureBirth
from tracker.nodes import Node


def parse_birth_model(node: Node) -> BirthModel | None:
    """The birth model of a ``birth_model`` node (None for null)."""
    if node.value is None:
        return None
    node.mapping(("velocity_mixture",))
    if not node.has("velocity_mixture"):
        raise node.error("give 'velocity_mixture'")
    vm = node.child("velocity_mixture").mapping(("velocity_volume", "weights", "stds", "means"))
    volume = vm.child("velocity_volume").number(0.0, low_open=True)
    weights = vm.child("weights").array((None,))
    stds = vm.child("stds").array((weights.size,))
    means = vm.child("means").array((weights.size, None)) if vm.has("means") else None
    try:
        return VelocityMixtureBirth(
            volume,
            tuple(weights.tolist()),
            tuple(stds.tolist()),
            None if means is None else tuple(tuple(m) for m in means.tolist()),
        )
    except InputError as exc:
        raise vm.error(exc.detail, exc.where) from None
