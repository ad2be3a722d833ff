"""Nonlinear sensors at a position: range-bearing in 2-D, range-azimuth-elevation in 3-D, with
the Jacobians of the extended Kalman filter.

Angles are in radians. In 2-D the bearing, and in 3-D the azimuth, is measured from the +x axis
towards +y (counter-clockwise seen from above); the elevation is measured from the horizontal
x-y plane, positive up (+z).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, Self

import numpy as np
from numpy.typing import NDArray

from tracker.errors import InputError
from tracker.filters.measurement.protocol import require_entries
from tracker.filters.state import CV_2D, CV_3D, StateLayout


def _wrap_angle(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """Wrap angles to [-pi, pi)."""
    return (np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi


class _SensorAt:
    """What the sensors share: the ``position`` of :attr:`ENTRIES` (checked finite), those
    entries found by name in ``state`` and bound to another state by :meth:`for_state`, and
    the residual with its angle (row 1: the bearing or the azimuth) wrapped."""

    #: The state entries of the sensor's position, in its order.
    ENTRIES: ClassVar[tuple[str, ...]]
    position: tuple[float, ...]
    name: str
    state: StateLayout

    def __post_init__(self) -> None:
        n = len(self.ENTRIES)
        pos = tuple(float(v) for v in np.asarray(self.position, dtype=float).ravel())
        if len(pos) != n or not all(math.isfinite(v) for v in pos):
            raise InputError(
                f"sensor position must be {n} finite numbers, got {self.position}", "position"
            )
        object.__setattr__(self, "position", pos)
        object.__setattr__(self, "_at", require_entries(self.name, self.state, self.ENTRIES))
        object.__setattr__(self, "_bound", {})

    def for_state(self, state: StateLayout) -> Self:
        """The same sensor on ``state`` (its entries of :attr:`ENTRIES`; others are not
        read)."""
        if state == self.state:
            return self
        hit = self._bound.get(state)  # type: ignore[attr-defined]
        if hit is None:
            hit = type(self)(self.position, self.name, state)  # type: ignore[call-arg]
            self._bound[state] = hit  # type: ignore[attr-defined]
        return hit

    @property
    def linear(self) -> bool:
        """False: the update is the EKF's, linearised at the prediction."""
        return False

    def _offsets(self, x: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
        """The position entries of ``x (..., d)`` minus the sensor's, one array an entry."""
        at: tuple[int, ...] = self._at  # type: ignore[attr-defined]
        return tuple(x[..., i] - p for i, p in zip(at, self.position, strict=True))

    def residual(self, z: NDArray[np.float64], z_pred: NDArray[np.float64]) -> NDArray:
        """z - z_pred with the angle difference of row 1 (the bearing, the azimuth) wrapped to
        [-pi, pi)."""
        d = np.asarray(z, dtype=float) - np.asarray(z_pred, dtype=float)
        d[..., 1] = _wrap_angle(d[..., 1])
        return d


@dataclass(frozen=True)
class RangeBearing(_SensorAt):
    """Nonlinear range-bearing sensor at ``position``: z = [range, bearing].

    range = |p - s|, bearing = atan2(p_y - s_y, p_x - s_x) in radians, p the target position and
    s the sensor position. The bearing residual is wrapped to [-pi, pi).

    At the sensor position itself (range 0) the bearing is undefined and the Jacobian is nan:
    a track predicted exactly there forms no pair with this sensor's detections (it counts a
    miss for the scan), and a detection of range 0 starts a track at the sensor with the prior
    covariance (one-point initiation). A negative range is rejected (:meth:`z_problem`).

    The state must have the entries x and y (a 3-D state's z is not read).
    """

    ENTRIES: ClassVar[tuple[str, ...]] = ("x", "y")
    position: tuple[float, float] = (0.0, 0.0)
    name: str = "range-bearing"
    state: StateLayout = CV_2D

    @property
    def dim(self) -> int:
        """2: range [m] and bearing [rad]."""
        return 2

    def h(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """[range, bearing] of the state's position seen from the sensor, shape (..., 2)."""
        dx, dy = self._offsets(np.asarray(x, dtype=float))
        return np.stack([np.hypot(dx, dy), np.arctan2(dy, dx)], axis=-1)

    def jacobian(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """d[range, bearing]/dx at x, shape (..., 2, d); nan at the sensor position (range 0)."""
        x = np.asarray(x, dtype=float)
        ix, iy = self._at  # type: ignore[attr-defined]
        dx, dy = self._offsets(x)
        r2 = dx * dx + dy * dy
        r = np.sqrt(r2)
        J = np.zeros(x.shape[:-1] + (2, self.state.dim))
        with np.errstate(invalid="ignore", divide="ignore"):
            J[..., 0, ix] = dx / r
            J[..., 0, iy] = dy / r
            J[..., 1, ix] = -dy / r2
            J[..., 1, iy] = dx / r2
        return J

    def z_problem(self, z: NDArray[np.float64]) -> tuple[NDArray[np.bool_], str]:
        """Detections outside the model's domain: a negative range (checked by make_scan)."""
        return np.asarray(z, dtype=float)[..., 0] < 0.0, "range must be >= 0"

    def position_guess(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        """The position sensor + range (cos bearing, sin bearing) (and 0 along z, for a 3-D
        state)."""
        z = np.asarray(z, dtype=float)
        xy = [
            self.position[0] + z[..., 0] * np.cos(z[..., 1]),
            self.position[1] + z[..., 0] * np.sin(z[..., 1]),
        ]
        rest = [np.zeros(z.shape[:-1])] * (len(self.state.axes) - 2)
        return np.stack(xy + rest, axis=-1)


@dataclass(frozen=True)
class RangeAzimuthElevation(_SensorAt):
    """Nonlinear 3-D sensor at ``position`` (px, py, pz): z = [range, azimuth, elevation].

    With d = p - s (p the target position, s the sensor position) and rho = hypot(d_x, d_y)
    the horizontal distance:

    * range = |d| [m] (3-D);
    * azimuth = atan2(d_y, d_x) [rad], from the +x axis towards +y (counter-clockwise seen
      from above), in [-pi, pi];
    * elevation = atan2(d_z, rho) [rad], from the horizontal x-y plane, positive up (+z), in
      [-pi/2, pi/2].

    The azimuth residual is wrapped to [-pi, pi); the elevation residual is not: two
    elevations in [-pi/2, pi/2] differ by at most pi, and an elevation is not periodic (beyond
    the pole it is the azimuth that turns).

    The model is singular where the azimuth is undefined: at the sensor position (range 0) and
    on the vertical through it (rho = 0, the target straight above or below the sensor). There
    h still returns numbers (the azimuth numpy's atan2(0, 0), elevation +-pi/2 on the vertical),
    but the Jacobian has nan in the x and y columns of its azimuth and elevation rows (and at
    the sensor position in its whole range row): a track predicted exactly there forms no pair
    with this sensor's detections (it counts a miss for the scan), as with
    :class:`RangeBearing`. The position guess of a detection of range 0 is the sensor position.
    A negative range or an elevation beyond +-pi/2 is rejected (:meth:`z_problem`).

    The state must have the entries x, y and z (the default is :data:`CV_3D`); they are read by
    name in any state (:meth:`for_state`).
    """

    ENTRIES: ClassVar[tuple[str, ...]] = ("x", "y", "z")
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    name: str = "range-azimuth-elevation"
    state: StateLayout = CV_3D

    @property
    def dim(self) -> int:
        """3: range [m], azimuth [rad] and elevation [rad]."""
        return 3

    def h(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """[range, azimuth, elevation] of the state's position seen from the sensor, shape
        (..., 3)."""
        dx, dy, dz = self._offsets(np.asarray(x, dtype=float))
        rho = np.hypot(dx, dy)
        return np.stack([np.hypot(rho, dz), np.arctan2(dy, dx), np.arctan2(dz, rho)], axis=-1)

    def jacobian(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """d[range, azimuth, elevation]/dx at x, shape (..., 3, d); nan where the azimuth is
        undefined (class docstring)."""
        x = np.asarray(x, dtype=float)
        ix, iy, iz = self._at  # type: ignore[attr-defined]
        dx, dy, dz = self._offsets(x)
        rho2 = dx * dx + dy * dy
        rho = np.sqrt(rho2)
        r2 = rho2 + dz * dz
        r = np.sqrt(r2)
        J = np.zeros(x.shape[:-1] + (3, self.state.dim))
        with np.errstate(invalid="ignore", divide="ignore"):
            J[..., 0, ix] = dx / r
            J[..., 0, iy] = dy / r
            J[..., 0, iz] = dz / r
            J[..., 1, ix] = -dy / rho2
            J[..., 1, iy] = dx / rho2
            el = -dz / (r2 * rho)
            J[..., 2, ix] = el * dx
            J[..., 2, iy] = el * dy
            J[..., 2, iz] = rho / r2
        return J

    def z_problem(self, z: NDArray[np.float64]) -> tuple[NDArray[np.bool_], str]:
        """Detections outside the model's domain (checked by make_scan): a negative range or
        an elevation beyond +-pi/2; the reason is that of the first of them."""
        z = np.asarray(z, dtype=float)
        negative = z[..., 0] < 0.0
        steep = np.abs(z[..., 2]) > 0.5 * math.pi
        bad = negative | steep
        if np.ravel(negative)[np.argmax(bad)]:
            return bad, "range must be >= 0"
        return bad, "elevation must be within [-pi/2, pi/2] rad"

    def position_guess(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        """The position sensor + range (cos el cos az, cos el sin az, sin el) (along x, y, z,
        the state's axes): h's inverse."""
        z = np.asarray(z, dtype=float)
        r, az, el = z[..., 0], z[..., 1], z[..., 2]
        flat = r * np.cos(el)
        return np.stack(
            [
                self.position[0] + flat * np.cos(az),
                self.position[1] + flat * np.sin(az),
                self.position[2] + r * np.sin(el),
            ],
            axis=-1,
        )
