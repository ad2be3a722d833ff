"""The state of a track: the names and order of its entries, and which of them are where the
target is in space.

A motion model declares its state (:attr:`MotionModel.state
<tracker.filters.motion.MotionModel>`); everything else asks the layout instead of assuming an
order: measurement models build H from the position entries, initiation sets the position
and velocity entries, the gate and the metrics read the positions, and recordings store the
names so that a replay rebuilds the layout.

Entries are named by convention, SI units:

* ``"x"``, ``"y"``, ``"z"``: position along that axis [m] (z is up, the altitude);
* ``"vx"``, ``"vy"``, ``"vz"``: velocity [m/s];
* ``"ax"``, ``"ay"``, ``"az"``: acceleration [m/s^2];
* ``"omega"``: turn rate [rad/s] (counter-clockwise in the x-y plane);
* any other name: an entry of another kind (``"other"``).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

from tracker.errors import InputError, did_you_mean

#: The spatial axes, in the order in which positions are reported.
AXES = ("x", "y", "z")

#: Units of each kind of entry (for printing and file headers).
UNITS = {
    "position": "m",
    "velocity": "m/s",
    "acceleration": "m/s^2",
    "turn-rate": "rad/s",
    "other": "",
}


def entry_kind(name: str) -> str:
    """The kind of a state entry from its name: ``"position"``, ``"velocity"``,
    ``"acceleration"``, ``"turn-rate"`` or ``"other"`` (module docstring)."""
    if name in AXES:
        return "position"
    if len(name) == 2 and name[1] in AXES:
        if name[0] == "v":
            return "velocity"
        if name[0] == "a":
            return "acceleration"
    if name == "omega":
        return "turn-rate"
    return "other"


@dataclass(frozen=True)
class StateLayout:
    """The ordered entries of a state vector, by name (module docstring for the names).

    ``StateLayout(("x", "y", "vx", "vy"))`` is the paper's constant-velocity state
    (:data:`CV_2D`, eq_state_vector).
    """

    names: tuple[str, ...]
    _index: dict[str, int] = field(init=False, repr=False, compare=False, hash=False)
    _axes: tuple[str, ...] = field(init=False, repr=False, compare=False, hash=False)
    _position: tuple[int, ...] = field(init=False, repr=False, compare=False, hash=False)

    def __post_init__(self) -> None:
        names = self.names
        if isinstance(names, str) or not isinstance(names, Iterable):
            raise InputError(f"must be a sequence of entry names, got {names!r}", "state")
        names = tuple(names)
        if not names or not all(isinstance(n, str) and n for n in names):
            raise InputError(f"must be non-empty entry names, got {names!r}", "state")
        if len(set(names)) != len(names):
            twice = sorted({n for n in names if names.count(n) > 1})
            raise InputError(f"entry names must differ, {', '.join(twice)} repeated", "state")
        object.__setattr__(self, "names", names)
        index = {n: i for i, n in enumerate(names)}
        object.__setattr__(self, "_index", index)
        # the axes and the position entries, asked for in every scan: found once
        axes = tuple(a for a in AXES if a in index)
        object.__setattr__(self, "_axes", axes)
        object.__setattr__(self, "_position", tuple(index[a] for a in axes))

    @property
    def dim(self) -> int:
        """The number of entries d."""
        return len(self.names)

    @property
    def axes(self) -> tuple[str, ...]:
        """The spatial axes that have a position entry, in the order x, y, z."""
        return self._axes

    @property
    def position(self) -> tuple[int, ...]:
        """Indices of the position entries, in the order of :attr:`axes`."""
        return self._position

    @property
    def velocity(self) -> tuple[int, ...]:
        """Indices of the velocity entries in the order of :attr:`axes`; empty unless every
        axis with a position has one."""
        return self._per_axis("v")

    @property
    def acceleration(self) -> tuple[int, ...]:
        """Indices of the acceleration entries in the order of :attr:`axes`; empty unless
        every axis with a position has one."""
        return self._per_axis("a")

    def _per_axis(self, prefix: str) -> tuple[int, ...]:
        idx = tuple(self._index.get(prefix + a, -1) for a in self.axes)
        return idx if idx and min(idx) >= 0 else ()

    def kinds(self) -> tuple[str, ...]:
        """The kind of every entry (:func:`entry_kind`)."""
        return tuple(entry_kind(n) for n in self.names)

    def index(self, name: str, where: str = "state") -> int:
        """The index of entry ``name``; InputError naming ``where`` when there is none."""
        try:
            return self._index[name]
        except KeyError:
            hint = did_you_mean(name, list(self.names))
            raise InputError(f"the state {self} has no entry {name!r}{hint}", where) from None

    def has(self, name: str) -> bool:
        """Whether the state has an entry ``name``."""
        return name in self._index

    def unit(self, i: int) -> str:
        """The unit of entry ``i`` (``""`` for an entry of another kind)."""
        return UNITS[entry_kind(self.names[i])]

    def __str__(self) -> str:
        return "[" + ", ".join(self.names) + "]"


def as_layout(state: StateLayout | Iterable[str], where: str = "state") -> StateLayout:
    """A layout from a layout or from entry names (a recording's ``state`` list)."""
    if isinstance(state, StateLayout):
        return state
    try:
        return StateLayout(tuple(state))
    except TypeError:
        raise InputError(f"must be a list of entry names, got {state!r}", where) from None


def require_tracking_state(state: StateLayout, where: str = "motion") -> None:
    """InputError naming ``where`` unless ``state`` is a whole tracking state: positions along
    x, x-y or x-y-z (a block of one other axis, e.g. a vertical ``[z, vz]``, is a part of a
    combined model, not a state of its own)."""
    axes = state.axes
    if axes not in (("x",), ("x", "y"), ("x", "y", "z")):
        raise InputError(
            f"the state {state} must have positions x, x-y or x-y-z, it has "
            f"{', '.join(axes) or 'none'}",
            where,
        )


#: The paper's constant-velocity state ``[x, y, vx, vy]`` (eq_state_vector).
CV_2D = StateLayout(("x", "y", "vx", "vy"))

#: The 3-D constant-velocity state ``[x, y, z, vx, vy, vz]``.
CV_3D = StateLayout(("x", "y", "z", "vx", "vy", "vz"))
