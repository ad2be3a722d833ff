"""The score model: fitted from labelled scores of known distributions, it recovers their log
density ratio; turned into per-detection false densities it decides a hand-worked case."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from tracker.errors import InputError
from tracker.lifecycle.confidence import (
    MAX_LOG_RATIO,
    BinnedScore,
    LogisticScore,
    false_log_factor,
    fit_score_model,
)


def test_logistic_fit_recovers_the_log_ratio_of_two_normals():
    """g_T = N(4, 1.5^2), g_F = N(1, 1.5^2): l(s) = ln g_T(s) - ln g_F(s) = (4 - 1) s / 2.25 -
    (16 - 1) / 4.5, linear; unequal class sizes must not shift the intercept."""
    rng = np.random.default_rng(0)
    t = rng.normal(4.0, 1.5, 40_000)
    f = rng.normal(1.0, 1.5, 10_000)
    m = fit_score_model(t, f)
    s = np.linspace(-1.0, 6.0, 8)
    exact = stats.norm.logpdf(s, 4.0, 1.5) - stats.norm.logpdf(s, 1.0, 1.5)
    np.testing.assert_allclose(m.log_ratio(s), exact, atol=0.12)
    assert m.slope == pytest.approx(3.0 / 2.25, rel=0.03)


def test_binned_fit_follows_a_nonlinear_log_ratio():
    """g_T = N(3, 1), g_F = N(0, 2^2): l is quadratic; the binned model follows it where the
    scores are dense."""
    rng = np.random.default_rng(1)
    t = rng.normal(3.0, 1.0, 50_000)
    f = rng.normal(0.0, 2.0, 50_000)
    m = fit_score_model(t, f, kind="binned", bins=30)
    s = np.linspace(0.0, 4.0, 9)
    exact = stats.norm.logpdf(s, 3.0, 1.0) - stats.norm.logpdf(s, 0.0, 2.0)
    np.testing.assert_allclose(m.log_ratio(s), exact, atol=0.25)


def test_missing_scores_clipping_and_checks():
    m = LogisticScore(slope=2.0, intercept=-1.0)
    out = m.log_ratio(np.array([np.nan, 0.5, 100.0, -100.0]))
    np.testing.assert_array_equal(out, [0.0, 0.0, MAX_LOG_RATIO, -MAX_LOG_RATIO])
    np.testing.assert_array_equal(false_log_factor(m, np.array([1.0, np.nan]), 2), [-1.0, -0.0])
    assert false_log_factor(None, np.array([1.0]), 1) is None
    assert false_log_factor(m, None, 3) is None
    with pytest.raises(InputError, match="finite number"):
        LogisticScore(slope=float("inf"), intercept=0.0)
    with pytest.raises(InputError, match="increasing"):
        BinnedScore((1.0, 0.0), (0.0, 1.0))
    with pytest.raises(InputError, match="at least two scores"):
        fit_score_model([1.0], [0.0, 1.0])
    with pytest.raises(InputError, match="unknown kind"):
        fit_score_model([1.0, 2.0], [0.0, 1.0], kind="kde")  # type: ignore[arg-type]


def _one_track(score_model, lifecycle=None):
    from tracker import AssociationParams, Tracker

    params = AssociationParams(p_d=0.9, beta_fd=1e-4, beta_nt=1e-6, gate_probability=0.9999)
    kw = {} if lifecycle is None else {"lifecycle": lifecycle}
    t = Tracker(strategy="gnn-assoll", params=params, score_model=score_model, **kw)
    t.start_confirmed(0.0, np.zeros((1, 4)), np.diag([4.0, 4.0, 1.0, 1.0])[None])
    return t, params


def test_a_low_score_makes_a_detection_false_at_the_hand_worked_threshold():
    """One confirmed track, one detection in its gate. The truncated matrix assigns it iff
    d2_AssoLL = -2 ln N(z; Hx^-, S) - 2 ln P_D < -2 ln beta_FD,j + (-2 ln(1 - P_D)) with
    -2 ln beta_FD,j = -2 ln beta_FD + 2 l(s): for l(s) = s the threshold is
    s* = (d2_AssoLL + 2 ln beta_FD + 2 ln(1 - P_D)) / 2."""
    from tracker import Detection
    from tracker.core import CONFIRMED_HIT

    model = LogisticScore(slope=1.0, intercept=0.0)
    t, params = _one_track(model)
    z, R = np.array([3.0, -2.0]), np.eye(2)
    from tracker.filters.motion import ConstantVelocity  # the tracker's default motion model

    F, Q = ConstantVelocity(q=1.0).F(1.0), ConstantVelocity(q=1.0).Q(1.0)
    P = F @ np.diag([4.0, 4.0, 1.0, 1.0]) @ F.T + Q
    S = P[:2, :2] + R
    d2 = -2.0 * stats.multivariate_normal(np.zeros(2), S).logpdf(z) - 2.0 * np.log(params.p_d)
    s_star = (d2 + 2.0 * np.log(params.beta_fd) + 2.0 * np.log(1.0 - params.p_d)) / 2.0
    for s, hit in ((s_star + 0.05, True), (s_star - 0.05, False)):
        t, _ = _one_track(model)
        t.step(1.0, [Detection.make(z, R, score=s)])
        assert bool(t.last_decision.det_kind[0] == CONFIRMED_HIT) is hit, s


def test_the_score_logic_takes_each_detections_log_ratio():
    """A track born from a detection of score s starts at ln(beta_NT / beta_FD) + l(s); a hit
    adds ln P_D + ln N(z; Hx^-, S) - ln beta_FD + l(s) (scipy's density)."""
    from tracker import AssociationParams, Detection, Tracker
    from tracker.filters.motion import ConstantVelocity
    from tracker.lifecycle.initiation import OnePointInitiation
    from tracker.lifecycle.score import ScoreLogic

    params = AssociationParams(p_d=0.9, beta_fd=1e-4, beta_nt=1e-6)
    model = LogisticScore(slope=0.5, intercept=-1.0)
    logic = ScoreLogic.from_params(params, confirm_threshold=50.0, delete_drop=50.0)
    init = OnePointInitiation(position_std=10.0, velocity_std=2.0)
    t = Tracker(
        strategy="gnn-assoll", params=params, lifecycle=logic, initiation=init, score_model=model
    )
    R = np.eye(2)
    (born,) = t.step(0.0, [Detection.make([5.0, 5.0], R, score=4.0)])
    assert born.score == pytest.approx(np.log(1e-6 / 1e-4) + (-1.0 + 0.5 * 4.0), abs=1e-12)
    x0, P0 = born.state, born.covariance
    F, Q = ConstantVelocity(q=1.0).F(1.0), ConstantVelocity(q=1.0).Q(1.0)
    xp, Pp = F @ x0, F @ P0 @ F.T + Q
    z = np.array([5.5, 4.0])
    (after,) = t.step(1.0, [Detection.make(z, R, score=2.0)])
    ln_n = stats.multivariate_normal(xp[:2], Pp[:2, :2] + R).logpdf(z)
    inc = np.log(0.9) + ln_n - np.log(1e-4) + (-1.0 + 0.5 * 2.0)
    assert after.score == pytest.approx(born.score + inc, abs=1e-9)


def test_jpda_and_mht_take_each_detections_unassigned_density():
    """One track, one detection of score s: the jpda marginal of the pair is
    P_D N / (P_D N + (1 - P_D) lambda_s) with lambda_s = beta_FD exp(-l(s)) + beta_NT (the
    detection's factors divided by g_T(s)); the mht's pair cost is shifted by
    2 ln(lambda_s / (beta_FD + beta_NT)), the same ratio against its one unassigned density."""
    from tracker import Detection
    from tracker.association.assoll import pair_costs
    from tracker.association.jpda import jpda_marginals_from_pairs

    model = LogisticScore(slope=1.0, intercept=0.0)
    z, R, s = np.array([3.0, -2.0]), np.eye(2), -1.5
    t, params = _one_track(model)
    t.step(1.0, [Detection.make(z, R, score=s)])
    pairs = t.last_pairs
    assert pairs.size == 1 and pairs.log_false is not None
    ln_n = -0.5 * float(pairs.neg_log_likelihood2()[0])
    lam = params.beta_fd * np.exp(-s) + params.beta_nt
    w_hit, w_miss = params.p_d * np.exp(ln_n), (1 - params.p_d) * lam
    m = jpda_marginals_from_pairs(pairs, params)
    assert m.pair[0] == pytest.approx(w_hit / (w_hit + w_miss), rel=1e-12)
    shift = pairs.unassigned_shift(params.beta_fd, params.beta_nt)
    assert shift[0] == pytest.approx(2 * np.log(lam / (params.beta_fd + params.beta_nt)))
    plain = pair_costs(pairs, params.p_d)
    assert plain[0] == pytest.approx(-2 * ln_n - 2 * np.log(params.p_d), rel=1e-12)


@pytest.mark.parametrize("strategy", ["gnn-assoll", "mht", "jpda"])
def test_a_tracks_evidence_is_the_sum_of_its_detections_log_ratios(strategy):
    """Evidence: l(s) of the birth detection plus l(s) of every detection taken, nothing for a
    miss (l(s) = -1 + 0.5 s by hand); a far detection's l goes to the track born from it."""
    from tracker import AssociationParams, Detection, Tracker
    from tracker.lifecycle.score import ScoreLogic

    params = AssociationParams(p_d=0.9, beta_fd=1e-4, beta_nt=1e-6)
    logic = ScoreLogic.from_params(params, confirm_threshold=50.0, delete_drop=50.0)
    t = Tracker(
        strategy=strategy, params=params, lifecycle=logic, score_model=LogisticScore(0.5, -1.0)
    )
    R = np.eye(2)
    t.step(0.0, [Detection.make([5.0, 5.0], R, score=4.0)])
    t.step(1.0, [Detection.make([5.2, 5.1], R, score=2.0)])
    t.step(2.0, [])
    tracks = t.step(
        3.0, [Detection.make([5.3, 4.9], R, score=6.0), Detection.make([500.0, 0.0], R, score=8.0)]
    )
    by_x = sorted(tracks, key=lambda tr: tr.position[0])
    assert by_x[0].evidence == pytest.approx((-1 + 2.0) + (-1 + 1.0) + (-1 + 3.0), abs=1e-12)
    assert by_x[1].evidence == pytest.approx(-1 + 4.0, abs=1e-12)
    np.testing.assert_allclose(tracks.evidence, [tr.evidence for tr in tracks])


def test_confirm_evidence_holds_back_a_track_of_low_scores():
    """Two tracks with the same detections' positions: the one whose scores give l < 0 reaches
    the kinematic threshold but not the evidence threshold; the other is confirmed. Without a
    score model the threshold is refused."""
    from tracker import AssociationParams, Detection, Tracker
    from tracker.lifecycle.score import ScoreLogic

    params = AssociationParams(p_d=0.9, beta_fd=1e-4, beta_nt=1e-6)
    logic = ScoreLogic.from_params(
        params, confirm_threshold=-10.0, delete_drop=50.0, confirm_evidence=1.5
    )
    t = Tracker(
        strategy="gnn-assoll", params=params, lifecycle=logic, score_model=LogisticScore(1.0, -2.0)
    )
    R = 0.01 * np.eye(2)
    for k in range(3):  # l = +1 per scan for the car at x 0, -1 for the object at x 50
        tracks = t.step(
            float(k),
            [Detection.make([0.0, 0.0], R, score=3.0), Detection.make([50.0, 0.0], R, score=1.0)],
        )
        car, other = sorted(tracks, key=lambda tr: tr.position[0])
        assert car.score >= -10.0 and other.score >= -10.0  # both above the kinematic threshold
        assert car.evidence == pytest.approx(k + 1.0) and other.evidence == pytest.approx(-k - 1.0)
        assert car.status.name == ("CONFIRMED" if k + 1.0 >= 1.5 else "TENTATIVE")
        assert other.status.name == "TENTATIVE"
    with pytest.raises(InputError) as err:
        Tracker(strategy="gnn-assoll", params=params, lifecycle=logic)
    assert err.value.where == "lifecycle.confirm_evidence"
    with pytest.raises(InputError) as err:
        ScoreLogic.from_params(params, confirm_evidence=float("nan"))
    assert err.value.where == "confirm_evidence"
