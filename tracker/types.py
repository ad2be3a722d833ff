"""Public data types: detections in, tracks out.

A track's state has the entries of its motion model's state (``Track.layout``, a
:class:`~tracker.filters.state.StateLayout`; the paper's ``[x, y, vx, vy]`` by default), SI
units.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass, field
from numbers import Real
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tracker.errors import InputError
from tracker.filters.measurement import (
    H1,
    MeasurementModel,
    is_measurement_model,
    measurement_model,
)
from tracker.filters.state import CV_2D, StateLayout

#: Origin label of a clutter (false) detection; target-originated detections carry the truth id.
CLUTTER = -1


class TrackStatus(enum.IntEnum):
    """Lifecycle state of a track: tentative -> confirmed -> deleted (never back)."""

    TENTATIVE = 0
    CONFIRMED = 1
    DELETED = 2

    def __str__(self) -> str:
        return self.name.lower()

    def __eq__(self, other: object) -> bool:
        """Equal to its member, its integer, and its printed name: ``status == "confirmed"``."""
        if isinstance(other, str):
            return self.name.lower() == other.lower()
        return int.__eq__(self, other)  # type: ignore[return-value]

    __hash__ = enum.IntEnum.__hash__


@dataclass(frozen=True, eq=False)
class Detection:
    """One measurement of one scan.

    Parameters
    ----------
    z : array (n,)
        The measurement.
    R : array (n, n)
        Its noise covariance, symmetric positive definite.
    model : MeasurementModel
        How z relates to the state (default: the paper's H1, 2-D position).
    time : float
        Scan time [s]; ``Tracker.step`` fills it in when it is left as nan.
    sensor : str
        Name of the sensor that made it.
    origin : int | None
        The truth id it came from, ``CLUTTER`` (-1) for a false detection, None when unknown.
        Simulations fill it in so that metrics can score association; the tracker never reads it.
    score : float
        The detector's confidence (higher is surer; nan: none). A tracker with a score model
        (:mod:`tracker.lifecycle.confidence`) turns it into this detection's false-detection
        density; without one it is carried along only.
    attributes : Mapping or None
        Anything else the detector reports (a box's size and heading, a class): the tracker never
        reads it; the track that takes the detection reports it (``Track.attributes``).
    """

    z: NDArray[np.float64]
    R: NDArray[np.float64]
    model: MeasurementModel = H1
    time: float = float("nan")
    sensor: str = ""
    origin: int | None = None
    score: float = float("nan")
    attributes: Mapping[str, Any] | None = None

    def __post_init__(self) -> None:
        """Shapes and the model are checked here, where a mistake is made (values, finiteness
        and positive definiteness when the detection is stepped, naming its index)."""
        model = self.model
        if isinstance(model, str):  # a named model: "H1", "H2", "H11"
            model = measurement_model(model)
            object.__setattr__(self, "model", model)
        elif not is_measurement_model(model):
            raise InputError(
                f"model must be a measurement model (H1, H2, H11, XYZ, LinearMeasurement, "
                f"RangeBearing, RangeAzimuthElevation) or one's name, got {model!r}",
                "detection.model",
            )
        try:
            given = {name: np.asarray(getattr(self, name)) for name in ("z", "R")}
        except (TypeError, ValueError) as exc:  # ragged lists
            raise InputError(f"z and R must be arrays of numbers: {exc}", "detection") from None
        for name, a in given.items():  # a complex value would lose its imaginary part silently
            if np.iscomplexobj(a):
                raise InputError(f"{name} must be real numbers, got complex", f"detection.{name}")
        try:
            z = np.atleast_1d(np.asarray(given["z"], dtype=float))
            R = np.atleast_2d(np.asarray(given["R"], dtype=float))
        except (TypeError, ValueError) as exc:  # strings, objects
            raise InputError(f"z and R must be arrays of numbers: {exc}", "detection") from None
        n = model.dim
        if z.shape != (n,):
            raise InputError(
                f"z must have the {n} entries of model {model.name}, got shape {z.shape}",
                "detection.z",
            )
        if R.shape != (n, n):
            raise InputError(
                f"R must be {n} x {n} for model {model.name}, got shape {R.shape}", "detection.R"
            )
        object.__setattr__(self, "z", z)
        object.__setattr__(self, "R", R)
        score = self.score
        if isinstance(score, bool) or not isinstance(score, Real):
            raise InputError(f"score must be a number, got {score!r}", "detection.score")
        object.__setattr__(self, "score", float(score))
        if self.attributes is not None and not isinstance(self.attributes, Mapping):
            raise InputError(
                f"attributes must be a mapping (e.g. a dict), got {type(self.attributes).__name__}",
                "detection.attributes",
            )

    @classmethod
    def make(
        cls,
        z: ArrayLike,
        R: ArrayLike,
        model: MeasurementModel | str = H1,
        time: float = float("nan"),
        sensor: str = "",
        origin: int | None = None,
        score: float = float("nan"),
        attributes: Mapping[str, Any] | None = None,
    ) -> Detection:
        """A detection from array-likes: ``Detection.make([x, y], 25 * np.eye(2))`` is a 2-D
        position (H1) with R = 25 m^2 per axis; ``Detection.make([x], [[25.0]], H11)`` (or
        ``"H11"``) a 1-D x measurement; ``Detection.make([x, y, z], R, "xyz")`` a 3-D
        position; ``RangeBearing(position=(px, py))`` as the model a range-bearing sensor and
        ``RangeAzimuthElevation(position=(px, py, pz))`` a 3-D radar. Shapes are checked
        here; the tracker checks the values (finite, R
        symmetric positive definite) when the detection is stepped, naming its index.
        ``score`` is the detector's confidence, ``attributes`` anything else it reports."""
        return cls(z, R, model, time, sensor, origin, score, attributes)  # type: ignore[arg-type]


@dataclass(frozen=True, eq=False)
class Track:
    """A snapshot of one track after a scan.

    ``state`` (d,) and ``covariance`` (d, d) are the posterior at ``time``, their entries those
    of ``layout`` (the motion model's state). ``hits`` and ``misses``
    count scans with and without an assigned detection since birth; ``consecutive_misses`` the
    current run of misses; ``score`` the track's log-likelihood ratio (score logic) or nan.
    ``detection`` is the index, within the scan, of the detection that updated it (-1 if none);
    ``attributes`` and ``detection_score`` those of the last detection it took (None and nan
    before any detection with them); ``evidence`` the sum of l = ln g_T(s) / g_F(s) over the
    scores of its detections (a tracker with a score model; 0 without one).
    ``mode_probabilities`` (r,) are an IMM track's mode probabilities mu_j in the order of its
    model set's motions (None for a single-model tracker); its ``state`` and ``covariance``
    are then the moment-matched combination of the models' estimates (docs/imm.md).
    """

    id: int
    status: TrackStatus
    time: float
    state: NDArray[np.float64]
    covariance: NDArray[np.float64]
    hits: int
    misses: int
    consecutive_misses: int
    age: int
    score: float = float("nan")
    detection: int = -1
    birth_time: float = float("nan")
    extra: dict = field(default_factory=dict)
    layout: StateLayout = CV_2D
    attributes: Mapping[str, Any] | None = None
    detection_score: float = float("nan")
    evidence: float = 0.0
    mode_probabilities: NDArray[np.float64] | None = None

    @property
    def position(self) -> NDArray[np.float64]:
        """The position [m] along the state's axes ((x, y) or (x, y, z)); see
        ``position_std`` for how well each is known."""
        return self.state[list(self.layout.position)]

    @property
    def velocity(self) -> NDArray[np.float64]:
        """The velocity [m/s] along the state's axes (empty for a state without one)."""
        return self.state[list(self.layout.velocity)]

    @property
    def position_std(self) -> NDArray[np.float64]:
        """Standard deviations of the position entries [m]: a coordinate that no detection
        observed (a track fed only 1-D x detections) keeps the large std of its prior."""
        return np.sqrt(np.diagonal(self.covariance)[list(self.layout.position)])

    def __str__(self) -> str:
        layout = self.layout
        parts = [
            f"{a} = {p:.1f} ± {s:.1f} m"
            for a, p, s in zip(layout.axes, self.position, self.position_std, strict=True)
        ]
        if layout.velocity:
            parts.append("v = (" + ", ".join(f"{v:.1f}" for v in self.velocity) + ") m/s")
        shown = set(layout.position) | set(layout.velocity)
        for i, name in enumerate(layout.names):
            if i not in shown:
                unit = layout.unit(i)
                parts.append(f"{name} = {self.state[i]:.3g}{' ' + unit if unit else ''}")
        return (
            f"track {self.id} ({self.status}) at t = {self.time:g} s: "
            + ", ".join(parts)
            + f", {self.hits} hits, {self.misses} misses"
        )

    @property
    def confirmed(self) -> bool:
        """Whether the track is confirmed (``status == "confirmed"``)."""
        return self.status == TrackStatus.CONFIRMED
