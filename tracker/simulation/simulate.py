"""Deterministic simulation of a scenario: ground truth and origin-labelled detections.

The same scenario and seed give the same frames, draw for draw. The truth, every sensor and every
random group draw from their own streams (:mod:`tracker.simulation.streams`), so adding a sensor
does not change the truth. Truth motion is each target's constant-velocity model with its process
noise, flown along its segments where it has some (:class:`SegmentPropagation`: straight legs,
turns and climbs in closed form); every detection carries its origin (the truth id, or
``CLUTTER``) and the sensor's model as the scenario names it, measured on the truth's state
(``model.for_state(scenario.truth_state)``). With ``tracker.initial_tracks`` the first frame
also carries the confirmed tracks to start from the truth (:mod:`tracker.simulation.initial`, a
stream of their own). The frame loop is vectorised over targets; per frame it loops only over
the sensors that scan. A scenario whose targets come from a trajectory file
(``Scenario.recorded``, :mod:`tracker.simulation.trajectories`) takes each frame's truth from
it: nothing of the truth is drawn, the sensors draw as for simulated targets.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from tracker.filters.measurement import RangeAzimuthElevation, RangeBearing
from tracker.filters.motion import (
    cv_noise_gain,
    cv_process_noise_continuous,
    cv_transition,
)
from tracker.filters.state import CV_2D, StateLayout
from tracker.simulation import streams
from tracker.simulation.covariance import FixedCovariance
from tracker.simulation.frames import AnyScan, Frame, MixedScan, SensorScan
from tracker.simulation.initial import draw_initial_tracks
from tracker.simulation.population import Population, draw_population, psd_factor
from tracker.simulation.scenario import Scenario
from tracker.simulation.sensors import (
    HALF_PI,
    PartialSpec,
    Region,
    Sector,
    Sector3D,
    SensorSpec,
    wrap_angle,
)
from tracker.simulation.targets import G0, SegmentMotion
from tracker.types import CLUTTER

__all__ = ["Frame", "MixedScan", "SensorScan", "partial_scan", "sensor_scan", "simulate"]


def _clutter(
    sensor: SensorSpec,
    region: Region,
    rng: np.random.Generator,
    n: int,
    state: StateLayout = CV_2D,
) -> NDArray[np.float64]:
    """n clutter measurements, shape (n, dim)."""
    support = sensor.clutter_support(region)
    if isinstance(support, Sector):
        if sensor.clutter.uniform == "area":
            return support.sample_area(rng, n)
        return support.sample_measurement(rng, n)
    if isinstance(support, Sector3D):
        if sensor.clutter.uniform == "volume":
            return support.sample_volume(rng, n)
        return support.sample_measurement(rng, n)
    x = np.zeros((n, state.dim))
    pos = support.sample(rng, n)
    x[:, list(state.position)[: pos.shape[1]]] = pos
    return sensor.model.for_state(state).h(x)


def _fold_elevation(z: NDArray[np.float64]) -> None:
    """[range, azimuth, elevation] rows with the elevation beyond +-pi/2 (noise near the
    vertical) moved to the same direction within [-pi/2, pi/2], the azimuth turned by pi; the
    azimuth wrapped to [-pi, pi) (in place)."""
    over = np.abs(z[:, 2]) > HALF_PI
    if np.any(over):
        el = z[over, 2]
        z[over, 2] = np.sign(el) * np.pi - el
        z[over, 1] += np.pi
    z[:, 1] = wrap_angle(z[:, 1])


def sensor_scan(
    sensor: SensorSpec,
    region: Region,
    time: float,
    ids: NDArray[np.int64],
    states: NDArray[np.float64],
    rng: np.random.Generator,
    partial_rng: np.random.Generator | None = None,
    state: StateLayout = CV_2D,
    score_rng: np.random.Generator | None = None,
) -> AnyScan:
    """One scan of ``sensor`` of the targets ``ids (N,)`` in ``states (N, d)`` (the truth's
    layout ``state``).

    Draw order: one uniform per target (detected if < P_D and inside the field of view); for a
    random R the covariances of the targets' detections; their measurement noise; the clutter
    count (Poisson); the clutter measurements; the random order of the scan's detections; for a
    random R the clutter's covariances. With ``scores``, ``score_rng`` (the sensor's own stream
    for them) draws one normal per detection (targets', then clutter's, before the random
    order), so that the detections are those of the same scenario without scores. With
    ``partial``, ``partial_rng`` (the sensor's own stream for it) chooses which detections are
    reduced (:func:`partial_scan`, a :class:`MixedScan`). The scan carries the sensor's model
    as the scenario names it.
    """
    model = sensor.model
    bound = model.for_state(state)
    n = model.dim
    detected = rng.random(len(ids)) < sensor.p_d
    if sensor.fov is not None:
        detected &= sensor.fov.contains(states[:, list(state.position)])
    x = states[detected]
    m_t = x.shape[0]
    noise = sensor.noise
    pose = None if sensor.platform is None else sensor.platform.pose_at(time)
    h = bound.h(x) if pose is None else pose.to_sensor(bound.h(x))  # the noise: sensor frame
    if isinstance(noise, FixedCovariance):
        L0 = noise._chol  # type: ignore[attr-defined]
        z_t = h + rng.standard_normal((m_t, n)) @ L0.T
    else:
        R_t, L = noise.sample(rng, m_t)
        z_t = h + np.einsum("mij,mj->mi", L, rng.standard_normal((m_t, n)))
    if isinstance(model, RangeBearing):
        z_t[:, 1] = wrap_angle(z_t[:, 1])
    elif isinstance(model, RangeAzimuthElevation):
        _fold_elevation(z_t)
    n_c = int(rng.poisson(sensor.clutter.rate))
    z_c = _clutter(sensor, region, rng, n_c, state)
    if pose is not None:
        z_c = pose.to_sensor(z_c)
    z = np.concatenate([z_t, z_c]) if n_c else z_t
    origin = np.concatenate([ids[detected], np.full(n_c, CLUTTER, np.int64)])
    m = m_t + n_c
    order = rng.permutation(m)
    if isinstance(noise, FixedCovariance):
        R = np.broadcast_to(noise.matrix, (m, n, n))
    else:
        R = np.concatenate([R_t, noise.sample(rng, n_c)[0]])[order]
    score = None
    if sensor.scores is not None:
        assert score_rng is not None, "a sensor with scores needs its stream"
        score = sensor.scores.sample(score_rng, m_t, n_c)[order]
    scan = SensorScan(sensor.name, time, model, z[order], R, origin[order], pose, score)
    if sensor.partial is None:
        return scan
    assert partial_rng is not None, "a sensor with partial needs its stream"
    return partial_scan(scan, sensor.partial, partial_rng)


def partial_scan(scan: SensorScan, partial: PartialSpec, rng: np.random.Generator) -> MixedScan:
    """The scan with each detection reduced to ``partial.rows`` with ``partial.probability``
    (one uniform per detection of ``rng``, in scan order): z[rows] and the R[rows, rows] block,
    as the reduced model."""
    reduced = rng.random(scan.size) < partial.probability
    rows = np.asarray(partial.rows, np.intp)
    full_idx, red_idx = np.flatnonzero(~reduced), np.flatnonzero(reduced)
    full = SensorScan(
        scan.sensor,
        scan.time,
        scan.model,
        scan.z[full_idx],
        scan.R[full_idx],
        scan.origin[full_idx],
        score=None if scan.score is None else scan.score[full_idx],
    )
    red = SensorScan(
        scan.sensor,
        scan.time,
        partial.model,
        scan.z[red_idx][:, rows],
        scan.R[red_idx][:, rows][:, :, rows],
        scan.origin[red_idx],
        score=None if scan.score is None else scan.score[red_idx],
    )
    return MixedScan(scan.sensor, scan.time, (full, red), (full_idx, red_idx), scan.origin)


def _turn(x: NDArray[np.float64], h: float, omega: NDArray[np.float64], k: int) -> None:
    """Rows ``x (n, 2k)`` of [positions, velocities] moved ``h`` seconds on a coordinated turn
    at ``omega (n,)`` [rad/s] in the x-y plane (straight where omega = 0), in place: the
    velocity turns by omega h, the position follows the circle of radius v / omega."""
    vx, vy = x[:, k].copy(), x[:, k + 1].copy()
    theta = omega * h
    c, s = np.cos(theta), np.sin(theta)
    # (sin theta) / omega and (1 - cos theta) / omega, exact for omega = 0
    with np.errstate(invalid="ignore", divide="ignore"):
        S = np.where(omega == 0.0, h, s / omega)
        C = np.where(omega == 0.0, 0.0, (1.0 - c) / omega)
    x[:, 0] += S * vx - C * vy
    x[:, 1] += C * vx + S * vy
    x[:, k] = c * vx - s * vy
    x[:, k + 1] = s * vx + c * vy


class SegmentPropagation:
    """The deterministic motion of the targets that fly segments
    (:class:`~tracker.simulation.targets.SegmentMotion`), in closed form.

    A target's segments start at its birth time and follow one another; after the last it
    flies straight on. In a segment of turn rate omega (``rate``, or ``g``: omega =
    g G0 / v with v the horizontal speed at the start of the step's piece) the horizontal
    velocity turns at omega and the position follows the circle; in a climb (descent) the
    vertical speed is the target's own plus (minus) the rate. A step of the frame loop is cut
    at the segment boundaries it crosses; each piece is exact. Reported states are left
    continuous at a boundary: the state at the end of a leg is that leg's.
    """

    def __init__(self, plans: tuple[SegmentMotion, ...], axes: int) -> None:
        self.axes = axes
        self.ends = [np.concatenate([[0.0], p.ends()]) for p in plans]
        self.rate = [np.array([s.rate or 0.0 for s in p.segments]) for p in plans]
        self.g = [np.array([s.g or 0.0 for s in p.segments]) for p in plans]
        self.climb = [np.array([s.climb for s in p.segments]) for p in plans]

    def climb_at(self, plan: int, tau: float) -> float:
        """The vertical speed the segment flown at ``tau`` seconds after birth adds (left
        continuous: 0 at the birth and after the last segment)."""
        ends = self.ends[plan]
        if tau <= 0.0 or tau > ends[-1]:
            return 0.0
        i = int(np.searchsorted(ends, tau, side="left")) - 1
        return float(self.climb[plan][i])

    def advance(
        self, x: NDArray[np.float64], plan: int, tau0: float, dt: float
    ) -> NDArray[np.float64]:
        """States ``x (n, 2k)`` of targets of one plan, all born ``tau0`` seconds before the
        step, moved by ``dt`` along the segments (no noise)."""
        k = self.axes
        x = np.array(x, dtype=float)
        ends = self.ends[plan]
        tau1 = tau0 + dt
        if k == 3:  # the target's own vertical speed: the state's, less the leg's climb
            x[:, 2 * k - 1] -= self.climb_at(plan, tau0)
        t = tau0
        cuts = ends[(ends > tau0) & (ends < tau1)].tolist() + [tau1]
        for end in cuts:
            h = end - t
            mid = 0.5 * (t + end)
            i = int(np.searchsorted(ends, mid, side="right")) - 1
            if 0 <= i < len(self.rate[plan]):
                rate, g, climb = self.rate[plan][i], self.g[plan][i], self.climb[plan][i]
            else:  # after the last segment: straight on
                rate = g = climb = 0.0
            if g != 0.0:
                v = np.hypot(x[:, k], x[:, k + 1])
                with np.errstate(divide="ignore"):
                    omega = np.where(v > 0.0, g * G0 / np.where(v > 0.0, v, 1.0), 0.0)
            else:
                omega = np.full(x.shape[0], float(rate))
            if k == 3:
                x[:, 2] += (x[:, 5] + climb) * h
            _turn(x, h, omega, k)
            t = end
        if k == 3:
            x[:, 2 * k - 1] += self.climb_at(plan, tau1)
        return x


class _TruthPropagator:
    """Moves the population from one frame time to the next, vectorised over targets."""

    def __init__(
        self, pop: Population, rng: np.random.Generator, birth_times: NDArray[np.float64]
    ) -> None:
        self.rng = rng
        self.k = pop.LV.shape[1]
        self.is_q = ~np.isnan(pop.q)
        self.sqrt_q = np.sqrt(np.where(self.is_q, pop.q, 0.0))
        self.LV = pop.LV
        self._unit_factor: dict[float, NDArray[np.float64]] = {}
        self.plan = pop.plan if pop.plan is not None else np.full(pop.size, -1, np.int64)
        self.birth_times = birth_times
        self.segments = SegmentPropagation(pop.plans, self.k) if pop.plans else None

    def unit_factor(self, dt: float) -> NDArray[np.float64]:
        """Factor of Q(dt) of the continuous model with q = 1 (cached per dt)."""
        L = self._unit_factor.get(dt)
        if L is None:
            if self.k == 2:
                L = psd_factor(cv_process_noise_continuous(dt, 1.0))
            else:
                L = psd_factor(cv_process_noise_continuous(dt, 1.0, self.k))
            self._unit_factor[dt] = L
        return L

    def advance(self, x: NDArray[np.float64], sel: NDArray[np.intp], t0: float, dt: float) -> None:
        """x[sel] <- g(x[sel], dt) + w, w ~ N(0, Q_i(dt)) per target (in place): g is F(dt)
        (constant velocity) or the target's segments from time ``t0``."""
        k = self.k
        d = 2 * k
        nu = self.rng.standard_normal((sel.size, d))
        w_q = self.sqrt_q[sel, None] * (nu @ self.unit_factor(dt).T)
        a = np.einsum("nij,nj->ni", self.LV[sel], nu[:, :k])
        if k == 2:
            w_v = a @ cv_noise_gain(dt).T
            F = cv_transition(dt)
        else:
            w_v = a @ cv_noise_gain(dt, k).T
            F = cv_transition(dt, k)
        w = np.where(self.is_q[sel, None], w_q, w_v)
        moved = x[sel] @ F.T
        if self.segments is not None:
            plan = self.plan[sel]
            flying = np.flatnonzero(plan >= 0)
            if flying.size:
                keys = np.stack([plan[flying], self.birth_times[sel[flying]]], axis=1)
                for key in np.unique(keys, axis=0):
                    rows = flying[np.all(keys == key, axis=1)]
                    moved[rows] = self.segments.advance(
                        x[sel[rows]], int(key[0]), t0 - float(key[1]), dt
                    )
        x[sel] = moved + w


def simulate(scenario: Scenario, seed: int | None = None) -> list[Frame]:
    """Simulate every frame of ``scenario`` (seed: the scenario's own unless given)."""
    seed = scenario.seed if seed is None else seed
    layout = scenario.truth_state
    pop = draw_population(scenario, seed)
    truth = _TruthPropagator(pop, streams.stream(seed, streams.TRUTH), scenario.times[pop.birth])
    sensor_rngs = [
        streams.stream(seed, streams.sensor_key(i)) for i in range(len(scenario.sensors))
    ]
    partial_rngs = [
        streams.stream(seed, streams.partial_key(i)) if s.partial is not None else None
        for i, s in enumerate(scenario.sensors)
    ]
    score_rngs = [
        streams.stream(seed, streams.score_key(i)) if s.scores is not None else None
        for i, s in enumerate(scenario.sensors)
    ]
    schedule = np.zeros((len(scenario.sensors), scenario.frames), bool)
    for i, s in enumerate(scenario.sensors):
        schedule[i, s.scan_frames] = True

    x = pop.x0.copy()
    frames: list[Frame] = []
    prev_time = 0.0
    for k, time in enumerate(scenario.times.tolist()):
        if k:
            moving = np.flatnonzero((pop.birth < k) & (pop.death > k))
            if moving.size:
                truth.advance(x, moving, prev_time, time - prev_time)
        prev_time = time
        if scenario.recorded is not None:  # the truth of a trajectory file, interpolated
            r_ids, r_x = scenario.recorded.at(k)
            a_ids, a_x = r_ids.copy(), r_x.copy()
        else:
            alive = (pop.birth <= k) & (pop.death > k)
            a_ids, a_x = pop.ids[alive], x[alive]
        scans = tuple(
            sensor_scan(s, scenario.region, time, a_ids, a_x, rng, p_rng, layout, s_rng)
            for s, rng, p_rng, s_rng, on in zip(
                scenario.sensors,
                sensor_rngs,
                partial_rngs,
                score_rngs,
                schedule[:, k],
                strict=True,
            )
            if on
        )
        a_ids.setflags(write=False)
        a_x.setflags(write=False)
        initial = None
        if k == 0 and scenario.tracker.initial_tracks is not None:
            initial = draw_initial_tracks(scenario, pop, a_ids, a_x, scans, seed)
        frames.append(Frame(k, time, a_ids, a_x, scans, initial, layout))
    return frames
