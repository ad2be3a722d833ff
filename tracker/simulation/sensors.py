"""The ``sensors`` section: measurement model, detection, field of view, clutter, noise, scans.

One sensor::

    - name: radar
      model: {range_bearing: {position: [0, -1500]}}   # or H1, H2, H11, xyz, {matrix: [[...]]},
                                                       # {range_azimuth_elevation: {position}}
      p_d: 0.8
      fov: {max_range: 3000, bearing: [0.3, 2.8]}      # or a box {x: [..], y: [..]}
      clutter: {rate: 5, over: fov, uniform: measurement}
      noise: {R: [100, 1.0e-4]}                          # or {random: {...}} per detection
      scan: {every: 2, offset: 1}                        # or {frames: [...]}, {times: [...]}
      partial: {rows: [0], probability: 0.5}             # linear models: some detections 1-D
      scores: {target: [6.0, 2.0], clutter: [2.0, 2.0]}  # optional: normal confidences

A target is detectable only inside the field of view (everywhere when there is none). Clutter is
Poisson with mean ``rate`` per scan, uniform over the surveillance region (``over: region``) or the
field of view (``over: fov``; the default when there is a field of view). For a range-bearing
field of view ``uniform: measurement`` (default) draws clutter uniform in range x bearing and
``uniform: area`` uniform in area. Clutter of a linear sensor is z = H [p, 0, 0] for a uniform
position p (zero velocity).

In a 3-D scenario (truth ``[x, y, z, vx, vy, vz]``) the region and a box field of view have a z
interval (an altitude band; optional for a box field of view, where none means any altitude),
clutter over a box is uniform in its volume, the 2-D models (H1, H2, H11, range-bearing) see the
x-y plane and the 3-D models are ``xyz`` (position) and ``range_azimuth_elevation`` (a
:class:`~tracker.filters.measurement.RangeAzimuthElevation`), whose field of view is a
spherical sector :class:`Sector3D` (range, azimuth and elevation intervals) with clutter
uniform in range x azimuth x elevation (``uniform: measurement``) or in volume
(``uniform: volume``).

With ``partial`` (linear models), each detection of a scan, target or clutter, independently
reports only the ``rows`` of its measurement with the given probability (z[rows] with the
R[rows, rows] block, as the model H[rows]: the first component of a 2-D Gaussian measurement is a
1-D Gaussian measurement), so that detections of two dimensions compete in one scan.

With ``scores`` every detection carries a confidence: a normal draw N(mean, std^2) of the
``target`` pair for a target's detection, of the ``clutter`` pair for clutter (a detector's
score, for trackers with a score model: docs/realdata.md). With one std for both, the exact
log ratio is linear, l(s) = (mu_T - mu_F) s / std^2 + (mu_F^2 - mu_T^2) / (2 std^2), a
``LogisticScore``. The scores come from a random stream of their own, so a scenario with them has
the same truth and detections as the scenario without them (a paired comparison of trackers
that read the scores and trackers that do not).

``measurement_volume`` is the volume of the clutter's support in the sensor's measurement
space; the tracker's default beta_FD and beta_NT of the sensor are densities per that volume.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from tracker.errors import InputError
from tracker.filters.measurement import (
    NAMED_MODELS,
    LinearMeasurement,
    MeasurementModel,
    RangeAzimuthElevation,
    RangeBearing,
    measurement_model,
)
from tracker.filters.state import CV_2D, CV_3D, StateLayout
from tracker.nodes import Node
from tracker.pose import Pose
from tracker.simulation.covariance import CovarianceSpec, FixedCovariance, parse_covariance

TWO_PI = 2.0 * math.pi
HALF_PI = 0.5 * math.pi
#: The truth's state of a 3-D scenario.
TRUTH_3D = CV_3D
#: The name of the 3-D position model in scenario files (measurement.XYZ).
XYZ_NAME = "xyz"
#: Models that measure a 3-D position, and need a 3-D scenario.
MODELS_3D = (XYZ_NAME,)


@dataclass(frozen=True)
class Region:
    """Axis-aligned rectangle [m], or box with an altitude band ``z`` [m] in a 3-D scenario:
    the surveillance region, or a box field of view (``z`` None: any altitude)."""

    x: tuple[float, float]
    y: tuple[float, float]
    z: tuple[float, float] | None = None

    @property
    def area(self) -> float:
        """The area of the rectangle in the x-y plane [m^2]."""
        return (self.x[1] - self.x[0]) * (self.y[1] - self.y[0])

    @property
    def volume(self) -> float:
        """The volume of the box [m^3] (a box with a z interval)."""
        assert self.z is not None, "a box with a z interval"
        return self.area * (self.z[1] - self.z[0])

    def sample(self, rng: np.random.Generator, n: int) -> NDArray[np.float64]:
        """n positions uniform over the rectangle, shape (n, 2), or over the box, (n, 3)."""
        if self.z is None:
            lo = np.array([self.x[0], self.y[0]])
            hi = np.array([self.x[1], self.y[1]])
            return lo + (hi - lo) * rng.random((n, 2))
        lo = np.array([self.x[0], self.y[0], self.z[0]])
        hi = np.array([self.x[1], self.y[1], self.z[1]])
        return lo + (hi - lo) * rng.random((n, 3))

    def contains(self, pos: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Which positions ``(m, 2)`` or ``(m, 3)`` are inside (closed; the z interval checked
        for 3-D positions when there is one)."""
        inside = (
            (pos[:, 0] >= self.x[0])
            & (pos[:, 0] <= self.x[1])
            & (pos[:, 1] >= self.y[0])
            & (pos[:, 1] <= self.y[1])
        )
        if self.z is not None and pos.shape[1] > 2:
            inside &= (pos[:, 2] >= self.z[0]) & (pos[:, 2] <= self.z[1])
        return inside


def wrap_angle(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """Angles wrapped to [-pi, pi)."""
    return (np.asarray(a) + math.pi) % TWO_PI - math.pi


@dataclass(frozen=True)
class Sector:
    """Range-bearing field of view around ``center``: range in [min_range, max_range] and
    bearing in [bearing_min, bearing_min + bearing_width] (radians, counter-clockwise from +x).
    In a 3-D scenario it is a vertical cylindrical sector (the x-y plane; any altitude)."""

    center: tuple[float, float]
    min_range: float
    max_range: float
    bearing_min: float
    bearing_width: float

    def contains(self, pos: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Which positions ``(m, 2)`` (or ``(m, 3)``: x and y) are inside the sector
        (boundaries included)."""
        d = pos[:, :2] - np.asarray(self.center)
        r = np.hypot(d[:, 0], d[:, 1])
        b = np.arctan2(d[:, 1], d[:, 0])
        rel = (b - self.bearing_min) % TWO_PI
        return (r >= self.min_range) & (r <= self.max_range) & (rel <= self.bearing_width)

    def sample_measurement(self, rng: np.random.Generator, n: int) -> NDArray[np.float64]:
        """n measurements [range, bearing] uniform in range x bearing, shape (n, 2)."""
        u = rng.random((n, 2))
        r = self.min_range + (self.max_range - self.min_range) * u[:, 0]
        b = wrap_angle(self.bearing_min + self.bearing_width * u[:, 1])
        return np.stack([r, b], axis=1)

    def sample_area(self, rng: np.random.Generator, n: int) -> NDArray[np.float64]:
        """n measurements [range, bearing] of positions uniform in the sector's area."""
        u = rng.random((n, 2))
        r2 = self.min_range**2 + (self.max_range**2 - self.min_range**2) * u[:, 0]
        b = wrap_angle(self.bearing_min + self.bearing_width * u[:, 1])
        return np.stack([np.sqrt(r2), b], axis=1)


@dataclass(frozen=True)
class Sector3D:
    """Range-azimuth-elevation field of view around ``center`` (x, y, z): 3-D range in
    [min_range, max_range], azimuth in [azimuth_min, azimuth_min + azimuth_width] (radians,
    counter-clockwise from +x seen from above) and elevation in [elevation_min,
    elevation_max] (radians from the horizontal plane, positive up)."""

    center: tuple[float, float, float]
    min_range: float
    max_range: float
    azimuth_min: float
    azimuth_width: float
    elevation_min: float
    elevation_max: float

    @property
    def measurement_volume(self) -> float:
        """(max_range - min_range) x azimuth width x elevation width [m rad^2]."""
        return (
            (self.max_range - self.min_range)
            * self.azimuth_width
            * (self.elevation_max - self.elevation_min)
        )

    def contains(self, pos: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Which positions ``(m, 3)`` are inside the sector (boundaries included)."""
        d = pos[:, :3] - np.asarray(self.center)
        rho = np.hypot(d[:, 0], d[:, 1])
        r = np.hypot(rho, d[:, 2])
        az = np.arctan2(d[:, 1], d[:, 0])
        el = np.arctan2(d[:, 2], rho)
        rel = (az - self.azimuth_min) % TWO_PI
        return (
            (r >= self.min_range)
            & (r <= self.max_range)
            & (rel <= self.azimuth_width)
            & (el >= self.elevation_min)
            & (el <= self.elevation_max)
        )

    def sample_measurement(self, rng: np.random.Generator, n: int) -> NDArray[np.float64]:
        """n measurements [range, azimuth, elevation] uniform in their box, shape (n, 3)."""
        u = rng.random((n, 3))
        r = self.min_range + (self.max_range - self.min_range) * u[:, 0]
        az = wrap_angle(self.azimuth_min + self.azimuth_width * u[:, 1])
        el = self.elevation_min + (self.elevation_max - self.elevation_min) * u[:, 2]
        return np.stack([r, az, el], axis=1)

    def sample_volume(self, rng: np.random.Generator, n: int) -> NDArray[np.float64]:
        """n measurements [range, azimuth, elevation] of positions uniform in the sector's
        volume (range^3 and sin(elevation) uniform)."""
        u = rng.random((n, 3))
        r3 = self.min_range**3 + (self.max_range**3 - self.min_range**3) * u[:, 0]
        az = wrap_angle(self.azimuth_min + self.azimuth_width * u[:, 1])
        s0, s1 = math.sin(self.elevation_min), math.sin(self.elevation_max)
        el = np.arcsin(np.clip(s0 + (s1 - s0) * u[:, 2], -1.0, 1.0))
        return np.stack([np.cbrt(r3), az, el], axis=1)


FieldOfView = Region | Sector | Sector3D


@dataclass(frozen=True)
class ClutterSpec:
    """Poisson clutter: mean ``rate`` per scan over ``over`` ('region' or 'fov'), ``uniform``
    in 'measurement' space, in 'area' (range-bearing field of view) or in 'volume'
    (range-azimuth-elevation field of view)."""

    rate: float = 0.0
    over: str = "region"
    uniform: str = "measurement"


@dataclass(frozen=True, eq=False)
class PartialSpec:
    """Detections that report only the ``rows`` of the sensor's measurement, each with
    ``probability``; ``model`` is the reduced model H[rows] (H11 for row 0 of H1)."""

    rows: tuple[int, ...]
    probability: float
    model: LinearMeasurement


@dataclass(frozen=True)
class ScoreSpec:
    """Normal detection confidences: N(target_mean, target_std^2) for a target's detection,
    N(clutter_mean, clutter_std^2) for clutter (module docstring)."""

    target_mean: float
    target_std: float
    clutter_mean: float
    clutter_std: float

    def sample(
        self, rng: np.random.Generator, n_target: int, n_clutter: int
    ) -> NDArray[np.float64]:
        """Scores of ``n_target`` target detections, then ``n_clutter`` clutter ones."""
        u = rng.standard_normal(n_target + n_clutter)
        mean = np.repeat([self.target_mean, self.clutter_mean], [n_target, n_clutter])
        std = np.repeat([self.target_std, self.clutter_std], [n_target, n_clutter])
        return mean + std * u


def _scores(node: Node) -> ScoreSpec:
    """``{target: [mean, std], clutter: [mean, std]}``."""
    node.mapping(("target", "clutter"))
    pairs = []
    for key in ("target", "clutter"):
        c = node.child(key)
        items = c.items()
        if len(items) != 2:
            raise c.error(f"needs [mean, std], got {len(items)} values")
        pairs.append((items[0].number(), items[1].number(0.0, low_open=True)))
    (mt, st), (mc, sc) = pairs
    return ScoreSpec(mt, st, mc, sc)


@dataclass(frozen=True)
class Platform:
    """A sensor on a vehicle driving at constant ``speed`` [m/s] and ``turn_rate`` [rad/s]
    from ``start`` (x, y or x, y, z [m]) at ``heading`` [rad] at time 0: a straight line, or a
    circle of radius speed / turn_rate. The sensor's x axis points along the heading; a 3-D
    platform keeps its altitude and turns about the vertical."""

    start: tuple[float, ...]
    heading: float
    speed: float
    turn_rate: float = 0.0

    def pose_at(self, time: float) -> Pose:
        """The sensor's pose at ``time``."""
        h0, w, v = self.heading, self.turn_rate, self.speed
        h = h0 + w * time
        if w == 0.0:
            dx, dy = v * time * math.cos(h0), v * time * math.sin(h0)
        else:
            dx, dy = (v / w) * (math.sin(h) - math.sin(h0)), -(v / w) * (math.cos(h) - math.cos(h0))
        x, y = self.start[0] + dx, self.start[1] + dy
        if len(self.start) == 3:
            return Pose.level(x, y, self.start[2], h)
        return Pose.planar(x, y, h)


def _platform(node: Node, model: MeasurementModel, state: StateLayout) -> Platform:
    """A sensor's ``platform`` mapping: start, heading [deg], speed [m/s], turn_rate [deg/s]."""
    node.mapping(("start", "heading", "speed", "turn_rate"))
    s = len(state.axes)
    if not (
        isinstance(model, LinearMeasurement) and model.dim == s and model.name in ("H1", "xyz")
    ):
        raise node.error(
            f"a sensor on a platform measures the position in its own frame (H1 for a 2-D"
            f" scenario, xyz for a 3-D one), got model {model.name!r}"
        )
    start = node.child("start").array((s,))
    return Platform(
        start=tuple(float(v) for v in start),
        heading=math.radians(node.child("heading", 0.0).number()),
        speed=node.child("speed", 0.0).number(),
        turn_rate=math.radians(node.child("turn_rate", 0.0).number()),
    )


@dataclass(frozen=True, eq=False)
class SensorSpec:
    """A sensor: measurement model, P_D, field of view, clutter, noise and scan schedule.

    ``scan_frames`` are the indices of the frames at which it scans (sorted). ``model`` is the
    model as the scenario names it (detections carry it); the simulation binds it to the
    truth's state (``model.for_state``) to measure the truth.
    """

    name: str
    model: MeasurementModel
    p_d: float
    clutter: ClutterSpec
    noise: CovarianceSpec
    scan_frames: NDArray[np.intp]
    fov: FieldOfView | None = None
    partial: PartialSpec | None = None
    platform: Platform | None = None
    scores: ScoreSpec | None = None

    @property
    def clutter_rate(self) -> float:
        """The mean number of false detections per scan (Poisson)."""
        return self.clutter.rate

    @property
    def R(self) -> NDArray[np.float64] | None:
        """The fixed noise covariance, or None when R is random per detection."""
        return self.noise.matrix if isinstance(self.noise, FixedCovariance) else None

    def clutter_support(self, region: Region) -> FieldOfView:
        """Where the clutter falls: the field of view when the clutter is over it, else
        ``region`` (a box field of view without a z interval takes the region's)."""
        if self.clutter.over == "fov" and self.fov is not None:
            if isinstance(self.fov, Region) and self.fov.z is None and region.z is not None:
                return replace(self.fov, z=region.z)
            return self.fov
        return region


def parse_model(node: Node, state: StateLayout = CV_2D) -> MeasurementModel:
    """A model name (H1, H2, H11, xyz), ``{matrix: [[...]]}`` (one column per entry of the
    truth's ``state``), ``{range_bearing: {position}}`` or, in 3-D,
    ``{range_azimuth_elevation: {position}}``."""
    three_d = len(state.axes) == 3
    v = node.value
    if isinstance(v, str):
        name = node.string(list(NAMED_MODELS))
        if name in MODELS_3D and not three_d:
            raise node.error(
                f"model '{name}' measures a 3-D position; it needs a 3-D scenario "
                "(target states [x, y, z, vx, vy, vz])"
            )
        return measurement_model(name)
    if isinstance(v, dict):
        node.mapping(("matrix", "range_bearing", "range_azimuth_elevation"))
        given = [k for k in ("matrix", "range_bearing", "range_azimuth_elevation") if node.has(k)]
        if len(given) != 1:
            raise node.error("give one of 'matrix', 'range_bearing' or 'range_azimuth_elevation'")
        if node.has("matrix"):
            H = node.child("matrix").array((None, state.dim))
            if H.shape[0] < 1 or np.linalg.matrix_rank(H) < H.shape[0]:
                raise node.error("matrix must have full row rank", "matrix")
            if state == CV_2D:
                return measurement_model(H)
            return LinearMeasurement(H, state=state)
        if node.has("range_bearing"):
            rb = node.child("range_bearing").mapping(("position",))
            pos = rb.child("position", [0.0, 0.0]).array((2,))
            return RangeBearing(position=(float(pos[0]), float(pos[1])))
        rae = node.child("range_azimuth_elevation").mapping(("position",))
        if not three_d:
            raise rae.error(
                "a range-azimuth-elevation sensor needs a 3-D scenario "
                "(target states [x, y, z, vx, vy, vz]); use range_bearing"
            )
        pos = rae.child("position", [0.0, 0.0, 0.0]).array((3,))
        return RangeAzimuthElevation(position=(float(pos[0]), float(pos[1]), float(pos[2])))
    raise node.error(
        "expected a model name (H1, H2, H11, xyz) or a mapping with 'matrix', 'range_bearing' "
        "or 'range_azimuth_elevation'"
    )


def _angles(node: Node, key: str, default: list[float] | None) -> tuple[float, float] | None:
    """An angle interval given as ``key`` [rad] or ``key_deg`` [degrees] (not both)."""
    deg = f"{key}_deg"
    if node.has(key) and node.has(deg):
        raise node.error(f"give '{key}' (radians) or '{deg}' (degrees), not both", deg)
    if node.has(deg):
        a, b = node.child(deg).interval()
        return math.radians(a), math.radians(b)
    if node.has(key) or default is not None:
        return node.child(key, default).interval()
    return None


def _bearing_interval(node: Node, key: str) -> tuple[float, float]:
    b0, b1 = _angles(node, key, [-math.pi, math.pi])  # type: ignore[misc]
    if b1 - b0 > TWO_PI + 1e-12:
        given = f"{key}_deg" if node.has(f"{key}_deg") else key
        raise node.error(f"the {key} interval is wider than 2 pi", given)
    return b0, min(b1 - b0, TWO_PI)


def _fov(node: Node, model: MeasurementModel, state: StateLayout = CV_2D) -> FieldOfView:
    three_d = len(state.axes) == 3
    sector_keys = ("min_range", "max_range")
    if isinstance(model, RangeAzimuthElevation):
        angle_keys: tuple[str, ...] = ("azimuth", "azimuth_deg", "elevation", "elevation_deg")
    else:
        angle_keys = ("bearing", "bearing_deg")
    box_keys = ("x", "y", "z") if three_d else ("x", "y")
    node.mapping(box_keys + sector_keys + angle_keys)
    if node.has("x") or node.has("y") or node.has("z"):
        for key in sector_keys + angle_keys:
            if node.has(key):
                raise node.error(f"a box field of view has only {', '.join(box_keys)}", key)
        z = node.child("z").interval() if node.has("z") else None
        return Region(node.child("x").interval(), node.child("y").interval(), z)
    if not isinstance(model, RangeBearing) and not isinstance(model, RangeAzimuthElevation):
        raise node.error(
            "a range field of view needs a range_bearing or range_azimuth_elevation model; "
            f"use {{{', '.join(box_keys)}}}"
        )
    rmin = node.child("min_range", 0.0).number(0.0)
    rmax = node.child("max_range").number(0.0, low_open=True)
    if rmax <= rmin:
        raise node.error(f"max_range {rmax:g} must be > min_range {rmin:g}", "max_range")
    if isinstance(model, RangeBearing):
        b0, width = _bearing_interval(node, "bearing")
        return Sector(model.position, rmin, rmax, b0, width)
    a0, width = _bearing_interval(node, "azimuth")
    e0, e1 = _angles(node, "elevation", [-HALF_PI, HALF_PI])  # type: ignore[misc]
    if e0 < -HALF_PI - 1e-12 or e1 > HALF_PI + 1e-12:
        key = "elevation_deg" if node.has("elevation_deg") else "elevation"
        raise node.error("the elevation interval must be within [-90, 90] degrees", key)
    return Sector3D(model.position, rmin, rmax, a0, width, max(e0, -HALF_PI), min(e1, HALF_PI))


def _schedule(node: Node, times: NDArray[np.float64]) -> NDArray[np.intp]:
    frames = len(times)
    node.mapping(("every", "offset", "frames", "times"))
    given = [k for k in ("every", "frames", "times") if node.has(k)]
    if len(given) > 1:
        raise node.error(f"give one of 'every', 'frames' or 'times', not {' and '.join(given)}")
    if node.has("offset") and not node.has("every"):
        raise node.error("'offset' goes with 'every'", "offset")
    if node.has("frames"):
        items = node.child("frames").items()
        out = np.array([c.integer(0, frames - 1) for c in items], np.intp)
    elif node.has("times"):
        tn = node.child("times")
        t = tn.array((None,))
        idx = np.clip(np.searchsorted(times, t), 0, frames - 1)
        # nearest frame time (the one at idx or just before it)
        prev = np.clip(idx - 1, 0, frames - 1)
        idx = np.where(np.abs(times[prev] - t) < np.abs(times[idx] - t), prev, idx)
        bad = np.abs(times[idx] - t) > 1e-9 * np.maximum(1.0, np.abs(t))
        if bad.any():
            j = int(np.argmax(bad))
            raise tn.error(
                f"scan time {t[j]:g} (index {j}) is not a frame time; "
                "every sensor scan happens at a frame (add it to timing.times)"
            )
        out = idx.astype(np.intp)
    else:
        every = node.child("every", 1).integer(1)
        offset = node.child("offset", 0).integer(0)
        out = np.arange(offset, frames, every, dtype=np.intp)
    if out.size and np.any(np.diff(out) <= 0):
        raise node.error("scan frames must increase (no repeats)")
    if out.size == 0:
        raise node.error("the sensor never scans within the scenario's frames")
    return out


def _partial(node: Node, model: MeasurementModel) -> PartialSpec:
    """``{rows: [...], probability: p}``: a strict, increasing subset of the model's rows."""
    node.mapping(("rows", "probability"))
    if not isinstance(model, LinearMeasurement):
        raise node.error(
            "'partial' needs a linear measurement model (H1, H2, H11, xyz or a matrix)"
        )
    rows_node = node.child("rows")
    items = rows_node.items()
    rows = tuple(c.integer(0, model.dim - 1) for c in items)
    if not rows or len(rows) >= model.dim:
        raise rows_node.error(
            f"needs between 1 and {model.dim - 1} of the model's {model.dim} rows, got {len(rows)}"
        )
    if any(b <= a for a, b in zip(rows, rows[1:], strict=False)):
        raise rows_node.error(f"rows must increase (no repeats), got {list(rows)}")
    H = model.H[list(rows)]
    reduced: LinearMeasurement | None = None
    if model.state == CV_2D:
        named = [m for m in NAMED_MODELS.values() if np.array_equal(m.H, H)]
        reduced = named[0] if named else measurement_model(H)
    else:  # a 3-D model: a named model that measures the same rows of its state, by name
        for m in NAMED_MODELS.values():
            try:
                bound = m.for_state(model.state) if model.state is not None else None
            except InputError:
                continue
            if bound is not None and np.array_equal(bound.H, H):
                reduced = m
                break
        if reduced is None:
            reduced = LinearMeasurement(H, state=model.state)
    probability = node.child("probability").probability()
    return PartialSpec(rows, probability, reduced)


def parse_sensor(
    s: Node, index: int, times: NDArray[np.float64], state: StateLayout = CV_2D
) -> SensorSpec:
    """One item of the ``sensors`` list, in a scenario whose truth has the state ``state``."""
    s.mapping(
        (
            "name",
            "model",
            "p_d",
            "fov",
            "clutter",
            "noise",
            "scan",
            "partial",
            "platform",
            "scores",
        )
    )
    model = parse_model(s.child("model", "H1"), state)
    platform = _platform(s.child("platform"), model, state) if s.has("platform") else None
    if platform is not None:
        for key in ("fov", "partial"):
            if s.has(key):
                raise s.error(f"a sensor on a platform has no '{key}' (the world frame's)", key)
    fov = _fov(s.child("fov"), model, state) if s.has("fov") else None
    cl = s.child("clutter", {}).mapping(("rate", "over", "uniform"))
    over = cl.child("over", "fov" if fov is not None else "region").string(["region", "fov"])
    if over == "fov" and fov is None:
        raise cl.error("clutter over the field of view needs a 'fov' for the sensor", "over")
    if isinstance(fov, Sector3D) and over == "fov":
        uniform_choices = ["measurement", "volume"]
    elif isinstance(fov, Sector) and over == "fov":
        uniform_choices = ["measurement", "area"]
    else:
        uniform_choices = []
    if cl.has("uniform") and not uniform_choices:
        raise cl.error(
            "'uniform' applies to clutter over a range-bearing or range-azimuth-elevation "
            "field of view",
            "uniform",
        )
    clutter = ClutterSpec(
        rate=cl.child("rate", 0.0).number(0.0, 1e7),
        over=over,
        uniform=cl.child("uniform", "measurement").string(uniform_choices or ["measurement"]),
    )
    noise = s.child("noise").mapping(("R",))
    return SensorSpec(
        name=s.child("name", f"sensor{index}").string(),
        model=model,
        p_d=s.child("p_d", 1.0).probability(open_low=True),
        clutter=clutter,
        noise=parse_covariance(noise.child("R"), model.dim),
        scan_frames=_schedule(s.child("scan", {}), times),
        fov=fov,
        partial=_partial(s.child("partial"), model) if s.has("partial") else None,
        platform=platform,
        scores=_scores(s.child("scores")) if s.has("scores") else None,
    )


def _mean_range(region: Region, center: tuple[float, float], n: int = 200) -> float:
    """Mean distance from ``center`` of a point uniform in ``region`` (midpoint rule)."""
    xs = region.x[0] + (np.arange(n) + 0.5) * (region.x[1] - region.x[0]) / n
    ys = region.y[0] + (np.arange(n) + 0.5) * (region.y[1] - region.y[0]) / n
    return float(np.mean(np.hypot(xs[:, None] - center[0], ys[None, :] - center[1])))


def _mean_jacobian_3d(box: Region, center: tuple[float, float, float], n: int = 64) -> float:
    """Mean of r^2 cos(elevation) = r rho (the volume element of range-azimuth-elevation
    space) over a point uniform in the box (midpoint rule)."""
    assert box.z is not None
    axes = [lo + (np.arange(n) + 0.5) * (hi - lo) / n for lo, hi in (box.x, box.y, box.z)]
    dx = axes[0][:, None, None] - center[0]
    dy = axes[1][None, :, None] - center[1]
    dz = axes[2][None, None, :] - center[2]
    rho = np.hypot(dx, dy)
    return float(np.mean(np.hypot(rho, dz) * rho))


def _linear_volume_3d(H: NDArray[np.float64], box: Region) -> float | None:
    """The volume of a box's image under a linear model on [x, y, z, vx, vy, vz] that reads
    n of the positions only, invertibly: the product of their widths x |det|."""
    if np.any(H[:, 3:] != 0) or box.z is None:
        return None
    used = [c for c in range(3) if np.any(H[:, c] != 0)]
    if len(used) != H.shape[0]:
        return None
    det = abs(float(np.linalg.det(H[:, used])))
    if det == 0:
        return None
    widths = (box.x[1] - box.x[0], box.y[1] - box.y[0], box.z[1] - box.z[0])
    return float(np.prod([widths[c] for c in used])) * det


def measurement_volume(sensor: SensorSpec, region: Region) -> float | None:
    """Volume of the sensor's clutter support in its measurement space (None if unknown).

    - linear, n = 2, H = [A 0] with A invertible: area x |det A| (H1, H2: the area);
    - linear, n = 1, H = [a 0 0 0] or [0 b 0 0]: the width of the support times |a| (|b|);
    - range-bearing over a sector: (max_range - min_range) x bearing width;
    - range-bearing over a rectangle: area / mean range (the mean of the Jacobian 1/r).

    In a 3-D scenario (a region with a z interval):

    - linear on [x, y, z, vx, vy, vz] reading n positions invertibly (xyz, and H1, H2, H11
      bound to the 3-D state): the product of those axes' widths x |det| (xyz: the volume);
    - range-bearing: as in 2-D (the x-y plane);
    - range-azimuth-elevation over a sector: (max_range - min_range) x azimuth width x
      elevation width [m rad^2];
    - range-azimuth-elevation over a box: volume / mean(r^2 cos elevation) over the box, the
      mean density of clutter uniform in the box in measurement space (as area / mean range
      in 2-D).
    """
    support = sensor.clutter_support(region)
    model = sensor.model
    if isinstance(model, RangeAzimuthElevation):
        if isinstance(support, Sector3D):
            return support.measurement_volume
        if not isinstance(support, Region) or support.z is None:
            return None
        mean_j = _mean_jacobian_3d(support, model.position)
        return support.volume / mean_j if mean_j > 0 else None
    if isinstance(model, RangeBearing):
        if isinstance(support, Sector):
            return (support.max_range - support.min_range) * support.bearing_width
        if not isinstance(support, Region):
            return None
        mean_r = _mean_range(support, model.position)
        return support.area / mean_r if mean_r > 0 else None
    if not isinstance(model, LinearMeasurement) or not isinstance(support, Region):
        return None
    if region.z is not None:  # a 3-D scenario
        try:
            H3 = model.for_state(TRUTH_3D).H
        except InputError:
            return None
        return _linear_volume_3d(H3, support)
    H = model.H
    if H.shape[1] != 4 or np.any(H[:, 2:] != 0):
        return None
    if H.shape[0] == 2:
        det = abs(float(np.linalg.det(H[:, :2])))
        return support.area * det if det > 0 else None
    if H.shape[0] == 1:
        a, b = float(H[0, 0]), float(H[0, 1])
        if b == 0 and a != 0:
            return abs(a) * (support.x[1] - support.x[0])
        if a == 0 and b != 0:
            return abs(b) * (support.y[1] - support.y[0])
    return None
