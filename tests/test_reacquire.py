"""Re-acquisition (docs/lifecycle.md, "Re-acquisition"): under a single-hypothesis strategy a
confirmed track left without a detection takes a free detection inside its birth gate, by the
strategy's own costs; the expected states, assignments and decisions are worked here with
numpy and scipy.stats."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy import stats

from tracker import AssociationParams, ConstantVelocity, Detection, Tracker, TrackStatus
from tracker.core import CONFIRMED_HIT, STARTED, UNUSED
from tracker.errors import InputError

R = 4.0 * np.eye(2)
MOTION = ConstantVelocity(q=0.5)
H = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0]])
GATE, BIRTH = stats.chi2.ppf(0.999, 2), stats.chi2.ppf(0.9999, 2)
PARAMS = AssociationParams(p_d=0.9, beta_fd=1e-5, beta_nt=1e-5)


def det(x: float, y: float) -> Detection:
    return Detection.make([x, y], R)


def confirmed(strategy: str, origins, params=PARAMS, **kw) -> Tracker:
    """Confirmed tracks at rest at ``origins`` after five clean scans."""
    tr = Tracker(motion=MOTION, strategy=strategy, params=params, **kw)
    for k in range(5):
        tr.step(float(k), [det(*o) for o in origins])
    assert [t.status for t in tr.tracks] == [TrackStatus.CONFIRMED] * len(origins)
    return tr


def predicted(track, dt: float = 1.0):
    """The track's prediction by ``dt`` and its S (worked independently)."""
    F, Q = MOTION.F(dt), MOTION.Q(dt)
    x, P = F @ track.state, F @ track.covariance @ F.T + Q
    return x, P, H @ P @ H.T + R


def d2(track, z) -> float:
    x, _, S = predicted(track)
    dz = np.asarray(z) - H @ x
    return float(dz @ np.linalg.solve(S, dz))


def in_gap(track, y: float = 0.0) -> float:
    """An x at which (x, y) lies between the track's assignment gate and its birth gate."""
    x = next(v for v in np.arange(0.0, 50.0, 0.01) if d2(track, [v, y]) > GATE + 0.5)
    assert GATE < d2(track, [x, y]) < BIRTH
    return float(x)


@pytest.mark.parametrize("strategy", ["gnn-maha", "gnn-assoll"])
def test_a_missed_track_takes_its_detection_from_between_the_gates(strategy):
    tr = confirmed(strategy, [(0.0, 0.0)])
    (t,) = tr.tracks
    x = in_gap(t)
    (u,) = tr.step(5.0, [det(x, 0.0)])
    assert u.id == t.id and u.detection == 0
    assert tr.last_decision.det_kind.tolist() == [CONFIRMED_HIT]
    # the Kalman update, by hand (Joseph form)
    xp, P, S = predicted(t)
    K = np.linalg.solve(S, H @ P).T
    A = np.eye(4) - K @ H
    np.testing.assert_allclose(u.state, xp + K @ (np.array([x, 0.0]) - H @ xp), atol=1e-9)
    np.testing.assert_allclose(u.covariance, A @ P @ A.T + K @ R @ K.T, atol=1e-9)
    # without re-acquisition the same detection updates nothing and starts nothing
    tr = confirmed(strategy, [(0.0, 0.0)], reacquire=False)
    (u,) = tr.step(5.0, [det(x, 0.0)])
    assert u.detection == -1 and tr.last_decision.det_kind.tolist() == [UNUSED]


def test_gnn_assoll_reacquires_by_the_likelihood_of_the_hypotheses():
    """Taking z (P_D N(z; Hx, S)) against a miss and a false detection ((1 - P_D) beta_FD):
    beta_FD at half and at twice the break-even density beta* = P_D N / (1 - P_D)."""
    probe = confirmed("gnn-assoll", [(0.0, 0.0)])
    (t,) = probe.tracks
    x = in_gap(t)
    xp, _, S = predicted(t)
    p_d = 0.9
    lik = stats.multivariate_normal(H @ xp, S).pdf([x, 0.0])
    even = p_d * lik / (1.0 - p_d)
    for factor, taken in ((0.5, True), (2.0, False)):
        params = AssociationParams(p_d=p_d, beta_fd=factor * even, beta_nt=factor * even / 100)
        tr = confirmed("gnn-assoll", [(0.0, 0.0)], params=params)
        np.testing.assert_allclose(tr.tracks[0].state, t.state, atol=1e-12)  # same history
        (u,) = tr.step(5.0, [det(x, 0.0)])
        assert (u.detection == 0) is taken
        assert tr.last_decision.det_kind.tolist() == [CONFIRMED_HIT if taken else UNUSED]


def test_two_missed_tracks_take_the_best_assignment_of_their_detections():
    """gnn-maha on two missed tracks and two detections, every pair between the gates: the
    pairing of least summed d2 (by enumeration of every partial assignment, an unassigned
    detection costing the birth gate's threshold)."""
    origins = [(0.0, 0.0), (0.0, 3.0)]
    tr = confirmed("gnn-maha", origins)
    tracks = sorted(tr.tracks, key=lambda u: u.id)
    rng = np.random.default_rng(7)
    for _ in range(2000):  # two detections whose four pairs are all between the gates
        zs = [np.array([12.5, 1.5]) + rng.uniform(-1.5, 1.5, 2) for _ in range(2)]
        cost = np.array([[d2(t, z) for z in zs] for t in tracks])
        swap = cost[0, 1] + cost[1, 0] - cost[0, 0] - cost[1, 1]
        if ((cost > GATE) & (cost < BIRTH)).all() and abs(swap) > 0.5:
            break
    else:
        pytest.fail("no pair of detections between both tracks' gates")
    best, best_cost = None, np.inf
    for k in range(3):  # k detections assigned
        for dets in itertools.permutations(range(2), k):
            for rows in itertools.combinations(range(2), k):
                c = sum(cost[r, d] for r, d in zip(rows, dets, strict=True)) + (2 - k) * BIRTH
                if c < best_cost:
                    best, best_cost = dict(zip(rows, dets, strict=True)), c
    out = {u.id: u.detection for u in tr.step(5.0, [det(*z) for z in zs])}
    assert len(out) == 2
    assert out == {tracks[r].id: d for r, d in best.items()}


@pytest.mark.parametrize("strategy", ["gnn-maha", "gnn-assoll"])
def test_a_track_with_a_detection_takes_no_second_one(strategy):
    """A hit track has its target's one detection: a detection between its gates starts a
    tentative track (its birth gate excludes only while it is missed)."""
    tr = confirmed(strategy, [(0.0, 0.0)])
    (t,) = tr.tracks
    x = in_gap(t)
    tracks = tr.step(5.0, [det(0.0, 0.0), det(x, 0.0)])
    assert [(u.id, u.detection) for u in tracks] == [(t.id, 0), (t.id + 1, 1)]
    assert tr.last_decision.det_kind.tolist() == [CONFIRMED_HIT, STARTED]


def test_mht_with_one_hypothesis_reacquires_as_gnn_assoll():
    """mht with K = 1 is the single hypothesis of gnn-assoll (docs/strategies.md)."""
    out = []
    for strategy, options in (("gnn-assoll", None), ("mht", {"max_hypotheses": 1})):
        tr = confirmed(strategy, [(0.0, 0.0)], strategy_options=options)
        x = in_gap(tr.tracks[0])
        (u,) = tr.step(5.0, [det(x, 0.0)])
        assert u.detection == 0
        out.append(u.state)
    np.testing.assert_array_equal(out[0], out[1])


@pytest.mark.parametrize("strategy", ["mht", "jpda"])
def test_the_hypotheses_of_mht_and_jpda_do_not_reacquire(strategy):
    """Their hypotheses are formed at the assignment gate: the option changes nothing."""
    runs = []
    for flag in (True, False):
        tr = confirmed(strategy, [(0.0, 0.0), (0.0, 3.0)], reacquire=flag)
        x = in_gap(tr.tracks[0])
        out = tr.step(5.0, [det(x, 0.0), det(40.0, 40.0)])
        runs.append([(u.id, u.detection, u.state.tolist()) for u in out])
        assert tr.last_decision.det_kind.tolist()[0] == UNUSED
    assert runs[0] == runs[1]


def test_reacquire_must_be_a_bool():
    with pytest.raises(InputError, match="reacquire"):
        Tracker(reacquire=1)  # type: ignore[arg-type]
    assert Tracker().get_params()["reacquire"] is True
    assert Tracker(**Tracker(reacquire=False).get_params()).reacquire is False
