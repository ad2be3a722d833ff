"""Measurement models: linear H (the paper's H1, H2, H11, or any matrix) and range-bearing.

Every detection carries its own model and its own covariance R, so one scan may mix 1-D and 2-D
detections and linear and nonlinear sensors (docs/architecture.md, "One scan"). Models are frozen,
hashable values: detections that share a model are grouped and processed as one batch.

All functions are vectorised over leading dimensions of the state ``x (..., d)``. A model is
defined on a state layout (:class:`~tracker.filters.state.StateLayout`; the paper's
``[x, y, vx, vy]`` unless it says otherwise) and is bound to the tracker's own state by
:meth:`MeasurementModel.for_state`: H1 measures the entries named x and y of whatever state
the motion model has, so one detection type serves 2-D and 3-D trackers alike.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tracker.errors import InputError, did_you_mean, shown
from tracker.filters.state import CV_2D, StateLayout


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
    return InputError(
        f"measurement model {model_name!r} does not fit the motion model's state {state}: {why}",
        "model",
    )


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
      its prior, shown by its y variance).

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
            want = f"(n, {d})" if self.state is not None else "(n, d)"
            raise InputError(f"H must have shape {want}, got {np.shape(self.H)}", "H")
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
                    self.name, state, f"its H has {self.H.shape[1]} columns, not {state.dim}"
                )
            H = self.H
        else:
            H = np.zeros((self.H.shape[0], state.dim))
            for c, entry in enumerate(self.state.names):
                if not np.any(self.H[:, c]):
                    continue
                if not state.has(entry):
                    raise _does_not_fit(self.name, state, f"it measures {entry!r}")
                H[:, state.index(entry)] = self.H[:, c]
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
        if not (self.state.has("x") and self.state.has("y")):
            raise _does_not_fit(self.name, self.state, "it needs the entries x and y")
        object.__setattr__(self, "_xy", (self.state.index("x"), self.state.index("y")))

    def for_state(self, state: StateLayout) -> RangeBearing:
        """The same sensor on ``state`` (its entries x and y)."""
        if state == self.state:
            return self
        return RangeBearing(self.position, self.name, state)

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

NAMED_MODELS: dict[str, LinearMeasurement] = {"H1": H1, "H2": H2, "H11": H11}


def measurement_model(spec: str | ArrayLike) -> LinearMeasurement:
    """A named model ('H1', 'H2', 'H11') or a linear model from an explicit (n, 4) matrix over
    the paper's state."""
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
