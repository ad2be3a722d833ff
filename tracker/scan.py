"""A scan's detections, validated and grouped by measurement model for vectorised processing."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from tracker.errors import DetectionError
from tracker.filters.measurement import MeasurementModel
from tracker.linalg import PD_RTOL, is_positive_definite
from tracker.types import Detection


@dataclass(frozen=True)
class DetectionGroup:
    """Detections of one scan that share a measurement model.

    ``index (m,)`` are their positions in the scan; ``z (m, n)``; ``R (m, n, n)`` symmetric
    positive definite.
    """

    model: MeasurementModel
    index: NDArray[np.intp]
    z: NDArray[np.float64]
    R: NDArray[np.float64]


@dataclass(frozen=True)
class Scan:
    """The ``size`` detections of one scan at ``time``, grouped by measurement model."""

    time: float
    size: int
    groups: tuple[DetectionGroup, ...]

    @property
    def dims(self) -> NDArray[np.intp]:
        """Measurement dimension of every detection, shape (N_D,)."""
        out = np.zeros(self.size, dtype=np.intp)
        for g in self.groups:
            out[g.index] = g.model.dim
        return out


@runtime_checkable
class ArrayScan(Protocol):
    """A scan given as arrays, all detections with one model: ``z (m, n)``, ``R (m, n, n)``."""

    @property
    def model(self) -> MeasurementModel:
        """The measurement model of every detection of the scan."""

    @property
    def z(self) -> NDArray[np.float64]:
        """The measurements, shape (m, n)."""

    @property
    def R(self) -> NDArray[np.float64]:
        """Their noise covariances, shape (m, n, n), symmetric positive definite."""


#: Largest magnitude of an entry of z or R (in the measurement's units). The Kalman equations
#: multiply covariances (H P H^T, K R K^T, the squares of the Joseph form), so entries near the
#: float maximum (1.8e308) overflow; 1e100 leaves every product of a few of them finite while
#: no physical measurement comes near it.
MAX_MAGNITUDE = 1e100


def _symmetric(R: NDArray[np.float64]) -> NDArray[np.bool_]:
    scale = np.maximum(np.max(np.abs(R), axis=(-1, -2)), np.finfo(float).tiny)
    return np.max(np.abs(R - np.swapaxes(R, -1, -2)), axis=(-1, -2)) <= 1e-9 * scale


def _validated_group(
    model: MeasurementModel, idx: NDArray[np.intp], z: NDArray, R: NDArray
) -> DetectionGroup:
    """One model's detections, checked vectorised; errors name the scan index of the first bad
    detection."""
    # one test for both (NaN compares False): the detailed ones only to name a failure
    if not ((np.abs(z) <= MAX_MAGNITUDE).all() and (np.abs(R) <= MAX_MAGNITUDE).all()):
        finite = np.isfinite(z).all(axis=1) & np.isfinite(R).all(axis=(1, 2))
        if not finite.all():
            j = int(idx[np.argmin(finite)])
            raise DetectionError("z or R is not finite (NaN or inf)", f"detection {j}")
        big = (np.abs(z) > MAX_MAGNITUDE).any(axis=1) | (np.abs(R) > MAX_MAGNITUDE).any(axis=(1, 2))
        j = int(idx[np.argmax(big)])
        raise DetectionError(
            f"z or R has an entry beyond +-{MAX_MAGNITUDE:g}: the filter's products of such values "
            "overflow to inf and NaN",
            f"detection {j}",
        )
    sym = _symmetric(R)
    if not sym.all():
        j = int(idx[np.argmin(sym)])
        raise DetectionError("R is not symmetric", f"detection {j}")
    pd = is_positive_definite(R)
    if not pd.all():
        j = int(idx[np.argmin(pd)])
        raise DetectionError(
            f"R is not positive definite (singular to within {PD_RTOL:g}: e.g. a correlation "
            "of +-1)",
            f"detection {j}",
        )
    z_problem = getattr(model, "z_problem", None)  # a model's own domain (range >= 0)
    if callable(z_problem):
        bad, reason = z_problem(z)
        if np.any(bad):
            j = int(idx[np.argmax(bad)])
            raise DetectionError(reason, f"detection {j}")
    return DetectionGroup(model, idx, z, 0.5 * (R + np.swapaxes(R, 1, 2)))


def make_array_scan(time: float, scan: ArrayScan) -> Scan:
    """A scan of one model from arrays ``z (m, n)``, ``R (m, n, n)``, validated as make_scan."""
    model = scan.model
    n = model.dim
    z = np.asarray(scan.z, dtype=float)
    R = np.asarray(scan.R, dtype=float)
    m = z.shape[0] if z.ndim == 2 else -1
    if z.shape != (m, n) or R.shape != (m, n, n):
        raise DetectionError(
            f"arrays of shape z {z.shape}, R {R.shape}; model {model.name!r} needs "
            f"(m, {n}) and (m, {n}, {n})",
            "scan",
        )
    if m == 0:
        return Scan(float(time), 0, ())
    return Scan(float(time), m, (_validated_group(model, np.arange(m, dtype=np.intp), z, R),))


def make_scan(time: float, detections: Sequence[Detection] | ArrayScan) -> Scan:
    """Validate ``detections`` and group them by measurement model.

    Raises :class:`DetectionError` naming the detection index when a detection has a non-finite
    z or R, an entry beyond :data:`MAX_MAGNITUDE`, a shape that does not match its model's
    dimension, an R that is not symmetric positive definite
    (:func:`~tracker.linalg.is_positive_definite`: a singular R, e.g. perfectly correlated, is
    rejected), or a z outside its model's domain (a negative range).
    """
    # a list or tuple is a sequence of Detections: the (slow) protocol check only for the rest
    if not isinstance(detections, list | tuple) and isinstance(detections, ArrayScan):
        return make_array_scan(time, detections)
    dets = tuple(detections)
    by_model: dict[MeasurementModel, list[int]] = {}
    last_model, last_list = None, []  # consecutive detections of one model: no hashing
    for j, d in enumerate(dets):
        if type(d) is not Detection and not isinstance(d, Detection):
            raise DetectionError(f"expected a Detection, got {type(d).__name__}", f"detection {j}")
        n = d.model.dim
        if d.z.shape != (n,):
            raise DetectionError(
                f"z has shape {d.z.shape}, model {d.model.name!r} needs ({n},)", f"detection {j}"
            )
        if d.R.shape != (n, n):
            raise DetectionError(
                f"R has shape {d.R.shape}, model {d.model.name!r} needs ({n}, {n})",
                f"detection {j}",
            )
        if d.model is not last_model:
            last_model, last_list = d.model, by_model.setdefault(d.model, [])
        last_list.append(j)
    groups = []
    for model, idx_list in by_model.items():  # one model: one shape, so np.array stacks
        z = np.array([dets[j].z for j in idx_list], dtype=float)
        R = np.array([dets[j].R for j in idx_list], dtype=float)
        groups.append(_validated_group(model, np.asarray(idx_list, dtype=np.intp), z, R))
    return Scan(float(time), len(dets), tuple(groups))
