"""The tracker's IMM model set in a scenario file (docs/scenarios.md, "IMM motion"):

    motion:
      imm:
        models:                               # r motion models of tracker.motion's form
          - {model: cv, q: 0.5}
          - {model: ct, q: 0.5, q_omega: 1.0e-4}
        transition: [[0.95, 0.05], [0.05, 0.95]]   # p_ij = P(mode j | mode i), or:
        # sojourn: [30, 10]                   # mean time in each mode [s] (.inf: never left)
        # jumps: [[0, 1], [1, 0]]             # where a left mode goes (with sojourn)
        initial: [0.9, 0.1]                   # a new track's mode probabilities (default 1/r)
        fill: {omega: [0, 1.0e-4]}            # prior (mean, variance) of an entry a model lacks

becomes a :class:`~tracker.filters.imm.ImmModels`. Every mistake is a
:class:`~tracker.errors.ScenarioError` at file:line naming the key
(``tracker.motion.imm.transition``, ``tracker.motion.imm.models[1].q``, ...).
"""

from __future__ import annotations

import math
from typing import Any

from tracker.errors import InputError
from tracker.filters.imm import ImmModels
from tracker.filters.state import StateLayout
from tracker.nodes import Node

#: The keys of ``tracker.motion.imm``.
IMM_KEYS = ("models", "transition", "sojourn", "jumps", "initial", "fill")


def _matrix(node: Node, r: int) -> Any:
    """An r x r matrix of numbers (its values checked by ImmModels)."""
    return node.array((r, r)).tolist()


def _sojourn(node: Node, r: int) -> list[float]:
    """r mean sojourn times [s], each > 0 or .inf."""
    items = node.items()
    if len(items) != r:
        raise node.error(f"expected {r} times (one a model), got {len(items)}")
    out = []
    for item in items:
        v = item.value
        if isinstance(v, bool) or not isinstance(v, int | float) or math.isnan(v) or v <= 0:
            raise item.error(f"expected a time > 0 s (.inf: never left), got {v!r}")
        out.append(float(v))
    return out


def _fill(node: Node) -> dict[str, tuple[float, float]]:
    """``{entry: [mean, variance]}``."""
    if not isinstance(node.value, dict):
        raise node.error("expected a mapping entry -> [mean, variance], e.g. {omega: [0, 1e-4]}")
    out = {}
    for key in node.mapping_keys():
        prior = node.child(key).array((2,))
        if prior[1] < 0.0:
            raise node.child(key).error(f"the variance must be >= 0, got {prior[1]:g}")
        out[str(key)] = (float(prior[0]), float(prior[1]))
    return out


def parse_imm(node: Node, truth_state: StateLayout, parse_model: Any) -> ImmModels:
    """The model set of ``tracker.motion.imm`` (module docstring); ``parse_model(node,
    truth_state)`` parses one model of ``models`` (tracker.motion's form)."""
    node.mapping(IMM_KEYS)
    models_node = node.child("models")
    items = models_node.items()
    if not items:
        raise models_node.error("needs at least one motion model")
    motions = [parse_model(item, truth_state) for item in items]
    r = len(motions)
    if node.has("transition") == node.has("sojourn"):
        raise node.error(
            "give exactly one of 'transition' (an r x r matrix) or 'sojourn' (r mean times [s])"
        )
    kw: dict[str, Any] = {}
    if node.has("transition"):
        kw["transition"] = _matrix(node.child("transition"), r)
    else:
        kw["sojourn"] = _sojourn(node.child("sojourn"), r)
    if node.has("jumps"):
        kw["jumps"] = _matrix(node.child("jumps"), r)
    if node.has("initial"):
        kw["initial"] = node.child("initial").array((r,)).tolist()
    if node.has("fill"):
        kw["fill"] = _fill(node.child("fill"))
    try:
        return ImmModels(motions, **kw)
    except InputError as exc:
        where = str(exc.where)
        if where.startswith("motions"):
            where = "models" + where[len("motions") :]
        key = where if where in IMM_KEYS else None
        if key is None and where.startswith("models["):
            j = int(where[len("models[") : where.index("]")])
            raise models_node.error(exc.detail, j) from None
        if key == "state":  # the common state is the union of the models' states
            key = "models"
        raise node.error(exc.detail, key) from None
