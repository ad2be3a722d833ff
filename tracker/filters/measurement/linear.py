"""Linear measurement models h(x) = H x: the paper's H1, H2 and H11, the 3-D position ``xyz``,
or any matrix, bound to a state by its entries' names; the named models."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tracker.errors import InputError, did_you_mean, shown
from tracker.filters.measurement.protocol import does_not_fit, entry_list
from tracker.filters.state import CV_2D, CV_3D, StateLayout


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
                raise does_not_fit(
                    self.name,
                    state,
                    f"its H has {self.H.shape[1]} columns, the state {state.dim} entries",
                )
            H = self.H
        else:
            read = [c for c in range(self.H.shape[1]) if np.any(self.H[:, c])]
            missing = [self.state.names[c] for c in read if not state.has(self.state.names[c])]
            if missing:
                raise does_not_fit(
                    self.name, state, f"it measures {entry_list(missing)}, which the state lacks"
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

#: 2-D position and velocity, z = (x, y, vx, vy): a report that carries its own velocity, such
#: as AIS's position with its speed and course over ground
#: (:func:`tracker.formats.surveillance.ground_velocity`).
XY_VXVY = LinearMeasurement(
    np.eye(4), name="xy-vxvy", description="2-D position and velocity: z = (x, y, vx, vy)"
)

#: The linear models by name, as scenario files and recordings give them.
NAMED_MODELS: dict[str, LinearMeasurement] = {
    "H1": H1,
    "H2": H2,
    "H11": H11,
    "xyz": XYZ,
    "xy-vxvy": XY_VXVY,
}


def measurement_model(spec: str | ArrayLike) -> LinearMeasurement:
    """A named model ('H1', 'H2', 'H11', 'xyz', 'xy-vxvy') or a linear model from an explicit (n, 4)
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
