"""IMM tracks inside the Tracker and every strategy (docs/imm.md, "Inside the tracker";
docs/strategies.md, "IMM tracks"): one track against tracker.filters.imm driven by hand and
filterpy's IMMEstimator, one model against the single-model tracker (bit for bit, every
strategy), the costs and score increments against scipy.stats densities, the mht's hypotheses
with their own mode probabilities, jpda's IMM-PDA update against a brute-force mixture, the
gate, and the scenario file's errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from filterpy.kalman import IMMEstimator
from filterpy.kalman import KalmanFilter as FilterpyKF
from scipy.stats import multivariate_normal

from tracker import AssociationParams, Tracker
from tracker.association.assoll import assoll_entries, pair_costs
from tracker.errors import InputError, ScenarioError
from tracker.filters import imm
from tracker.filters.gaussian import ExtendedKalmanFilter
from tracker.filters.imm import ImmModels
from tracker.filters.measurement import H1
from tracker.filters.motion import ConstantVelocity, CoordinatedTurn
from tracker.lifecycle.score import ScoreLogic
from tracker.runner import run_scenario
from tracker.simulation.scenario import scenario_from_text
from tracker.types import Detection

R_MEAS = np.diag([25.0, 25.0])
DT = 1.0
STRATEGIES = ("gnn-maha", "gnn-assoll", "mht", "jpda")


def _cv_ct() -> ImmModels:
    return ImmModels(
        [ConstantVelocity(q=0.5), CoordinatedTurn(q=0.5, q_omega=1e-3)],
        transition=[[0.9, 0.1], [0.2, 0.8]],
        initial=[0.7, 0.3],
        fill={"omega": (0.0, 0.01)},
    )


def _turning_target(rng: np.random.Generator, n: int) -> np.ndarray:
    """Detections of a target at 15 m/s that goes straight, turns at 0.1 rad/s, goes straight."""
    x, y, heading, speed = 0.0, 0.0, 0.3, 15.0
    out = []
    for k in range(n):
        omega = 0.1 if (n // 3) <= k < (2 * n // 3) else 0.0
        heading += omega * DT
        x, y = x + speed * DT * math.cos(heading), y + speed * DT * math.sin(heading)
        out.append(np.array([x, y]) + rng.normal(0.0, 5.0, 2))
    return np.array(out)


def _start(ms: ImmModels) -> tuple[np.ndarray, np.ndarray]:
    d = ms.common.dim
    x0 = np.zeros(d)
    x0[ms.common.index("vx")], x0[ms.common.index("vy")] = 14.0, 4.0
    P0 = np.diag([25.0, 25.0, 4.0, 4.0, 0.01][:d])
    return x0, P0


# ---------------------------------------------------------------------------------------------
# One track


def test_one_imm_track_equals_the_filter_driven_by_hand(rng):
    """A confirmed IMM track fed one detection a scan for 150 scans: the Tracker's track (its
    combined state, covariance, mode probabilities) equals tracker.filters.imm's predict,
    project, pair_likelihoods, update and combine driven by hand, to rounding."""
    ms = _cv_ct()
    filt = ExtendedKalmanFilter()
    x0, P0 = _start(ms)
    tr = Tracker(
        motion=ms, strategy="gnn-assoll", params=AssociationParams(0.99, 1e-12, 1e-12, 0.99999)
    )
    tr.start_confirmed(0.0, x0[None], P0[None])
    ref = imm.start_tracks(ms, x0[None], P0[None])
    meas = H1.for_state(ms.common)
    turned = False
    for k, z in enumerate(_turning_target(rng, 150)):
        t = (k + 1) * DT
        (track,) = tr.step(t, [Detection.make(z, R_MEAS)])
        ref = imm.predict(ms, filt, ref, DT)
        proj = imm.project(ms, filt, meas, ref)
        lik = imm.pair_likelihoods(proj, [0], z[None], R_MEAS[None])
        ref = imm.update(ms, filt, meas, ref, lik, z[None], R_MEAS[None])
        x, P = imm.combine(ref)
        assert track.detection == 0
        np.testing.assert_allclose(track.state, x[0], rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(track.covariance, P[0], rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(track.mode_probabilities, ref.mu[0], rtol=1e-10, atol=1e-12)
        turned |= bool(track.mode_probabilities[1] > 0.8)
    assert turned  # the turn model took over in the turn: the run tests the modes


def test_one_imm_track_equals_filterpy_imm_estimator(rng):
    """Two constant-velocity models (q = 0.1 and 10) in a Tracker against filterpy's
    IMMEstimator of two KalmanFilters over 200 scans (1e-9)."""
    ms = ImmModels(
        [ConstantVelocity(q=0.1), ConstantVelocity(q=10.0)], transition=[[0.95, 0.05], [0.1, 0.9]]
    )
    x0, P0 = np.array([0.0, 0.0, 14.0, 4.0]), np.diag([25.0, 25.0, 4.0, 4.0])
    refs = []
    for m in ms.motions:
        kf = FilterpyKF(dim_x=4, dim_z=2)
        kf.F, kf.Q, kf.H, kf.R = m.F(DT), m.Q(DT), H1.H, R_MEAS.copy()
        kf.x, kf.P = x0.copy(), P0.copy()
        refs.append(kf)
    fp = IMMEstimator(refs, np.array(ms.initial), np.array(ms.transition_matrix(DT)))
    tr = Tracker(motion=ms, strategy="mht", params=AssociationParams(0.99, 1e-12, 1e-12, 0.99999))
    tr.start_confirmed(0.0, x0[None], P0[None])
    for k, z in enumerate(_turning_target(rng, 200)):
        (track,) = tr.step((k + 1) * DT, [Detection.make(z, R_MEAS)])
        fp.predict()
        fp.update(z)
        np.testing.assert_allclose(track.state, fp.x, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(track.covariance, fp.P, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(track.mode_probabilities, fp.mu, rtol=1e-9, atol=1e-12)
        for j, f in enumerate(refs):
            np.testing.assert_allclose(tr.pool.mode_x[0, j], f.x, rtol=1e-9, atol=1e-9)


# ---------------------------------------------------------------------------------------------
# One model: the single-model tracker exactly


def _crossing_scans(seed: int, n: int = 40) -> list[tuple[float, list[Detection]]]:
    """Four targets whose paths cross in pairs, P_D 0.9, three clutter detections a scan."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        t, z = float(k), []
        for a in range(4):
            if rng.random() < 0.9:
                z.append([10 * t + rng.normal(0, 3), 20 * a + (a % 2 * 2 - 1) * 2 * (t - 20)])
        z += list(rng.uniform(-50, 450, (3, 2)))
        out.append((t, [Detection.make(zz, 9 * np.eye(2)) for zz in z]))
    return out


@pytest.mark.parametrize("strategy", STRATEGIES)
@pytest.mark.parametrize("score", [False, True])
def test_one_model_set_is_the_single_model_tracker_bit_for_bit(strategy, score):
    """r = 1 (the set of one constant-velocity model) against the plain tracker with that
    model: every scan's ids, states, covariances, statuses and scores are the same bits, and
    the mht keeps the same hypotheses."""
    params = AssociationParams(p_d=0.9, beta_fd=1e-4, beta_nt=1e-5)
    runs = []
    for motion in (ConstantVelocity(q=1.0), ImmModels([ConstantVelocity(q=1.0)], sojourn=[10.0])):
        kw = {"lifecycle": ScoreLogic.from_params(params)} if score else {}
        tr = Tracker(motion=motion, strategy=strategy, params=params, **kw)
        rec = []
        for t, dets in _crossing_scans(1):
            out = tr.step(t, dets)
            rec.append((out.ids, out.states, out.covariances, out.statuses, [x.score for x in out]))
        if strategy == "mht":
            rec.append([[h.log_score for h in c.hypotheses] for c in tr.hypotheses.clusters])
        runs.append(rec)
        if isinstance(motion, ImmModels):
            assert np.all(out.mode_probabilities == 1.0)
    for a, b in zip(*runs, strict=True):
        for u, v in zip(a, b, strict=True):
            np.testing.assert_array_equal(np.asarray(u, float), np.asarray(v, float))


# ---------------------------------------------------------------------------------------------
# Costs, score increments


def _two_tracks(ms: ImmModels):
    x0, P0 = _start(ms)
    x1 = x0.copy()
    x1[1] = 30.0
    return np.stack([x0, x1]), np.stack([P0, P0 * 2.0])


def _mixture_neg2(ref, i, z, R):
    """-2 ln sum_j c_j N(z; H x_j, H P_j H^T + R) of track i from scipy.stats densities."""
    H = H1.for_state(_cv_ct().common).H
    total = 0.0
    for j in range(ref.r):
        S = H @ ref.P[i, j] @ H.T + R
        total += ref.mu[i, j] * multivariate_normal(H @ ref.x[i, j], S).pdf(z)
    return -2.0 * math.log(total)


@pytest.mark.parametrize("strategy", ["gnn-assoll", "mht"])
def test_costs_are_minus_two_ln_of_the_mixture(strategy):
    """Every gated pair's entry (gnn-assoll's matrix, the mht's hit cost) equals -2 ln of a
    direct sum of scipy.stats densities - 2 ln P_D (1e-12); the mht's best hypothesis of a
    lone track with one detection scores ln(P_D p(z))."""
    ms = _cv_ct()
    params = AssociationParams(p_d=0.8, beta_fd=1e-6, beta_nt=1e-7, gate_probability=0.9999)
    x, P = _two_tracks(ms)
    tr = Tracker(motion=ms, strategy=strategy, params=params)
    tr.start_confirmed(0.0, x, P)
    ref = imm.predict(ms, ExtendedKalmanFilter(), imm.start_tracks(ms, x, P), DT)
    zs = np.array([[16.0, 6.0], [12.0, 33.0], [20.0, 15.0]])
    tr.step(DT, [Detection.make(z, R_MEAS) for z in zs])
    pairs = tr.last_pairs
    assert pairs is not None and pairs.size >= 4
    costs = pair_costs(pairs, params.p_d)
    hit = assoll_entries(pairs, params).hit
    for k in range(pairs.size):
        i, j = int(pairs.track[k]), int(pairs.det[k])
        want = _mixture_neg2(ref, i, zs[j], R_MEAS) - 2.0 * math.log(params.p_d)
        assert costs[k] == pytest.approx(want, rel=1e-12)
        assert hit[j, i] == pytest.approx(want, rel=1e-12)


def test_mht_hypothesis_score_uses_the_mixture():
    """One confirmed IMM track, one detection: the mht's best hypothesis (the hit) has the log
    score ln P_D + ln sum_j c_j N(z; z_j, S_j) (scipy.stats), and its alternative (missed, the
    detection unexplained) ln(1 - P_D) + ln(beta_FD + beta_NT)."""
    ms = _cv_ct()
    params = AssociationParams(p_d=0.8, beta_fd=1e-6, beta_nt=1e-7, gate_probability=0.9999)
    x, P = _two_tracks(ms)
    tr = Tracker(motion=ms, strategy="mht", params=params)
    tr.start_confirmed(0.0, x[:1], P[:1])
    ref = imm.predict(ms, ExtendedKalmanFilter(), imm.start_tracks(ms, x[:1], P[:1]), DT)
    z = np.array([16.0, 6.0])
    tr.step(DT, [Detection.make(z, R_MEAS)])
    (cluster,) = tr.hypotheses.clusters
    scores = sorted((h.log_score for h in cluster.hypotheses), reverse=True)
    want_hit = math.log(params.p_d) - 0.5 * _mixture_neg2(ref, 0, z, R_MEAS)
    want_miss = math.log(1 - params.p_d) + math.log(params.beta_fd + params.beta_nt)
    assert scores[0] == pytest.approx(want_hit, rel=1e-12)
    assert scores[1] == pytest.approx(want_miss, rel=1e-12)


def test_score_increments_use_the_mixture():
    """The score logic's increment of an IMM track hit by a detection is ln P_D + ln p(z) -
    ln beta_FD, p(z) the mixture (scipy.stats densities, the track's models predicted by
    hand from its state after its birth)."""
    ms = _cv_ct()
    params = AssociationParams(p_d=0.9, beta_fd=1e-5, beta_nt=1e-6, gate_probability=0.9999)
    tr = Tracker(motion=ms, params=params, lifecycle=ScoreLogic.from_params(params))
    tr.step(0.0, [Detection.make([0.0, 0.0], R_MEAS)])
    born = tr.tentative
    s0 = float(born.score[0])
    ref = imm.predict(
        ms, ExtendedKalmanFilter(), imm.ImmTracks(born.mode_x, born.mode_P, born.log_mu), DT
    )
    z = np.array([3.0, -2.0])
    (track,) = tr.step(DT, [Detection.make(z, R_MEAS)])
    want = math.log(0.9) - 0.5 * _mixture_neg2(ref, 0, z, R_MEAS) - math.log(1e-5)
    assert track.score - s0 == pytest.approx(want, rel=1e-12)


# ---------------------------------------------------------------------------------------------
# The mht's hypotheses, jpda's IMM-PDA update, the gate


def test_mht_hypotheses_keep_their_own_mode_probabilities():
    """Two confirmed IMM tracks that cross share two detections: every pool row (a track's
    history under some hypothesis) holds the models and mode probabilities of tracker.filters.imm
    updated by hand with that row's detection (or predicted, missed), and the rows of one track
    (hit by one detection or by the other) differ in their mode probabilities."""
    ms = _cv_ct()
    params = AssociationParams(p_d=0.9, beta_fd=1e-6, beta_nt=1e-7, gate_probability=0.9999)
    x, P = _two_tracks(ms)
    x[1, 1], x[1, 3] = 10.0, -4.0  # the second track crosses the first
    tr = Tracker(motion=ms, strategy="mht", params=params)
    tr.start_confirmed(0.0, x, P)
    filt = ExtendedKalmanFilter()
    pred = imm.predict(ms, filt, imm.start_tracks(ms, x, P), DT)
    zs = np.array([[14.0, 5.0], [15.0, 7.0]])
    tr.step(DT, [Detection.make(z, R_MEAS) for z in zs])
    pool = tr.pool
    meas = H1.for_state(ms.common)
    proj = imm.project(ms, filt, meas, pred)
    for row in range(len(pool)):
        i = int(pool.id[row])
        d = int(pool.detection[row])
        if d < 0:
            np.testing.assert_allclose(pool.log_mu[row], pred.log_mu[i], rtol=1e-12)
            continue
        lik = imm.pair_likelihoods(proj, [i], zs[d][None], R_MEAS[None])
        want = imm.update(ms, filt, meas, pred, lik, zs[d][None], R_MEAS[None])
        np.testing.assert_allclose(pool.log_mu[row], want.log_mu[0], rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(pool.mode_x[row], want.x[0], rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(pool.x[row], imm.combine(want)[0][0], rtol=1e-12, atol=1e-9)
    rows0 = np.flatnonzero(pool.id == 0)
    assert rows0.size >= 2 and np.unique(pool.detection[rows0]).size == rows0.size
    assert np.ptp(np.exp(pool.log_mu[rows0, 0])) > 1e-5


def test_jpda_imm_pda_update_is_the_moment_matched_mixture():
    """One confirmed IMM track and two detections in its gate under jpda: its models are, per
    mode j, the moments of the posterior mixture sum_a beta_a mu_{j|a} N(x_{j,a}, P_{j,a})
    over the miss and each detection, its mode probabilities sum_a beta_a mu_{j|a}, the
    marginals beta_a from the mixture likelihoods (brute force with scipy.stats densities)."""
    ms = _cv_ct()
    params = AssociationParams(p_d=0.8, beta_fd=1e-4, beta_nt=1e-5, gate_probability=0.9999)
    x, P = _two_tracks(ms)
    tr = Tracker(motion=ms, strategy="jpda", params=params)
    tr.start_confirmed(0.0, x[:1], P[:1])
    filt = ExtendedKalmanFilter()
    pred = imm.predict(ms, filt, imm.start_tracks(ms, x[:1], P[:1]), DT)
    zs = np.array([[16.0, 6.0], [10.0, 1.0]])
    tr.step(DT, [Detection.make(z, R_MEAS) for z in zs])
    meas = H1.for_state(ms.common)
    H = meas.H
    lam = params.beta_fd + params.beta_nt
    # the association events: missed, or detection k (the other unexplained)
    w = [(1 - params.p_d) * lam * lam]
    comps = [[(pred.mu[0, j], pred.x[0, j], pred.P[0, j]) for j in range(2)]]
    for z in zs:
        terms, post = [], []
        for j in range(2):
            S = H @ pred.P[0, j] @ H.T + R_MEAS
            terms.append(pred.mu[0, j] * multivariate_normal(H @ pred.x[0, j], S).pdf(z))
            K = pred.P[0, j] @ H.T @ np.linalg.inv(S)
            xj = pred.x[0, j] + K @ (z - H @ pred.x[0, j])
            IKH = np.eye(5) - K @ H
            Pj = IKH @ pred.P[0, j] @ IKH.T + K @ R_MEAS @ K.T
            post.append((xj, Pj))
        w.append(params.p_d * sum(terms) * lam)
        comps.append([(terms[j] / sum(terms), *post[j]) for j in range(2)])
    beta = np.array(w) / sum(w)
    pool = tr.pool
    for j in range(2):
        wj = np.array([beta[a] * comps[a][j][0] for a in range(3)])
        mu_j = wj.sum()
        xm = sum(wj[a] * comps[a][j][1] for a in range(3)) / mu_j
        Pm = (
            sum(
                wj[a] * (comps[a][j][2] + np.outer(comps[a][j][1] - xm, comps[a][j][1] - xm))
                for a in range(3)
            )
            / mu_j
        )
        assert math.exp(pool.log_mu[0, j]) == pytest.approx(mu_j, rel=1e-10)
        np.testing.assert_allclose(pool.mode_x[0, j], xm, rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(pool.mode_P[0, j], Pm, rtol=1e-9, atol=1e-9)


def test_the_gate_is_the_union_of_the_models_and_the_moment_matched_gate():
    """A detection inside the chi-square gate of one model (a mode of probability 0.05) and
    outside the moment-matched gate is gated; one outside every gate is not; an impossible mode
    (c_j = 0) gates nothing."""
    ms = ImmModels(
        [ConstantVelocity(q=0.01), ConstantVelocity(q=400.0)],
        transition=[[1.0, 0.0], [0.0, 1.0]],
        initial=[0.95, 0.05],
    )
    x0, P0 = np.array([0.0, 0.0, 10.0, 0.0]), np.diag([1.0, 1.0, 0.01, 0.01])
    params = AssociationParams(p_d=0.9, beta_fd=1e-6, beta_nt=1e-7, gate_probability=0.99)
    tr = Tracker(motion=ms, strategy="gnn-assoll", params=params, birth_gate=0.99)
    filt = ExtendedKalmanFilter()
    pred = imm.predict(ms, filt, imm.start_tracks(ms, x0[None], P0[None]), DT)
    proj = imm.project(ms, filt, H1.for_state(ms.common), pred)
    z_bar, C_bar = imm.moment_matched_measurement(proj)
    thr = 9.21034037197618  # chi2.ppf(0.99, 2)

    def d2(zh, C, z):
        return float((z - zh) @ np.linalg.solve(C + R_MEAS, z - zh))

    # along y: inside model 2's gate, outside model 1's and the moment-matched one
    ys = np.linspace(0.0, 200.0, 4001)
    d_wide = np.array([d2(proj.z[0, 1], proj.C[0, 1], np.array([10.0, y])) for y in ys])
    d_bar = np.array([d2(z_bar[0], C_bar[0], np.array([10.0, y])) for y in ys])
    y_in = float(ys[np.flatnonzero((d_wide < thr * 0.9) & (d_bar > thr))[-1]])
    y_out = float(ys[np.flatnonzero(d_wide > thr * 1.1)[0]])
    for y, inside in ((y_in, True), (y_out, False)):
        tr.reset()
        tr.start_confirmed(0.0, x0[None], P0[None])
        tr.step(DT, [Detection.make([10.0, y], R_MEAS)])
        assert tr.last_pairs is not None and (tr.last_pairs.size == 1) == inside
    impossible = ImmModels(ms.motions, transition=[[1.0, 0.0], [0.0, 1.0]], initial=[1.0, 0.0])
    tr = Tracker(motion=impossible, strategy="gnn-assoll", params=params, birth_gate=0.99)
    tr.start_confirmed(0.0, x0[None], P0[None])
    tr.step(DT, [Detection.make([10.0, y_in], R_MEAS)])
    assert tr.last_pairs is not None and tr.last_pairs.size == 0


def test_ablations_are_refused_for_a_mixture():
    with pytest.raises(InputError) as exc:
        Tracker(motion=_cv_ct(), strategy="gnn-assoll", strategy_options={"log_det": False})
    assert exc.value.where == "strategy_options.log_det"
    # one model: the ablations are those of its one Gaussian
    Tracker(
        motion=ImmModels([ConstantVelocity(q=1.0)], transition=[[1.0]]),
        strategy="mht",
        strategy_options={"dim_term": False},
    )


def test_tracks_report_combined_states_and_mode_probabilities():
    """Every strategy runs IMM tracks over crossing targets; every track's state and
    covariance are the combination of its models (tracker.filters.imm.combine) and its mode
    probabilities sum to 1."""
    for strategy in STRATEGIES:
        tr = Tracker(motion=_cv_ct(), strategy=strategy, params=AssociationParams(0.9, 1e-4, 1e-5))
        for t, dets in _crossing_scans(2, 25):
            out = tr.step(t, dets)
        assert len(out) and out.mode_probabilities is not None
        np.testing.assert_allclose(out.mode_probabilities.sum(axis=1), 1.0, rtol=1e-12)
        x, P = imm.combine(imm.ImmTracks(tr.state.mode_x, tr.state.mode_P, tr.state.log_mu))
        np.testing.assert_allclose(out.states, x, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(out.covariances, P, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(out[0].mode_probabilities, out.mode_probabilities[0])


# ---------------------------------------------------------------------------------------------
# The scenario file

BASE = """\
name: t
seed: 1
timing: {frames: 8, dt: 1.0}
region: {x: [-100, 100], y: [-100, 100]}
targets:
  - {state: [0, 0, 1, 1], motion: {q: 0.1}}
sensors:
  - name: radar
    model: H1
    p_d: 0.9
    clutter: {rate: 2}
    noise: {R: [[4, 1], [1, 4]]}
tracker:
  strategy: jpda
  motion:
    imm:
      models:
        - {model: cv, q: 0.5}
        - {model: ct, q: 0.5, q_omega: 0.001}
      transition: [[0.9, 0.1], [0.2, 0.8]]
      initial: [0.6, 0.4]
      fill: {omega: [0, 0.01]}
metrics:
  gospa: {c: 20, p: 2}
"""


def test_scenario_imm_motion_runs():
    s = scenario_from_text(BASE, "t.yaml")
    models = s.tracker.motion
    assert isinstance(models, ImmModels) and models.r == 2
    np.testing.assert_array_equal(models.transition, [[0.9, 0.1], [0.2, 0.8]])
    assert models.fill == {"omega": (0.0, 0.01)}
    result = run_scenario(s)
    assert len(result.tracks) == 8
    sojourn = BASE.replace("transition: [[0.9, 0.1], [0.2, 0.8]]", "sojourn: [20, .inf]")
    assert scenario_from_text(sojourn, "t.yaml").tracker.motion.sojourn.tolist() == [20, math.inf]


def _mutate(old: str, new: str) -> str:
    assert old in BASE
    return BASE.replace(old, new)


IMM_CASES = [
    (
        _mutate("[[0.9, 0.1], [0.2, 0.8]]", "[[0.9, 0.2], [0.2, 0.8]]"),
        "t.yaml:20: tracker.motion.imm.transition: is not row-stochastic: row 0 sums to 1.1,",
    ),
    (
        _mutate("[[0.9, 0.1], [0.2, 0.8]]", "[[0.9, 0.1]]"),
        "t.yaml:20: tracker.motion.imm.transition: expected a numeric array of shape (2, 2)",
    ),
    (_mutate("[0.6, 0.4]", "[0.6, 0.5]"), "t.yaml:21: tracker.motion.imm.initial: must sum to 1"),
    (
        _mutate("      fill: {omega: [0, 0.01]}\n", ""),
        "t.yaml:16: tracker.motion.imm.fill: motions[0] (ConstantVelocity)'s state",
    ),
    (
        _mutate("fill: {omega: [0, 0.01]}", "fill: {omegaa: [0, 0.01]}"),
        "t.yaml:22: tracker.motion.imm.fill: 'omegaa' is not an entry of the state",
    ),
    (
        _mutate("fill: {omega: [0, 0.01]}", "fill: {omega: [0, -1]}"),
        "t.yaml:22: tracker.motion.imm.fill.omega: the variance must be >= 0",
    ),
    (
        _mutate("{model: ct, q: 0.5, q_omega: 0.001}", "{model: ct, q: -1, q_omega: 0.001}"),
        "t.yaml:19: tracker.motion.imm.models[1].q: must be >= 0",
    ),
    (
        _mutate("transition: [[0.9, 0.1], [0.2, 0.8]]", "sojourn: [20, -1]"),
        "t.yaml:20: tracker.motion.imm.sojourn[1]: expected a time > 0 s",
    ),
    (
        _mutate("transition: [[0.9, 0.1], [0.2, 0.8]]", "tranistion: [[0.9, 0.1], [0.2, 0.8]]"),
        "t.yaml:20: tracker.motion.imm.tranistion: unknown key 'tranistion'; did you mean "
        "'transition'?",
    ),
    (
        _mutate("      transition: [[0.9, 0.1], [0.2, 0.8]]\n", ""),
        "t.yaml:16: tracker.motion.imm: give exactly one of 'transition'",
    ),
    (
        _mutate("      models:\n", "      model:\n"),
        "t.yaml:17: tracker.motion.imm.model: unknown key",
    ),
    (
        _mutate("    imm:\n", "    imm:\n      extra: 1\n"),
        "t.yaml:17: tracker.motion.imm.extra: unknown key",
    ),
]


@pytest.mark.parametrize(("text", "expect"), IMM_CASES, ids=[c[1][:40] for c in IMM_CASES])
def test_imm_configuration_errors_name_file_line_and_key(text, expect):
    with pytest.raises(ScenarioError) as exc:
        scenario_from_text(text, "t.yaml")
    assert expect in str(exc.value)


@pytest.mark.parametrize("candidates", ["all-pairs", "tree", "auto"])
def test_gated_pairs_equal_the_brute_force_union_gate(candidates):
    """The pairs of imm_scan_pairs (the widened trace bound's candidates, from all pairs or
    k-d trees, then the exact gate) are exactly the track x detection pairs inside some
    possible model's chi-square gate or the moment-matched one, computed by brute force with
    numpy solves; their mixture log-likelihoods equal scipy.stats'."""
    from tracker.association.imm_pairs import imm_projections, imm_scan_pairs
    from tracker.scan import make_scan

    rng = np.random.default_rng(3)
    ms = ImmModels(
        [ConstantVelocity(q=0.01), ConstantVelocity(q=50.0)], transition=[[0.9, 0.1], [0.1, 0.9]]
    )
    n_t, n_d = 40, 300
    x = np.zeros((n_t, 2, 4))
    x[:, :, :2] = rng.uniform(-300, 300, (n_t, 1, 2))
    x[:, 1, :2] += rng.normal(0, 15, (n_t, 2))  # the modes' positions apart
    x[:, :, 2:] = rng.normal(0, 3, (n_t, 2, 2))
    P = np.broadcast_to(np.diag([4.0, 4.0, 1.0, 1.0]), (n_t, 2, 4, 4)).copy()
    P[:, 1] *= 25.0
    log_mu = np.log(rng.dirichlet([1.0, 1.0], n_t))
    log_mu[0] = [0.0, -np.inf]  # an impossible mode
    tracks = imm.ImmTracks(x, P, log_mu)
    z = rng.uniform(-320, 320, (n_d, 2))
    R = np.broadcast_to(np.diag([9.0, 16.0]), (n_d, 2, 2))
    scan = make_scan(0.0, [Detection.make(zz, RR) for zz, RR in zip(z, R, strict=True)], ms.common)
    filt = ExtendedKalmanFilter()
    proj = imm_projections(ms, filt, tracks, scan)
    pairs = imm_scan_pairs(proj, n_t, scan, 0.99, candidates)
    thr = 9.21034037197618  # chi2.ppf(0.99, 2)
    (p,) = proj
    z_bar, C_bar = imm.moment_matched_measurement(p)
    want = set()
    for i in range(n_t):
        for j in range(n_d):
            dz = z[j] - z_bar[i]
            d2 = [float(dz @ np.linalg.solve(C_bar[i] + R[j], dz))]
            for m in range(2):
                if np.isfinite(log_mu[i, m]):
                    dm = z[j] - p.z[i, m]
                    d2.append(float(dm @ np.linalg.solve(p.C[i, m] + R[j], dm)))
            if min(d2) <= thr:
                want.add((i, j))
    got = set(zip(pairs.track.tolist(), pairs.det.tolist(), strict=True))
    assert got == want and len(want) > n_t
    assert pairs.log_lik is not None
    for k in range(0, pairs.size, 7):
        i, j = int(pairs.track[k]), int(pairs.det[k])
        dens = sum(
            math.exp(log_mu[i, m]) * multivariate_normal(p.z[i, m], p.C[i, m] + R[j]).pdf(z[j])
            for m in range(2)
        )
        assert pairs.log_lik[k] == pytest.approx(math.log(dens), rel=1e-12)
