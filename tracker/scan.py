"""A scan's detections, validated and grouped by measurement model for vectorised processing."""

from __future__ import annotations

import math
import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, Protocol, TypeGuard, cast, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from tracker.errors import DetectionError, InputError
from tracker.filters.measurement import (
    LinearMeasurement,
    MeasurementModel,
    is_measurement_model,
    measurement_model,
)
from tracker.filters.state import CV_2D, StateLayout
from tracker.linalg import PD_RTOL, is_positive_definite
from tracker.pose import Pose
from tracker.types import Detection


@dataclass(frozen=True)
class DetectionGroup:
    """Detections of one scan that share a measurement model.

    ``model`` is bound to the scan's state (:meth:`MeasurementModel.for_state
    <tracker.filters.measurement.MeasurementModel>`); ``index (m,)`` are their positions in the
    scan; ``z (m, n)``; ``R (m, n, n)`` symmetric positive definite.
    """

    model: MeasurementModel
    index: NDArray[np.intp]
    z: NDArray[np.float64]
    R: NDArray[np.float64]


@dataclass(frozen=True)
class Scan:
    """The ``size`` detections of one scan at ``time``, grouped by measurement model, for
    tracks of the state ``state``. ``score (size,)``: each detection's confidence (nan for
    none), None when no detection has one; ``attributes``: each detection's attributes, None
    when no detection has any."""

    time: float
    size: int
    groups: tuple[DetectionGroup, ...]
    state: StateLayout = CV_2D
    score: NDArray[np.float64] | None = None
    attributes: tuple[Mapping[str, Any] | None, ...] | None = None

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
        """Their noise covariances, shape (m, n, n), symmetric positive definite.

        An array scan may also have ``score (m,)`` (the detector's confidences) and
        ``attributes`` (m mappings, or None each); both are optional."""


#: Largest magnitude of an entry of z or R (in the measurement's units). The Kalman equations
#: multiply covariances (H P H^T, K R K^T, the squares of the Joseph form), so entries near the
#: float maximum (1.8e308) overflow; 1e100 leaves every product of a few of them finite while
#: no physical measurement comes near it.
MAX_MAGNITUDE = 1e100


_TINY = float(np.finfo(float).tiny)


def _asymmetry(R: NDArray[np.float64]) -> NDArray[np.float64]:
    """R - R^T's entries that can be nonzero, per matrix of a stack (m, n, n): for n = 2 the
    one R_01 - R_10 (the others are 0 or its negative), shape (m,); else (m, n * n)."""
    m, n = R.shape[0], R.shape[-1]
    if n == 2:
        return R[:, 0, 1] - R[:, 1, 0]
    return (R - np.swapaxes(R, -1, -2)).reshape(m, n * n)


def _symmetric(
    R: NDArray[np.float64], abs_R: NDArray[np.float64], asym: NDArray[np.float64]
) -> NDArray[np.bool_]:
    """max |R - R^T| <= 1e-9 max |R| per matrix of a stack (m, n, n) of finite matrices;
    ``abs_R = |R|``, ``asym = _asymmetry(R)``."""
    m, n = R.shape[0], R.shape[-1]
    scale = np.maximum(abs_R.reshape(m, n * n).max(axis=1), _TINY)
    dev = np.abs(asym) if asym.ndim == 1 else np.abs(asym).max(axis=1)
    return dev <= 1e-9 * scale


def not_pd_reason(R: NDArray[np.float64], what: str = "R") -> str:
    """Why the symmetric matrix ``R`` failed :func:`~tracker.linalg.is_positive_definite`:
    indefinite (a negative eigenvalue beyond rounding: not a covariance at all) or singular
    (a zero eigenvalue to within the test's ``PD_RTOL``, e.g. a correlation of +-1), with its
    smallest eigenvalue. The verdict is taken on the correlation matrix ``D^-1/2 R D^-1/2``
    (positive diagonal), so that it does not depend on units, as the test itself does not."""
    R = np.asarray(R, dtype=float)
    S = 0.5 * (R + R.T)
    smallest = float(np.linalg.eigvalsh(S)[0])
    diag = np.diag(S)
    if np.any(diag < 0):
        indefinite = True
    else:
        d = np.sqrt(np.where(diag > 0, diag, 1.0))
        corr_min = float(np.linalg.eigvalsh(S / np.outer(d, d))[0])
        indefinite = corr_min < -PD_RTOL * S.shape[0]
    if indefinite:
        return (
            f"{what} is not positive definite: indefinite (smallest eigenvalue {smallest:.6g}),"
            " not a covariance"
        )
    return (
        f"{what} is not positive definite: singular to within {PD_RTOL:g} (smallest eigenvalue"
        f" {smallest:.3g}), e.g. a correlation of +-1"
    )


def bind_model(model: MeasurementModel, state: StateLayout, where: str) -> MeasurementModel:
    """``model`` on ``state`` (its ``for_state``; a model without one is taken as it is), a
    model that does not fit the state a DetectionError naming ``where``."""
    bind = getattr(model, "for_state", None)
    if not callable(bind):
        return model
    try:
        return bind(state)
    except InputError as exc:
        raise DetectionError(exc.detail, where) from None


def _validated_group(
    model: MeasurementModel, idx: NDArray[np.intp], z: NDArray, R: NDArray, owned: bool = False
) -> DetectionGroup:
    """One model's detections, checked vectorised; errors name the scan index of the first bad
    detection. ``owned``: R is a new array of the scan's own (not a caller's), kept as it is
    when it is exactly symmetric. An R that repeats one matrix already found valid (a
    configured R broadcast over the detections, :func:`_is_known_shared_R`) is not tested
    again: only z is."""
    known = _known_shared_R(R)
    if known is not None and np.abs(z).max() <= MAX_MAGNITUDE:
        _check_z_domain(model, idx, z)
        return DetectionGroup(model, idx, z, known)
    # one test for both (a NaN maximum compares False): the detailed ones only to name a failure
    abs_R = np.abs(R)
    if not (np.abs(z).max() <= MAX_MAGNITUDE and abs_R.max() <= MAX_MAGNITUDE):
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
    asym = _asymmetry(R)
    exact = not asym.any()  # the common case: nothing to test and nothing to symmetrize
    if not exact:
        sym = _symmetric(R, abs_R, asym)
        if not sym.all():
            j = int(idx[np.argmin(sym)])
            raise DetectionError("R is not symmetric", f"detection {j}")
    pd = is_positive_definite(R)
    if not pd.all():
        k = int(np.argmin(pd))
        raise DetectionError(not_pd_reason(R[k]), f"detection {int(idx[k])}")
    _check_z_domain(model, idx, z)
    # an exactly symmetric R is its own symmetrisation (0.5 * (a + a) == a below the
    # magnitude bound); a caller's array is copied all the same, the scan owns its R
    if not exact:
        R = 0.5 * (R + np.swapaxes(R, -1, -2))
    elif _shared_key(R) is not None:
        R = _remember_shared_R(R)
    elif not owned:
        R = R.copy()
    return DetectionGroup(model, idx, z, R)


def _check_z_domain(model: MeasurementModel, idx: NDArray[np.intp], z: NDArray) -> None:
    """A DetectionError naming the first detection whose z is outside the model's own domain
    (its ``z_problem``: a range >= 0), if the model has one."""
    z_problem = getattr(model, "z_problem", None)
    if callable(z_problem):
        bad, reason = z_problem(z)
        if np.any(bad):
            j = int(idx[np.argmax(bad)])
            raise DetectionError(reason, f"detection {j}")


#: The matrices (shape and bytes) that passed every R test exactly symmetric, as one matrix
#: repeated over a scan's detections (:func:`_remember_shared_R`), each with the scans' own
#: copy of it broadcast over some detections (read-only, stride 0: the steps can tell that the
#: detections share it, e.g. the one-point initiation's one gain); at most
#: :data:`_SHARED_R_MEMORY` of them, the oldest forgotten first.
_valid_shared_R: dict[tuple[tuple[int, ...], bytes], NDArray[np.float64]] = {}
_SHARED_R_MEMORY = 32
_shared_R_lock = threading.Lock()


def _shared_key(R: NDArray) -> tuple[tuple[int, ...], bytes] | None:
    """The key of the one matrix that ``R (m, n, n)`` repeats over its detections (a float
    array broadcast along its first axis, stride 0), None for any other R."""
    if R.ndim != 3 or R.shape[0] == 0 or R.strides[0] != 0 or R.dtype != np.float64:
        return None
    return R.shape[1:], R[0].tobytes()


def _is_known_shared_R(R: NDArray) -> bool:
    """Whether ``R`` repeats one matrix that passed the R tests before (finite, within
    :data:`MAX_MAGNITUDE`, exactly symmetric, positive definite): the same matrix passes them
    again, so a configured R given with every scan is tested once."""
    return _known_shared_R(R) is not None


def _known_shared_R(R: NDArray) -> NDArray[np.float64] | None:
    """The scan's own R for an ``R (m, n, n)`` that repeats a matrix known to be valid
    (:func:`_is_known_shared_R`): that matrix's copy broadcast over m detections; None
    otherwise."""
    key = _shared_key(R)
    own = None if key is None else _valid_shared_R.get(key)
    if own is None:
        return None
    return own[: R.shape[0]] if own.shape[0] >= R.shape[0] else _remember_shared_R(R)


def _remember_shared_R(R: NDArray) -> NDArray[np.float64]:
    """Remember the matrix that ``R (m, n, n)`` repeats (which has just passed the R tests
    exactly symmetric); the scan's own R for it: a copy of the matrix broadcast over the m
    detections (read-only)."""
    key = _shared_key(R)
    assert key is not None
    # broadcast over more detections than this scan's: later scans take its first rows
    own = np.broadcast_to(R[0].copy(), (max(64, 2 * R.shape[0]),) + R.shape[1:])
    with _shared_R_lock:  # (scans made in several threads)
        if key not in _valid_shared_R and len(_valid_shared_R) >= _SHARED_R_MEMORY:
            _valid_shared_R.pop(next(iter(_valid_shared_R)), None)
        _valid_shared_R[key] = own
    return own[: R.shape[0]]


def _scan_model(model: object) -> MeasurementModel:
    """An array scan's model: a measurement model or one's name (``"H1"``), as
    :meth:`Detection.make <tracker.types.Detection.make>` takes it."""
    if isinstance(model, str):
        try:
            return measurement_model(model)
        except InputError as exc:
            raise DetectionError(exc.detail, "scan.model") from None
    if not is_measurement_model(model):
        raise DetectionError(
            "model must be a measurement model (H1, H2, H11, XYZ, LinearMeasurement, RangeBearing,"
            f" RangeAzimuthElevation) or one's name, got {type(model).__name__}",
            "scan.model",
        )
    return model


def _real_array(values: object, what: str) -> NDArray[np.float64]:
    """``values`` (an array scan's z or R) as floats; a complex entry (its imaginary part would
    be dropped) or a non-numeric one (a string, None) is a DetectionError naming the first
    detection that has one."""
    try:
        a = np.asarray(values)
    except (TypeError, ValueError) as exc:  # ragged nesting
        raise DetectionError(f"{what} is not an array of numbers: {exc}", "scan") from None
    if a.dtype.kind in "iuf":
        return a.astype(float, copy=False)
    if a.dtype.kind == "c" and a.ndim >= 1 and a.shape[0]:
        imag = np.abs(a.imag.reshape(a.shape[0], -1)).max(axis=1, initial=0.0)
        j = int(np.argmax(imag != 0))  # the first with an imaginary part (0 if none has one)
        raise DetectionError(
            f"{what} is complex ({a.dtype}): z and R are real; the imaginary part would be lost",
            f"detection {j}",
        )
    rows = a.reshape(a.shape[0], -1) if a.ndim >= 1 and a.shape[0] else a.reshape(1, -1)
    for j, row in enumerate(rows):
        for v in row.tolist():
            if isinstance(v, complex) or np.iscomplexobj(v):
                raise DetectionError(
                    f"{what} has a complex entry {v!r}: z and R are real", f"detection {j}"
                )
            if isinstance(v, bool | np.bool_) or not isinstance(v, int | float | np.number):
                raise DetectionError(
                    f"{what} has an entry that is not a number: {v!r:.40}", f"detection {j}"
                )
    return a.astype(float)


def _array_parts(
    scan: ArrayScan, where: str
) -> tuple[
    MeasurementModel,
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64] | None,
    tuple[Mapping[str, Any] | None, ...] | None,
]:
    """An array scan's model, z (m, n), R (m, n, n), scores and attributes, checked; a shape
    that does not fit the model is an error at ``where``."""
    model = _scan_model(scan.model)
    n = model.dim
    z = _real_array(scan.z, "z")
    R = _real_array(scan.R, "R")
    m = z.shape[0] if z.ndim == 2 else -1
    if z.shape != (m, n) or R.shape != (m, n, n):
        raise DetectionError(
            f"arrays of shape z {z.shape}, R {R.shape}; model {model.name!r} needs "
            f"(m, {n}) and (m, {n}, {n})",
            where,
        )
    score, attributes = _extras(m, getattr(scan, "score", None), getattr(scan, "attributes", None))
    return model, z, R, score, attributes


def make_array_scan(time: float, scan: ArrayScan, state: StateLayout = CV_2D) -> Scan:
    """A scan of one model from arrays ``z (m, n)``, ``R (m, n, n)``, validated as make_scan.
    The model may be named (``"H1"``), as for :meth:`Detection.make
    <tracker.types.Detection.make>`; complex or non-numeric entries of z or R are refused with
    the index of their detection."""
    model, z, R, score, attributes = _array_parts(scan, "scan")
    m = z.shape[0]
    if m == 0:
        return Scan(float(time), 0, (), state)
    model = bind_model(model, state, "scan")
    group = _validated_group(model, np.arange(m, dtype=np.intp), z, R)
    return Scan(float(time), m, (group,), state, score, attributes)


def make_array_scans(time: float, scans: Sequence[object], state: StateLayout = CV_2D) -> Scan:
    """One scan from several array scans at one time, e.g. one per measurement model (reports
    with and without a height): their detections in order, the first scan's first, indexed
    across all of them as the errors name them. Every item must be an array scan (named
    ``scan[i]`` when one is not); items of one model form one group. A scan without scores has
    nan for each of its detections when another has scores, as a Detection without one."""
    parts: dict[MeasurementModel, tuple[list, list, list]] = {}
    scores: list[NDArray[np.float64]] = []
    attributes: list[tuple[Mapping[str, Any] | None, ...]] = []
    offset = 0
    for i, item in enumerate(scans):
        if not _is_array_scan(item):
            raise DetectionError(
                "in a sequence of array scans every item must be one (model, z, R), got "
                f"{type(item).__name__}",
                f"scan[{i}]",
            )
        model, z, R, score, attrs = _array_parts(item, f"scan[{i}]")
        m = z.shape[0]
        scores.append(score if score is not None else np.full(m, np.nan))
        attributes.append(attrs if attrs is not None else (None,) * m)
        if m:
            idx, zs, Rs = parts.setdefault(model, ([], [], []))
            idx.append(np.arange(offset, offset + m, dtype=np.intp))
            zs.append(z)
            Rs.append(R)
        offset += m
    groups = []
    for model, (idx, zs, Rs) in parts.items():
        index = np.concatenate(idx)
        bound = bind_model(model, state, f"detection {int(index[0])}")
        z_all = zs[0] if len(zs) == 1 else np.concatenate(zs)
        R_all = Rs[0] if len(Rs) == 1 else np.concatenate(Rs)
        groups.append(_validated_group(bound, index, z_all, R_all, owned=len(Rs) > 1))
    score_all = np.concatenate(scores) if scores else np.zeros(0)
    attrs_all = tuple(a for part in attributes for a in part)
    return Scan(
        float(time),
        offset,
        tuple(groups),
        state,
        None if np.isnan(score_all).all() else score_all,
        None if all(a is None for a in attrs_all) else attrs_all,
    )


def _extras(
    m: int, score: object, attributes: object
) -> tuple[NDArray[np.float64] | None, tuple[Mapping[str, Any] | None, ...] | None]:
    """An array scan's optional scores (m,) and attributes (m mappings or None), checked."""
    out_score = None
    if score is not None:
        try:
            out_score = np.asarray(score, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise DetectionError("score must be an array of numbers", "scan.score") from None
        if out_score.shape != (m,):
            raise DetectionError(
                f"score has {out_score.size} entries for {m} detections", "scan.score"
            )
    out_attributes: tuple[Mapping[str, Any] | None, ...] | None = None
    if attributes is not None:
        out_attributes = tuple(attributes)  # type: ignore[call-overload, arg-type]
        if len(out_attributes) != m:
            raise DetectionError(
                f"attributes has {len(out_attributes)} entries for {m} detections",
                "scan.attributes",
            )
        for j, a in enumerate(out_attributes):
            if a is not None and type(a) is not dict and not isinstance(a, Mapping):
                raise DetectionError(
                    f"attributes must be mappings or None, got {type(a).__name__}",
                    f"detection {j}",
                )
    return out_score, out_attributes


def _is_array_scan(scan: object) -> TypeGuard[ArrayScan]:
    """``isinstance(scan, ArrayScan)`` (its members ``model``, ``z`` and ``R``) without the
    runtime protocol check's cost, once per scan."""
    return hasattr(scan, "z") and hasattr(scan, "R") and hasattr(scan, "model")


def make_scan(
    time: float,
    detections: Sequence[Detection] | ArrayScan | Sequence[ArrayScan],
    state: StateLayout = CV_2D,
) -> Scan:
    """Validate ``detections`` and group them by measurement model, each model bound to the
    tracks' ``state`` (a model that does not fit it is an error naming its first detection).

    Raises :class:`DetectionError` naming the detection index when a detection has a non-finite
    z or R, an entry beyond :data:`MAX_MAGNITUDE`, a shape that does not match its model's
    dimension, an R that is not symmetric positive definite
    (:func:`~tracker.linalg.is_positive_definite`: a singular R, e.g. perfectly correlated, is
    rejected), or a z outside its model's domain (a negative range).
    """
    # a list or tuple is a sequence of Detections: the (slow) protocol check only for the rest
    if not isinstance(detections, list | tuple):
        if _is_array_scan(detections):
            return make_array_scan(time, detections, state)
    elif detections and type(detections[0]) is not Detection and _is_array_scan(detections[0]):
        return make_array_scans(time, detections, state)
    try:
        dets = tuple(cast("Sequence[Detection]", detections))
    except TypeError:  # None, a number, a single Detection
        raise DetectionError(
            "detections must be a sequence of Detections (an empty one for a scan without"
            f" any) or an array scan, got {type(detections).__name__}",
            "scan",
        ) from None
    # per model: the scan indices, z and R of its detections
    by_model: dict[MeasurementModel, tuple[list[int], list, list]] = {}
    model: MeasurementModel | None = None
    n = 0
    z_shape: tuple[int, ...] = ()
    R_shape: tuple[int, ...] = ()
    idx_list: list[int] = []
    z_list: list = []
    R_list: list = []
    for j, d in enumerate(dets):
        if type(d) is not Detection and not isinstance(d, Detection):
            raise DetectionError(f"expected a Detection, got {type(d).__name__}", f"detection {j}")
        new_model = d.model is not model  # consecutive detections of one model: no hashing
        if new_model:
            model = d.model
            n = d.model.dim
            z_shape, R_shape = (n,), (n, n)
        z, R = d.z, d.R
        if z.shape != z_shape:
            raise DetectionError(
                f"z has shape {z.shape}, model {d.model.name!r} needs ({n},)", f"detection {j}"
            )
        if R.shape != R_shape:
            raise DetectionError(
                f"R has shape {R.shape}, model {d.model.name!r} needs ({n}, {n})",
                f"detection {j}",
            )
        if new_model:
            idx_list, z_list, R_list = by_model.setdefault(d.model, ([], [], []))
        idx_list.append(j)
        z_list.append(z)
        R_list.append(R)
    groups = []
    for group_model, (idx, zs, Rs) in by_model.items():  # one model: one shape, so they stack
        n = group_model.dim
        z_arr = np.array(zs, dtype=float)
        R_arr = np.concatenate(Rs, dtype=float).reshape(len(Rs), n, n)
        bound = bind_model(group_model, state, f"detection {idx[0]}")
        groups.append(
            _validated_group(bound, np.array(idx, dtype=np.intp), z_arr, R_arr, owned=True)
        )
    score, attributes = _detection_extras(dets)
    return Scan(float(time), len(dets), tuple(groups), state, score, attributes)


def _detection_extras(
    dets: Sequence[Detection],
) -> tuple[NDArray[np.float64] | None, tuple[Mapping[str, Any] | None, ...] | None]:
    """The detections' scores (None when none has one) and attributes (None when none has
    any)."""
    scores = [d.score for d in dets]
    attributes = tuple(d.attributes for d in dets)
    return (
        None if all(math.isnan(v) for v in scores) else np.array(scores, dtype=float),
        None if all(a is None for a in attributes) else attributes,
    )


def to_world(scan: Scan, pose: Pose) -> Scan:
    """The scan's detections moved from the sensor frame into the world frame by ``pose``
    (:meth:`Pose.to_world <tracker.pose.Pose.to_world>`): every group's model must measure the
    position of the state, all of its ``pose.dim`` axes in order (H1 for x-y, xyz), else a
    DetectionError names its first detection."""
    groups = []
    d = scan.state.dim
    for g in scan.groups:
        H = getattr(g.model, "H", None)
        axes = list(scan.state.position[: pose.dim])
        if (
            not isinstance(g.model, LinearMeasurement)
            or g.model.dim != pose.dim
            or len(axes) != pose.dim
            or not np.array_equal(np.asarray(H), np.eye(d)[axes])
        ):
            raise DetectionError(
                f"a {pose.dim}-D pose moves detections of the position (H1 for x-y, xyz for"
                f" x-y-z); model {g.model.name!r} is not one",
                f"detection {int(g.index[0])}",
            )
        z, R = pose.to_world(g.z, g.R)
        groups.append(DetectionGroup(g.model, g.index, z, R))
    return replace(scan, groups=tuple(groups))
