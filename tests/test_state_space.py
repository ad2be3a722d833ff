"""The engine on states other than the paper's [x, y, vx, vy]: 3-D constant velocity, the layout
asked of the motion model everywhere, and one update path for every strategy and backend."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from filterpy.kalman import KalmanFilter

from tracker import Detection, Tracker
from tracker.association.strategy import AssociationParams
from tracker.errors import DetectionError, InputError
from tracker.filters.measurement import H1, LinearMeasurement
from tracker.filters.state import StateLayout
from tracker.lifecycle.initiation import OnePointInitiation

CV3 = StateLayout(("x", "y", "z", "vx", "vy", "vz"))
POS3 = LinearMeasurement(np.hstack([np.eye(3), np.zeros((3, 3))]), name="pos3", state=CV3)
STRATEGIES = ("gnn-maha", "gnn-assoll", "mht", "jpda")


@dataclass(frozen=True)
class CV3Motion:
    """Nearly-constant velocity in 3-D, discrete white-noise acceleration of variance ``var``
    per axis (written here from the textbook formulas, independent of tracker.filters.motion)."""

    var: float = 0.5

    @property
    def state(self) -> StateLayout:
        return CV3

    @property
    def linear(self) -> bool:
        return True

    def F(self, dt: float) -> np.ndarray:
        F = np.eye(6)
        F[:3, 3:] = dt * np.eye(3)
        return F

    def Q(self, dt: float) -> np.ndarray:
        G = np.vstack([0.5 * dt * dt * np.eye(3), dt * np.eye(3)])
        return self.var * G @ G.T

    def f(self, x: np.ndarray, dt: float) -> np.ndarray:
        return np.asarray(x) @ self.F(dt).T

    def jacobian(self, x: np.ndarray, dt: float) -> np.ndarray:
        return np.broadcast_to(self.F(dt), np.shape(x)[:-1] + (6, 6))


def _truth(k: int, target: int) -> np.ndarray:
    """Straight-line 3-D truth of two targets, positions at scan k (1 s apart)."""
    start = [np.array([0.0, 0.0, 3000.0]), np.array([5000.0, 2000.0, 8000.0])][target]
    vel = [np.array([200.0, 10.0, 5.0]), np.array([-150.0, 80.0, -10.0])][target]
    return start + k * vel


def test_a_3d_track_equals_filterpy_kalman_filter_from_the_one_point_prior():
    """One 3-D target, no clutter: the track is filterpy's KalmanFilter started where one-point
    initiation starts it (the update of the prior N((z, 0), diag(sp^2, sv^2)) with the first
    detection), then predicted and updated with every detection (1e-9)."""
    rng = np.random.default_rng(5)
    R = np.diag([100.0, 100.0, 400.0])
    motion = CV3Motion(var=0.5)
    init = OnePointInitiation(position_std=1000.0, velocity_std=300.0)
    mot = Tracker(motion=motion, initiation=init, strategy="gnn-maha")
    kf = KalmanFilter(dim_x=6, dim_z=3)
    for k in range(25):
        z = _truth(k, 0) + rng.multivariate_normal(np.zeros(3), R)
        tracks = mot.step(float(k), [Detection.make(z, R, POS3)])
        if k == 0:
            kf.x = np.concatenate([z, np.zeros(3)])
            kf.P = np.diag([1000.0**2] * 3 + [300.0**2] * 3)
        else:
            kf.predict(F=motion.F(1.0), Q=motion.Q(1.0))
        kf.update(z, R=R, H=POS3.H)
        assert len(tracks) == 1
        np.testing.assert_allclose(tracks[0].state, kf.x, rtol=1e-9, atol=1e-7)
        np.testing.assert_allclose(tracks[0].covariance, kf.P, rtol=1e-9, atol=1e-7)
    track = tracks[0]
    assert track.layout == CV3 and track.position.shape == (3,)
    assert "z = " in str(track) and "v = (" in str(track)
    np.testing.assert_allclose(track.position_std, np.sqrt(np.diag(kf.P)[:3]))


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_every_strategy_holds_two_3d_targets_in_clutter(strategy):
    """Two 3-D targets with clutter, every third scan target 0 seen by an x-y sensor (H1 on
    the 3-D state): every strategy confirms one track per target and keeps its id."""
    rng = np.random.default_rng(11)
    R3 = np.diag([100.0, 100.0, 400.0])
    params = AssociationParams.from_rates(
        volume=2e4 * 2e4 * 1e4, false_per_scan=5.0, births_per_scan=0.01, p_d=0.95
    )
    mot = Tracker(
        motion=CV3Motion(var=1.0),
        strategy=strategy,
        params=params,
        initiation=OnePointInitiation(position_std=500.0, velocity_std=300.0),
    )
    held: dict[int, set[int]] = {0: set(), 1: set()}
    for k in range(30):
        dets = []
        for target in (0, 1):
            if rng.random() > 0.95:
                continue
            z = _truth(k, target) + rng.normal(0, [10, 10, 20])
            if target == 0 and k % 3 == 0 and k > 0:
                dets.append(Detection.make(z[:2], 100.0 * np.eye(2), H1))
            else:
                dets.append(Detection.make(z, R3, POS3))
        for _ in range(rng.poisson(5.0)):
            dets.append(Detection.make(rng.uniform([-1e4, -1e4, 0], [1e4, 1e4, 1e4]), R3, POS3))
        tracks = mot.step(float(k), dets)
        if k >= 10:
            for target in (0, 1):
                near = [
                    t.id
                    for t in tracks
                    if t.confirmed and np.linalg.norm(t.position - _truth(k, target)) < 100.0
                ]
                assert len(near) == 1, (k, target, near)
                held[target].add(near[0])
    assert all(len(ids) == 1 for ids in held.values()), held


def test_a_model_that_does_not_fit_the_state_names_the_detection_and_both():
    mot = Tracker(motion=CV3Motion())
    wide4 = LinearMeasurement(np.eye(2, 4), name="four-wide", state=None)
    R = np.eye(2)
    with pytest.raises(DetectionError, match=r"detection 1.*four-wide.*\[x, y, z, vx, vy, vz\]"):
        mot.step(0.0, [Detection.make([0.0, 0.0], R, H1), Detection.make([1.0, 2.0], R, wide4)])
    assert mot.time is None  # nothing changed


def test_start_confirmed_takes_states_of_the_motion_models_dimension():
    mot = Tracker(motion=CV3Motion())
    with pytest.raises(InputError, match=r"x \(k, 6\).*\[x, y, z, vx, vy, vz\]"):
        mot.start_confirmed(0.0, np.zeros((1, 4)), np.eye(4)[None])
    ids = mot.start_confirmed(0.0, np.zeros((2, 6)), np.broadcast_to(np.eye(6), (2, 6, 6)))
    assert ids.tolist() == [0, 1] and mot.tracks.states.shape == (2, 6)
    assert mot.tracks.positions.shape == (2, 3)


def test_a_motion_model_without_a_tracking_state_is_an_error():
    @dataclass(frozen=True)
    class Vertical(CV3Motion):
        @property
        def state(self) -> StateLayout:
            return StateLayout(("z", "vz"))

    with pytest.raises(InputError, match="motion"):
        Tracker(motion=Vertical())


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_the_filterpy_backend_updates_every_track_through_filterpy(strategy, monkeypatch):
    """Under every strategy (jpda's soft update of the confirmed tracks included) the
    filterpy backend's update is the one called, and the tracks equal the batched filter's."""
    from tracker.filters import filterpy_backend

    calls = {"n": 0}
    original = filterpy_backend.FilterpyFilter.update

    def counting(self, *args, **kwargs):
        calls["n"] += 1
        return original(self, *args, **kwargs)

    monkeypatch.setattr(filterpy_backend.FilterpyFilter, "update", counting)
    rng = np.random.default_rng(3)
    R = np.diag([25.0, 25.0])
    scans = []
    for k in range(12):
        dets = [
            Detection.make([10.0 * k + j * 40.0, 5.0 * j] + rng.normal(0, 5, 2), R) for j in (0, 1)
        ]
        dets += [Detection.make(rng.uniform(-100, 300, 2), R) for _ in range(2)]
        scans.append(dets)
    results = {}
    for backend in ("batched", "filterpy"):
        mot = Tracker(strategy=strategy, filter_backend=backend)
        for k, dets in enumerate(scans):
            out = mot.step(float(k), dets)
        results[backend] = out
    assert calls["n"] > 0
    a, b = results["batched"], results["filterpy"]
    np.testing.assert_array_equal(a.ids, b.ids)
    np.testing.assert_allclose(a.states, b.states, rtol=1e-9, atol=1e-8)
    np.testing.assert_allclose(a.covariances, b.covariances, rtol=1e-9, atol=1e-8)
