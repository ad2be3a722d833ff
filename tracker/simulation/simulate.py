"""Deterministic simulation of a scenario: ground truth and origin-labelled detections.

The same scenario and seed give the same frames, draw for draw. The truth, every sensor and every
random group draw from their own streams (:mod:`tracker.simulation.streams`), so adding a sensor
does not change the truth. Truth motion is each target's constant-velocity model with its process
noise; every detection carries its origin (the truth id, or ``CLUTTER``). With
``tracker.initial_tracks`` the first frame also carries the confirmed tracks to start from the
truth (:mod:`tracker.simulation.initial`, a stream of their own). The frame loop is
vectorised over targets; per frame it loops only over the sensors that scan.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from tracker.filters.measurement import RangeBearing
from tracker.filters.motion import (
    STATE_DIM,
    cv_noise_gain,
    cv_process_noise_continuous,
    cv_transition,
)
from tracker.simulation import streams
from tracker.simulation.covariance import FixedCovariance
from tracker.simulation.frames import AnyScan, Frame, MixedScan, SensorScan
from tracker.simulation.initial import draw_initial_tracks
from tracker.simulation.population import Population, draw_population, psd_factor
from tracker.simulation.scenario import Scenario
from tracker.simulation.sensors import PartialSpec, Region, Sector, SensorSpec, wrap_angle
from tracker.types import CLUTTER

__all__ = ["Frame", "MixedScan", "SensorScan", "partial_scan", "sensor_scan", "simulate"]


def _clutter(
    sensor: SensorSpec, region: Region, rng: np.random.Generator, n: int
) -> NDArray[np.float64]:
    """n clutter measurements, shape (n, dim)."""
    support = sensor.clutter_support(region)
    if isinstance(support, Sector):
        if sensor.clutter.uniform == "area":
            return support.sample_area(rng, n)
        return support.sample_measurement(rng, n)
    state = np.zeros((n, STATE_DIM))
    state[:, :2] = support.sample(rng, n)
    return sensor.model.h(state)


def sensor_scan(
    sensor: SensorSpec,
    region: Region,
    time: float,
    ids: NDArray[np.int64],
    states: NDArray[np.float64],
    rng: np.random.Generator,
    partial_rng: np.random.Generator | None = None,
) -> AnyScan:
    """One scan of ``sensor`` of the targets ``ids (N,)`` in ``states (N, 4)``.

    Draw order: one uniform per target (detected if < P_D and inside the field of view); for a
    random R the covariances of the targets' detections; their measurement noise; the clutter
    count (Poisson); the clutter measurements; the random order of the scan's detections; for a
    random R the clutter's covariances. With ``partial``, ``partial_rng`` (the sensor's own
    stream for it) chooses which detections are reduced (:func:`partial_scan`, a
    :class:`MixedScan`).
    """
    model = sensor.model
    n = model.dim
    detected = rng.random(len(ids)) < sensor.p_d
    if sensor.fov is not None:
        detected &= sensor.fov.contains(states[:, :2])
    x = states[detected]
    m_t = x.shape[0]
    noise = sensor.noise
    if isinstance(noise, FixedCovariance):
        L0 = noise._chol  # type: ignore[attr-defined]
        z_t = model.h(x) + rng.standard_normal((m_t, n)) @ L0.T
    else:
        R_t, L = noise.sample(rng, m_t)
        z_t = model.h(x) + np.einsum("mij,mj->mi", L, rng.standard_normal((m_t, n)))
    if isinstance(model, RangeBearing):
        z_t[:, 1] = wrap_angle(z_t[:, 1])
    n_c = int(rng.poisson(sensor.clutter.rate))
    z_c = _clutter(sensor, region, rng, n_c)
    z = np.concatenate([z_t, z_c]) if n_c else z_t
    origin = np.concatenate([ids[detected], np.full(n_c, CLUTTER, np.int64)])
    m = m_t + n_c
    order = rng.permutation(m)
    if isinstance(noise, FixedCovariance):
        R = np.broadcast_to(noise.matrix, (m, n, n))
    else:
        R = np.concatenate([R_t, noise.sample(rng, n_c)[0]])[order]
    scan = SensorScan(sensor.name, time, model, z[order], R, origin[order])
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
    )
    red = SensorScan(
        scan.sensor,
        scan.time,
        partial.model,
        scan.z[red_idx][:, rows],
        scan.R[red_idx][:, rows][:, :, rows],
        scan.origin[red_idx],
    )
    return MixedScan(scan.sensor, scan.time, (full, red), (full_idx, red_idx), scan.origin)


class _TruthPropagator:
    """Moves the population from one frame time to the next, vectorised over targets."""

    def __init__(self, pop: Population, rng: np.random.Generator) -> None:
        self.rng = rng
        self.is_q = ~np.isnan(pop.q)
        self.sqrt_q = np.sqrt(np.where(self.is_q, pop.q, 0.0))
        self.LV = pop.LV
        self._unit_factor: dict[float, NDArray[np.float64]] = {}

    def unit_factor(self, dt: float) -> NDArray[np.float64]:
        """Factor of Q(dt) of the continuous model with q = 1 (cached per dt)."""
        L = self._unit_factor.get(dt)
        if L is None:
            L = psd_factor(cv_process_noise_continuous(dt, 1.0))
            self._unit_factor[dt] = L
        return L

    def advance(self, x: NDArray[np.float64], sel: NDArray[np.intp], dt: float) -> None:
        """x[sel] <- F(dt) x[sel] + w, w ~ N(0, Q_i(dt)) per target (in place)."""
        nu = self.rng.standard_normal((sel.size, STATE_DIM))
        w_q = self.sqrt_q[sel, None] * (nu @ self.unit_factor(dt).T)
        a = np.einsum("nij,nj->ni", self.LV[sel], nu[:, :2])
        w_v = a @ cv_noise_gain(dt).T
        w = np.where(self.is_q[sel, None], w_q, w_v)
        x[sel] = x[sel] @ cv_transition(dt).T + w


def simulate(scenario: Scenario, seed: int | None = None) -> list[Frame]:
    """Simulate every frame of ``scenario`` (seed: the scenario's own unless given)."""
    seed = scenario.seed if seed is None else seed
    pop = draw_population(scenario, seed)
    truth = _TruthPropagator(pop, streams.stream(seed, streams.TRUTH))
    sensor_rngs = [
        streams.stream(seed, streams.sensor_key(i)) for i in range(len(scenario.sensors))
    ]
    partial_rngs = [
        streams.stream(seed, streams.partial_key(i)) if s.partial is not None else None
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
                truth.advance(x, moving, time - prev_time)
        prev_time = time
        alive = (pop.birth <= k) & (pop.death > k)
        a_ids, a_x = pop.ids[alive], x[alive]
        scans = tuple(
            sensor_scan(s, scenario.region, time, a_ids, a_x, rng, p_rng)
            for s, rng, p_rng, on in zip(
                scenario.sensors, sensor_rngs, partial_rngs, schedule[:, k], strict=True
            )
            if on
        )
        a_ids.setflags(write=False)
        a_x.setflags(write=False)
        initial = None
        if k == 0 and scenario.tracker.initial_tracks is not None:
            initial = draw_initial_tracks(scenario, pop, a_ids, a_x, scans, seed)
        frames.append(Frame(k, time, a_ids, a_x, scans, initial))
    return frames
