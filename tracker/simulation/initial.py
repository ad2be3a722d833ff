"""Confirmed tracks started from the truth of the first frame (``tracker.initial_tracks``,
docs/scenarios.md "Initial tracks"): the single-scan experiment of the paper's section
"Comparison of distances" as a scenario.

For every target alive at the first frame, a track with covariance P and state x:

* ``covariance: steady_state``: P is the steady-state prediction covariance P^- of the filter
  (the paper's equation (11), :func:`tracker.filters.steady_state.steady_state_prediction_cov`)
  with the scenario's ``dt``, the target's own acceleration covariance V and the sensor's model
  H; R is the covariance of the target's detection in the sensor's scan of the first frame (the
  paper: the track's P^- is built from the R of its own measurement), or, when that scan has no
  detection of the target (P_D < 1, or no scan at the first frame), a draw of the sensor's R;
* a fixed matrix: P is that matrix for every track (d x d, the truth's state: 4, or 6 in 3-D);
* ``state: draw``: x = truth + chol(P) e with e ~ N(0, I_d), the paper's predicted state
  xi_hat^- ~ N(xi, P^-) (as ``tracker.experiments.paper.inputs`` draws it); ``state: truth``:
  x = truth.

Draws come from the stream ``streams.INITIAL_TRACKS`` of the simulation seed, in this order: the
R of the targets without a detection (in target order), then e (targets x d): the sensors, the
truth and every other stream are unchanged by the section.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from tracker.filters.steady_state import steady_state_prediction_cov
from tracker.linalg import cholesky_lower
from tracker.simulation import streams
from tracker.simulation.covariance import FixedCovariance
from tracker.simulation.frames import AnyScan, InitialTracks, SensorScan
from tracker.simulation.population import Population
from tracker.simulation.scenario import Scenario


def _detection_R(
    scans: Sequence[AnyScan], sensor: str, ids: NDArray[np.int64], n: int
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """R (k, n, n) of each target's detection in ``sensor``'s scan, and which targets have one."""
    R = np.zeros((ids.size, n, n))
    found = np.zeros(ids.size, bool)
    for scan in scans:
        if scan.sensor != sensor or not isinstance(scan, SensorScan):
            continue
        pos = {int(o): j for j, o in enumerate(scan.origin.tolist()) if o >= 0}
        for i, tid in enumerate(ids.tolist()):
            j = pos.get(tid)
            if j is not None:
                R[i], found[i] = scan.R[j], True
    return R, found


def draw_initial_tracks(
    scenario: Scenario,
    pop: Population,
    ids: NDArray[np.int64],
    states: NDArray[np.float64],
    scans: Sequence[AnyScan],
    seed: int,
) -> InitialTracks:
    """The initial tracks of the targets ``ids (k,)`` with truth ``states (k, d)`` at the first
    frame, whose ``scans`` are given; ``pop`` holds the targets' motion (module docstring)."""
    spec = scenario.tracker.initial_tracks
    assert spec is not None, "called for a scenario with initial_tracks"
    rng = streams.stream(seed, streams.INITIAL_TRACKS)
    k = ids.size
    if spec.steady_state:
        sensor = scenario.sensor(spec.sensor)
        n = sensor.model.dim
        R, found = _detection_R(scans, sensor.name, ids, n)
        missing = np.flatnonzero(~found)
        if missing.size:
            noise = sensor.noise
            if isinstance(noise, FixedCovariance):
                R[missing] = noise.matrix
            else:
                R[missing] = noise.sample(rng, missing.size)[0]
        row = {int(t): r for r, t in enumerate(pop.ids.tolist())}
        LV = pop.LV[[row[int(t)] for t in ids.tolist()]]
        V = LV @ np.swapaxes(LV, 1, 2)
        assert spec.dt is not None, "resolved by the scenario"
        H = sensor.model.H  # type: ignore[attr-defined]  # checked: a linear model [T 0]
        P = steady_state_prediction_cov(spec.dt, V, R, H)
    else:
        d = states.shape[1]
        P = np.broadcast_to(np.asarray(spec.covariance, float), (k, d, d)).copy()
    P = 0.5 * (P + np.swapaxes(P, 1, 2))
    x = np.array(states, dtype=float)
    if spec.state == "draw":
        e = rng.standard_normal((k, x.shape[1]))
        x = x + np.einsum("kij,kj->ki", cholesky_lower(P), e)
    return InitialTracks(np.array(ids, np.int64), x, P)
