"""The measurement model's protocol, and the errors of a model that does not fit a state."""

from __future__ import annotations

from typing import Protocol, TypeGuard, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from tracker.errors import InputError
from tracker.filters.state import StateLayout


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


def does_not_fit(model_name: str, state: StateLayout, why: str) -> InputError:
    """The error of a model that cannot be bound to ``state``, naming both."""
    return InputError(
        f"measurement model {model_name!r} does not fit the motion model's state {state}: {why}",
        "model",
    )


def entry_list(names: list[str] | tuple[str, ...]) -> str:
    """``'x'``, ``'x' and 'y'``, ``'x', 'y' and 'z'``: entry names for a message."""
    quoted = [repr(n) for n in names]
    return quoted[0] if len(quoted) == 1 else ", ".join(quoted[:-1]) + " and " + quoted[-1]


def require_entries(
    model_name: str, state: StateLayout, needed: tuple[str, ...]
) -> tuple[int, ...]:
    """The indices of the entries ``needed`` in ``state``; the does-not-fit error naming the
    missing ones when it lacks any."""
    missing = [n for n in needed if not state.has(n)]
    if missing:
        why = f"it needs the entries {entry_list(needed)}, the state lacks {entry_list(missing)}"
        raise does_not_fit(model_name, state, why)
    return tuple(state.index(n) for n in needed)


#: The types whose instances passed ``isinstance(model, MeasurementModel)`` (a runtime protocol
#: check looks up every member, about 20 us; the check is made per scan and per detection).
_MODEL_TYPES: set[type] = set()


def is_measurement_model(model: object) -> TypeGuard[MeasurementModel]:
    """``isinstance(model, MeasurementModel)``, remembered per type: the protocol's members are
    a class's methods and properties (or attributes its constructor sets), so the instances of
    a type that passed once pass."""
    kind = type(model)
    if kind in _MODEL_TYPES:
        return True
    if isinstance(model, MeasurementModel):
        _MODEL_TYPES.add(kind)
        return True
    return False
