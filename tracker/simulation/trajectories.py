"""Targets from a trajectory file: ``targets: {from: {...}}`` in a scenario (docs/scenarios.md,
"Targets from a trajectory file").

The truth of such a scenario is not simulated: it is read from recorded trajectories, ADS-B
state vectors (``opensky-csv``, ``traffic-json``), AIS reports (``ais-csv``, the readers of
:mod:`tracker.formats.surveillance`) or the project's own ``truth.jsonl``
(``truth-jsonl`` of :mod:`tracker.simulation.recorded`, :func:`read_truth_jsonl`), interpolated to
the scenario's frame times; the scenario's sensors then look at it as at simulated targets::

    targets:
      from:
        file: ../data/OpenSky_Plane_States.csv   # relative to the scenario file
        format: opensky-csv
        origin: {lat: 51.47, lon: -0.46, alt: 25}   # or "centre" (the default)
        start: 0            # scenario time 0 = the first report + start [s] (or a UTC date)
        duration: 1200      # targets exist at scenario times in [0, duration] [s]
        altitude: geoaltitude
        velocity: reports   # or differences
        max_gap: 60         # [s]: no target across a longer silence
        identities: ["3c4591"]
        min_reports: 2
        clip: region        # only inside the region (fov: also in a sensor's view)
        duplicates: drop

Positions: the reports' latitude, longitude and height in the scenario's local east-north-up
frame (:class:`tracker.geodetic.LocalFrame` at ``origin``; truth-jsonl states are already in
the scenario's frame). Velocities: the reports' own (speed and course over ground, vertical
rate), turned from the report's east-north-up axes into the origin's, or (``velocity:
differences``, and for a report without them) the finite differences of the positions.

At a frame time t between two consecutive reports i, j of one identity (t_i <= t < t_j,
t_j - t_i <= ``max_gap``) the target is at p_i + w (p_j - p_i), w = (t - t_i) / (t_j - t_i),
with the velocity v_i + w (v_j - v_i) (``reports``) or (p_j - p_i) / (t_j - t_i)
(``differences``); at the time of its last report before a longer gap (or its very last) it
is at that report. A target exists only from its first report to its last, and not across a
gap longer than ``max_gap``. The whole computation is array operations over the reports and
the (target, frame) pairs, without a loop over either.

Truth ids: the identity as a number, the ICAO 24-bit address read as hexadecimal (ADS-B), the
MMSI as a decimal (AIS), the id (truth-jsonl); when some identity of the file is not such a
number, every identity gets its index in sorted order instead. :attr:`RecordedTargets.labels`
maps each id back to its identity. The identities are the truth's labels only: the detections
carry them as their origin, as a simulated target's id, and the tracker never sees them.
"""

from __future__ import annotations

import datetime
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tracker.errors import DetectionError, InputError, did_you_mean, shown
from tracker.filters.state import CV_2D, StateLayout
from tracker.formats.surveillance import (
    DUPLICATES,
    Reports,
    read_ais_csv,
    read_opensky_csv,
    read_traffic_json,
)
from tracker.geodetic import CENTRES, LocalFrame
from tracker.nodes import Node
from tracker.simulation.sensors import Region

__all__ = [
    "DEFAULT_MAX_GAP",
    "FORMATS",
    "FROM_KEYS",
    "RecordedTargets",
    "TrajectorySpec",
    "describe",
    "interpolate",
    "is_trajectory_source",
    "parse_trajectories",
    "parse_trajectory_spec",
    "read_truth_jsonl",
]

#: The formats of a trajectory file.
FORMATS = ("opensky-csv", "traffic-json", "ais-csv", "truth-jsonl")
#: The keys of ``targets.from``.
FROM_KEYS = (
    "file",
    "format",
    "origin",
    "start",
    "duration",
    "altitude",
    "velocity",
    "max_gap",
    "identities",
    "min_reports",
    "clip",
    "duplicates",
)
#: The longest silence [s] a target is interpolated across (``max_gap``'s default).
DEFAULT_MAX_GAP = 60.0
#: The choices of ``velocity``.
VELOCITIES = ("reports", "differences")
#: The choices of ``clip``: the targets inside the region, inside it and some sensor's field
#: of view, or all of them.
CLIPS = ("region", "fov", "none")
#: The height columns of an OpenSky CSV (``altitude``).
ALTITUDES = ("geoaltitude", "baroaltitude")
_GEODETIC = ("opensky-csv", "traffic-json", "ais-csv")
_ADSB = ("opensky-csv", "traffic-json")


@dataclass(frozen=True)
class TrajectorySpec:
    """The options of ``targets.from`` (module docstring); ``path`` resolved against the
    scenario file's directory; ``origin`` None for the data's centre (``centre`` the rule of
    :func:`tracker.geodetic.centre_of`); ``start`` seconds after the file's first report, or
    ``start_epoch`` (Unix seconds) for a date."""

    path: Path
    format: str
    origin: tuple[float, float, float] | None = None
    centre: str = "median"
    start: float = 0.0
    start_epoch: float | None = None
    duration: float = math.inf
    altitude: str = "geoaltitude"
    velocity: str = "reports"
    max_gap: float = DEFAULT_MAX_GAP
    identities: tuple[str, ...] | None = None
    min_reports: int = 1
    clip: str = "region"
    duplicates: str = "drop"


@dataclass(frozen=True, eq=False)
class RecordedTargets:
    """The truth of every frame from a trajectory file, in the scenario's truth layout.

    The rows of ``ids (m,)`` and ``states (m, d)`` are (frame, target) pairs sorted by frame,
    then id; frame k's are ``offsets[k]:offsets[k + 1]``. ``labels`` maps every truth id to
    its identity in the file; ``frame`` is the local frame of the geodetic formats (None for
    truth-jsonl); ``epoch`` the file's time at scenario time 0 (Unix seconds for the
    geodetic formats, the recording's seconds for truth-jsonl); ``births`` the number of
    times a target appears (at the first frame, or after a frame without it).
    """

    spec: TrajectorySpec
    ids: NDArray[np.int64]
    states: NDArray[np.float64]
    offsets: NDArray[np.intp]
    labels: dict[int, str]
    frame: LocalFrame | None
    epoch: float
    births: int

    def arrays(self) -> tuple[NDArray, ...]:
        """The truth's arrays, ``(ids, states, offsets)``: what a study's identity hashes."""
        return self.ids, self.states, self.offsets

    def at(self, k: int) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """The ids ``(N,)`` and states ``(N, d)`` of the targets at frame ``k``."""
        a, b = int(self.offsets[k]), int(self.offsets[k + 1])
        return self.ids[a:b], self.states[a:b]

    def restricted(self, keep: NDArray[np.bool_]) -> RecordedTargets:
        """The same truth with only the (frame, target) rows ``keep (m,)``."""
        k = np.repeat(np.arange(self.offsets.size - 1), np.diff(self.offsets))[keep]
        return _assemble(
            self.spec,
            k.astype(np.intp),
            self.ids[keep],
            self.states[keep],
            self.offsets.size - 1,
            self.labels,
            self.frame,
            self.epoch,
        )

    @property
    def targets(self) -> int:
        """The number of distinct targets over all frames."""
        return int(np.unique(self.ids).size)


def is_trajectory_source(node: Node) -> bool:
    """Whether ``targets`` is the trajectory-file form ``{from: {...}}`` (a mapping)."""
    return isinstance(node.value, dict)


# -- the section ----------------------------------------------------------------------------
def _identity_text(node: Node) -> str:
    v = node.value
    if isinstance(v, str) and v:
        return v
    if isinstance(v, int) and not isinstance(v, bool) and v >= 0:
        return str(v)
    hint = " (quote it: an unquoted 4008e5 is the number 4.008e8)" if isinstance(v, float) else ""
    raise node.error(f"an identity is a string or a non-negative integer, got {shown(v)}{hint}")


def _start(node: Node) -> tuple[float, float | None]:
    """``start``: seconds after the first report, or a UTC date ``YYYY-MM-DD hh:mm:ss`` (a
    string, or the date-time a YAML reader makes of it unquoted; one without a time zone is
    UTC)."""
    if isinstance(node.value, datetime.datetime):
        when = node.value
        if when.tzinfo is None:
            when = when.replace(tzinfo=datetime.UTC)
        return 0.0, when.timestamp()
    if isinstance(node.value, str):
        stamp: np.datetime64 | None
        try:
            stamp = np.datetime64(node.value.replace("Z", ""), "us")
        except ValueError:
            stamp = None
        if stamp is None or np.isnat(stamp):
            raise node.error(
                f"{shown(node.value)} is not a date and time YYYY-MM-DD hh:mm:ss[.fff] (UTC) "
                "nor a number of seconds after the first report"
            )
        return 0.0, float(stamp.astype(np.int64)) / 1e6
    return node.number(), None


def parse_trajectory_spec(node: Node, file: str) -> TrajectorySpec:
    """``targets: {from: {...}}`` checked (keys, types, ranges) into a :class:`TrajectorySpec`;
    the file itself is read by :func:`parse_trajectories`."""
    node.mapping(("from",))
    f = node.child("from").mapping(FROM_KEYS)
    fmt_node = f.child("format")
    fmt = fmt_node.string(FORMATS)
    file_node = f.child("file")
    name = file_node.string()
    if not name:
        raise file_node.error("an empty file name")
    base = Path(file).parent if file not in ("<string>", "-") else Path(".")
    path = Path(name) if Path(name).is_absolute() else base / name
    if not path.exists():
        raise file_node.error(f"no such file: {path} (a path is relative to the scenario file)")
    if path.is_dir():
        raise file_node.error(f"{path} is a directory, not a trajectory file")
    geodetic = fmt in _GEODETIC
    for key, applies, what in (
        ("origin", geodetic, "the geodetic formats (truth-jsonl is in the scenario's frame)"),
        ("altitude", fmt == "opensky-csv", "opensky-csv (its two height columns)"),
        ("duplicates", geodetic, f"the readers of {', '.join(_GEODETIC)}"),
    ):
        if f.has(key) and not applies:
            raise f.error(f"'{key}' applies to {what}, not to format {fmt!r}", key)
    origin: tuple[float, float, float] | None = None
    centre = "median"
    if f.has("origin"):
        o = f.child("origin")
        if isinstance(o.value, str):
            text = o.string(("centre",) + CENTRES)
            centre = "median" if text == "centre" else text
        else:
            o.mapping(("lat", "lon", "alt"))
            origin = (
                o.child("lat").number(-90.0, 90.0),
                o.child("lon").number(-180.0, 180.0),
                o.child("alt", 0.0).number(-1.0e5, 1.0e6),
            )
    start, start_epoch = _start(f.child("start", 0.0))
    duration = f.child("duration", math.inf).value
    if duration != math.inf:
        duration = f.child("duration").number(0.0)
    identities = None
    if f.has("identities"):
        items = f.child("identities").items()
        if not items:
            raise f.error(
                "needs at least one identity (leave the key out to keep them all)", "identities"
            )
        identities = tuple(_identity_text(i) for i in items)
    return TrajectorySpec(
        path=path,
        format=fmt,
        origin=origin,
        centre=centre,
        start=start,
        start_epoch=start_epoch,
        duration=float(duration),
        altitude=f.child("altitude", "geoaltitude").string(ALTITUDES),
        velocity=f.child("velocity", "reports").string(VELOCITIES),
        max_gap=f.child("max_gap", DEFAULT_MAX_GAP).number(0.0),
        identities=identities,
        min_reports=f.child("min_reports", 1).integer(1),
        clip=f.child("clip", "region").string(CLIPS),
        duplicates=f.child("duplicates", "drop").string([d for d in DUPLICATES if d != "keep"]),
    )


# -- truth.jsonl ------------------------------------------------------------------------------
#: The fields of a truth.jsonl record and of its first line (tracker.simulation.recorded).
TRUTH_FIELDS = ("frame", "time", "id", "state")
LAYOUT_FIELD = "state_layout"
#: Most bytes of a truth.jsonl trajectory file (as recorded.MAX_RECORDING_BYTES).
MAX_TRUTH_BYTES = 100_000_000


def _json_value(text: str, where: str) -> Any:
    def refuse(name: str) -> None:
        raise ValueError(f"{name} is not allowed")

    try:
        return json.loads(text, parse_constant=refuse)
    except ValueError as exc:
        raise DetectionError(f"not valid JSON: {exc}", where) from None
    except RecursionError:
        raise DetectionError("not valid JSON: nested too deeply", where) from None


def _number(v: Any, what: str, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise DetectionError(f"{what} must be a finite number, got {json.dumps(v)[:40]}", where)
    return float(v)


def read_truth_jsonl(
    path: Path,
) -> tuple[StateLayout, NDArray[np.float64], NDArray[np.int64], NDArray[np.float64]]:
    """The records of a ``truth.jsonl`` file (:mod:`tracker.simulation.recorded`) on their
    own, not matched to a scenario's frames: its state layout (the first line, else
    ``[x, y, vx, vy]``) and every record's time, id and state. Checked as a replay checks
    them: JSON objects of the known fields, integer frame and id >= 0, finite numbers, a
    state of the layout's length, an id at most once per frame, frames and times that never
    go backwards; DetectionError naming ``file:line``."""
    try:
        size = path.stat().st_size
        if size > MAX_TRUTH_BYTES:
            raise DetectionError(f"larger than {MAX_TRUTH_BYTES:,} bytes", str(path))
        data = path.read_bytes()
    except OSError as exc:
        raise DetectionError(f"cannot read: {exc.strerror or exc}", str(path)) from None
    layout = CV_2D
    times: list[float] = []
    ids: list[int] = []
    states: list[list[float]] = []
    frame, time = -1, -math.inf
    seen: set[int] = set()
    lines = data.split(b"\n")
    if lines and lines[-1] == b"":
        lines.pop()  # the end of the last line
    for lineno, raw in enumerate(lines, 1):
        where = f"{path}:{lineno}"
        if not raw.strip():
            raise DetectionError("empty line", where)
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise DetectionError(f"not UTF-8 text (byte {exc.start})", where) from None
        rec = _json_value(text, where)
        if not isinstance(rec, dict):
            raise DetectionError(f"expected a JSON object, got {type(rec).__name__}", where)
        if LAYOUT_FIELD in rec:
            if lineno != 1 or len(rec) != 1:
                raise DetectionError(f"{LAYOUT_FIELD!r} is a line of its own, the first", where)
            names = rec[LAYOUT_FIELD]
            if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
                raise DetectionError(f"{LAYOUT_FIELD} must be a list of entry names", where)
            try:
                layout = StateLayout(tuple(names))
            except InputError as exc:
                raise DetectionError(f"{LAYOUT_FIELD}: {exc.detail}", where) from None
            continue
        for key in rec:
            if key not in TRUTH_FIELDS:
                raise DetectionError(
                    f"unknown field {shown(key)}{did_you_mean(key, TRUTH_FIELDS)}", where
                )
        for key in TRUTH_FIELDS:
            if key not in rec:
                raise DetectionError(f"missing field {key!r}", where)
        k, tid = rec["frame"], rec["id"]
        for what, v in (("frame", k), ("id", tid)):
            if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v < 2**63:
                raise DetectionError(
                    f"{what} must be an integer in [0, 2^63), got {json.dumps(v)[:40]}", where
                )
        t = _number(rec["time"], "time", where)
        if t < time:
            raise DetectionError(f"time goes backwards ({t!r} after {time!r})", where)
        if k < frame:
            raise DetectionError(f"frame goes backwards ({k} after {frame})", where)
        if k != frame:
            seen = set()
        frame, time = k, t
        if tid in seen:
            raise DetectionError(f"truth id {tid} appears twice in frame {k}", where)
        seen.add(tid)
        state = rec["state"]
        if not isinstance(state, list) or len(state) != layout.dim:
            raise DetectionError(
                f"state must be a list of {layout.dim} numbers (the layout {layout})", where
            )
        states.append([_number(e, f"state[{i}]", where) for i, e in enumerate(state)])
        times.append(t)
        ids.append(tid)
    return (
        layout,
        np.array(times, float),
        np.array(ids, np.int64),
        np.array(states, float).reshape(len(states), layout.dim),
    )


# -- reading --------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class _Reports:
    """The reports of a file in a common form: time [s of the file], identity (str), and
    either geodetic rows (``geo``) or local positions and velocities (truth-jsonl)."""

    time: NDArray[np.float64]
    identity: NDArray[np.str_]
    geo: Reports | None = None
    position: NDArray[np.float64] | None = None
    velocity: NDArray[np.float64] | None = None


def _read(spec: TrajectorySpec, axes: int) -> _Reports:
    path = spec.path
    if spec.format == "truth-jsonl":
        layout, time, ids, states = read_truth_jsonl(path)
        need = ("x", "y", "z")[:axes]
        missing = [n for n in need + tuple("v" + a for a in need) if not layout.has(n)]
        if missing:
            raise InputError(
                f"the truth's state {layout} has no {', '.join(missing)}: a {axes}-D scenario "
                f"needs positions and velocities along {', '.join(need)}",
                f"{path}:1",
            )
        pos = np.zeros((time.size, 3))
        vel = np.zeros((time.size, 3))
        pos[:, :axes] = states[:, [layout.index(a) for a in need]]
        vel[:, :axes] = states[:, [layout.index("v" + a) for a in need]]
        return _Reports(time, ids.astype(str), position=pos, velocity=vel)
    if spec.format == "opensky-csv":
        r = read_opensky_csv(path, altitude=spec.altitude, sort=True, duplicates=spec.duplicates)
    elif spec.format == "traffic-json":
        r = read_traffic_json(path, sort=True, duplicates=spec.duplicates)
    else:
        r = read_ais_csv(path, sort=True, duplicates=spec.duplicates)
    if axes == 3 and spec.format in _ADSB:  # an aircraft without a height is not placed
        r = r.take(np.flatnonzero(np.isfinite(r.alt)))
    return _Reports(r.time, r.identity, geo=r)


def _truth_ids(identity: NDArray[np.str_], fmt: str) -> tuple[NDArray[np.int64], dict[int, str]]:
    """The truth id of every report and the labels (module docstring)."""
    names, inverse = np.unique(identity, return_inverse=True)
    base = 16 if fmt in _ADSB else 10
    try:
        numbers = [int(n, base) for n in names.tolist()]
        if any(n < 0 or n >= 2**62 for n in numbers) or len(set(numbers)) != len(numbers):
            raise ValueError
    except ValueError:
        numbers = list(range(names.size))
    ids = np.array(numbers, np.int64)
    return ids[inverse], dict(zip(numbers, names.tolist(), strict=True))


def _enu_rotations(lat: NDArray[np.float64], lon: NDArray[np.float64]) -> NDArray[np.float64]:
    """(n, 3, 3): rows east, north, up of each position's local frame, in ECEF axes."""
    phi, lam = np.radians(lat), np.radians(lon)
    sp, cp, sl, cl = np.sin(phi), np.cos(phi), np.sin(lam), np.cos(lam)
    z = np.zeros_like(phi)
    return np.stack(
        [
            np.stack([-sl, cl, z], axis=-1),
            np.stack([-sp * cl, -sp * sl, cp], axis=-1),
            np.stack([cp * cl, cp * sl, sp], axis=-1),
        ],
        axis=-2,
    )


def _differences(
    t: NDArray[np.float64], p: NDArray[np.float64], link: NDArray[np.bool_]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The chord velocity of every linked interval (i, i + 1) ``(n - 1, 3)`` (0 where not
    linked) and of every report ``(n, 3)``: the chord of the interval after it, else of the
    one before it, else 0 (a report alone)."""
    dt = np.diff(t)
    chord = np.where(link[:, None], np.diff(p, axis=0) / np.where(link, dt, 1.0)[:, None], 0.0)
    after = np.concatenate([link, [False]])
    before = np.concatenate([[False], link])
    zero = np.zeros((1, 3))
    v = np.where(
        after[:, None],
        np.concatenate([chord, zero]),
        np.where(before[:, None], np.concatenate([zero, chord]), 0.0),
    )
    return chord, v


def interpolate(
    ids: NDArray[np.int64],
    t: NDArray[np.float64],
    p: NDArray[np.float64],
    v: NDArray[np.float64] | None,
    times: NDArray[np.float64],
    max_gap: float,
) -> tuple[NDArray[np.intp], NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
    """The targets at the frame ``times (F,)`` from reports sorted by (id, time): ``ids (n,)``,
    times ``t (n,)`` [s, the scenario's clock], positions ``p (n, 3)`` and velocities
    ``v (n, 3)`` (None: the finite differences, ``velocity: differences``).

    Returns (frame index, id, position, velocity) of every (frame, target) pair where the
    target exists (module docstring), unsorted. Array operations over the reports and the
    pairs (``np.repeat`` of each interval over the frames inside it)."""
    if t.size == 0:
        return np.zeros(0, np.intp), np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros((0, 3))
    same = ids[1:] == ids[:-1]
    dt = np.diff(t)
    link = same & (dt > 0.0) & (dt <= max_gap)
    chord, v_diff = _differences(t, p, link)
    # intervals [t_i, t_{i+1}) of linked reports, and the instants of the reports not linked
    # to a next one (a target's last report before a gap, or its very last)
    first = np.flatnonzero(link)
    lone = np.flatnonzero(~np.concatenate([link, [False]]))
    a = np.concatenate(
        [np.searchsorted(times, t[first], "left"), np.searchsorted(times, t[lone], "left")]
    )
    b = np.concatenate(
        [np.searchsorted(times, t[first + 1], "left"), np.searchsorted(times, t[lone], "right")]
    )
    i = np.concatenate([first, lone])
    j = np.concatenate([first + 1, lone])
    count = b - a
    total = int(count.sum())
    pair_i = np.repeat(i, count)
    pair_j = np.repeat(j, count)
    start = np.cumsum(count) - count
    frame = np.repeat(a, count) + (np.arange(total) - np.repeat(start, count))
    span = t[pair_j] - t[pair_i]
    w = np.where(span > 0.0, (times[frame] - t[pair_i]) / np.where(span > 0.0, span, 1.0), 0.0)
    pos = p[pair_i] + w[:, None] * (p[pair_j] - p[pair_i])
    if v is None:
        vel = v_diff[pair_i]
        interval = pair_j > pair_i
        vel[interval] = chord[pair_i[interval]]
    else:
        vel = v[pair_i] + w[:, None] * (v[pair_j] - v[pair_i])
    return frame.astype(np.intp), ids[pair_i], pos, vel


def _velocities(
    r: Reports, frame: LocalFrame, p: NDArray[np.float64], link: NDArray[np.bool_]
) -> NDArray[np.float64]:
    """Every report's velocity in the origin's axes: its speed and course over ground and its
    vertical rate in its own east-north-up axes, turned into the origin's; a component the
    report lacks (NaN) from the finite differences (``_differences``)."""
    course = np.radians(r.course)
    local = np.stack([r.speed * np.sin(course), r.speed * np.cos(course), r.vertical_rate], axis=-1)
    rot = _enu_rotations(r.lat, r.lon)  # report's axes in ECEF rows
    to_origin = frame.rotation @ np.swapaxes(rot, 1, 2)  # (n, 3, 3): report's ENU -> origin's
    _, v_diff = _differences(r.time, p, link)
    diff_local = np.einsum("nji,nj->ni", to_origin, v_diff)  # the transpose: origin -> report
    horizontal = np.isfinite(local[:, :2]).all(axis=1)
    local[:, :2] = np.where(horizontal[:, None], local[:, :2], diff_local[:, :2])
    local[:, 2] = np.where(np.isfinite(local[:, 2]), local[:, 2], diff_local[:, 2])
    return np.einsum("nij,nj->ni", to_origin, local)


def _window_start(spec: TrajectorySpec, first: float) -> float:
    return spec.start_epoch if spec.start_epoch is not None else first + spec.start


def parse_trajectories(
    node: Node,
    file: str,
    times: NDArray[np.float64],
    truth_state: StateLayout,
    region: Region,
) -> RecordedTargets:
    """``targets: {from: {...}}``: the file read and interpolated to the frame ``times`` in
    the layout ``truth_state`` (module docstring). Mistakes in the section are ScenarioErrors
    naming the scenario's file, line and key; the file's own errors are the readers'
    (InputError naming the trajectory file's line)."""
    spec = parse_trajectory_spec(node, file)
    f = node.child("from")
    axes = len(truth_state.axes)
    rep = _read(spec, axes)
    if rep.time.size == 0:
        raise f.error(f"{spec.path} has no reports", "file")
    epoch = _window_start(spec, float(rep.time.min()))
    t = rep.time - epoch
    ids, labels = _truth_ids(rep.identity, spec.format)
    keep = np.ones(t.size, bool)
    if spec.identities is not None:
        known = set(rep.identity.tolist())
        for j, name in enumerate(spec.identities):
            if name not in known:
                raise (
                    f.child("identities")
                    .items()[j]
                    .error(
                        f"identity {name!r} is not in {spec.path}"
                        + did_you_mean(name, sorted(known))
                    )
                )
        keep &= np.isin(rep.identity, np.array(spec.identities, dtype=np.str_))
    window = (t >= 0.0) & (t <= spec.duration)
    if spec.min_reports > 1:
        _, inv, counts = np.unique(ids, return_inverse=True, return_counts=True)
        in_window = np.bincount(inv, weights=(keep & window).astype(float), minlength=counts.size)
        keep &= in_window[inv] >= spec.min_reports
        if not keep.any():
            most = int(in_window.max()) if in_window.size else 0
            raise f.error(
                f"no identity has {spec.min_reports} reports in the window (the most is {most})",
                "min_reports",
            )
    order = np.lexsort((t, ids))
    order = order[keep[order]]
    # a second report of one identity at one time (truth-jsonl's repeated frame times): the
    # first is kept (the readers have dropped or refused such repeats already)
    again = (ids[order][1:] == ids[order][:-1]) & (t[order][1:] == t[order][:-1])
    order = order[np.r_[True, ~again]] if order.size else order
    ids_s, t_s = ids[order], t[order]
    frame: LocalFrame | None = None
    velocity: NDArray[np.float64] | None
    if rep.geo is not None:
        geo = rep.geo.take(order)
        alt = np.where(np.isfinite(geo.alt), geo.alt, 0.0)
        if spec.origin is not None:
            frame = LocalFrame(*spec.origin)
        elif geo.lat.size:
            frame = LocalFrame.centred(geo.lat, geo.lon, centre=spec.centre)
        else:
            frame = LocalFrame(0.0, 0.0)
        p = frame.to_enu(geo.lat, geo.lon, alt).reshape(-1, 3)
        link = (ids_s[1:] == ids_s[:-1]) & (np.diff(t_s) > 0) & (np.diff(t_s) <= spec.max_gap)
        geo_t = Reports(
            t_s, geo.identity, geo.lat, geo.lon, alt, geo.speed, geo.course, geo.vertical_rate
        )
        velocity = _velocities(geo_t, frame, p, link) if spec.velocity == "reports" else None
    else:
        assert rep.position is not None and rep.velocity is not None
        p = rep.position[order]
        velocity = rep.velocity[order] if spec.velocity == "reports" else None
    k, tid, pos, vel = interpolate(ids_s, t_s, p, velocity, times, spec.max_gap)
    inside = (times[k] >= 0.0) & (times[k] <= spec.duration)
    if spec.clip != "none":
        inside &= region.contains(pos[:, :axes])
    k, tid, pos, vel = k[inside], tid[inside], pos[inside], vel[inside]
    by = np.lexsort((tid, k))
    states = np.zeros((k.size, truth_state.dim))
    states[:, list(truth_state.position)] = pos[by, :axes]
    states[:, list(truth_state.velocity)] = vel[by, :axes]
    return _assemble(spec, k[by], tid[by], states, times.size, labels, frame, epoch)


def _assemble(
    spec: TrajectorySpec,
    k: NDArray[np.intp],
    tid: NDArray[np.int64],
    states: NDArray[np.float64],
    frames: int,
    labels: dict[int, str],
    frame: LocalFrame | None,
    epoch: float,
) -> RecordedTargets:
    """The :class:`RecordedTargets` of (frame, target) pairs sorted by frame, then id."""
    offsets = np.searchsorted(k, np.arange(frames + 1), "left").astype(np.intp)
    # appearances: a target at a frame where it was not at the frame before
    along = np.lexsort((k, tid))
    kk, ti = k[along], tid[along]
    births = 0
    if kk.size:
        births = int(np.count_nonzero(np.r_[True, (ti[1:] != ti[:-1]) | (np.diff(kk) > 1)]))
    used = {int(i): labels[int(i)] for i in np.unique(tid).tolist()}
    return RecordedTargets(
        spec=spec,
        ids=tid.astype(np.int64),
        states=states,
        offsets=offsets,
        labels=used,
        frame=frame,
        epoch=epoch,
        births=births,
    )


def describe(recorded: RecordedTargets) -> dict[str, Any]:
    """A summary of the recorded truth (for messages and docs): targets, births, frames with
    a target, the local frame's origin."""
    counts = np.diff(recorded.offsets)
    out: dict[str, Any] = {
        "targets": recorded.targets,
        "births": recorded.births,
        "frames_with_targets": int(np.count_nonzero(counts)),
        "mean_targets_per_frame": float(counts.mean()) if counts.size else 0.0,
        "max_targets_per_frame": int(counts.max()) if counts.size else 0,
    }
    if recorded.frame is not None:
        out["origin"] = (recorded.frame.lat0, recorded.frame.lon0, recorded.frame.alt0)
    return out
