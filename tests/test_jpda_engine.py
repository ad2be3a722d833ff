"""``jpda`` on the one scan engine: the confirmed tracks' states are the PDA mixture moments of
the cluster's normalised joint association probabilities (worked here by enumerating the joint
hypotheses, with scipy.stats densities and filterpy's Kalman update), and the rest of the scan
(tentative tracks, births, lifecycle) is as for every strategy."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from filterpy.kalman import KalmanFilter
from scipy import stats

from tracker import AssociationParams, ConstantVelocity, Detection, Tracker, TrackStatus
from tracker.core import CONFIRMED_HIT, STARTED, UNUSED
from tracker.errors import InputError
from tracker.simulation.scenario import scenario_from_text
from tracker.strategies import make_strategy

R = 4.0 * np.eye(2)
MOTION = ConstantVelocity(q=0.5)
H = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0]])
PARAMS = AssociationParams(p_d=0.9, beta_fd=1e-4, beta_nt=1e-5)


def det(x: float, y: float) -> Detection:
    return Detection.make([x, y], R)


def confirmed_pair(strategy: str = "jpda", **kw) -> Tracker:
    """Two confirmed tracks at rest, at (0, 0) and (12, 0), after five clean scans."""
    tr = Tracker(motion=MOTION, strategy=strategy, params=PARAMS, **kw)
    for k in range(5):
        tr.step(float(k), [det(0.0, 0.0), det(12.0, 0.0)])
    assert [t.status for t in tr.tracks] == [TrackStatus.CONFIRMED] * 2
    return tr


def enumerated_pda(xs, Ps, zs, p_d, beta):
    """The PDA states of tracks ``xs, Ps`` (predicted) with detections ``zs``: every joint
    hypothesis (each track misses or takes a distinct detection) weighted by eq_joint_
    association_probability, normalised; each track's mixture of filterpy updates."""
    n_t, n_d = len(xs), len(zs)
    lik = np.array(
        [
            [
                stats.multivariate_normal(H @ xs[i], H @ Ps[i] @ H.T + R).pdf(zs[j])
                for j in range(n_d)
            ]
            for i in range(n_t)
        ]
    )
    weights = np.zeros((n_t, n_d + 1))  # column n_d: missed
    total = 0.0
    for choice in itertools.product(range(-1, n_d), repeat=n_t):
        used = [c for c in choice if c >= 0]
        if len(used) != len(set(used)):
            continue
        w = beta ** (n_d - len(used))
        for i, c in enumerate(choice):
            w *= (1 - p_d) if c < 0 else p_d * lik[i, c]
        total += w
        for i, c in enumerate(choice):
            weights[i, c if c >= 0 else n_d] += w
    weights /= total
    out = []
    for i in range(n_t):
        alts = [(weights[i, n_d], xs[i], Ps[i])]
        for j in range(n_d):
            kf = KalmanFilter(dim_x=4, dim_z=2)
            kf.x, kf.P, kf.H, kf.R = xs[i].copy(), Ps[i].copy(), H, R
            kf.update(zs[j])
            alts.append((weights[i, j], kf.x.copy(), kf.P.copy()))
        x = sum(w * a for w, a, _ in alts)
        P = sum(w * (B + np.outer(a - x, a - x)) for w, a, B in alts)
        out.append((x, P))
    return out, weights


def test_confirmed_tracks_take_the_pda_moments_of_the_enumerated_marginals():
    tr = confirmed_pair()
    F, Q = MOTION.F(1.0), MOTION.Q(1.0)
    before = sorted(tr.tracks, key=lambda t: t.id)
    xs = [F @ t.state for t in before]
    Ps = [F @ t.covariance @ F.T + Q for t in before]
    # three detections: one near each track and one between them, in both gates
    zs = [np.array([1.0, 0.5]), np.array([6.0, 0.0]), np.array([11.0, -0.5])]
    after = {t.id: t for t in tr.step(5.0, [Detection.make(z, R) for z in zs])}
    expected, weights = enumerated_pda(xs, Ps, zs, PARAMS.p_d, PARAMS.beta_fd + PARAMS.beta_nt)
    assert 0.01 < weights[0, 1] < 0.99  # the middle detection is genuinely shared
    for t, (x, P) in zip(before, expected, strict=True):
        np.testing.assert_allclose(after[t.id].state, x, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(after[t.id].covariance, P, rtol=1e-9, atol=1e-9)
    # the best hypothesis drives the decision: each track its nearest detection
    assert tr.last_decision.det_kind.tolist()[0] == CONFIRMED_HIT
    assert tr.last_decision.det_kind.tolist()[2] == CONFIRMED_HIT


def test_none_threshold_decides_which_unassigned_detections_start_tracks():
    """Two detections around one track: the best hypothesis gives it the nearer; the other
    starts a tentative track (as under gnn-assoll) when its probability of belonging to no
    track, 1 - beta_ij (enumerated), reaches none_threshold, and nothing otherwise."""
    zs = [np.array([0.3, 0.0]), np.array([-1.5, 0.0]), np.array([12.0, 0.0])]
    scan = [Detection.make(z, R) for z in zs]
    ref = confirmed_pair()
    F, Q = MOTION.F(1.0), MOTION.Q(1.0)
    t0 = min(ref.tracks, key=lambda t: t.id)
    _, w = enumerated_pda([F @ t0.state], [F @ t0.covariance @ F.T + Q], zs[:2], PARAMS.p_d, 1.1e-4)
    none_far = 1.0 - w[0, 1]
    assert 0.5 < none_far < 0.95
    gnn = confirmed_pair("gnn-assoll")
    gnn.step(5.0, scan)
    assert gnn.last_decision.det_kind.tolist() == [CONFIRMED_HIT, STARTED, CONFIRMED_HIT]
    for threshold, kind in ((0.5, STARTED), (none_far - 1e-6, STARTED), (none_far + 1e-6, UNUSED)):
        tr = confirmed_pair(strategy_options={"none_threshold": threshold})
        tr.step(5.0, scan)
        assert tr.last_decision.det_kind.tolist() == [CONFIRMED_HIT, kind, CONFIRMED_HIT]
        assert len(tr.tracks) == (3 if kind == STARTED else 2)


def test_a_lone_track_without_detection_keeps_its_prediction():
    tr = confirmed_pair()
    F, Q = MOTION.F(1.0), MOTION.Q(1.0)
    before = sorted(tr.tracks, key=lambda t: t.id)
    after = {t.id: t for t in tr.step(5.0, [det(12.0, 0.0)])}
    t0 = before[0]
    np.testing.assert_allclose(after[t0.id].state, F @ t0.state, atol=1e-12)
    np.testing.assert_allclose(after[t0.id].covariance, F @ t0.covariance @ F.T + Q, atol=1e-9)


def test_jpda_options_are_checked_and_selectable_from_a_scenario():
    s = make_strategy("jpda", exact_max=4, k=50, none_threshold=0.3)
    assert (s.exact_max, s.k, s.none_threshold) == (4, 50, 0.3)
    for bad in ({"exact_max": -1}, {"exact_max": 40}, {"k": 0}, {"none_threshold": 0.0}):
        with pytest.raises(InputError, match=f"options.{next(iter(bad))}"):
            make_strategy("jpda", **bad)
    from pathlib import Path

    text = (Path(__file__).parents[1] / "scenarios" / "crossing.yaml").read_text()
    scen = scenario_from_text(
        text.replace("strategy: gnn-maha", "strategy: jpda\n  options: {k: 20}")
    )
    assert scen.tracker.strategy == "jpda" and scen.tracker.strategy_options == {"k": 20}
