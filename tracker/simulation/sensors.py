"""The ``sensors`` section: measurement model, detection, field of view, clutter, noise, scans.

One sensor::

    - name: radar
      model: {range_bearing: {position: [0, -1500]}}   # or H1, H2, H11, {matrix: [[...]]}
      p_d: 0.8
      fov: {max_range: 3000, bearing: [0.3, 2.8]}      # or a box {x: [..], y: [..]}
      clutter: {rate: 5, over: fov, uniform: measurement}
      noise: {R: [100, 1.0e-4]}                          # or {random: {...}} per detection
      scan: {every: 2, offset: 1}                        # or {frames: [...]}, {times: [...]}
      partial: {rows: [0], probability: 0.5}             # linear models: some detections 1-D

A target is detectable only inside the field of view (everywhere when there is none). Clutter is
Poisson with mean ``rate`` per scan, uniform over the surveillance region (``over: region``) or the
field of view (``over: fov``; the default when there is a field of view). For a range-bearing
field of view ``uniform: measurement`` (default) draws clutter uniform in range x bearing and
``uniform: area`` uniform in area. Clutter of a linear sensor is z = H [p, 0, 0] for a uniform
position p (zero velocity).

With ``partial`` (linear models), each detection of a scan, target or clutter, independently
reports only the ``rows`` of its measurement with the given probability (z[rows] with the
R[rows, rows] block, as the model H[rows]: the first component of a 2-D Gaussian measurement is a
1-D Gaussian measurement), so that detections of two dimensions compete in one scan.

``measurement_volume`` is the volume of the clutter's support in the sensor's measurement
space; the tracker's default beta_FD and beta_NT of the sensor are densities per that volume.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tracker.filters.measurement import (
    NAMED_MODELS,
    LinearMeasurement,
    MeasurementModel,
    RangeBearing,
    measurement_model,
)
from tracker.nodes import Node
from tracker.simulation.covariance import CovarianceSpec, FixedCovariance, parse_covariance

TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class Region:
    """Axis-aligned rectangle [m]: the surveillance region, or a box field of view."""

    x: tuple[float, float]
    y: tuple[float, float]

    @property
    def area(self) -> float:
        """The area of the rectangle [m^2]."""
        return (self.x[1] - self.x[0]) * (self.y[1] - self.y[0])

    def sample(self, rng: np.random.Generator, n: int) -> NDArray[np.float64]:
        """n positions uniform over the rectangle, shape (n, 2)."""
        lo = np.array([self.x[0], self.y[0]])
        hi = np.array([self.x[1], self.y[1]])
        return lo + (hi - lo) * rng.random((n, 2))

    def contains(self, pos: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Which positions ``(m, 2)`` are inside (closed rectangle)."""
        return (
            (pos[:, 0] >= self.x[0])
            & (pos[:, 0] <= self.x[1])
            & (pos[:, 1] >= self.y[0])
            & (pos[:, 1] <= self.y[1])
        )


def wrap_angle(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """Angles wrapped to [-pi, pi)."""
    return (np.asarray(a) + math.pi) % TWO_PI - math.pi


@dataclass(frozen=True)
class Sector:
    """Range-bearing field of view around ``center``: range in [min_range, max_range] and
    bearing in [bearing_min, bearing_min + bearing_width] (radians, counter-clockwise from +x)."""

    center: tuple[float, float]
    min_range: float
    max_range: float
    bearing_min: float
    bearing_width: float

    def contains(self, pos: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Which positions ``(m, 2)`` are inside the sector (boundaries included)."""
        d = pos - np.asarray(self.center)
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


FieldOfView = Region | Sector


@dataclass(frozen=True)
class ClutterSpec:
    """Poisson clutter: mean ``rate`` per scan over ``over`` ('region' or 'fov'), ``uniform``
    in 'measurement' space or in 'area' (range-bearing field of view only)."""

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


@dataclass(frozen=True, eq=False)
class SensorSpec:
    """A sensor: measurement model, P_D, field of view, clutter, noise and scan schedule.

    ``scan_frames`` are the indices of the frames at which it scans (sorted).
    """

    name: str
    model: MeasurementModel
    p_d: float
    clutter: ClutterSpec
    noise: CovarianceSpec
    scan_frames: NDArray[np.intp]
    fov: FieldOfView | None = None
    partial: PartialSpec | None = None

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
        ``region``."""
        return self.fov if self.clutter.over == "fov" and self.fov is not None else region


def parse_model(node: Node) -> MeasurementModel:
    """A model name (H1, H2, H11), ``{matrix: [[...]]}`` or ``{range_bearing: {position}}``."""
    v = node.value
    if isinstance(v, str):
        return measurement_model(node.string(list(NAMED_MODELS)))
    if isinstance(v, dict):
        node.mapping(("matrix", "range_bearing"))
        if node.has("matrix") == node.has("range_bearing"):
            raise node.error("give one of 'matrix' or 'range_bearing'")
        if node.has("matrix"):
            H = node.child("matrix").array((None, 4))
            if H.shape[0] < 1 or np.linalg.matrix_rank(H) < H.shape[0]:
                raise node.error("matrix must have full row rank", "matrix")
            return measurement_model(H)
        rb = node.child("range_bearing").mapping(("position",))
        pos = rb.child("position", [0.0, 0.0]).array((2,))
        return RangeBearing(position=(float(pos[0]), float(pos[1])))
    raise node.error("expected a model name (H1, H2, H11) or a mapping with 'matrix'")


def _fov(node: Node, model: MeasurementModel) -> FieldOfView:
    node.mapping(("x", "y", "min_range", "max_range", "bearing"))
    if node.has("x") or node.has("y"):
        for key in ("min_range", "max_range", "bearing"):
            if node.has(key):
                raise node.error("a box field of view has only 'x' and 'y'", key)
        return Region(node.child("x").interval(), node.child("y").interval())
    if not isinstance(model, RangeBearing):
        raise node.error("a range-bearing field of view needs a range_bearing model; use {x, y}")
    rmin = node.child("min_range", 0.0).number(0.0)
    rmax = node.child("max_range").number(0.0, low_open=True)
    if rmax <= rmin:
        raise node.error(f"max_range {rmax:g} must be > min_range {rmin:g}", "max_range")
    bnode = node.child("bearing", [-math.pi, math.pi])
    b0, b1 = bnode.interval()
    if b1 - b0 > TWO_PI + 1e-12:
        raise bnode.error("the bearing interval is wider than 2 pi")
    return Sector(model.position, rmin, rmax, b0, min(b1 - b0, TWO_PI))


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
        raise node.error("'partial' needs a linear measurement model (H1, H2, H11 or a matrix)")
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
    named = [m for m in NAMED_MODELS.values() if np.array_equal(m.H, H)]
    reduced = named[0] if named else measurement_model(H)
    probability = node.child("probability").probability()
    return PartialSpec(rows, probability, reduced)


def parse_sensor(s: Node, index: int, times: NDArray[np.float64]) -> SensorSpec:
    """One item of the ``sensors`` list."""
    s.mapping(("name", "model", "p_d", "fov", "clutter", "noise", "scan", "partial"))
    model = parse_model(s.child("model", "H1"))
    fov = _fov(s.child("fov"), model) if s.has("fov") else None
    cl = s.child("clutter", {}).mapping(("rate", "over", "uniform"))
    over = cl.child("over", "fov" if fov is not None else "region").string(["region", "fov"])
    if over == "fov" and fov is None:
        raise cl.error("clutter over the field of view needs a 'fov' for the sensor", "over")
    if cl.has("uniform") and not (over == "fov" and isinstance(fov, Sector)):
        raise cl.error("'uniform' applies to clutter over a range-bearing field of view", "uniform")
    clutter = ClutterSpec(
        rate=cl.child("rate", 0.0).number(0.0, 1e7),
        over=over,
        uniform=cl.child("uniform", "measurement").string(["measurement", "area"]),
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
    )


def _mean_range(region: Region, center: tuple[float, float], n: int = 200) -> float:
    """Mean distance from ``center`` of a point uniform in ``region`` (midpoint rule)."""
    xs = region.x[0] + (np.arange(n) + 0.5) * (region.x[1] - region.x[0]) / n
    ys = region.y[0] + (np.arange(n) + 0.5) * (region.y[1] - region.y[0]) / n
    return float(np.mean(np.hypot(xs[:, None] - center[0], ys[None, :] - center[1])))


def measurement_volume(sensor: SensorSpec, region: Region) -> float | None:
    """Volume of the sensor's clutter support in its measurement space (None if unknown).

    - linear, n = 2, H = [A 0] with A invertible: area x |det A| (H1, H2: the area);
    - linear, n = 1, H = [a 0 0 0] or [0 b 0 0]: the width of the support times |a| (|b|);
    - range-bearing over a sector: (max_range - min_range) x bearing width;
    - range-bearing over a rectangle: area / mean range (the mean of the Jacobian 1/r).
    """
    support = sensor.clutter_support(region)
    model = sensor.model
    if isinstance(model, RangeBearing):
        if isinstance(support, Sector):
            return (support.max_range - support.min_range) * support.bearing_width
        mean_r = _mean_range(support, model.position)
        return support.area / mean_r if mean_r > 0 else None
    if not isinstance(model, LinearMeasurement) or not isinstance(support, Region):
        return None
    H = model.H
    if np.any(H[:, 2:] != 0):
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
