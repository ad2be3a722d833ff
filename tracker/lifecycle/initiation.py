"""Track initiation: the state and covariance of a track born from detections.

One-point initiation (:class:`OnePointInitiation`): a Kalman update of a wide prior. The prior
is centred on the detection's position guess (the model's inverse: z for H1, the minimum-norm
solution for other linear models, polar-to-Cartesian for range-bearing) with zero velocity,
covariance diag(sigma_p^2, sigma_p^2, sigma_v^2, sigma_v^2); the update with z and R then takes
what the detection measures from it and leaves the unmeasured components (velocity, the unseen
axis of a 1-D detection) at the prior. For range-bearing the update is linearised at the guess,
where the residual is zero; a detection of range 0 (the target at the sensor, where the bearing
and the Jacobian are undefined) starts a track at the sensor position with the prior covariance.

Two-point initiation (:class:`TwoPointInitiation`): velocity from differencing the positions of
two detections of consecutive scans; see its docstring for the exact semantics.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from tracker.errors import InputError
from tracker.filters import kalman
from tracker.filters.measurement import LinearMeasurement, MeasurementModel
from tracker.filters.motion import STATE_DIM
from tracker.lazy import linear_sum_assignment
from tracker.scan import Scan


def _positive(value: float, key: str) -> None:
    number = isinstance(value, int | float | np.floating | np.integer) and not isinstance(
        value, bool
    )
    if not (number and np.isfinite(value) and value > 0):
        raise InputError(f"{key} must be finite and > 0, got {value}", f"tracker.initiation.{key}")


@dataclass(frozen=True)
class OnePointInitiation:
    """One-point initiation with prior standard deviations [m] and [m/s]."""

    #: Every detection handed to it starts a track (what a multi-hypothesis tracker needs).
    starts_every_detection: ClassVar[bool] = True

    position_std: float = 1000.0
    velocity_std: float = 10.0

    def __post_init__(self) -> None:
        for key in ("position_std", "velocity_std"):
            _positive(getattr(self, key), key)

    def prior_covariance(self) -> NDArray[np.float64]:
        """The prior diag(sigma_p^2, sigma_p^2, sigma_v^2, sigma_v^2) that the detection's update
        starts from."""
        sp2, sv2 = self.position_std**2, self.velocity_std**2
        return np.diag([sp2, sp2, sv2, sv2])

    def initiate(
        self, scan: Scan, det_index: NDArray[np.intp]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
        """States (k, 4) and covariances (k, 4, 4) of tracks born from detections ``det_index``.

        Every detection starts a track (``started`` is all True).
        """
        det_index = np.asarray(det_index, dtype=np.intp)
        k = len(det_index)
        if k == 0:
            return np.zeros((0, STATE_DIM)), np.zeros((0, STATE_DIM, STATE_DIM)), np.ones(0, bool)
        P0 = self.prior_covariance()
        if len(scan.groups) == 1 and (k == 1 or (det_index[1:] > det_index[:-1]).all()):
            # one model (its group's index is 0 .. size - 1) and increasing detections: the
            # rows of the result are the group's rows det_index
            g = scan.groups[0]
            x, P = _one_point(g.model, g.z[det_index], g.R[det_index], P0)
            return x, P, np.ones(k, bool)
        x = np.zeros((k, STATE_DIM))
        P = np.zeros((k, STATE_DIM, STATE_DIM))
        order = np.empty(scan.size, dtype=np.intp)
        order[det_index] = np.arange(k)
        wanted = np.zeros(scan.size, bool)
        wanted[det_index] = True
        for g in scan.groups:
            sel = wanted[g.index]
            if not sel.any():
                continue
            rows = order[g.index[sel]]
            x[rows], P[rows] = _one_point(g.model, g.z[sel], g.R[sel], P0)
        return x, P, np.ones(k, bool)


def _one_point(
    model: MeasurementModel, z: NDArray[np.float64], R: NDArray[np.float64], P0: NDArray
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """States (m, 4) and covariances (m, 4, 4) of one-point tracks from detections z, R of one
    model: the update of the prior (m0, P0) centred on the model's position guess."""
    m0 = np.zeros((len(z), STATE_DIM))
    m0[:, :2] = model.position_guess(z)
    if type(model) is LinearMeasurement:  # H finite and shared: H P0 formed once
        return kalman.update(m0, P0, model.residual(z, model.h(m0)), model.H, R)
    P_prior = np.broadcast_to(P0, (len(z), STATE_DIM, STATE_DIM))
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


def position_estimate(
    model: MeasurementModel, z: NDArray[np.float64], R: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """Position (m, 2) and its covariance (m, 2, 2) from single detections, where possible.

    A detection determines the position when its model does not depend on velocity and its
    position Jacobian J (n x 2, at the model's position guess p0) has rank 2. Then
    C = (J^T R^-1 J)^-1 and p = p0 + C J^T R^-1 (z - h(p0)) (weighted least squares; for H1
    p = z, C = R; for range-bearing the converted measurement p0 with C = J^-1 R J^-T).
    Returns (p, C, ok); rows with ok False (e.g. a 1-D H11 detection) are nan.
    """
    m = len(z)
    m0 = np.zeros((m, STATE_DIM))
    m0[:, :2] = model.position_guess(z)
    J = np.asarray(model.jacobian(m0), dtype=float)
    Jp = J[..., :2]
    ok = np.all(J[..., 2:] == 0.0, axis=(-1, -2)) & np.all(np.isfinite(Jp), axis=(-1, -2))
    ok &= model.dim >= 2
    p = np.full((m, 2), np.nan)
    C = np.full((m, 2, 2), np.nan)
    if not ok.any():
        return p, C, ok
    Jo, Ro = Jp[ok], R[ok]
    RiJ = np.linalg.solve(Ro, Jo)  # R^-1 J, (m, n, 2)
    info = np.swapaxes(Jo, -1, -2) @ RiJ  # J^T R^-1 J, (m, 2, 2)
    info = 0.5 * (info + np.swapaxes(info, -1, -2))
    det = info[:, 0, 0] * info[:, 1, 1] - info[:, 0, 1] ** 2
    well = det > 1e-12 * (info[:, 0, 0] + info[:, 1, 1]) ** 2
    idx = np.flatnonzero(ok)
    ok[idx[~well]] = False
    Jo, RiJ, info, idx = Jo[well], RiJ[well], info[well], idx[well]
    Cw = np.linalg.solve(info, np.broadcast_to(np.eye(2), info.shape))
    Cw = 0.5 * (Cw + np.swapaxes(Cw, -1, -2))
    dz = model.residual(z[idx], model.h(m0[idx]))
    g = np.einsum("mnk,mn->mk", RiJ, dz)  # J^T R^-1 dz
    p[idx] = m0[idx, :2] + np.einsum("mkl,ml->mk", Cw, g)
    C[idx] = Cw
    return p, C, ok


def two_point_state(
    p_first: NDArray[np.float64],
    C_first: NDArray[np.float64],
    p_second: NDArray[np.float64],
    C_second: NDArray[np.float64],
    dt: NDArray[np.float64] | float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """State and covariance at the second detection from two independent positions dt apart.

    x = [p2, (p2 - p1) / dt];  P = [[C2, C2 / dt], [C2 / dt, (C1 + C2) / dt^2]]
    (velocity by differencing; process noise over dt is neglected). Shapes (k, 2), (k, 2, 2).
    """
    dt = np.asarray(dt, dtype=float).reshape(-1, 1)
    k = len(p_second)
    x = np.empty((k, STATE_DIM))
    x[:, :2] = p_second
    x[:, 2:] = (p_second - p_first) / dt
    d = dt[:, :, None]
    P = np.empty((k, STATE_DIM, STATE_DIM))
    P[:, :2, :2] = C_second
    P[:, :2, 2:] = C_second / d
    P[:, 2:, :2] = C_second / d
    P[:, 2:, 2:] = (C_first + C_second) / (d * d)
    return x, P


@dataclass
class _Memory:
    """Detections of one scan time kept for pairing: positions (m, 2), covariances (m, 2, 2)."""

    time: float = -np.inf
    p: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 2)))
    C: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 2, 2)))

    def keep(self, mask: NDArray[np.bool_]) -> None:
        self.p, self.C = self.p[mask], self.C[mask]

    def add(self, p: NDArray[np.float64], C: NDArray[np.float64]) -> None:
        self.p, self.C = np.concatenate([self.p, p]), np.concatenate([self.C, C])


def pair_by_speed(
    p_prev: NDArray[np.float64], p_new: NDArray[np.float64], max_distance: float
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """One-to-one pairs (prev index, new index) with |p_new - p_prev| <= max_distance.

    Among the pairings with the most pairs, the one with the least total distance
    (``scipy.optimize.linear_sum_assignment``; a forbidden pair costs more than any pairing).
    """
    if len(p_prev) == 0 or len(p_new) == 0:
        return np.zeros(0, np.intp), np.zeros(0, np.intp)
    d = np.linalg.norm(p_new[None, :, :] - p_prev[:, None, :], axis=-1)
    allowed = d <= max_distance
    if not allowed.any():
        return np.zeros(0, np.intp), np.zeros(0, np.intp)
    big = (min(d.shape) + 1) * (max_distance + 1.0)
    rows, cols = linear_sum_assignment(np.where(allowed, d, big))
    good = allowed[rows, cols]
    return rows[good].astype(np.intp), cols[good].astype(np.intp)


@dataclass(eq=False)
class TwoPointInitiation:
    """Two-point initiation: a track starts from two detections of consecutive scan times.

    Semantics, per call ``initiate(scan, det_index)`` (the scan's new-track detections):

    1. The object remembers the unpaired new-track detections of the latest earlier scan time
       ("previous") and of the current scan time ("current"). A call at a later time than the
       current one makes current the previous and starts an empty current; several scans at the
       same time (sensors dt = 0 apart) share both. A call at an earlier time forgets both.
    2. Each new detection that determines a 2-D position (:func:`position_estimate`) is paired
       with at most one previous detection, each previous one with at most one new one, within
       the speed gate |p_new - p_prev| <= max_speed * dt (dt = time - previous time > 0); among
       pairings with the most pairs the one with the least total distance is taken.
    3. A paired detection starts a track now: :func:`two_point_state` (velocity = difference
       / dt, covariance from both detections). The previous detection is used up.
    4. An unpaired new detection starts nothing now; it is remembered (current) and can pair
       with a detection of the next scan time. Previous detections left unpaired when the next
       time comes are forgotten.
    5. A detection that does not determine a 2-D position (e.g. 1-D H11) starts a track now by
       one-point initiation with ``position_std``, ``velocity_std``.

    Returns ``(x (k, 4), P (k, 4, 4), started (k,) bool)``; rows not started are nan. The
    object holds state: one per tracker (and one per hypothesis in a multi-hypothesis tracker,
    see :meth:`copy`).
    """

    #: A detection may start no track now (it waits for a partner in the next scan).
    starts_every_detection: ClassVar[bool] = False

    max_speed: float = 50.0
    position_std: float = 1000.0
    velocity_std: float = 10.0

    def __post_init__(self) -> None:
        for key in ("max_speed", "position_std", "velocity_std"):
            _positive(getattr(self, key), key)
        self._one_point = OnePointInitiation(self.position_std, self.velocity_std)
        self.reset()

    def reset(self) -> None:
        """Forget every remembered detection."""
        self._previous = _Memory()
        self._current = _Memory()

    def copy(self) -> TwoPointInitiation:
        """An independent copy, memory included."""
        out = TwoPointInitiation(self.max_speed, self.position_std, self.velocity_std)
        for name in ("_previous", "_current"):
            m = getattr(self, name)
            setattr(out, name, _Memory(m.time, m.p.copy(), m.C.copy()))
        return out

    @property
    def pending(self) -> int:
        """Number of remembered detections that can still pair."""
        return len(self._previous.p) + len(self._current.p)

    def _roll(self, time: float) -> None:
        if time > self._current.time:
            self._previous, self._current = self._current, _Memory(time)
        elif time < self._current.time:
            self._previous, self._current = _Memory(), _Memory(time)

    def initiate(
        self, scan: Scan, det_index: NDArray[np.intp]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
        """States, covariances and the started mask of the detections ``det_index``."""
        det_index = np.asarray(det_index, dtype=np.intp)
        k = len(det_index)
        self._roll(float(scan.time))
        x = np.full((k, STATE_DIM), np.nan)
        P = np.full((k, STATE_DIM, STATE_DIM), np.nan)
        started = np.zeros(k, bool)
        if k == 0:
            return x, P, started
        order = np.empty(scan.size, dtype=np.intp)
        order[det_index] = np.arange(k)
        wanted = np.zeros(scan.size, bool)
        wanted[det_index] = True
        p = np.full((k, 2), np.nan)
        C = np.full((k, 2, 2), np.nan)
        measurable = np.zeros(k, bool)
        for g in scan.groups:
            sel = wanted[g.index]
            if not sel.any():
                continue
            rows = order[g.index[sel]]
            p[rows], C[rows], measurable[rows] = position_estimate(g.model, g.z[sel], g.R[sel])

        # detections without a 2-D position: one-point now
        single = np.flatnonzero(~measurable)
        if single.size:
            x[single], P[single], _ = self._one_point.initiate(scan, det_index[single])
            started[single] = True

        rows = np.flatnonzero(measurable)
        prev = self._previous
        dt = self._current.time - prev.time
        paired = np.zeros(k, bool)
        if rows.size and len(prev.p) and np.isfinite(dt) and dt > 0:
            i_prev, i_new = pair_by_speed(prev.p, p[rows], self.max_speed * dt)
            r = rows[i_new]
            x[r], P[r] = two_point_state(prev.p[i_prev], prev.C[i_prev], p[r], C[r], dt)
            started[r] = paired[r] = True
            used = np.zeros(len(prev.p), bool)
            used[i_prev] = True
            prev.keep(~used)
        rest = measurable & ~paired
        self._current.add(p[rest], C[rest])
        return x, P, started
