"""Two-point initiation (:class:`TwoPointInitiation`): a track's velocity from differencing
the positions of two detections of consecutive scans; see its docstring for the exact
semantics."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from tracker.filters.measurement import MeasurementModel
from tracker.filters.state import CV_2D, StateLayout
from tracker.lazy import linear_sum_assignment
from tracker.lifecycle.one_point import OnePointInitiation
from tracker.lifecycle.prior import check_positive, position_columns
from tracker.scan import Scan


def _well_conditioned(info: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Whether each information matrix (m, s, s) is far from singular: for s = 2 the
    determinant test det > 1e-12 tr^2, else the smallest eigenvalue above 1e-12 of the
    largest."""
    s = info.shape[-1]
    if s == 2:
        det = info[:, 0, 0] * info[:, 1, 1] - info[:, 0, 1] ** 2
        return det > 1e-12 * (info[:, 0, 0] + info[:, 1, 1]) ** 2
    eig = np.linalg.eigvalsh(info)
    return eig[:, 0] > 1e-12 * np.maximum(eig[:, -1], np.finfo(float).tiny)


def position_estimate(
    model: MeasurementModel,
    z: NDArray[np.float64],
    R: NDArray[np.float64],
    state: StateLayout = CV_2D,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """Position (m, s) and its covariance (m, s, s) from single detections, where possible
    (s the number of spatial axes of ``state``, the model bound to it).

    A detection determines the position when its model does not depend on the other entries
    and its position Jacobian J (n x s, at the model's position guess p0) has rank s. Then
    C = (J^T R^-1 J)^-1 and p = p0 + C J^T R^-1 (z - h(p0)) (weighted least squares; for H1
    p = z, C = R; for range-bearing the converted measurement p0 with C = J^-1 R J^-T).
    Returns (p, C, ok); rows with ok False (e.g. a 1-D H11 detection, or H1 on a 3-D state)
    are nan.
    """
    m, s = len(z), len(state.axes)
    cols = position_columns(state)
    others = np.ones(state.dim, bool)
    others[list(state.position)] = False
    m0 = np.zeros((m, state.dim))
    m0[:, cols] = model.position_guess(z)
    J = np.asarray(model.jacobian(m0), dtype=float)
    Jp = J[..., cols]
    ok = np.all(J[..., others] == 0.0, axis=(-1, -2)) & np.all(np.isfinite(Jp), axis=(-1, -2))
    ok &= model.dim >= s
    p = np.full((m, s), np.nan)
    C = np.full((m, s, s), np.nan)
    if not ok.any():
        return p, C, ok
    Jo, Ro = Jp[ok], R[ok]
    RiJ = np.linalg.solve(Ro, Jo)  # R^-1 J, (m, n, s)
    info = np.swapaxes(Jo, -1, -2) @ RiJ  # J^T R^-1 J, (m, s, s)
    info = 0.5 * (info + np.swapaxes(info, -1, -2))
    well = _well_conditioned(info)
    idx = np.flatnonzero(ok)
    ok[idx[~well]] = False
    Jo, RiJ, info, idx = Jo[well], RiJ[well], info[well], idx[well]
    Cw = np.linalg.solve(info, np.broadcast_to(np.eye(s), info.shape))
    Cw = 0.5 * (Cw + np.swapaxes(Cw, -1, -2))
    dz = model.residual(z[idx], model.h(m0[idx]))
    g = np.einsum("mnk,mn->mk", RiJ, dz)  # J^T R^-1 dz
    p[idx] = m0[idx][:, cols] + np.einsum("mkl,ml->mk", Cw, g)
    C[idx] = Cw
    return p, C, ok


def two_point_state(
    p_first: NDArray[np.float64],
    C_first: NDArray[np.float64],
    p_second: NDArray[np.float64],
    C_second: NDArray[np.float64],
    dt: NDArray[np.float64] | float,
    state: StateLayout = CV_2D,
    prior: NDArray[np.float64] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """State and covariance at the second detection from two independent positions dt apart.

    x = [p2, (p2 - p1) / dt];  P = [[C2, C2 / dt], [C2 / dt, (C1 + C2) / dt^2]]
    (velocity by differencing; process noise over dt is neglected), in the position and
    velocity entries of ``state``; every other entry has mean 0 and the variance ``prior``
    (d,) gives it, uncorrelated. Shapes (k, s), (k, s, s).
    """
    dt = np.asarray(dt, dtype=float).reshape(-1, 1)
    k, dim = len(p_second), state.dim
    pos, vel = list(state.position), list(state.velocity)
    if pos == [0, 1] and vel == [2, 3] and dim == 4:  # the paper's state: the blocks in order
        x = np.empty((k, dim))
        x[:, :2] = p_second
        x[:, 2:] = (p_second - p_first) / dt
        d = dt[:, :, None]
        P = np.empty((k, dim, dim))
        P[:, :2, :2] = C_second
        P[:, :2, 2:] = C_second / d
        P[:, 2:, :2] = C_second / d
        P[:, 2:, 2:] = (C_first + C_second) / (d * d)
        return x, P
    x = np.zeros((k, dim))
    P = np.zeros((k, dim, dim))
    if prior is not None:
        P[:, np.arange(dim), np.arange(dim)] = prior
    d = dt[:, :, None]
    x[:, pos] = p_second
    P[:, np.ix_(pos, pos)[0], np.ix_(pos, pos)[1]] = C_second
    if vel:
        x[:, vel] = (p_second - p_first) / dt
        P[:, np.ix_(pos, vel)[0], np.ix_(pos, vel)[1]] = C_second / d
        P[:, np.ix_(vel, pos)[0], np.ix_(vel, pos)[1]] = C_second / d
        P[:, np.ix_(vel, vel)[0], np.ix_(vel, vel)[1]] = (C_first + C_second) / (d * d)
    return x, P


@dataclass
class _Memory:
    """Detections of one scan time kept for pairing: positions (m, s), covariances (m, s, s)."""

    time: float = -np.inf
    p: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 2)))
    C: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 2, 2)))

    def keep(self, mask: NDArray[np.bool_]) -> None:
        self.p, self.C = self.p[mask], self.C[mask]

    def add(self, p: NDArray[np.float64], C: NDArray[np.float64]) -> None:
        if p.shape[1:] != self.p.shape[1:]:  # the first positions of another dimension
            self.p, self.C = p, C
            return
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
    5. A detection that does not determine a position (e.g. 1-D H11; H1 on a 3-D state)
       starts a track now by one-point initiation with ``position_std``, ``velocity_std``.

    Positions have the state's spatial axes (2 or 3); entries other than positions and
    velocities (an acceleration, a turn rate) start at 0 with the one-point prior's variance.
    Returns ``(x (k, d), P (k, d, d), started (k,) bool)``; rows not started are nan. The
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
            check_positive(getattr(self, key), key)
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

    def restore(self, saved: TwoPointInitiation) -> None:
        """Take the memory of ``saved`` (a :meth:`copy` of this object) back: the tracker's
        undo of a failed step's births."""
        self._previous, self._current = saved._previous, saved._current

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
        state = scan.state
        d, s = state.dim, len(state.axes)
        x = np.full((k, d), np.nan)
        P = np.full((k, d, d), np.nan)
        started = np.zeros(k, bool)
        if k == 0:
            return x, P, started
        order = np.empty(scan.size, dtype=np.intp)
        order[det_index] = np.arange(k)
        wanted = np.zeros(scan.size, bool)
        wanted[det_index] = True
        p = np.full((k, s), np.nan)
        C = np.full((k, s, s), np.nan)
        measurable = np.zeros(k, bool)
        for g in scan.groups:
            sel = wanted[g.index]
            if not sel.any():
                continue
            rows = order[g.index[sel]]
            p[rows], C[rows], measurable[rows] = position_estimate(
                g.model, g.z[sel], g.R[sel], state
            )

        # detections without a 2-D position: one-point now
        single = np.flatnonzero(~measurable)
        if single.size:
            x[single], P[single], _ = self._one_point.initiate(scan, det_index[single])
            started[single] = True

        rows = np.flatnonzero(measurable)
        prev = self._previous
        dt = self._current.time - prev.time
        paired = np.zeros(k, bool)
        if rows.size and len(prev.p) and prev.p.shape[1] == s and np.isfinite(dt) and dt > 0:
            i_prev, i_new = pair_by_speed(prev.p, p[rows], self.max_speed * dt)
            r = rows[i_new]
            prior = np.diagonal(self._one_point.prior_covariance(state))
            x[r], P[r] = two_point_state(
                prev.p[i_prev], prev.C[i_prev], p[r], C[r], dt, state, prior
            )
            started[r] = paired[r] = True
            used = np.zeros(len(prev.p), bool)
            used[i_prev] = True
            prev.keep(~used)
        rest = measurable & ~paired
        self._current.add(p[rest], C[rest])
        return x, P, started
