"""Track lifecycle: history and score logics, covariance limit, one- and two-point initiation.

Every expected number comes from an independent reference: binomial / negative-binomial
formulas, brute-force enumeration of hit/miss sequences, scipy.stats densities, Wald's formulas,
closed-form covariance growth of the constant-velocity model, hand-written differencing.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.stats import multivariate_normal

from tracker import (
    H1,
    H11,
    AssociationParams,
    ConstantVelocity,
    Detection,
    InputError,
    RangeBearing,
    ScenarioError,
    Tracker,
    TrackStatus,
)
from tracker.config.lifecycle import parse_initiation, parse_lifecycle
from tracker.lifecycle import (
    CovarianceLimit,
    HistoryLogic,
    OnePointInitiation,
    ScoreLogic,
    TwoPointInitiation,
    hit_increment,
    initial_score,
    largest_position_variance,
    miss_increment,
    position_estimate,
    wald_thresholds,
)
from tracker.nodes import Node
from tracker.scan import make_scan
from tracker.trackset import TrackSet
from tracker.yamlio import load_yaml_text

TENTATIVE, CONFIRMED, DELETED = TrackStatus.TENTATIVE, TrackStatus.CONFIRMED, TrackStatus.DELETED


# -- helpers ---------------------------------------------------------------------------------
def born(n: int) -> TrackSet:
    """n tracks just born from a detection (age 1, one hit), as core.Tracker makes them."""
    return TrackSet.new(
        np.arange(n), np.zeros((n, 4)), np.zeros((n, 4, 4)), 0.0, np.zeros(n, np.intp)
    )


def confirmed_veterans(n: int) -> TrackSet:
    """n confirmed tracks whose last 64 scans were all hits."""
    ts = born(n)
    ts.status[:] = CONFIRMED
    ts.age[:] = 64
    ts.hits[:] = 64
    ts.history[:] = np.uint64(0xFFFFFFFFFFFFFFFF)
    return ts


def drive(logic, ts: TrackSet, hits: np.ndarray, loglik: np.ndarray | None = None) -> np.ndarray:
    """Run the logic alone over scans of hits (T, n); statuses after every scan (T + 1, n).

    Row 0 is the status after the lifecycle of the birth scan (as core.Tracker calls it).
    """
    n = len(ts)
    nan = np.full(n, np.nan)
    out = [None] * (len(hits) + 1)
    logic.update(ts, nan)
    out[0] = ts.status.copy()
    for k, h in enumerate(hits):
        ts.record_scan(h)
        ll = np.where(h, 0.0 if loglik is None else loglik[k], np.nan)
        logic.update(ts, ll)
        out[k + 1] = ts.status.copy()
    return np.array(out)


def first_scan(statuses: np.ndarray, value: int) -> np.ndarray:
    """1-based scan number (birth scan = 1) at which each track first has ``value``; 0 = never."""
    hit = statuses == value
    return np.where(hit.any(axis=0), hit.argmax(axis=0) + 1, 0)


def within(measured: float, p: float, n: int, sigmas: float = 4.0) -> None:
    se = math.sqrt(p * (1.0 - p) / n)
    assert abs(measured - p) <= sigmas * se + 1e-12, (measured, p, se)


def node_of(text: str, *path: str) -> Node:
    data, marks = load_yaml_text(text, "s.yaml")
    node = Node(data, (), marks, "s.yaml")
    for key in path:
        node = node.child(key)
    return node


# -- history logic: M of N confirmation ---------------------------------------------------------
@pytest.mark.parametrize(("m", "n", "p_d"), [(2, 3, 0.9), (2, 3, 0.6), (3, 5, 0.6), (4, 6, 0.7)])
def test_m_of_n_confirmation_probability_monte_carlo(m: int, n: int, p_d: float) -> None:
    """P(confirmed) and the distribution of the confirmation scan equal the binomial formulas.

    Definition (window rule): the birth scan is scan 1 and is a hit; a track is confirmed at
    scan k <= N when its (M-1)-th hit after birth comes at scan k. Hence (negative binomial over
    the N - 1 scans after birth)

        P(confirmed at scan k) = C(k-2, M-2) p^(M-1) (1-p)^(k-M),   k = M..N
        P(confirmed)           = P(Bin(N-1, p) >= M-1) = sum_j C(N-1, j) p^j (1-p)^(N-1-j), j>=M-1

    (2 of 3 at P_D = 0.9: 1 - 0.1^2 = 0.99. The often quoted 0.972 = P(Bin(3, 0.9) >= 2) is the
    same rule when the first of the three scans is also a random Bernoulli(P_D) trial.)
    """
    tracks = 200_000
    rng = np.random.default_rng(2024)
    hits = rng.random((n + 3, tracks)) < p_d
    st = drive(HistoryLogic(m, n), born(tracks), hits)
    t_conf = first_scan(st, CONFIRMED)
    q = 1.0 - p_d
    p_conf = sum(math.comb(n - 1, j) * p_d**j * q ** (n - 1 - j) for j in range(m - 1, n))
    within(float(np.mean(t_conf > 0)), p_conf, tracks)
    for k in range(m, n + 1):
        p_k = math.comb(k - 2, m - 2) * p_d ** (m - 1) * q ** (k - m)
        within(float(np.mean(t_conf == k)), p_k, tracks)
    # never confirmed after scan N; every unconfirmed track deleted by scan N
    assert t_conf.max() <= n
    t_del = first_scan(st, DELETED)
    assert np.all((t_conf > 0) | ((t_del > 0) & (t_del <= n)))


def test_two_of_three_with_random_first_scan_is_0972() -> None:
    """The textbook figure: a target seen in scans 0, 1, 2 with Bernoulli(0.9) each; is a
    track confirmed by the end of scan 2? P(Bin(3, p) >= 2) = 3 p^2 (1 - p) + p^3 = 0.972.

    The track starts at the target's first detection: scan 0 hit -> born at scan 0, sees scans
    1, 2; scan 0 missed and scan 1 hit -> born at scan 1, sees scan 2; else at most one hit.
    """
    p, tracks = 0.9, 200_000
    rng = np.random.default_rng(7)
    s = rng.random((3, tracks)) < p
    # scan 0 hit: a track is born at scan 0 and sees scans 1, 2
    a = np.flatnonzero(s[0])
    st_a = drive(HistoryLogic(2, 3), born(a.size), s[1:, a])
    conf_a = first_scan(st_a, CONFIRMED) > 0
    # scan 0 missed, scan 1 hit: born at scan 1, sees scan 2 (its third scan is outside)
    b = np.flatnonzero(~s[0] & s[1])
    st_b = drive(HistoryLogic(2, 3), born(b.size), s[2:, b])
    conf_b = first_scan(st_b, CONFIRMED) > 0
    measured = (conf_a.sum() + conf_b.sum()) / tracks
    within(float(measured), 3 * p * p * (1 - p) + p**3, tracks)


def enumerate_probability(length: int, p: float, event) -> float:
    """Probability of ``event(seq)`` over all hit/miss sequences of ``length`` (brute force)."""
    total = 0.0
    for seq in itertools.product((True, False), repeat=length):
        if event(seq):
            k = sum(seq)
            total += p**k * (1 - p) ** (length - k)
    return total


def test_sliding_confirmation_with_consecutive_miss_tentative_deletion() -> None:
    """tentative_misses = k: confirmed at any age on M of the last N, deleted on k misses."""
    m, n, k_miss, p, scans = 3, 5, 3, 0.5, 12
    rng = np.random.default_rng(11)
    tracks = 200_000
    hits = rng.random((scans, tracks)) < p
    st = drive(HistoryLogic(m, n, tentative_misses=k_miss), born(tracks), hits)

    def confirmed_by_end(seq: tuple[bool, ...]) -> bool:
        hist = [True]  # birth
        run = 0
        for h in seq:
            hist.append(h)
            run = 0 if h else run + 1
            if sum(hist[-n:]) >= m:
                return True
            if run >= k_miss:
                return False
        return False

    expected = enumerate_probability(scans, p, confirmed_by_end)
    within(float(np.mean(first_scan(st, CONFIRMED) > 0)), expected, tracks)


# -- history logic: K of L deletion ---------------------------------------------------------
@pytest.mark.parametrize(("k", "l_win", "p_d"), [(5, 5, 0.5), (3, 5, 0.7), (2, 4, 0.8)])
def test_k_of_l_deletion_probability_monte_carlo(k: int, l_win: int, p_d: float) -> None:
    """P(a confirmed track is deleted within T scans) equals the enumeration over sequences."""
    scans, tracks = 12, 200_000
    rng = np.random.default_rng(5)
    hits = rng.random((scans, tracks)) < p_d
    logic = HistoryLogic(2, 3, delete_misses=k, delete_window=l_win)
    ts = confirmed_veterans(tracks)
    st = drive(logic, ts, hits)

    def deleted(seq: tuple[bool, ...]) -> bool:
        hist = [True] * 64
        for h in seq:
            hist.append(h)
            if hist[-l_win:].count(False) >= k:
                return True
        return False

    within(float(np.mean(st[-1] == DELETED)), enumerate_probability(scans, p_d, deleted), tracks)


def test_default_history_logic_deletes_on_five_consecutive_misses() -> None:
    H, M = True, False
    seq = [M, M, M, M, H, M, M, M, M, M]
    st = drive(HistoryLogic(), confirmed_veterans(1), np.array(seq)[:, None])
    assert first_scan(st, DELETED)[0] == 11  # birth row + 10 scans; the 10th scan is the 5th miss
    st = drive(
        HistoryLogic(delete_misses=3, delete_window=5),
        confirmed_veterans(1),
        np.array([M, H, M, H, M])[:, None],
    )
    assert first_scan(st, DELETED)[0] == 6  # 3 misses among the last 5 at the 5th scan


def test_young_confirmed_track_counts_only_scans_since_birth() -> None:
    """2 misses of the last 5: a track confirmed at birth (1 of 1) with scans H, M, H has one
    miss in its 4 scans, not 5 - 3 = 2 (scans before birth are not misses)."""
    H, M = True, False
    logic = HistoryLogic(1, 1, delete_misses=2, delete_window=5)
    st = drive(logic, born(1), np.array([H, M, H, M])[:, None])
    assert st[:, 0].tolist() == [CONFIRMED, CONFIRMED, CONFIRMED, CONFIRMED, DELETED]


def test_history_parameter_errors_name_the_key() -> None:
    """Library errors name the library's arguments (a scenario names its own keys)."""
    with pytest.raises(InputError, match="^confirm_m: "):
        HistoryLogic(3, 2)
    with pytest.raises(InputError, match="^delete_misses: "):
        HistoryLogic(delete_misses=4, delete_window=3)
    with pytest.raises(InputError, match="^tentative_misses: "):
        HistoryLogic(tentative_misses=0)


# -- score logic ----------------------------------------------------------------------------
def test_score_increments_equal_hand_computed_values() -> None:
    p_d, beta_fd, beta_nt = 0.85, 2.5e-5, 1.35e-8
    z, z_pred = np.array([103.0, -48.0]), np.array([100.0, -50.0])
    S = np.array([[60.0, 12.0], [12.0, 45.0]])
    ll = multivariate_normal(z_pred, S).logpdf(z)
    pdf = multivariate_normal(z_pred, S).pdf(z)
    assert hit_increment(ll, p_d, beta_fd) == pytest.approx(math.log(p_d * pdf / beta_fd), 1e-12)
    assert miss_increment(p_d) == pytest.approx(math.log(0.15), 1e-12)
    assert initial_score(beta_nt, beta_fd) == pytest.approx(math.log(1.35e-8 / 2.5e-5), 1e-12)
    # vectorised, and the impossible events are -inf
    np.testing.assert_allclose(
        hit_increment(np.array([ll, ll - 1.0]), p_d, beta_fd),
        [math.log(p_d * pdf / beta_fd), math.log(p_d * pdf / beta_fd) - 1.0],
        rtol=1e-12,
    )
    assert miss_increment(1.0) == -math.inf
    assert initial_score(0.0, beta_fd) == -math.inf


def test_score_logic_through_the_tracker_equals_closed_form() -> None:
    """Birth, a hit and a miss; S from the closed-form one-point prior and CV prediction."""
    p_d, beta_fd, beta_nt, q, sp, sv, dt = 0.9, 1e-4, 1e-5, 0.5, 1000.0, 10.0, 2.0
    params = AssociationParams(p_d=p_d, beta_fd=beta_fd, beta_nt=beta_nt)
    logic = ScoreLogic.from_params(params, confirm_threshold=100.0, delete_drop=100.0)
    tr = Tracker(
        motion=ConstantVelocity(q=q),
        params=params,
        lifecycle=logic,
        initiation=OnePointInitiation(sp, sv),
    )
    z0, R0 = np.array([10.0, 20.0]), np.diag([25.0, 16.0])
    z1, R1 = np.array([24.0, 9.0]), np.diag([30.0, 20.0])
    (t0,) = tr.step(0.0, [Detection.make(z0, R0)])
    s0 = math.log(beta_nt / beta_fd)
    assert t0.score == pytest.approx(s0, abs=1e-12)
    # one-point posterior per axis: var sp^2 r / (sp^2 + r) at z0, velocity 0 with var sv^2
    p0 = sp**2 * np.diag(R0) / (sp**2 + np.diag(R0))
    S = np.diag(p0 + sv**2 * dt**2 + q * dt**3 / 3.0 + np.diag(R1))
    (t1,) = tr.step(dt, [Detection.make(z1, R1)])
    s1 = s0 + math.log(p_d * multivariate_normal(z0, S).pdf(z1) / beta_fd)
    assert t1.score == pytest.approx(s1, rel=1e-10)
    (t2,) = tr.step(2 * dt, [])
    assert t2.score == pytest.approx(s1 + math.log(1 - p_d), rel=1e-10)


def test_score_logic_confirms_and_deletes_at_the_hand_computed_scans() -> None:
    p_d, beta_fd, beta_nt = 0.9, 1e-3, 1e-4
    s0 = math.log(0.1)
    inc = math.log(0.9 * math.exp(-4.0) / 1e-3)  # a hit with ln N = -4: +2.802
    miss = math.log(0.1)
    logic = ScoreLogic(p_d, beta_fd, beta_nt, confirm_threshold=5.0, delete_drop=4.0)
    ts = born(1)
    H, M = True, False
    seq = [H, H, H, M, H, M, M]
    st = drive(logic, ts, np.array(seq)[:, None], loglik=np.full((len(seq), 1), -4.0))
    scores = np.cumsum([s0] + [inc if h else miss for h in seq])
    # s: -2.303, 0.499, 3.302, 6.104 (confirm), 3.801, 6.604 (max), 4.301, 1.998 (drop 4.6 > 4)
    assert first_scan(st, CONFIRMED)[0] == 1 + int(np.argmax(scores >= 5.0))
    drop = np.maximum.accumulate(scores) - scores
    assert first_scan(st, DELETED)[0] == 1 + int(np.argmax(drop > 4.0)) == 8
    assert ts.score[0] == pytest.approx(scores[-1], rel=1e-12)
    assert ts.max_score[0] == pytest.approx(scores.max(), rel=1e-12)


def test_score_logic_uses_the_scan_params_when_given() -> None:
    """A tracker whose sensors differ passes the scan's P_D, beta_FD, beta_NT."""
    logic = ScoreLogic(0.9, 1e-3, 1e-3, confirm_threshold=50.0, delete_drop=50.0)
    scan_params = AssociationParams(p_d=0.5, beta_fd=1e-2, beta_nt=1e-3)
    ts = born(2)
    logic.update(ts, np.full(2, np.nan), scan_params)
    np.testing.assert_allclose(ts.score, math.log(1e-3 / 1e-2))
    ts.record_scan(np.array([True, False]))
    logic.update(ts, np.array([-3.0, np.nan]), scan_params)
    np.testing.assert_allclose(
        ts.score, math.log(0.1) + np.array([math.log(0.5 * math.exp(-3.0) / 1e-2), math.log(0.5)])
    )
    wrapped = CovarianceLimit(logic, 1e9)
    wrapped.update(ts, np.array([np.nan, np.nan]), scan_params)
    np.testing.assert_allclose(ts.score[1], math.log(0.1) + 2 * math.log(0.5))


def test_score_logic_with_p_d_one_deletes_on_a_miss() -> None:
    logic = ScoreLogic(1.0, 1e-3, 1e-3, confirm_threshold=50.0, delete_drop=1e6)
    st = drive(logic, born(2), np.array([[True, False]]), loglik=np.zeros((1, 2)))
    assert st[-1].tolist() == [TENTATIVE, DELETED]


def test_wald_thresholds() -> None:
    for alpha, beta in [(1e-3, 0.05), (1e-6, 1e-3), (0.2, 0.3)]:
        t_c, t_d = wald_thresholds(alpha, beta)
        assert t_c == pytest.approx(math.log((1 - beta) / alpha), rel=1e-15)
        assert t_d == pytest.approx(math.log(beta / (1 - alpha)), rel=1e-15)
        logic = ScoreLogic.from_params(AssociationParams(), alpha=alpha, beta=beta)
        assert logic.confirm_threshold == pytest.approx(math.log((1 - beta) / alpha), rel=1e-15)
        assert logic.delete_drop == pytest.approx(math.log((1 - alpha) / beta), rel=1e-15)
    params = AssociationParams(p_d=0.8, beta_fd=2e-5, beta_nt=3e-7)
    direct = ScoreLogic.from_params(params, confirm_threshold=12.5, delete_drop=6.0, alpha=0.01)
    assert (direct.confirm_threshold, direct.delete_drop) == (12.5, 6.0)
    assert (direct.p_d, direct.beta_fd, direct.beta_nt) == (0.8, 2e-5, 3e-7)
    with pytest.raises(InputError, match="^alpha: "):
        wald_thresholds(0.6, 0.5)
    with pytest.raises(InputError, match="^beta: "):
        wald_thresholds(0.1, 0.0)
    with pytest.raises(InputError, match="^beta_fd: "):
        ScoreLogic.from_params(AssociationParams(beta_fd=0.0))


# -- ids over a long run ------------------------------------------------------------------------
@pytest.mark.parametrize("which", ["history", "score"])
@pytest.mark.slow
def test_ids_unique_and_never_reused_over_a_long_run(which: str) -> None:
    scans = 10_000 if which == "history" else 3_000
    rng = np.random.default_rng(99)
    params = AssociationParams(p_d=0.9, beta_fd=4e-6, beta_nt=1e-7)
    logic = (
        HistoryLogic()
        if which == "history"
        else ScoreLogic.from_params(params, alpha=1e-3, beta=0.05)
    )
    tr = Tracker(motion=ConstantVelocity(q=0.1), params=params, lifecycle=logic)
    R = 25.0 * np.eye(2)
    # two targets that appear and disappear, plus clutter over 500 m x 500 m
    targets = np.array([[100.0, 100.0], [-150.0, 50.0]])
    issued, alive, dead = -1, set(), set()
    status: dict[int, int] = {}
    confirmations = 0
    for k in range(scans):
        on = (k // 200) % 2 == 0
        dets = [Detection(z, R) for z in rng.uniform(-250, 250, (rng.poisson(2), 2))]
        if on:
            dets += [Detection(t + rng.normal(0, 5, 2), R) for t in targets if rng.random() < 0.9]
        tracks = tr.step(float(k), dets)
        ids = [t.id for t in tracks]
        assert len(ids) == len(set(ids))
        for t in tracks:
            if t.id not in alive:
                assert t.id > issued  # a new track takes a fresh id
                assert t.id not in dead
                issued = t.id
            assert t.status >= status.get(t.id, TENTATIVE)  # never back to tentative
            confirmations += t.status == CONFIRMED and status.get(t.id) == TENTATIVE
            status[t.id] = t.status
        dead |= set(tr.deleted_ids)
        assert not dead & set(ids)
        alive = set(ids)
    assert issued > 100 and len(dead) > 100 and confirmations > 10


# -- covariance limit ------------------------------------------------------------------------
def test_covariance_limit_deletes_a_coasting_track_at_the_predicted_scan() -> None:
    """Coasting from a one-point start: P_xx(T) = p0 + sv^2 T^2 + q T^3 / 3, p0 = sp^2 r/(sp^2+r)
    (continuous white-noise acceleration, no position-velocity correlation at birth; the same
    for y, no x-y correlation, so the largest eigenvalue is max(P_xx, P_yy))."""
    q, sp, sv, dt, limit = 0.8, 1000.0, 6.0, 1.5, 5000.0
    R = np.diag([25.0, 9.0])
    logic = CovarianceLimit(HistoryLogic(1, 1, delete_misses=64), max_position_variance=limit)
    tr = Tracker(
        motion=ConstantVelocity(q=q), lifecycle=logic, initiation=OnePointInitiation(sp, sv)
    )
    tr.step(0.0, [Detection.make([0.0, 0.0], R)])
    p0 = sp**2 * np.diag(R) / (sp**2 + np.diag(R))

    def var(k: int) -> float:
        T = k * dt
        return float(np.max(p0 + sv**2 * T**2 + q * T**3 / 3.0))

    k_expected = next(k for k in range(1, 1000) if var(k) > limit)
    assert var(k_expected - 1) < 0.98 * limit < limit < var(k_expected)  # not a near tie
    for k in range(1, k_expected):
        (t,) = tr.step(k * dt, [])
        assert largest_position_variance(t.covariance[None])[0] == pytest.approx(var(k), rel=1e-9)
    assert tr.step(k_expected * dt, []) == []
    assert len(tr.deleted_ids) == 1


def test_largest_position_variance_is_the_eigenvalue_and_wraps_the_score_logic() -> None:
    rng = np.random.default_rng(3)
    A = rng.normal(size=(50, 4, 4))
    P = A @ A.transpose(0, 2, 1)
    np.testing.assert_allclose(
        largest_position_variance(P), np.linalg.eigvalsh(P[:, :2, :2])[:, -1], rtol=1e-12
    )
    ts = born(3)
    ts.P[:] = np.diag([10.0, 10.0, 1.0, 1.0])
    ts.P[1, :2, :2] = [[60.0, 50.0], [50.0, 60.0]]  # eigenvalues 10, 110: trace 120
    logic = CovarianceLimit(ScoreLogic(0.9, 1e-3, 1e-3, 50.0, 10.0), max_position_variance=100.0)
    logic.update(ts, np.full(3, np.nan))
    assert ts.status.tolist() == [TENTATIVE, DELETED, TENTATIVE]
    with pytest.raises(InputError, match="max_position_variance"):
        CovarianceLimit(HistoryLogic(), 0.0)


# -- one-point initiation ------------------------------------------------------------------
def test_one_point_initiation_h11_and_range_bearing() -> None:
    sp, sv = 500.0, 8.0
    init = OnePointInitiation(sp, sv)
    rb = RangeBearing(position=(100.0, -50.0))
    r, b = 2000.0, 0.7
    R_rb = np.diag([100.0, 1e-4])
    scan = make_scan(
        0.0,
        [
            Detection.make([50.0], [[4.0]], model=H11),
            Detection.make([r, b], R_rb, model=rb),
            Detection.make([3.0, 4.0], np.eye(2), model=H1),
        ],
    )
    x, P, _ = init.initiate(scan, np.array([0, 1]))
    # H11: x measured (information 1/sp^2 + 1/4), y and velocity left at the prior
    np.testing.assert_allclose(x[0], [50.0, 0.0, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(P[0], np.diag([1 / (1 / sp**2 + 1 / 4.0), sp**2, sv**2, sv**2]))
    # range-bearing: mean at the polar-to-Cartesian point; covariance (P0^-1 + H^T R^-1 H)^-1
    # with H the range-bearing Jacobian there (written out by hand)
    c, s = math.cos(b), math.sin(b)
    np.testing.assert_allclose(x[1, :2], [100.0 + r * c, -50.0 + r * s], rtol=1e-12)
    Hp = np.array([[c, s], [-s / r, c / r]])
    info = np.diag([1 / sp**2, 1 / sp**2]) + Hp.T @ np.linalg.inv(R_rb) @ Hp
    np.testing.assert_allclose(P[1, :2, :2], np.linalg.inv(info), rtol=1e-9)
    np.testing.assert_allclose(P[1, 2:, 2:], sv**2 * np.eye(2))
    np.testing.assert_allclose(P[1, :2, 2:], 0.0, atol=1e-12)


# -- two-point initiation ------------------------------------------------------------------
def test_two_point_state_equals_the_difference_formula() -> None:
    init = TwoPointInitiation(max_speed=20.0)
    Ri = np.array([[25.0, 5.0], [5.0, 16.0]])
    Rj = np.array([[36.0, -4.0], [-4.0, 9.0]])
    zi, zj, dt = np.array([100.0, 200.0]), np.array([110.0, 195.0]), 2.0
    x, P, started = init.initiate(make_scan(3.0, [Detection.make(zi, Ri)]), np.array([0]))
    assert started.tolist() == [False] and np.isnan(x).all() and init.pending == 1
    x, P, started = init.initiate(make_scan(3.0 + dt, [Detection.make(zj, Rj)]), np.array([0]))
    assert started.tolist() == [True]
    np.testing.assert_allclose(x[0], [110.0, 195.0, 5.0, -2.5], rtol=1e-12)
    expected = np.block([[Rj, Rj / dt], [Rj / dt, (Ri + Rj) / dt**2]])
    np.testing.assert_allclose(P[0], expected, rtol=1e-12)
    assert init.pending == 0


def test_two_point_semantics_gate_one_to_one_memory_and_fallback() -> None:
    R = 4.0 * np.eye(2)
    init = TwoPointInitiation(max_speed=10.0, position_std=300.0, velocity_std=5.0)

    def call(t: float, zs, models=None):
        dets = [
            Detection.make(
                z,
                R if (models is None or models[i] is H1) else [[4.0]],
                model=H1 if models is None else models[i],
            )
            for i, z in enumerate(zs)
        ]
        return init.initiate(make_scan(t, dets), np.arange(len(dets)))

    # t = 0: nothing to pair with
    _, _, s = call(0.0, [[0.0, 0.0], [100.0, 0.0]])
    assert s.tolist() == [False, False]
    # t = 1: [5, 0] pairs with [0, 0] (5 m/s); [100, 30] is too far (30 m/s > 10); one previous
    # detection ([100, 0]) left unpaired -> forgotten at the next time
    x, _, s = call(1.0, [[5.0, 0.0], [100.0, 30.0]])
    assert s.tolist() == [True, False]
    np.testing.assert_allclose(x[0, 2:], [5.0, 0.0])
    # a second sensor at the same time pairs with what is left of t = 0, not with t = 1
    x, _, s = call(1.0, [[108.0, 0.0], [100.0, 31.0]])
    assert s.tolist() == [True, False]
    np.testing.assert_allclose(x[0, 2:], [8.0, 0.0])
    # t = 3: [100, 30] and [100, 31] of t = 1 are 2 s old; two new detections compete:
    # one-to-one, least total distance
    x, _, s = call(3.0, [[100.0, 45.0], [100.0, 46.0], [200.0, 0.0]])
    assert s.tolist() == [True, True, False]
    np.testing.assert_allclose(x[:2, 3], [(45.0 - 30.0) / 2, (46.0 - 31.0) / 2])
    # t = 4: nothing of t = 1 remains; [200, 0] of t = 3 pairs
    x, _, s = call(4.0, [[100.0, 31.0], [204.0, 3.0]])
    assert s.tolist() == [False, True]
    # a 1-D detection does not give a position: started now by one-point initiation
    x, P, s = call(5.0, [[7.0]], models=[H11])
    assert s.tolist() == [True]
    np.testing.assert_allclose(P[0], np.diag([1 / (1 / 300.0**2 + 1 / 4.0), 300.0**2, 25, 25]))
    # an earlier time forgets everything
    call(0.5, [])
    assert init.pending == 0


def test_position_estimate_range_bearing_is_the_converted_measurement() -> None:
    rb = RangeBearing(position=(10.0, 20.0))
    r, b = 1500.0, -2.0
    R = np.diag([64.0, 4e-6])
    p, C, ok = position_estimate(rb, np.array([[r, b]]), R[None])
    assert ok.tolist() == [True]
    c, s = math.cos(b), math.sin(b)
    np.testing.assert_allclose(p[0], [10.0 + r * c, 20.0 + r * s], rtol=1e-12)
    A = np.array([[c, -r * s], [s, r * c]])  # d(x, y) / d(r, b)
    np.testing.assert_allclose(C[0], A @ R @ A.T, rtol=1e-9)
    _, _, ok = position_estimate(H11, np.array([[1.0]]), np.array([[[1.0]]]))
    assert ok.tolist() == [False]


# -- configuration -------------------------------------------------------------------------
def test_parse_lifecycle_history_and_score() -> None:
    logic = parse_lifecycle(node_of("{}"))
    assert logic == HistoryLogic(2, 3, 5, 5, None)
    text = """
tracker:
  lifecycle:
    confirm: [3, 5]
    delete: [4, 6]
    tentative_delete: 2
    max_position_variance: 2500
"""
    logic = parse_lifecycle(node_of(text, "tracker", "lifecycle"))
    assert logic == CovarianceLimit(HistoryLogic(3, 5, 4, 6, 2), 2500.0)
    assert parse_lifecycle(node_of("delete_misses: 3")) == HistoryLogic(2, 3, 3, 3)
    params = AssociationParams(p_d=0.8, beta_fd=1e-5, beta_nt=1e-7)
    logic = parse_lifecycle(node_of("{logic: score, alpha: 0.001, beta: 0.01}"), params)
    assert logic == ScoreLogic(0.8, 1e-5, 1e-7, math.log(0.99 / 0.001), math.log(0.999 / 0.01))
    logic = parse_lifecycle(node_of("{logic: score, confirm_threshold: 9, delete_drop: 3}"), params)
    assert (logic.confirm_threshold, logic.delete_drop) == (9.0, 3.0)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            "tracker:\n  lifecycle:\n    confrim: [2, 3]\n",
            "s.yaml:3: tracker.lifecycle.confrim: unknown key 'confrim'; did you mean 'confirm'",
        ),
        ("tracker:\n  lifecycle:\n    confirm: [3, 2]\n", "s.yaml:3: tracker.lifecycle.confirm"),
        (
            "tracker:\n  lifecycle:\n    tentative_delete: never\n",
            "tracker.lifecycle.tentative_delete: unknown value 'never'",
        ),
        (
            "tracker:\n  lifecycle:\n    logic: score\n    alpha: 0.6\n    beta: 0.5\n",
            "s.yaml:4: tracker.lifecycle.alpha: needs alpha + beta < 1",
        ),
        (
            "tracker:\n  lifecycle:\n    logic: score\n    delete_drop: -1\n",
            "tracker.lifecycle.delete_drop: must be > 0",
        ),
        (
            "tracker:\n  lifecycle:\n    logic: score\n    confirm: [2, 3]\n",
            "unknown key 'confirm'",
        ),
    ],
)
def test_parse_lifecycle_errors_name_file_line_and_key(text: str, message: str) -> None:
    with pytest.raises(ScenarioError) as exc:
        parse_lifecycle(node_of(text, "tracker", "lifecycle"), AssociationParams())
    assert message in str(exc.value)


def test_parse_initiation() -> None:
    assert parse_initiation(node_of("{}")) == OnePointInitiation()
    assert parse_initiation(node_of("{position_std: 200, velocity_std: 5}")) == OnePointInitiation(
        200.0, 5.0
    )
    tp = parse_initiation(node_of("{method: two-point, max_speed: 40, position_std: 300}"))
    assert isinstance(tp, TwoPointInitiation)
    assert (tp.max_speed, tp.position_std, tp.velocity_std) == (40.0, 300.0, 10.0)
    with pytest.raises(ScenarioError, match="did you mean 'two-point'"):
        parse_initiation(node_of("method: two_point"))
    with pytest.raises(ScenarioError, match="max_speed"):
        parse_initiation(node_of("{method: one-point, max_speed: 3}"))
    with pytest.raises(ScenarioError, match="s.yaml:1: max_speed: must be > 0"):
        parse_initiation(node_of("{method: two-point, max_speed: 0}"))
