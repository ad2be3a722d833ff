"""Measurement models: linear H (the paper's H1, H2, H11, 3-D position ``xyz``, or any matrix),
range-bearing (2-D) and range-azimuth-elevation (3-D).

Every detection carries its own model and its own covariance R, so one scan may mix 1-D and 2-D
detections and linear and nonlinear sensors (docs/architecture.md, "One scan"). Models are frozen,
hashable values: detections that share a model are grouped and processed as one batch.

All functions are vectorised over leading dimensions of the state ``x (..., d)``. A model is
defined on a state layout (:class:`~tracker.filters.state.StateLayout`; the paper's
``[x, y, vx, vy]`` unless it says otherwise) and is bound to the tracker's own state by
:meth:`MeasurementModel.for_state`: H1 measures the entries named x and y of whatever state
the motion model has, so one detection type serves 2-D and 3-D trackers alike.

Angles are in radians. In 2-D the bearing, and in 3-D the azimuth, is measured from the +x axis
towards +y (counter-clockwise seen from above); the elevation is measured from the horizontal
x-y plane, positive up (+z).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tracker.errors import InputError, did_you_mean, shown
from tracker.filters.state import CV_2D, CV_3D, StateLayout

# The 3-D models (XYZ, RangeAzimuthElevation) are defined on CV_3D and measure its entries by
# name in any state that has them.


@runtime_checkable
class MeasurementModel(Protocol):
    """z = h(x) + r, r ~ N(0, R). ``jacobian`` is H = dh/dx (constant for a linear model)."""

    @property
    def name(self) -> str:
        """The model's name, as scenario files and recordings give it ("H1", "range-bearing")."""

    @property
    def dim(self) -> int:
        """n, the dimension of z."""

    @property
    def linear(self) -> bool:
        """Whether h is linear (H x): then the Kalman update is exact, not an EKF."""

    @property
    def state(self) -> StateLayout | None:
        """The state layout the model's h acts on (None: any state of the width of its H)."""

    def for_state(self, state: StateLayout) -> MeasurementModel:
        """The same measurement of the state ``state`` (entries found by name); InputError
        naming both when the state lacks an entry the model measures."""

    def h(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """The predicted measurement h(x), shape (..., n), for states x (..., d)."""

    def jacobian(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """H = dh/dx at x, shape (..., n, d) (the matrix itself for a linear model)."""

    def residual(self, z: NDArray[np.float64], z_pred: NDArray[np.float64]) -> NDArray:
        """The innovation z - z_pred in the model's space, shape (..., n) (angles wrapped where the
        model has them)."""

    def position_guess(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        """A position (..., s) consistent with z, along the state's axes (``state.axes``, s of
        them), where one-point initiation centres its prior."""


def _does_not_fit(model_name: str, state: StateLayout, why: str) -> InputError:
    """The error of a model that cannot be bound to ``state``, naming both."""
    return InputError(
        f"measurement model {model_name!r} does not fit the motion model's state {state}: {why}",
        "model",
    )


def _entries(names: list[str] | tuple[str, ...]) -> str:
    """``'x'``, ``'x' and 'y'``, ``'x', 'y' and 'z'``: entry names for a message."""
    quoted = [repr(n) for n in names]
    return quoted[0] if len(quoted) == 1 else ", ".join(quoted[:-1]) + " and " + quoted[-1]


def _require(model_name: str, state: StateLayout, needed: tuple[str, ...]) -> tuple[int, ...]:
    """The indices of the entries ``needed`` in ``state``; the does-not-fit error naming the
    missing ones when it lacks any."""
    missing = [n for n in needed if not state.has(n)]
    if missing:
        why = f"it needs the entries {_entries(needed)}, the state lacks {_entries(missing)}"
        raise _does_not_fit(model_name, state, why)
    return tuple(state.index(n) for n in needed)


@dataclass(frozen=True, eq=False)
class LinearMeasurement:
    """h(x) = H x for a fixed (n, d) matrix H over the entries of ``state``.

    With ``state`` given (the named models are on the paper's ``[x, y, vx, vy]``), the model
    measures those entries by name in any state that has them (:meth:`for_state`). With
    ``state=None`` its H is over whatever state it is used with, whose width must be H's.

    The named models (``tracker.H1``, ``H2``, ``H11``; by name in scenario files and
    recordings):

    * ``H1``: 2-D position, z = (x, y);
    * ``H2``: sheared 2-D position, z = (x - y, y) (the paper's second model);
    * ``H11``: 1-D, z = x only: y is not observed (a track started from it knows y only through
      its prior, shown by its y variance);
    * ``xyz`` (``tracker.filters.measurement.XYZ``, on :data:`CV_3D`): 3-D position,
      z = (x, y, z).

    ``LinearMeasurement([[1, 0, 0, 0]], name="x-only")`` is any other linear model.
    """

    H: NDArray[np.float64]
    name: str = "linear"
    description: str = ""
    state: StateLayout | None = CV_2D

    def __post_init__(self) -> None:
        H = np.array(self.H, dtype=float)
        if H.ndim == 1:
            H = H[None, :]
        d = self.state.dim if self.state is not None else (H.shape[-1] if H.ndim == 2 else 0)
        if H.ndim != 2 or H.shape[1] != d or H.shape[0] < 1 or d < 1:
            want = (
                f"(n, {d}), one column per entry of the state {self.state}"
                if self.state is not None
                else "(n, d)"
            )
            raise InputError(
                f"H must have shape {want}, got {np.shape(self.H)} (model {self.name!r})", "H"
            )
        if not np.all(np.isfinite(H)):
            raise InputError("H must be finite", "H")
        H.setflags(write=False)
        object.__setattr__(self, "H", H)
        key = (H.shape, H.tobytes(), None if self.state is None else self.state.names)
        object.__setattr__(self, "_key", key)
        object.__setattr__(self, "_bound", {})
        # Minimum-norm position solution of H[:, position] p = z, to seed one-point initiation
        # (the first two columns of a model of no stated state).
        cols = list(self.state.position) if self.state is not None else [0, 1][: H.shape[1]]
        object.__setattr__(self, "_pos_pinv", np.linalg.pinv(H[:, cols]))

    def for_state(self, state: StateLayout) -> LinearMeasurement:
        """The model on ``state``: itself when it is on that state already; H's columns moved
        to the entries of the same names (an entry H does not read need not exist there)."""
        if state == self.state:
            return self
        hit = self._bound.get(state)  # type: ignore[attr-defined]
        if hit is not None:
            return hit
        if self.state is None:
            if self.H.shape[1] != state.dim:
                raise _does_not_fit(
                    self.name,
                    state,
                    f"its H has {self.H.shape[1]} columns, the state {state.dim} entries",
                )
            H = self.H
        else:
            read = [c for c in range(self.H.shape[1]) if np.any(self.H[:, c])]
            missing = [self.state.names[c] for c in read if not state.has(self.state.names[c])]
            if missing:
                raise _does_not_fit(
                    self.name, state, f"it measures {_entries(missing)}, which the state lacks"
                )
            H = np.zeros((self.H.shape[0], state.dim))
            for c in read:
                H[:, state.index(self.state.names[c])] = self.H[:, c]
        bound = LinearMeasurement(H, self.name, self.description, state)
        self._bound[state] = bound  # type: ignore[attr-defined]
        return bound

    @property
    def dim(self) -> int:
        """n, the number of rows of H."""
        return int(self.H.shape[0])

    @property
    def linear(self) -> bool:
        """True: the Kalman update is exact."""
        return True

    def h(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """H x, shape (..., n)."""
        return np.asarray(x) @ self.H.T

    def jacobian(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """H itself, broadcast to (..., n, d)."""
        x = np.asarray(x)
        return np.broadcast_to(self.H, x.shape[:-1] + self.H.shape)

    def residual(self, z: NDArray[np.float64], z_pred: NDArray[np.float64]) -> NDArray:
        """z - z_pred."""
        return np.asarray(z) - np.asarray(z_pred)

    def position_guess(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        """The minimum-norm position p with H[:, position] p = z, along the state's axes (z
        itself for H1 on a 2-D state; x with y = 0 for H11)."""
        return np.asarray(z) @ self._pos_pinv.T  # type: ignore[attr-defined]

    def __hash__(self) -> int:
        return hash(self._key)  # type: ignore[attr-defined]

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, LinearMeasurement):
            return NotImplemented
        return self._key == other._key  # type: ignore[attr-defined]

    def __repr__(self) -> str:
        on = "" if self.state is None else f", state={self.state}"
        return f"LinearMeasurement(name={self.name!r}, H={self.H.tolist()}{on})"


def _wrap_angle(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """Wrap angles to [-pi, pi)."""
    return (np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class RangeBearing:
    """Nonlinear range-bearing sensor at ``position``: z = [range, bearing].

    range = |p - s|, bearing = atan2(p_y - s_y, p_x - s_x) in radians, p the target position and
    s the sensor position. The bearing residual is wrapped to [-pi, pi).

    At the sensor position itself (range 0) the bearing is undefined and the Jacobian is nan:
    a track predicted exactly there forms no pair with this sensor's detections (it counts a
    miss for the scan), and a detection of range 0 starts a track at the sensor with the prior
    covariance (one-point initiation). A negative range is rejected (:meth:`z_problem`).
    """

    position: tuple[float, float] = (0.0, 0.0)
    name: str = "range-bearing"
    state: StateLayout = CV_2D

    def __post_init__(self) -> None:
        pos = tuple(float(v) for v in np.asarray(self.position, dtype=float).ravel())
        if len(pos) != 2 or not all(math.isfinite(v) for v in pos):
            raise InputError(
                f"sensor position must be 2 finite numbers, got {self.position}", "position"
            )
        object.__setattr__(self, "position", pos)
        object.__setattr__(self, "_xy", _require(self.name, self.state, ("x", "y")))
        object.__setattr__(self, "_bound", {})

    def for_state(self, state: StateLayout) -> RangeBearing:
        """The same sensor on ``state`` (its entries x and y; a 3-D state's z is not read)."""
        if state == self.state:
            return self
        hit = self._bound.get(state)  # type: ignore[attr-defined]
        if hit is None:
            hit = RangeBearing(self.position, self.name, state)
            self._bound[state] = hit  # type: ignore[attr-defined]
        return hit

    @property
    def dim(self) -> int:
        """2: range [m] and bearing [rad]."""
        return 2

    @property
    def linear(self) -> bool:
        """False: the update is the EKF's, linearised at the prediction."""
        return False

    def h(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """[range, bearing] of the state's position seen from the sensor, shape (..., 2)."""
        x = np.asarray(x, dtype=float)
        ix, iy = self._xy  # type: ignore[attr-defined]
        dx = x[..., ix] - self.position[0]
        dy = x[..., iy] - self.position[1]
        return np.stack([np.hypot(dx, dy), np.arctan2(dy, dx)], axis=-1)

    def jacobian(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """d[range, bearing]/dx at x, shape (..., 2, d); nan at the sensor position (range 0)."""
        x = np.asarray(x, dtype=float)
        ix, iy = self._xy  # type: ignore[attr-defined]
        dx = x[..., ix] - self.position[0]
        dy = x[..., iy] - self.position[1]
        r2 = dx * dx + dy * dy
        r = np.sqrt(r2)
        J = np.zeros(x.shape[:-1] + (2, self.state.dim))
        with np.errstate(invalid="ignore", divide="ignore"):
            J[..., 0, ix] = dx / r
            J[..., 0, iy] = dy / r
            J[..., 1, ix] = -dy / r2
            J[..., 1, iy] = dx / r2
        return J

    def residual(self, z: NDArray[np.float64], z_pred: NDArray[np.float64]) -> NDArray:
        """z - z_pred with the bearing difference wrapped to [-pi, pi)."""
        d = np.asarray(z, dtype=float) - np.asarray(z_pred, dtype=float)
        d[..., 1] = _wrap_angle(d[..., 1])
        return d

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
class RangeAzimuthElevation:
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

    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    name: str = "range-azimuth-elevation"
    state: StateLayout = CV_3D

    def __post_init__(self) -> None:
        pos = tuple(float(v) for v in np.asarray(self.position, dtype=float).ravel())
        if len(pos) != 3 or not all(math.isfinite(v) for v in pos):
            raise InputError(
                f"sensor position must be 3 finite numbers, got {self.position}", "position"
            )
        object.__setattr__(self, "position", pos)
        object.__setattr__(self, "_xyz", _require(self.name, self.state, ("x", "y", "z")))
        object.__setattr__(self, "_bound", {})

    def for_state(self, state: StateLayout) -> RangeAzimuthElevation:
        """The same sensor on ``state`` (its entries x, y and z)."""
        if state == self.state:
            return self
        hit = self._bound.get(state)  # type: ignore[attr-defined]
        if hit is None:
            hit = RangeAzimuthElevation(self.position, self.name, state)
            self._bound[state] = hit  # type: ignore[attr-defined]
        return hit

    @property
    def dim(self) -> int:
        """3: range [m], azimuth [rad] and elevation [rad]."""
        return 3

    @property
    def linear(self) -> bool:
        """False: the update is the EKF's, linearised at the prediction."""
        return False

    def _offsets(
        self, x: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        ix, iy, iz = self._xyz  # type: ignore[attr-defined]
        return (
            x[..., ix] - self.position[0],
            x[..., iy] - self.position[1],
            x[..., iz] - self.position[2],
        )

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
        ix, iy, iz = self._xyz  # type: ignore[attr-defined]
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

    def residual(self, z: NDArray[np.float64], z_pred: NDArray[np.float64]) -> NDArray:
        """z - z_pred with the azimuth difference wrapped to [-pi, pi) (the elevation's is
        not wrapped: class docstring)."""
        d = np.asarray(z, dtype=float) - np.asarray(z_pred, dtype=float)
        d[..., 1] = _wrap_angle(d[..., 1])
        return d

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


#: The paper's 2-D position measurement (eq_measurement_models).
H1 = LinearMeasurement(
    np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0]]), name="H1", description="2-D position: z = (x, y)"
)
#: The paper's sheared 2-D position measurement (eq_measurement_models).
H2 = LinearMeasurement(
    np.array([[1.0, -1.0, 0, 0], [0, 1.0, 0, 0]]),
    name="H2",
    description="sheared 2-D position: z = (x - y, y)",
)
#: The paper's 1-D measurement: the first row of H1 (tables 3 and 4 of the paper).
H11 = LinearMeasurement(
    np.array([[1.0, 0, 0, 0]]), name="H11", description="1-D: z = x, y not observed"
)

#: 3-D position, z = (x, y, z), on the 3-D state :data:`CV_3D` (any state with x, y and z).
XYZ = LinearMeasurement(
    np.hstack([np.eye(3), np.zeros((3, 3))]),
    name="xyz",
    description="3-D position: z = (x, y, z)",
    state=CV_3D,
)

#: The linear models by name, as scenario files and recordings give them.
NAMED_MODELS: dict[str, LinearMeasurement] = {"H1": H1, "H2": H2, "H11": H11, "xyz": XYZ}


def measurement_model(spec: str | ArrayLike) -> LinearMeasurement:
    """A named model ('H1', 'H2', 'H11', 'xyz') or a linear model from an explicit (n, 4)
    matrix over the paper's state."""
    if isinstance(spec, str):
        try:
            return NAMED_MODELS[spec]
        except KeyError:
            hint = did_you_mean(spec, list(NAMED_MODELS))
            raise InputError(
                f"unknown measurement model {shown(spec)} (known: {', '.join(NAMED_MODELS)}){hint}",
                "model",
            ) from None
    return LinearMeasurement(np.asarray(spec, dtype=float))
