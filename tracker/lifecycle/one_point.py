"""One-point initiation (:class:`OnePointInitiation`): a Kalman update of a wide prior centred
on the detection's position guess (:mod:`tracker.lifecycle.initiation`)."""

from __future__ import annotations

import functools
import threading
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from tracker.errors import InputError
from tracker.filters import kalman
from tracker.filters.measurement import LinearMeasurement, MeasurementModel
from tracker.filters.state import CV_2D, StateLayout
from tracker.lifecycle.prior import check_positive, position_columns, prior_variances
from tracker.scan import Scan


@dataclass(frozen=True)
class OnePointInitiation:
    """One-point initiation with prior standard deviations: position [m], velocity [m/s],
    acceleration [m/s^2], turn rate [rad/s], and ``other_std`` for entries of another kind
    (in their own units), for the entries of whichever state the motion model has.

    ``velocity_mean`` is the prior mean of the velocity entries [m/s] in the state's axis order
    (default zero): where most new targets move alike in the sensor's frame, e.g. the cars a
    moving vehicle's lidar sees approach at about minus its speed. A position measurement
    leaves it unchanged (the prior has no position-velocity correlation), so a new track
    starts with that velocity and ``velocity_std`` around it."""

    #: Every detection handed to it starts a track (what a multi-hypothesis tracker needs).
    starts_every_detection: ClassVar[bool] = True

    position_std: float = 1000.0
    velocity_std: float = 10.0
    acceleration_std: float = 5.0
    turn_rate_std: float = 0.1
    other_std: float = 1.0
    velocity_mean: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        for key in (
            "position_std",
            "velocity_std",
            "acceleration_std",
            "turn_rate_std",
            "other_std",
        ):
            check_positive(getattr(self, key), key)
        if self.velocity_mean is not None:
            try:
                mean = tuple(float(v) for v in self.velocity_mean)
            except (TypeError, ValueError):
                raise InputError(
                    f"must be a sequence of numbers, got {self.velocity_mean!r}", "velocity_mean"
                ) from None
            if not (mean and all(np.isfinite(mean))):
                raise InputError(f"must be finite numbers, got {mean}", "velocity_mean")
            object.__setattr__(self, "velocity_mean", mean)

    def prior_mean(self, state: StateLayout = CV_2D) -> NDArray[np.float64]:
        """The prior mean (d,) before the position is set from the detection: ``velocity_mean``
        on the velocity entries, zero elsewhere (InputError when ``velocity_mean`` does not have
        one value per velocity entry of ``state``)."""
        m0 = np.zeros(state.dim)
        if self.velocity_mean is None:
            return m0
        vel = list(state.velocity)
        if len(vel) != len(self.velocity_mean):
            raise InputError(
                f"has {len(self.velocity_mean)} values; the state {state} has {len(vel)}"
                " velocity entries",
                "velocity_mean",
            )
        m0[vel] = self.velocity_mean
        return m0

    def prior_covariance(self, state: StateLayout = CV_2D) -> NDArray[np.float64]:
        """The diagonal prior that the detection's update starts from: for the paper's state
        diag(sigma_p^2, sigma_p^2, sigma_v^2, sigma_v^2)."""
        return np.diag(
            prior_variances(
                state,
                self.position_std,
                self.velocity_std,
                self.acceleration_std,
                self.turn_rate_std,
                self.other_std,
            )
        )

    def initiate(
        self, scan: Scan, det_index: NDArray[np.intp]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
        """States (k, d) and covariances (k, d, d) of tracks born from detections ``det_index``
        (the scan's state, d entries).

        Every detection starts a track (``started`` is all True).
        """
        det_index = np.asarray(det_index, dtype=np.intp)
        k = len(det_index)
        d = scan.state.dim
        if k == 0:
            return np.zeros((0, d)), np.zeros((0, d, d)), np.ones(0, bool)
        P0 = _shared_prior(self, scan.state)
        mean = None if self.velocity_mean is None else self.prior_mean(scan.state)
        if len(scan.groups) == 1 and (k == 1 or (det_index[1:] > det_index[:-1]).all()):
            # one model (its group's index is 0 .. size - 1) and increasing detections: the
            # rows of the result are the group's rows det_index
            g = scan.groups[0]
            z = g.z.take(det_index, axis=0)  # (faster than indexing for a few rows)
            x, P = _one_point(g.model, z, _rows(g.R, det_index), P0, scan.state, mean)
            return x, P, np.ones(k, bool)
        x = np.zeros((k, d))
        P = np.zeros((k, d, d))
        order = np.empty(scan.size, dtype=np.intp)
        order[det_index] = np.arange(k)
        wanted = np.zeros(scan.size, bool)
        wanted[det_index] = True
        for g in scan.groups:
            sel = wanted[g.index]
            if not sel.any():
                continue
            rows = order[g.index[sel]]
            R = _rows(g.R, sel)
            x[rows], P[rows] = _one_point(g.model, g.z[sel], R, P0, scan.state, mean)
        return x, P, np.ones(k, bool)


def _rows(R: NDArray[np.float64], index: NDArray) -> NDArray[np.float64]:
    """``R[index]``; for one matrix broadcast over the detections (a configured R, stride 0)
    that matrix broadcast over the rows chosen, which the update recognises as shared."""
    if R.ndim == 3 and R.shape[0] and R.strides[0] == 0:
        k = int(index.sum()) if index.dtype == bool else len(index)
        return np.broadcast_to(R[0], (k,) + R.shape[1:])
    return R[index]


@functools.lru_cache(maxsize=16)
def _shared_prior(initiation: OnePointInitiation, state: StateLayout) -> NDArray[np.float64]:
    """``initiation.prior_covariance(state)``, made once per initiation and state (read-only:
    every scan's births share it)."""
    P0 = initiation.prior_covariance(state)
    P0.setflags(write=False)
    return P0


def _one_point(
    model: MeasurementModel,
    z: NDArray[np.float64],
    R: NDArray[np.float64],
    P0: NDArray,
    state: StateLayout = CV_2D,
    mean: NDArray[np.float64] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """States (m, d) and covariances (m, d, d) of one-point tracks from detections z, R of one
    model (bound to ``state``): the update of the prior (m0, P0), m0 the prior ``mean`` (zero
    by default) with its position at the model's position guess."""
    d = state.dim
    m0 = np.zeros((len(z), d)) if mean is None else np.tile(mean, (len(z), 1))
    m0[:, position_columns(state)] = model.position_guess(z)
    if type(model) is LinearMeasurement:  # H finite and shared: H P0 formed once
        dz = model.residual(z, model.h(m0))
        if R.ndim == 3 and R.strides[0] == 0 and P0.ndim == 2:  # one R for all (configured)
            return kalman.update_shared(m0, dz, _gain_of(P0, model.H, R[0]))
        return kalman.update(m0, P0, dz, model.H, R)
    P_prior = np.broadcast_to(P0, (len(z), d, d))
    H = np.asarray(model.jacobian(m0), dtype=float)
    dz = model.residual(z, model.h(m0))
    # where the model has no derivative at the guess (range-bearing at range 0: the target at
    # the sensor, bearing undefined) the track starts at the guess with the prior covariance:
    # no update, no nan
    lin = np.isfinite(H).all(axis=(-1, -2))
    if lin.all():
        return kalman.update(m0, P_prior, dz, H, R)
    xs, Ps = m0.copy(), np.array(P_prior)
    if lin.any():
        xs[lin], Ps[lin] = kalman.update(m0[lin], P_prior[lin], dz[lin], H[lin], R[lin])
    return xs, Ps


#: The gains of :func:`_gain_of` by (P0, H, R) bytes, the oldest forgotten first.
_GAINS: dict[tuple[bytes, ...], kalman.SharedGain] = {}
_GAINS_MEMORY = 16
_GAINS_LOCK = threading.Lock()


def _gain_of(P0: NDArray, H: NDArray, R: NDArray) -> kalman.SharedGain:
    """The one-point update's gain and covariance of detections with one configured ``R``
    (:func:`tracker.filters.kalman.shared_gain`): every such birth's, made once."""
    key = (repr((P0.shape, H.shape, R.shape)).encode(), P0.tobytes(), H.tobytes(), R.tobytes())
    gain = _GAINS.get(key)
    if gain is None:
        gain = kalman.shared_gain(np.asarray(P0, float), np.asarray(H, float), np.asarray(R, float))
        with _GAINS_LOCK:  # (trackers stepped in several threads)
            if len(_GAINS) >= _GAINS_MEMORY:
                _GAINS.pop(next(iter(_GAINS)), None)
            _GAINS[key] = gain
    return gain
