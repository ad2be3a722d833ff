"""The IMM filter (tracker.filters.imm): filterpy's IMMEstimator over long runs, the mixture
likelihood against scipy's densities and a 50-digit Decimal sum, mixing and the sojourn-time
transition against hand-worked two-mode numbers, batched tracks against single tracks, and the
errors of a bad model set naming their key."""

from __future__ import annotations

import math
from dataclasses import dataclass
from decimal import Decimal, localcontext

import numpy as np
import pytest
from conftest import random_spd
from filterpy.kalman import ExtendedKalmanFilter as FilterpyEKF
from filterpy.kalman import IMMEstimator, MerweScaledSigmaPoints
from filterpy.kalman import KalmanFilter as FilterpyKF
from filterpy.kalman import UnscentedKalmanFilter as FilterpyUKF
from scipy.special import logsumexp as scipy_logsumexp
from scipy.stats import multivariate_normal

from tracker.association.distances import asso_ll_from_maha, mahalanobis_sq
from tracker.errors import InputError
from tracker.filters import imm
from tracker.filters.gaussian import ExtendedKalmanFilter
from tracker.filters.imm import ImmModels, ImmProjection
from tracker.filters.measurement import H1, RangeBearing
from tracker.filters.motion import (
    ConstantAcceleration,
    ConstantVelocity,
    CoordinatedTurn,
    KnownTurnRate,
)
from tracker.filters.state import CV_2D, StateLayout
from tracker.filters.unscented import UnscentedKalmanFilter

STEPS = 200
TOL = 1e-9
DT = 1.0
R_MEAS = np.diag([25.0, 16.0])
H_XY = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0]])


def _close(a, b, tol=TOL):
    """|a - b| <= tol |b| entrywise, or tol max|b| (for entries near zero by cancellation)."""
    b = np.asarray(b, dtype=float)
    np.testing.assert_allclose(a, b, rtol=tol, atol=tol * max(float(np.abs(b).max()), 1e-300))


# ---------------------------------------------------------------------------------------------
# One IMM track against filterpy's IMMEstimator


def _embed(F, Q, d, idx, fill_var):
    """A model's F and Q in a state of d entries: its entries at ``idx``, every other entry
    reset to 0 by F and given the variance ``fill_var`` by Q (uncorrelated): filterpy's
    equivalent of a model that lacks those entries, with a fill prior N(0, fill_var)."""
    Fe, Qe = np.zeros((d, d)), np.zeros((d, d))
    Fe[np.ix_(idx, idx)] = F
    Qe[np.ix_(idx, idx)] = Q
    rest = [i for i in range(d) if i not in idx]
    Qe[rest, rest] = fill_var
    return Fe, Qe


def _kf(F, Q, H, x0, P0):
    kf = FilterpyKF(dim_x=F.shape[0], dim_z=2)
    kf.F, kf.Q, kf.H, kf.R = F, Q, H, R_MEAS.copy()
    kf.x, kf.P = x0.copy(), P0.copy()
    return kf


class _TurnEKF(FilterpyEKF):
    """filterpy's EKF with the coordinated turn's f and Jacobian (predict_x overridden, F the
    Jacobian at x), updated through H (what IMMEstimator's update(z) calls)."""

    def __init__(self, motion, H, x0, P0):
        super().__init__(dim_x=5, dim_z=2)
        self.motion, self.H_lin = motion, H
        self.Q, self.R = motion.Q(DT).copy(), R_MEAS.copy()
        self.x, self.P = x0.copy(), P0.copy()

    def predict_x(self, u=0):
        self.x = self.motion.f(self.x, DT)

    def predict(self, u=0):
        self.F = self.motion.jacobian(self.x, DT)
        super().predict(u)

    def update(self, z):
        H = self.H_lin
        super().update(z, HJacobian=lambda x: H, Hx=lambda x: H @ x)


def _ukf(fx, Q, H, x0, P0):
    d = x0.size
    points = MerweScaledSigmaPoints(d, alpha=0.5, beta=2.0, kappa=0.0)
    ukf = FilterpyUKF(d, 2, DT, hx=lambda x: H @ x, fx=fx, points=points)
    ukf.Q, ukf.R = Q, R_MEAS.copy()
    ukf.x, ukf.P = x0.copy(), P0.copy()
    return ukf


@dataclass
class FilterpyCase:
    models: ImmModels
    filt: object
    refs: list  # filterpy filters, one per model, in the common state
    x0: np.ndarray
    P0: np.ndarray


def _start(d, extra_var):
    """x0, P0 in a common state of d entries: [x, y, vx, vy] then entries of mean 0 and
    variance extra_var."""
    x0 = np.zeros(d)
    x0[:4] = [0.0, 0.0, 10.0, 2.0]
    P0 = np.diag([100.0, 100.0, 25.0, 25.0] + [extra_var] * (d - 4))
    return x0, P0


T2 = np.array([[0.95, 0.05], [0.10, 0.90]])
T3 = np.array([[0.90, 0.05, 0.05], [0.10, 0.85, 0.05], [0.10, 0.05, 0.85]])


def _case(name: str) -> FilterpyCase:
    cv = ConstantVelocity(q=0.05)
    if name == "cv-two-q":  # the same state, two noise levels
        loud = ConstantVelocity(q=20.0)
        x0, P0 = _start(4, 0.0)
        refs = [_kf(m.F(DT), m.Q(DT), H_XY, x0, P0) for m in (cv, loud)]
        return FilterpyCase(
            ImmModels([cv, loud], transition=T2), ExtendedKalmanFilter(), refs, x0, P0
        )
    if name == "cv-turns":  # linearised turns at a known rate, both ways
        ms = [cv, KnownTurnRate(omega=0.1, q=0.5), KnownTurnRate(omega=-0.1, q=0.5)]
        x0, P0 = _start(4, 0.0)
        refs = [_kf(m.F(DT), m.Q(DT), H_XY, x0, P0) for m in ms]
        return FilterpyCase(ImmModels(ms, transition=T3), ExtendedKalmanFilter(), refs, x0, P0)
    if name == "cv-in-ca":  # CV inside the CA state: accelerations from the fill prior
        ca = ConstantAcceleration(q=0.5)
        v = 0.3
        x0, P0 = _start(6, v)
        H6 = np.hstack([H_XY, np.zeros((2, 2))])
        Fcv, Qcv = _embed(cv.F(DT), cv.Q(DT), 6, [0, 1, 2, 3], v)
        refs = [_kf(Fcv, Qcv, H6, x0, P0), _kf(ca.F(DT), ca.Q(DT), H6, x0, P0)]
        models = ImmModels([cv, ca], transition=T2, fill={"ax": (0.0, v), "ay": (0.0, v)})
        return FilterpyCase(models, ExtendedKalmanFilter(), refs, x0, P0)
    # CV [x, y, vx, vy] with the nonlinear turn [x, y, vx, vy, omega]: omega from the fill
    ct = CoordinatedTurn(q=0.5, q_omega=1e-4)
    v = 0.01
    x0, P0 = _start(5, v)
    H5 = np.hstack([H_XY, np.zeros((2, 1))])
    Fcv, Qcv = _embed(cv.F(DT), cv.Q(DT), 5, [0, 1, 2, 3], v)
    models = ImmModels([cv, ct], transition=T2, fill={"omega": (0.0, v)})
    if name == "cv-ct-ekf":
        refs = [_kf(Fcv, Qcv, H5, x0, P0), _TurnEKF(ct, H5, x0, P0)]
        return FilterpyCase(models, ExtendedKalmanFilter(), refs, x0, P0)
    assert name == "cv-ct-ukf"
    refs = [
        _ukf(lambda x, dt: Fcv @ x, Qcv, H5, x0, P0),
        _ukf(lambda x, dt: ct.f(x, dt), ct.Q(DT).copy(), H5, x0, P0),
    ]
    return FilterpyCase(models, UnscentedKalmanFilter(), refs, x0, P0)


def _manoeuvring_detections(rng: np.random.Generator) -> np.ndarray:
    """Position detections of a target that goes straight, turns left at 0.1 rad/s, goes
    straight, turns right at 0.15 rad/s (STEPS scans DT apart, noise R_MEAS)."""
    rates = np.concatenate(
        [np.zeros(50), np.full(40, 0.1), np.zeros(50), np.full(STEPS - 140, -0.15)]
    )
    pos, vel = np.zeros(2), np.array([10.0, 2.0])
    out = np.empty((STEPS, 2))
    for k, w in enumerate(rates):
        c, s = math.cos(w * DT), math.sin(w * DT)
        pos = pos + vel * DT
        vel = np.array([c * vel[0] - s * vel[1], s * vel[0] + c * vel[1]])
        out[k] = pos + rng.multivariate_normal(np.zeros(2), R_MEAS)
    return out


@pytest.mark.parametrize("name", ["cv-two-q", "cv-turns", "cv-in-ca", "cv-ct-ekf", "cv-ct-ukf"])
def test_one_track_equals_filterpy_imm_estimator(name, rng):
    """Every scan of 200: each model's prediction and update, the predicted and updated mode
    probabilities, the combined estimate, each model's log-likelihood and the mixture's, equal
    to filterpy's IMMEstimator on the same models, transition matrix and detections (1e-9)."""
    case = _case(name)
    ms, filt = case.models, case.filt
    fp = IMMEstimator(case.refs, ms.initial.copy(), np.array(ms.transition_matrix(DT)))
    meas = H1.for_state(ms.common)
    tracks = imm.start_tracks(ms, case.x0[None], case.P0[None])
    min_mu = 1.0
    for z in _manoeuvring_detections(rng):
        fp.predict()
        tracks = imm.predict(ms, filt, tracks, DT)
        for j, f in enumerate(case.refs):
            _close(tracks.x[0, j], f.x)
            _close(tracks.P[0, j], f.P)
        _close(tracks.mu[0], fp.cbar)
        cbar = fp.cbar.copy()
        proj = imm.project(ms, filt, meas, tracks)
        pairs = imm.pair_likelihoods(proj, [0], z[None], R_MEAS[None])
        fp.update(z)
        tracks = imm.update(ms, filt, meas, tracks, pairs, z[None], R_MEAS[None])
        for j, f in enumerate(case.refs):
            _close(tracks.x[0, j], f.x)
            _close(tracks.P[0, j], f.P)
            _close(pairs.log_model[0, j], f.log_likelihood)
        np.testing.assert_allclose(tracks.mu[0], fp.mu, rtol=TOL, atol=1e-12)
        lik = sum(c * f.likelihood for c, f in zip(cbar, case.refs, strict=True))
        _close(pairs.log_lik[0], math.log(lik))
        x, P = imm.combine(tracks)
        _close(x[0], fp.x)
        _close(P[0], fp.P)
        min_mu = min(min_mu, float(fp.mu.min()))
    assert min_mu < 0.2  # the modes were told apart: the run tests the mode probabilities


def test_one_model_is_the_filter_itself(rng):
    """r = 1: the prediction and update are the filter's own, the likelihood is N(z; Hx, S)
    (scipy) and the mixture distance is d2_AssoLL (tracker.association.distances)."""
    cv = ConstantVelocity(q=0.3)
    ms = ImmModels([cv], transition=[[1.0]])
    filt = ExtendedKalmanFilter()
    x = rng.normal(size=(3, 4)) * 10
    P = random_spd(rng, 4, (3,))
    tracks = imm.predict(ms, filt, imm.start_tracks(ms, x, P), 2.0)
    xp, Pp = filt.predict(cv, x, P, 2.0)
    np.testing.assert_allclose(tracks.x[:, 0], xp, rtol=1e-14)
    np.testing.assert_allclose(tracks.P[:, 0], Pp, rtol=1e-14)
    z = H1.h(xp) + rng.normal(size=(3, 2))
    R = random_spd(rng, 2, (3,))
    pairs = imm.pair_likelihoods(imm.project(ms, filt, H1, tracks), np.arange(3), z, R)
    S = Pp[:, :2, :2] + R
    ref = [multivariate_normal(xp[i, :2], S[i]).logpdf(z[i]) for i in range(3)]
    np.testing.assert_allclose(pairs.log_lik, ref, rtol=1e-12)
    d2 = asso_ll_from_maha(mahalanobis_sq(z - xp[:, :2], S), np.linalg.slogdet(S)[1], 2, p_d=0.8)
    np.testing.assert_allclose(imm.mixture_asso_ll(pairs.log_lik, 0.8), d2, rtol=1e-12)
    assert imm.mixture_asso_ll(pairs.log_lik, 0.0)[0] == math.inf
    upd = imm.update(ms, filt, H1, tracks, pairs, z, R)
    from tracker.filters import kalman

    xu, Pu = kalman.update(xp, Pp, z - xp[:, :2], H1.jacobian(xp), R)
    np.testing.assert_allclose(upd.x[:, 0], xu, rtol=1e-12)
    np.testing.assert_allclose(upd.P[:, 0], Pu, rtol=1e-12, atol=1e-14)
    np.testing.assert_array_equal(upd.log_mu, 0.0)


# ---------------------------------------------------------------------------------------------
# The mixture likelihood against scipy


def _projection(rng, n_trk, r, n, log_mu):
    z = rng.normal(size=(n_trk, r, n)) * 5
    C = random_spd(rng, n, (n_trk, r))
    return ImmProjection(z, C, np.asarray(log_mu, dtype=float))


def _reference_terms(proj, i, z, R):
    """ln c_j + ln N(z; z_j, S_j) of track i from scipy.stats.multivariate_normal.logpdf."""
    return np.array(
        [
            proj.log_mu[i, j] + multivariate_normal(proj.z[i, j], proj.C[i, j] + R).logpdf(z)
            for j in range(proj.z.shape[1])
        ]
    )


def _decimal_log_sum(terms) -> float:
    """ln sum_j exp(terms_j) in 50-digit decimal arithmetic (no underflow)."""
    with localcontext() as ctx:
        ctx.prec = 50
        return float(sum(Decimal(float(t)).exp() for t in terms).ln())


def test_mixture_likelihood_equals_direct_sum(rng):
    """Moderate cases: ln sum_j c_j N(z; z_j, S_j) of pairs and of the dense track x detection
    matrix equals ln of the sum of scipy's pdf values (1e-12 relative in the likelihood)."""
    n_trk, r, n, m = 4, 3, 2, 5
    mu = rng.dirichlet(np.ones(r), size=n_trk)
    proj = _projection(rng, n_trk, r, n, np.log(mu))
    z = rng.normal(size=(m, n)) * 5
    R = random_spd(rng, n, (m,))
    dense = imm.dense_log_likelihood(proj, z, R)
    track = np.repeat(np.arange(n_trk), m)
    det = np.tile(np.arange(m), n_trk)
    pairs = imm.pair_likelihoods(proj, track, z[det], R[det])
    for k, (i, j) in enumerate(zip(track, det, strict=True)):
        direct = sum(
            mu[i, q] * multivariate_normal(proj.z[i, q], proj.C[i, q] + R[j]).pdf(z[j])
            for q in range(r)
        )
        assert direct > 1e-30
        assert math.exp(pairs.log_lik[k] - math.log(direct)) == pytest.approx(1.0, abs=1e-12)
        assert math.exp(dense[i, j] - math.log(direct)) == pytest.approx(1.0, abs=1e-12)
        ref_model = _reference_terms(proj, i, z[j], R[j]) - proj.log_mu[i]
        np.testing.assert_allclose(pairs.log_model[k], ref_model, rtol=1e-12)


def test_mixture_likelihood_extreme_probabilities_and_far_detections(rng):
    """Mode probabilities of 1e-300 and exactly 0, detections 40 to 300 standard deviations
    away: the direct sum of pdf values underflows to 0 (ln = -inf) while the mixture is
    finite; ln of it equals scipy's logsumexp of logpdf + ln c_j and a 50-digit Decimal sum
    (1e-12 relative)."""
    r, n = 3, 2
    log_mu = np.array(
        [
            [math.log(1e-300), math.log(1e-300), math.log1p(-2e-300)],
            [-math.inf, math.log(1e-300), 0.0],
        ]
    )
    proj = ImmProjection(
        np.array([[[0.0, 0.0], [50.0, 0.0], [0.0, 80.0]]] * 2),
        np.broadcast_to(np.diag([1.0, 2.0]), (2, r, n, n)).copy(),
        log_mu,
    )
    R = np.eye(2)
    z = np.array([[0.5, -0.3], [400.0, 400.0], [-200.0, 300.0], [50.0, 1.0]])
    dense = imm.dense_log_likelihood(proj, z, R)
    underflows = 0
    for i in range(2):
        for j in range(z.shape[0]):
            terms = _reference_terms(proj, i, z[j], R)
            direct = sum(math.exp(t) if t > -1e4 else 0.0 for t in terms)  # pdf x c_j as a float
            underflows += direct == 0.0
            assert np.isfinite(dense[i, j])
            np.testing.assert_allclose(dense[i, j], scipy_logsumexp(terms), rtol=1e-12)
            np.testing.assert_allclose(dense[i, j], _decimal_log_sum(terms), rtol=1e-12)
    assert underflows >= 4  # the direct sum is -inf where the mixture is finite
    # a mode of probability 1e-300 near the detection carries the mixture
    pairs = imm.pair_likelihoods(proj, [0], z[:1], R)
    assert pairs.log_lik[0] < math.log(1e-299)


def test_logsumexp_impossible_and_nan():
    out = imm.logsumexp(np.array([[-np.inf, -np.inf], [0.0, -np.inf], [np.nan, 0.0]]), axis=1)
    assert out[0] == -math.inf and out[1] == 0.0 and math.isnan(out[2])


def test_moment_matched_measurement_hand_worked():
    """Two modes of 1-D measurements, c = (1/4, 3/4), z = (0, 4), C = (1, 2): z_bar = 3,
    C_bar = 1/4 (1 + 9) + 3/4 (2 + 1) = 4.75; bearings pi - 0.01 and -pi + 0.01 at 1/2 each
    average to the bearing pi between them, not to 0."""
    proj = ImmProjection(
        np.array([[[0.0], [4.0]]]), np.array([[[[1.0]], [[2.0]]]]), np.log([[0.25, 0.75]])
    )
    z_bar, C_bar = imm.moment_matched_measurement(proj)
    np.testing.assert_allclose(z_bar, [[3.0]], rtol=1e-15)
    np.testing.assert_allclose(C_bar, [[[4.75]]], rtol=1e-15)
    rb = RangeBearing()
    proj = ImmProjection(
        np.array([[[100.0, math.pi - 0.01], [100.0, -math.pi + 0.01]]]),
        np.broadcast_to(np.eye(2), (1, 2, 2, 2)),
        np.log([[0.5, 0.5]]),
        rb.residual,
    )
    z_bar, C_bar = imm.moment_matched_measurement(proj)
    assert abs(rb.residual(z_bar, np.array([[100.0, math.pi]]))[0, 1]) < 1e-12
    np.testing.assert_allclose(C_bar[0], np.diag([1.0, 1.0 + 0.01**2]), rtol=1e-12)


def test_moment_matched_measurement_is_the_combined_prediction_measured(rng):
    """With one H for every model, z_bar and C_bar are H x and H P H^T of the combined
    prediction (x, P) with the predicted mode probabilities."""
    ms = ImmModels(
        [ConstantVelocity(q=0.05), CoordinatedTurn(q=0.5, q_omega=1e-3)],
        sojourn=[20.0, 8.0],
        fill={"omega": (0.0, 0.01)},
    )
    filt = ExtendedKalmanFilter()
    x = np.hstack([rng.normal(size=(4, 4)) * 10, rng.normal(size=(4, 1)) * 0.1])
    P = random_spd(rng, 5, (4,))
    tracks = imm.predict(ms, filt, imm.start_tracks(ms, x, P, np.log([0.3, 0.7])), 1.0)
    z_bar, C_bar = imm.moment_matched_measurement(
        imm.project(ms, filt, H1.for_state(ms.common), tracks)
    )
    xc, Pc = imm.combine(tracks)
    np.testing.assert_allclose(z_bar, xc[:, :2], rtol=1e-12)
    np.testing.assert_allclose(C_bar, Pc[:, :2, :2], rtol=1e-12)


# ---------------------------------------------------------------------------------------------
# Mixing and the transition matrix, hand-worked


def test_mixing_hand_worked_two_modes():
    """mu = (0.8, 0.2), p = [[0.9, 0.1], [0.3, 0.7]]: c = (0.78, 0.22),
    mu_{.|1} = (12/13, 1/13), mu_{.|2} = (4/11, 7/11). x_1 = (0, 0), x_2 = (13, -26),
    P_1 = I, P_2 = 2 I: x0_1 = (1, -2), x0_2 = (91/11, -182/11), and
    P0_1 = [[170/13, -24], [-24, 638/13]] (P_i plus the spread of the means)."""
    log_c, log_w = imm.mixing(np.log([[0.8, 0.2]]), np.log([[0.9, 0.1], [0.3, 0.7]]))
    np.testing.assert_allclose(np.exp(log_c), [[0.78, 0.22]], rtol=1e-14)
    np.testing.assert_allclose(np.exp(log_w[0]), [[12 / 13, 4 / 11], [1 / 13, 7 / 11]], rtol=1e-14)
    x = np.array([[[0.0, 0.0], [13.0, -26.0]]])
    P = np.array([[np.eye(2), 2 * np.eye(2)]])
    x0, P0 = imm.mix(x, P, log_w)
    np.testing.assert_allclose(x0[0], [[1.0, -2.0], [91 / 11, -182 / 11]], rtol=1e-14)
    np.testing.assert_allclose(P0[0, 0], [[170 / 13, -24.0], [-24.0, 638 / 13]], rtol=1e-14)
    # P0_2[0, 0] = 4/11 (1 + (91/11)^2) + 7/11 (2 + (52/11)^2) = 54230/1331
    assert P0[0, 1, 0, 0] == pytest.approx(54230 / 1331, rel=1e-14)


def test_mixing_unreachable_mode_keeps_its_own_estimate():
    """No switching (p = I) and mode 2 impossible: c_2 = 0, and mode 2 mixes from itself."""
    with np.errstate(divide="ignore"):
        log_eye = np.log(np.eye(2))
    log_c, log_w = imm.mixing(np.array([[0.0, -np.inf]]), log_eye)
    assert log_c[0, 0] == 0.0 and log_c[0, 1] == -math.inf
    np.testing.assert_array_equal(np.exp(log_w[0]), np.eye(2))


def test_transition_from_sojourn_two_modes_hand_worked():
    """tau = (10 s, 5 s), dt = 1 s: a = 0.1, b = 0.2, s = 0.3, p_11 = (b + a e^-s) / s,
    p_22 = (a + b e^-s) / s; dt = 0 is the identity; two half steps are one step."""
    e = math.exp(-0.3)
    p11, p22 = (0.2 + 0.1 * e) / 0.3, (0.1 + 0.2 * e) / 0.3
    Pi = imm.transition_from_sojourn([10.0, 5.0], 1.0)
    np.testing.assert_allclose(Pi, [[p11, 1 - p11], [1 - p22, p22]], rtol=1e-13)
    assert p11 == pytest.approx(0.913606073560573, rel=1e-12)
    np.testing.assert_array_equal(imm.transition_from_sojourn([10.0, 5.0], 0.0), np.eye(2))
    half = imm.transition_from_sojourn([10.0, 5.0], 0.5)
    np.testing.assert_allclose(half @ half, Pi, rtol=1e-13)
    # dt << tau: the discrete rule p_ii = 1 - dt / tau_i to first order
    small = imm.transition_from_sojourn([10.0, 5.0], 1e-4)
    np.testing.assert_allclose(np.diag(small), [1 - 1e-5, 1 - 2e-5], rtol=1e-9)


def test_transition_from_sojourn_uniform_jumps_closed_form():
    """r modes of one sojourn tau jumping uniformly: p_ii = 1/r + (1 - 1/r) e^(-l dt),
    p_ij = (1 - e^(-l dt)) / r with l = r / ((r - 1) tau)."""
    r, tau, dt = 3, 4.0, 1.5
    e = math.exp(-r / ((r - 1) * tau) * dt)
    ref = np.full((r, r), (1 - e) / r)
    np.fill_diagonal(ref, 1 / r + (1 - 1 / r) * e)
    np.testing.assert_allclose(imm.transition_from_sojourn([tau] * r, dt), ref, rtol=1e-13)
    ms = ImmModels([ConstantVelocity(q=q) for q in (0.1, 1.0, 10.0)], sojourn=[tau] * r)
    np.testing.assert_allclose(ms.transition_matrix(dt), ref, rtol=1e-13)
    np.testing.assert_array_equal(imm.transition_from_sojourn([tau], dt), [[1.0]])  # one mode
    given = ImmModels([ConstantVelocity(q=0.1), ConstantVelocity(q=1.0)], transition=T2)
    np.testing.assert_array_equal(given.transition_matrix(0.0), np.eye(2))
    np.testing.assert_array_equal(given.transition_matrix(3.0), T2)


def test_state_maps_fill_and_drop():
    """CV inside [x, y, vx, vy, omega]: up adds omega ~ N(0.02, 0.01) uncorrelated, down drops
    it; CT's map is the identity."""
    ms = ImmModels(
        [ConstantVelocity(q=1.0), CoordinatedTurn(q=1.0, q_omega=1e-3)],
        transition=T2,
        fill={"omega": (0.02, 0.01)},
    )
    assert ms.common.names == ("x", "y", "vx", "vy", "omega")
    cv_map, ct_map = ms.maps
    assert cv_map.index == (0, 1, 2, 3) and cv_map.fill == (4,) and ct_map.identity
    x4 = np.array([[1.0, 2.0, 3.0, 4.0]])
    P4 = np.array([np.arange(16.0).reshape(4, 4)])
    x5, P5 = imm.to_common(cv_map, x4, P4)
    np.testing.assert_array_equal(x5, [[1.0, 2.0, 3.0, 4.0, 0.02]])
    ref = np.zeros((5, 5))
    ref[:4, :4] = P4[0]
    ref[4, 4] = 0.01
    np.testing.assert_array_equal(P5[0], ref)
    back = imm.to_model(cv_map, x5, P5)
    np.testing.assert_array_equal(back[0], x4)
    np.testing.assert_array_equal(back[1], P4)
    # a new track: every model from the initiation's estimate, CV's omega at its fill prior
    tracks = imm.start_tracks(ms, x5 + 1.0, P5 + np.eye(5))
    assert tracks.x[0, 0, 4] == 0.02 and tracks.x[0, 1, 4] == 1.02
    assert tracks.P[0, 0, 4, 4] == 0.01 and tracks.P[0, 1, 4, 4] == 1.01
    np.testing.assert_array_equal(tracks.mu, [[0.5, 0.5]])


def test_state_map_reorders_entries():
    """CV on [x, y, vx, vy] inside the common [x, vx, y, vy] of per-axis blocks: its entries
    sit at (0, 2, 1, 3), and down after up is the identity."""
    from tracker.filters.motion import Combined

    blocks = Combined(ConstantVelocity(q=1.0, axes="x"), ConstantVelocity(q=1.0, axes="y"))
    ms = ImmModels([blocks, ConstantVelocity(q=3.0)], transition=T2)
    assert ms.common.names == ("x", "vx", "y", "vy")
    m = ms.maps[1]
    assert m.index == (0, 2, 1, 3) and m.fill == ()
    x = np.array([[1.0, 2.0, 3.0, 4.0]])  # x, y, vx, vy
    P = np.array([np.arange(16.0).reshape(4, 4)])
    xc, Pc = imm.to_common(m, x, P)
    np.testing.assert_array_equal(xc, [[1.0, 3.0, 2.0, 4.0]])
    assert Pc[0, 1, 2] == P[0, 2, 1]  # (vx, y) of the common state is (vx, y) of the model
    back = imm.to_model(m, xc, Pc)
    np.testing.assert_array_equal(back[0], x)
    np.testing.assert_array_equal(back[1], P)


# ---------------------------------------------------------------------------------------------
# Batched over tracks = one track at a time


@pytest.mark.parametrize("filt", [ExtendedKalmanFilter(), UnscentedKalmanFilter()])
def test_batched_tracks_equal_single_tracks(filt, rng):
    """Five tracks of CV + CT under a range-bearing sensor, 30 scans, some tracks missed in
    some scans (they keep their prediction): every row of the batch equals that track run
    alone (1e-12)."""
    n_trk, steps = 5, 30
    ms = ImmModels(
        [ConstantVelocity(q=0.1), CoordinatedTurn(q=0.5, q_omega=1e-3)],
        sojourn=[15.0, 6.0],
        fill={"omega": (0.0, 0.01)},
    )
    meas = RangeBearing(position=(-50.0, 20.0)).for_state(ms.common)
    R = np.diag([4.0, 1e-5])
    x = np.zeros((n_trk, 5))
    x[:, :2] = rng.uniform(-3000, 3000, (n_trk, 2))
    x[:, 2:4] = rng.normal(0, 8, (n_trk, 2))
    P = np.broadcast_to(np.diag([400.0, 400.0, 25.0, 25.0, 0.01]), (n_trk, 5, 5))
    batch = imm.start_tracks(ms, x, P)
    singles = [imm.start_tracks(ms, x[i : i + 1], P[i : i + 1]) for i in range(n_trk)]
    truth = x.copy()
    for _ in range(steps):
        truth = CoordinatedTurn(q=0.0, q_omega=0.0).f(truth + [0, 0, 0, 0, 0.0], 1.0)
        z = meas.h(truth) + rng.normal(size=(n_trk, 2)) * np.sqrt(np.diag(R))
        hit = np.flatnonzero(rng.random(n_trk) < 0.8)
        batch = imm.predict(ms, filt, batch, 1.0)
        pairs = imm.pair_likelihoods(imm.project(ms, filt, meas, batch), hit, z[hit], R)
        rows = imm.update(ms, filt, meas, batch, pairs, z[hit], R)
        new = batch.take(np.arange(n_trk))
        new.x[hit], new.P[hit], new.log_mu[hit] = rows.x, rows.P, rows.log_mu
        batch = new
        for i in range(n_trk):
            one = imm.predict(ms, filt, singles[i], 1.0)
            if i in hit:
                p1 = imm.pair_likelihoods(imm.project(ms, filt, meas, one), [0], z[i : i + 1], R)
                k = int(np.flatnonzero(hit == i)[0])
                np.testing.assert_allclose(p1.log_lik, pairs.log_lik[k : k + 1], rtol=1e-12)
                one = imm.update(ms, filt, meas, one, p1, z[i : i + 1], R)
            singles[i] = one
            _close(batch.x[i], one.x[0], 1e-12)
            _close(batch.P[i], one.P[0], 1e-12)
            np.testing.assert_allclose(batch.mu[i], one.mu[0], rtol=1e-12, atol=1e-15)
    xc, Pc = imm.combine(batch)
    for i in range(n_trk):
        x1, P1 = imm.combine(singles[i])
        _close(xc[i], x1[0], 1e-12)
        _close(Pc[i], P1[0], 1e-12)


def test_missed_scan_keeps_the_predicted_mode_probabilities():
    """A scan without a detection: the mode probabilities are c_j = sum_i p_ij mu_i."""
    ms = ImmModels([ConstantVelocity(q=0.1), ConstantVelocity(q=5.0)], transition=T2)
    tracks = imm.start_tracks(ms, np.zeros((1, 4)), np.eye(4)[None], np.log([0.6, 0.4]))
    pred = imm.predict(ms, ExtendedKalmanFilter(), tracks, 1.0)
    np.testing.assert_allclose(
        pred.mu[0], [0.6 * 0.95 + 0.4 * 0.10, 0.6 * 0.05 + 0.4 * 0.90], rtol=1e-14
    )
    same = imm.predict(ms, ExtendedKalmanFilter(), tracks, 0.0)  # dt = 0: no switch, no move
    np.testing.assert_array_equal(same.log_mu, tracks.log_mu)
    np.testing.assert_array_equal(same.x, tracks.x)


# ---------------------------------------------------------------------------------------------
# Errors name their key


CV, CV2 = ConstantVelocity(q=0.1), ConstantVelocity(q=2.0)
CT = CoordinatedTurn(q=0.5, q_omega=1e-3)


@pytest.mark.parametrize(
    ("kwargs", "key", "words"),
    [
        (dict(motions=[CV, CV2], transition=[[0.9, 0.2], [0.1, 0.9]]), "transition", "row 0"),
        (dict(motions=[CV, CV2], transition=[[1.1, -0.1], [0.1, 0.9]]), "transition", "negative"),
        (dict(motions=[CV, CV2], transition=[[1.0]]), "transition", "shape"),
        (dict(motions=[CV, CV2], transition=[[1, 0], [np.nan, 1]]), "transition", "finite"),
        (dict(motions=[CV, CV2]), "transition", "exactly one"),
        (dict(motions=[CV, CV2], transition=T2, sojourn=[1, 2]), "transition", "exactly one"),
        (dict(motions=[CV, CV2], sojourn=[10.0, -1.0]), "sojourn", "> 0"),
        (dict(motions=[CV, CV2], sojourn=[10.0]), "sojourn", "2 times"),
        (dict(motions=[CV, CV2, CV], sojourn=[1, 2, 3], jumps=np.eye(3)), "jumps", "diagonal"),
        (dict(motions=[CV, CV2], transition=T2, jumps=[[0, 1], [1, 0]]), "jumps", "sojourn"),
        (dict(motions=[CV, CV2], transition=T2, initial=[0.5, 0.6]), "initial", "sum to 1"),
        (dict(motions=[CV, CV2], transition=T2, initial=[1.5, -0.5]), "initial", ">= 0"),
        (dict(motions=[CV, CV2], transition=T2, initial=[1.0]), "initial", "2 probabilities"),
        (dict(motions=[CV, CT], transition=T2), "fill", "'omega'"),
        (dict(motions=[CV, CT], transition=T2, state=CV_2D), "state", "'omega'"),
        (dict(motions=[CV, CT], transition=T2, fill={"omga": (0, 1)}), "fill", "did you mean"),
        (dict(motions=[CV, CT], transition=T2, fill={"omega": (0, -1)}), "fill", "variance"),
        (dict(motions=[CV, CT], transition=T2, fill={"omega": 1.0}), "fill", "(mean, variance)"),
        (dict(motions=[], transition=T2), "motions", "non-empty"),
        (dict(motions=[CV, "CT"], transition=T2), "motions[1]", "motion model"),
        (dict(motions=[CV], transition=[[1.0]], state=StateLayout(("z", "vz"))), "state", "x"),
    ],
)
def test_errors_name_their_key(kwargs, key, words):
    with pytest.raises(InputError) as info:
        ImmModels(**kwargs)
    assert info.value.where == key
    assert words in info.value.detail


def test_negative_time_step_is_an_error():
    ms = ImmModels([CV, CV2], sojourn=[5.0, 5.0])
    with pytest.raises(InputError) as info:
        ms.transition_matrix(-1.0)
    assert info.value.where == "dt"


@pytest.mark.parametrize("r", [1, 2, 3, 4])
def test_mixture_covariance_is_the_moments_about_the_mean(r):
    """sum_j w_j (C_j + (x_j - m)(x_j - m)^T) with m = sum_j w_j x_j, formed term by term about
    the mean (positions of 1e5 m, as a local frame's), against the pairwise sum that the
    filter forms; weights down to 1e-300."""
    from tracker.filters.imm_likelihood import mixture_covariance

    rng = np.random.default_rng(40 + r)
    n = 6
    w = rng.dirichlet(np.ones(r), size=n)
    if r > 1:
        w[0] = np.r_[1.0 - 1e-300 * (r - 1), np.full(r - 1, 1e-300)]
    x = 1e5 + rng.normal(scale=50.0, size=(n, r, 3))
    C = np.stack([[random_spd(rng, 3) for _ in range(r)] for _ in range(n)])
    got = mixture_covariance(w, C, x)
    for row in range(n):
        m = sum(w[row, j] * x[row, j] for j in range(r))
        want = sum(
            w[row, j] * (C[row, j] + np.outer(x[row, j] - m, x[row, j] - m)) for j in range(r)
        )
        np.testing.assert_allclose(got[row], want, rtol=1e-9, atol=1e-9)
    # broadcast means and covariances: the mixing of every mode j from the same models i
    wj = rng.dirichlet(np.ones(r), size=(n, r))  # (n, j, i)
    shared = mixture_covariance(wj, C[:, None], x[:, None])
    for j in range(r):
        np.testing.assert_allclose(shared[:, j], mixture_covariance(wj[:, j], C, x), rtol=1e-12)
