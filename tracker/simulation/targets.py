"""The ``targets`` section: explicit targets, random groups and the truth's motion.

An item of ``targets`` is either an explicit target::

    - {id: 3, state: [x, y, vx, vy], birth_frame: 0, death_frame: 40, motion: {q: 0.05}}
    - {state: [x, y, z, vx, vy, vz], motion: {segments: [{straight: 30}, ...]}}   # 3-D

or a random group (targets drawn at simulation time from the group's own random stream)::

    - group:
        count: 30              # 30 targets born at birth_frame; or
        # birth_rate: 0.2      # Poisson births per frame in [birth_frame, last_birth_frame]
        birth_frame: 0
        survival: 0.98         # probability of surviving from one frame to the next
        box: {x: [-20, 20], y: [-20, 20], vx: [-40, 40], vy: [-40, 40]}   # + z, vz in 3-D
        motion: {V: {random: {variances: [0.001, 4]}}}

A target's state length says whether the scenario is 2-D (``[x, y, vx, vy]``) or 3-D
(``[x, y, z, vx, vy, vz]``, z up); a scenario is one or the other (:func:`scenario_axes`).

The truth's motion is constant velocity with white-noise acceleration, ``q`` (continuous,
spectral density per axis) or ``V`` (the acceleration covariance of the discrete model,
Q = G V G^T; a fixed V, or in 2-D a random rotated-diagonal V drawn per target), optionally
flown along ``segments`` (:class:`Segment`): straight legs, turns at a rate or a lateral
acceleration, climbs and descents, deterministic and in closed form, with the noise on top.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tracker.errors import did_you_mean, shown
from tracker.filters.state import CV_2D, CV_3D
from tracker.nodes import Node
from tracker.simulation.covariance import (
    FixedCovariance,
    RandomRotatedDiagonal,
    parse_covariance,
)
from tracker.yamlio import format_path

#: Upper bound on the expected number of targets of a random group (memory guard).
MAX_GROUP_TARGETS = 5_000_000
#: death_frame of a target that never dies.
NEVER = np.iinfo(np.int64).max
#: Standard gravity of a turn given in g [m/s^2]: omega = g * G0 / speed.
G0 = 9.81
#: The truth's state of a 3-D scenario, z up.
#: The truth's state by number of spatial axes (2-D, 3-D).
TRUTH_STATES = {2: CV_2D, 3: CV_3D}
BOX_KEYS = ("x", "y", "vx", "vy")
BOX_KEYS_3D = ("x", "y", "z", "vx", "vy", "vz")
MOTION_KEYS = ("model", "q", "V", "segments")
SEGMENT_KEYS = ("straight", "duration", "turn", "direction", "climb", "descend")


@dataclass(frozen=True, eq=False)
class AccelerationNoise:
    """White-noise acceleration of the truth, the same on every axis: ``q`` (continuous model,
    spectral density [m^2/s^3] per axis) or ``V`` (a x a acceleration covariance [m^2/s^4] of
    the discrete model, Q = G(dt) V G(dt)^T, a the number of spatial axes)."""

    q: float | None = None
    V: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        if self.V is not None:
            V = np.asarray(self.V, dtype=float)
            object.__setattr__(self, "V", 0.5 * (V + V.T))


@dataclass(frozen=True, eq=False)
class RandomMotion:
    """Constant velocity whose acceleration covariance V is drawn per target (2-D)."""

    V: RandomRotatedDiagonal


#: The truth's process noise: fixed, or drawn per target.
Noise = AccelerationNoise | RandomMotion


@dataclass(frozen=True)
class Segment:
    """One leg of a flight plan, ``duration`` seconds long.

    ``rate``: the turn rate [rad/s], positive counter-clockwise (left) seen from above; or
    ``g``: the lateral acceleration in units of :data:`G0`, signed like ``rate``
    (omega = g G0 / v, v the horizontal speed); neither: straight. ``climb``: the vertical
    speed added during the leg [m/s] (negative: a descent; 3-D only).
    """

    duration: float
    rate: float | None = None
    g: float | None = None
    climb: float = 0.0


@dataclass(frozen=True, eq=False)
class SegmentMotion:
    """The truth flies ``segments`` one after the other from its birth time (then straight on),
    with ``noise`` on top."""

    segments: tuple[Segment, ...]
    noise: Noise

    def ends(self) -> NDArray[np.float64]:
        """The end of every segment, in seconds after the target's birth."""
        return np.cumsum([s.duration for s in self.segments])


Motion = AccelerationNoise | RandomMotion | SegmentMotion


def motion_noise(motion: Motion) -> Noise:
    """The process noise of a motion (a segment motion's is the one on top)."""
    return motion.noise if isinstance(motion, SegmentMotion) else motion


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
    the next with probability ``survival``. Initial states are uniform in ``box (d, 2)``
    (rows in the truth's state order x, y, [z,] vx, vy, [vz]; columns min, max).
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


def _noise(node: Node, axes: int, required: bool) -> Noise:
    """``q`` or ``V`` of a motion mapping (exactly one; at most one when not ``required``)."""
    if node.has("q") and node.has("V"):
        raise node.error(
            f"give exactly one of 'q' (spectral density) or 'V' ({axes}x{axes} covariance)"
        )
    if not node.has("V"):
        if not node.has("q") and required:
            raise node.error(
                f"give exactly one of 'q' (spectral density) or 'V' ({axes}x{axes} covariance)"
            )
        return AccelerationNoise(q=node.child("q", 0.0).number(0.0))
    V = node.child("V")
    if isinstance(V.value, dict) and axes != 2:
        raise node.error("a random V is available in 2-D scenarios only; give a fixed V", "V")
    spec = parse_covariance(V, axes)
    if isinstance(spec, FixedCovariance):
        return AccelerationNoise(V=spec.matrix)
    return RandomMotion(spec)


def _positive(node: Node, key: str) -> float:
    return node.child(key).number(0.0, low_open=True)


def _segment(node: Node, axes: int) -> Segment:
    node.mapping(SEGMENT_KEYS)
    if node.has("straight"):
        for key in SEGMENT_KEYS[1:]:
            if node.has(key):
                raise node.error(
                    "'straight: T' is a whole segment; give 'duration' with 'turn' or 'climb'",
                    key,
                )
        return Segment(_positive(node, "straight"))
    if not node.has("duration"):
        raise node.error("missing required key 'duration' (seconds; or 'straight: T')")
    duration = _positive(node, "duration")
    rate = g = None
    if node.has("turn"):
        turn = node.child("turn").mapping(("rate", "g"))
        if turn.has("rate") == turn.has("g"):
            raise turn.error("give exactly one of 'rate' (rad/s) or 'g' (lateral acceleration)")
        direction = node.child("direction", None)
        if direction.value is None:
            sign = 1.0
        else:
            sign = 1.0 if direction.string(("left", "right")) == "left" else -1.0
        if turn.has("g"):
            g = sign * _positive(turn, "g")
        elif direction.value is None:
            rate = turn.child("rate").number()
        else:
            rate = sign * _positive(turn, "rate")
    elif node.has("direction"):
        raise node.error("'direction' goes with 'turn'", "direction")
    climb = 0.0
    if node.has("climb") and node.has("descend"):
        raise node.error("give one of 'climb' or 'descend', not both")
    for key, sign in (("climb", 1.0), ("descend", -1.0)):
        if node.has(key):
            if axes != 3:
                raise node.error(
                    f"'{key}' needs a 3-D scenario (states [x, y, z, vx, vy, vz])", key
                )
            c = node.child(key).mapping(("rate",))
            climb = sign * _positive(c, "rate")
    return Segment(duration, rate, g, climb)


def parse_motion(node: Node, axes: int = 2) -> Motion:
    """The truth's motion of a target or group in a scenario of ``axes`` spatial axes:
    ``{model: cv, q: ...}``, ``{model: cv, V: <covariance>}`` (V may be drawn at random per
    target in 2-D, ``V: {random: ...}``, see
    :func:`~tracker.simulation.covariance.parse_covariance`), or ``{segments: [...]}`` with an
    optional ``q`` or ``V`` on top (default none)."""
    node.mapping(MOTION_KEYS)
    if node.has("model"):
        model = node.child("model")
        name = model.string()
        if name != "cv":
            raise model.error(
                f"unknown value {shown(name)}{did_you_mean(name, ['cv'])} (known: cv; the "
                "truth turns and climbs along 'segments')"
            )
    if not node.has("segments"):
        return _noise(node, axes, required=True)
    seg_node = node.child("segments")
    items = seg_node.items()
    if not items:
        raise seg_node.error("needs at least one segment")
    segments = tuple(_segment(s, axes) for s in items)
    return SegmentMotion(segments, _noise(node, axes, required=False))


def _frame(node: Node, frames: int, what: str) -> int:
    k = node.integer(0)
    if k >= frames:
        raise node.error(f"{what} {k} is not a frame (frames are 0 to {frames - 1})")
    return k


def _item_axes(item: Node) -> tuple[int, Node] | None:
    """The number of spatial axes an item of ``targets`` states, and the node stating it
    (None when it says nothing readable: the item's own parse reports the mistake)."""
    if item.has("group"):
        g = item.child("group")
        if not g.has("box") or not isinstance(g.child("box").value, dict):
            return None
        box = g.child("box")
        return (3 if box.has("z") or box.has("vz") else 2), box
    if item.has("state") and isinstance(item.child("state").value, list):
        state = item.child("state")
        n = len(state.value)
        return (3 if n == 6 else 2), state
    return None


def _describe_axes(axes: int, node: Node) -> str:
    where = format_path(node.path)
    if node.path and node.path[-1] == "box":
        return f"{where} is {axes}-D"
    return f"{where} has {2 * axes} entries ({axes}-D)"


def scenario_axes(node: Node, region: Node) -> int:
    """2 or 3: the number of spatial axes of a scenario, stated by its first target (a state
    of 4 or 6 entries, a group box without or with z and vz), or without targets by the
    region (with or without z). Every target must agree: a ScenarioError names the first
    one that does not."""
    items = node.items() if node.value is not None else []
    first: tuple[int, Node] | None = None
    for item in items:
        got = _item_axes(item)
        if got is None:
            continue
        if first is None:
            first = got
            continue
        if got[0] != first[0]:
            raise got[1].error(
                f"a scenario is all 2-D or all 3-D: this target is {got[0]}-D but "
                f"{_describe_axes(*first)}"
            )
    if first is None:
        return 3 if region.has("z") else 2
    return first[0]


#: The keys of an explicit target (a list item of ``targets`` without ``group``).
EXPLICIT_KEYS = ("id", "state", "birth_frame", "death_frame", "motion")


def _explicit(t: Node, tid_default: int, frames: int, axes: int) -> TargetSpec:
    if isinstance(t.value, dict):  # a misspelt 'group' makes the item an explicit target
        for key in t.value:
            if key not in EXPLICIT_KEYS and did_you_mean(str(key), ["group"]):
                raise t.error(
                    f"unknown key {shown(key)}; did you mean 'group'? (a random group is"
                    " {group: {...}}; an explicit target has "
                    f"{', '.join(EXPLICIT_KEYS)})",
                    key,
                )
    t.mapping(EXPLICIT_KEYS)
    birth = _frame(t.child("birth_frame", 0), frames, "birth_frame")
    death_node = t.child("death_frame", None)
    death = None if death_node.value is None else death_node.integer(0)
    if death is not None and death <= birth:
        raise t.error(f"death_frame {death} must be after birth_frame {birth}", "death_frame")
    return TargetSpec(
        id=t.child("id", tid_default).integer(0, 2**62),
        state=t.child("state").array((2 * axes,)),
        birth_frame=birth,
        death_frame=death,
        motion=parse_motion(t.child("motion", {"q": 0.0}), axes),
    )


def _group(item: Node, index: int, frames: int, axes: int) -> GroupSpec:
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
    keys = BOX_KEYS_3D if axes == 3 else BOX_KEYS
    box = g.child("box").mapping(keys)
    ranges = np.array([box.child(k).interval(positive_width=False) for k in keys])
    return GroupSpec(
        index=index,
        count=count,
        birth_rate=rate,
        birth_frame=birth,
        last_birth_frame=last,
        survival=g.child("survival", 1.0).probability(),
        box=ranges,
        motion=parse_motion(g.child("motion", {"q": 0.0}), axes),
    )


def parse_targets(
    node: Node, frames: int, axes: int = 2
) -> tuple[tuple[TargetSpec, ...], tuple[GroupSpec, ...]]:
    """The explicit targets and the random groups of a ``targets`` list, in file order, for a
    scenario of ``axes`` spatial axes (:func:`scenario_axes`)."""
    targets: list[TargetSpec] = []
    groups: list[GroupSpec] = []
    for item in node.items():
        if item.has("group"):
            groups.append(_group(item, len(groups), frames, axes))
            continue
        t = _explicit(item, len(targets), frames, axes)
        if any(o.id == t.id for o in targets):
            raise item.error(f"duplicate target id {t.id}", "id")
        targets.append(t)
    return tuple(targets), tuple(groups)
