"""The ``targets`` section: explicit targets, random groups and their motion models.

An item of ``targets`` is either an explicit target::

    - {id: 3, state: [x, y, vx, vy], birth_frame: 0, death_frame: 40, motion: {q: 0.05}}

or a random group (targets drawn at simulation time from the group's own random stream)::

    - group:
        count: 30              # 30 targets born at birth_frame; or
        # birth_rate: 0.2      # Poisson births per frame in [birth_frame, last_birth_frame]
        birth_frame: 0
        survival: 0.98         # probability of surviving from one frame to the next
        box: {x: [-20, 20], y: [-20, 20], vx: [-40, 40], vy: [-40, 40]}
        motion: {V: {random: {variances: [0.001, 4]}}}

A motion model is constant velocity (the paper's appendix) with either ``q`` (continuous
white-noise acceleration, spectral density per axis) or ``V`` (2x2 acceleration covariance of the
discrete model, Q = G V G^T): a fixed V, or a random rotated-diagonal V drawn per target.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tracker.config.tracker_section import parse_fixed_motion
from tracker.filters.motion import ConstantVelocity
from tracker.nodes import Node
from tracker.simulation.covariance import (
    FixedCovariance,
    RandomRotatedDiagonal,
    parse_covariance,
)

#: Upper bound on the expected number of targets of a random group (memory guard).
MAX_GROUP_TARGETS = 5_000_000
#: death_frame of a target that never dies.
NEVER = np.iinfo(np.int64).max
BOX_KEYS = ("x", "y", "vx", "vy")


@dataclass(frozen=True, eq=False)
class RandomMotion:
    """Constant velocity whose acceleration covariance V is drawn per target."""

    V: RandomRotatedDiagonal


Motion = ConstantVelocity | RandomMotion


@dataclass(frozen=True)
class TargetSpec:
    """An explicit target: initial state at its birth frame, alive in [birth, death)."""

    id: int
    state: NDArray[np.float64]
    birth_frame: int
    death_frame: int | None
    motion: Motion


@dataclass(frozen=True, eq=False)
class GroupSpec:
    """A random group: how many targets are born when, where, and how long they live.

    ``count`` targets are born at ``birth_frame``, or (``birth_rate``) a Poisson number with
    that mean at every frame of [birth_frame, last_birth_frame]. Each lives from one frame to
    the next with probability ``survival``. Initial states are uniform in ``box (4, 2)``
    (rows x, y, vx, vy; columns min, max).
    """

    index: int
    count: int | None
    birth_rate: float | None
    birth_frame: int
    last_birth_frame: int
    survival: float
    box: NDArray[np.float64]
    motion: Motion

    def expected_births(self) -> float:
        """The expected number of targets the group creates."""
        if self.count is not None:
            return float(self.count)
        assert self.birth_rate is not None
        return self.birth_rate * (self.last_birth_frame - self.birth_frame + 1)


def parse_motion(node: Node) -> Motion:
    """``{model: cv, q: ...}`` or ``{model: cv, V: <covariance>}``, where V may be drawn at
    random per target (``V: {random: ...}``, see
    :func:`~tracker.simulation.covariance.parse_covariance`)."""
    V = node.child("V", None)
    if not isinstance(V.value, dict):
        return parse_fixed_motion(node)
    node.mapping(("model", "q", "V"))
    if node.has("model"):
        node.child("model").string(["cv"])
    if node.has("q"):
        raise node.error("give exactly one of 'q' (spectral density) or 'V' (2x2 covariance)")
    spec = parse_covariance(V, 2)
    if isinstance(spec, FixedCovariance):  # not reached: a mapping is a random covariance
        return ConstantVelocity(V=spec.matrix)
    return RandomMotion(spec)


def _frame(node: Node, frames: int, what: str) -> int:
    k = node.integer(0)
    if k >= frames:
        raise node.error(f"{what} {k} is not a frame (frames are 0 to {frames - 1})")
    return k


def _explicit(t: Node, tid_default: int, frames: int) -> TargetSpec:
    t.mapping(("id", "state", "birth_frame", "death_frame", "motion"))
    birth = _frame(t.child("birth_frame", 0), frames, "birth_frame")
    death_node = t.child("death_frame", None)
    death = None if death_node.value is None else death_node.integer(0)
    if death is not None and death <= birth:
        raise t.error(f"death_frame {death} must be after birth_frame {birth}", "death_frame")
    return TargetSpec(
        id=t.child("id", tid_default).integer(0, 2**62),
        state=t.child("state").array((4,)),
        birth_frame=birth,
        death_frame=death,
        motion=parse_motion(t.child("motion", {"q": 0.0})),
    )


def _group(item: Node, index: int, frames: int) -> GroupSpec:
    item.mapping(("group",))
    g = item.child("group").mapping(
        ("count", "birth_rate", "birth_frame", "last_birth_frame", "survival", "box", "motion")
    )
    if g.has("count") == g.has("birth_rate"):
        raise g.error("give exactly one of 'count' (all born at birth_frame) or 'birth_rate'")
    birth = _frame(g.child("birth_frame", 0), frames, "birth_frame")
    count = rate = None
    last = birth
    if g.has("count"):
        count = g.child("count").integer(0, MAX_GROUP_TARGETS)
        if g.has("last_birth_frame"):
            raise g.error(
                "only a group with a birth_rate has a last_birth_frame", "last_birth_frame"
            )
    else:
        rate = g.child("birth_rate").number(0.0)
        last = _frame(g.child("last_birth_frame", frames - 1), frames, "last_birth_frame")
        if last < birth:
            raise g.error(
                f"last_birth_frame {last} is before birth_frame {birth}", "last_birth_frame"
            )
        if rate * (last - birth + 1) > MAX_GROUP_TARGETS:
            raise g.error(
                f"expects {rate * (last - birth + 1):.3g} births, more than {MAX_GROUP_TARGETS}",
                "birth_rate",
            )
    box = g.child("box").mapping(BOX_KEYS)
    ranges = np.array([box.child(k).interval(positive_width=False) for k in BOX_KEYS])
    return GroupSpec(
        index=index,
        count=count,
        birth_rate=rate,
        birth_frame=birth,
        last_birth_frame=last,
        survival=g.child("survival", 1.0).probability(),
        box=ranges,
        motion=parse_motion(g.child("motion", {"q": 0.0})),
    )


def parse_targets(node: Node, frames: int) -> tuple[tuple[TargetSpec, ...], tuple[GroupSpec, ...]]:
    """The explicit targets and the random groups of a ``targets`` list, in file order."""
    targets: list[TargetSpec] = []
    groups: list[GroupSpec] = []
    for item in node.items():
        if item.has("group"):
            groups.append(_group(item, len(groups), frames))
            continue
        t = _explicit(item, len(targets), frames)
        if any(o.id == t.id for o in targets):
            raise item.error(f"duplicate target id {t.id}", "id")
        targets.append(t)
    return tuple(targets), tuple(groups)
