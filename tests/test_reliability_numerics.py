"""Reliability, numerics (docs/reliability.md): near-singular and singular covariances, huge
coordinates, tiny variances, NaN and inf anywhere, the range-bearing singularity, and 100,000
Kalman updates that keep every covariance symmetric positive definite.

References are independent of the code under test: matrices singular by construction, numpy's
eigvalsh / solve / LAPACK Cholesky, scipy.stats.multivariate_normal, chi-square statistics."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from tracker.association.distances import asso_ll_sq, mahalanobis_sq
from tracker.association.pairs import scan_pairs
from tracker.association.strategy import AssociationParams
from tracker.core import Tracker
from tracker.errors import DetectionError, ScenarioError
from tracker.filters import kalman
from tracker.filters.measurement import H1, H11, RangeBearing
from tracker.filters.motion import ConstantVelocity
from tracker.linalg import cholesky_lower, is_positive_definite, log_det_from_cholesky
from tracker.scan import make_scan
from tracker.simulation.scenario import scenario_from_text
from tracker.types import Detection

SCALES = [1e-24, 1e-12, 1.0, 1e7, 1e14]


def correlated(s1: float, s2: float, rho: float) -> np.ndarray:
    return np.array([[s1 * s1, rho * s1 * s2], [rho * s1 * s2, s2 * s2]])


# -- positive definiteness ---------------------------------------------------------------------
def test_perfectly_correlated_R_is_always_rejected(rng):
    """Rank-1 R = v v^T (singular by construction): a plain 'pivot > 0' Cholesky accepts a few
    of them through rounding; the relative pivot test rejects every one, at every scale."""
    s = np.exp(rng.uniform(-30, 30, size=(20000, 2)))
    th = rng.uniform(0, 2 * np.pi, 20000)
    v = np.stack([s[:, 0] * np.cos(th), s[:, 1] * np.sin(th)], -1)
    R = v[:, :, None] * v[:, None, :]
    plain = np.isfinite(cholesky_lower(R)).all(axis=(1, 2))
    assert plain.any()  # the rounding hazard is real
    assert not is_positive_definite(R).any()


@pytest.mark.parametrize("scale", SCALES)
def test_positive_definite_is_scale_invariant(scale):
    for rho, expect in [(0.0, True), (0.9, True), (1 - 1e-9, True), (1.0, False), (-1.0, False)]:
        R = correlated(1.0, 3.0, rho) * scale
        assert bool(is_positive_definite(R)) is expect, (scale, rho)
        # numpy's own view agrees for the clear cases
        if abs(rho) < 1:
            assert np.linalg.eigvalsh(R)[0] > 0


def test_tracker_rejects_singular_R_naming_the_detection():
    good = Detection(np.zeros(2), np.eye(2))
    bad = Detection(np.ones(2), correlated(0.1, 0.3, 1.0))  # rounds to a positive pivot
    t = Tracker()
    with pytest.raises(DetectionError, match=r"^detection 1: R is not positive definite"):
        t.step(0.0, [good, bad])
    assert t.time is None and len(t.state) == 0  # nothing happened


@pytest.mark.parametrize("scale", SCALES)
def test_symmetry_check_is_relative(scale):
    R = correlated(1.0, 2.0, 0.5) * scale
    make_scan(0.0, [Detection(np.zeros(2), R)])  # accepted at every scale
    asym = R.copy()
    asym[0, 1] *= 1 + 1e-6
    with pytest.raises(DetectionError, match="detection 0: R is not symmetric"):
        make_scan(0.0, [Detection(np.zeros(2), asym)])


SCENARIO = """
timing: {{frames: 3, dt: 1.0}}
region: {{x: [-1.0e7, 1.0e7], y: [-1.0e7, 1.0e7]}}
targets: [{{id: 0, state: [1.0e7, -1.0e7, 1.0, 0.0]}}]
sensors:
  - name: s
    model: H1
    noise: {{R: {R}}}
"""


@pytest.mark.parametrize("scale", [1e-12, 1.0, 1e14])
def test_scenario_covariance_checks_are_relative(scale):
    R = (correlated(1.0, 2.0, 0.5) * scale).tolist()
    s = scenario_from_text(SCENARIO.format(R=R), "s.yaml")
    assert np.allclose(s.sensors[0].noise.matrix, R, rtol=1e-15, atol=0)
    with pytest.raises(ScenarioError, match=r"s.yaml:\d+: sensors\[0\].noise.R: matrix is not pos"):
        scenario_from_text(SCENARIO.format(R=(correlated(1, 2, 1.0) * scale).tolist()), "s.yaml")
    asym = np.array(R)
    asym[0, 1] *= 1 + 1e-6
    with pytest.raises(ScenarioError, match="not symmetric"):
        scenario_from_text(SCENARIO.format(R=asym.tolist()), "s.yaml")


# -- distances at extreme scales ----------------------------------------------------------------
@pytest.mark.parametrize("scale", SCALES)
@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_distances_at_extreme_scales_match_scipy(rng, scale, n):
    A = rng.normal(size=(50, n, n))
    S = (A @ np.swapaxes(A, 1, 2) + 0.05 * np.eye(n)) * scale
    dz = rng.normal(size=(50, n)) * math.sqrt(scale)
    d2 = mahalanobis_sq(dz, S)
    ref = np.array([dz[i] @ np.linalg.solve(S[i], dz[i]) for i in range(50)])
    np.testing.assert_allclose(d2, ref, rtol=1e-8)
    logdet = log_det_from_cholesky(cholesky_lower(S))
    np.testing.assert_allclose(logdet, np.linalg.slogdet(S)[1], rtol=1e-10, atol=1e-9)
    ll = np.array([stats.multivariate_normal(np.zeros(n), S[i]).logpdf(dz[i]) for i in range(50)])
    np.testing.assert_allclose(asso_ll_sq(dz, S, 0.9), -2 * ll - 2 * math.log(0.9), rtol=1e-9)


def test_ill_conditioned_S_is_factored_backward_stably(rng):
    """cond(S) up to 1e12: L L^T reproduces S to rounding (backward error ~ eps), and d2 agrees
    with LAPACK's solve to the accuracy the condition number allows (~ eps cond)."""
    for cond in (1e3, 1e6, 1e9, 1e12):
        th = rng.uniform(0, np.pi, 200)
        c, s = np.cos(th), np.sin(th)
        Rot = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], 1)
        S = Rot @ np.diag([1.0, 1.0 / cond]) @ np.swapaxes(Rot, 1, 2)
        S = 0.5 * (S + np.swapaxes(S, 1, 2))
        L = cholesky_lower(S)
        assert np.isfinite(L).all()
        assert np.abs(L @ np.swapaxes(L, 1, 2) - S).max() <= 4 * np.finfo(float).eps
        dz = rng.normal(size=(200, 2))
        ref = np.array([dz[i] @ np.linalg.solve(S[i], dz[i]) for i in range(200)])
        np.testing.assert_allclose(mahalanobis_sq(dz, S), ref, rtol=max(1e-12, 1e-14 * cond))


def test_pairs_at_huge_coordinates_use_the_exact_offset():
    """Tracks at 1e7 m: dz is huge relative to nothing (z and h(x) are both ~1e7) and S is
    unaffected; with offsets exactly representable at 1e7 the gated d2 is the closed form."""
    x = np.array([[1e7, -1e7, 0.0, 0.0], [1e7 + 2.0, -1e7, 0.0, 0.0]])
    P = np.broadcast_to(np.diag([4.0, 9.0, 1.0, 1.0]), (2, 4, 4)).copy()
    R = np.diag([1.0, 1.0])
    z = np.array([1e7 + 1.5, -1e7 - 2.25])
    pairs = scan_pairs(x, P, make_scan(0.0, [Detection(z, R)]), 0.999999)
    S = np.diag([5.0, 10.0])
    for i, dz in enumerate([np.array([1.5, -2.25]), np.array([-0.5, -2.25])]):
        k = np.flatnonzero(pairs.track == i)[0]
        assert pairs.d2_maha[k] == pytest.approx(dz @ np.linalg.solve(S, dz), rel=1e-14)
        assert pairs.log_det_s[k] == pytest.approx(math.log(50.0), rel=1e-14)


def test_tiny_variances_give_the_right_d2_and_log_det():
    """R = 1e-12 I and P ~ 1e-12: S ~ 1e-12, ln|S| ~ -55; both exact against closed forms."""
    x = np.array([[1e-3, 0.0, 0.0, 0.0]])
    P = np.diag([1e-12, 3e-12, 1.0, 1.0])[None]
    z = np.array([1e-3 + 2e-6, 1e-6])
    pairs = scan_pairs(x, P, make_scan(0.0, [Detection(z, 1e-12 * np.eye(2))]), 1.0)
    S = np.diag([2e-12, 4e-12])
    dz = z - x[0, :2]
    assert pairs.d2_maha[0] == pytest.approx(dz @ np.linalg.solve(S, dz), rel=1e-9)
    assert pairs.log_det_s[0] == pytest.approx(math.log(8e-24), rel=1e-12)


# -- NaN and inf ----------------------------------------------------------------------------------
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_values_anywhere_are_rejected(value):
    for where in [("z", 0), ("z", 1), ("R", (0, 0)), ("R", (0, 1)), ("R", (1, 1))]:
        dets = [Detection(np.array([1.0, 2.0]), np.eye(2)) for _ in range(3)]
        z, R = dets[2].z.copy(), dets[2].R.copy()
        (z if where[0] == "z" else R)[where[1]] = value
        dets[2] = Detection(z, R)
        t = Tracker()
        with pytest.raises(DetectionError, match=r"^detection 2: z or R is not finite"):
            t.step(0.0, dets)
    for time in (math.nan, math.inf):
        with pytest.raises(DetectionError, match="scan: scan time must be finite"):
            Tracker().step(time, [])


# -- range-bearing at the sensor ------------------------------------------------------------------
def test_range_bearing_negative_range_is_rejected():
    rb = RangeBearing((10.0, -5.0))
    dets = [Detection(np.array([3.0, 0.1]), np.diag([1.0, 1e-4]), rb)]
    dets.append(Detection(np.array([-1e-9, 0.1]), np.diag([1.0, 1e-4]), rb))
    with pytest.raises(DetectionError, match=r"^detection 1: range must be >= 0"):
        Tracker().step(0.0, dets)


@pytest.mark.parametrize("strategy", ["gnn-maha", "gnn-assoll", "mht", "jpda"])
def test_range_zero_detection_and_track_at_the_sensor_stay_finite(strategy):
    rb = RangeBearing((10.0, -5.0))
    R = np.diag([4.0, 1e-4])
    t = Tracker(strategy=strategy, params=AssociationParams(beta_fd=1e-8, beta_nt=1e-4))
    tracks = t.step(0.0, [Detection(np.array([0.0, 0.7]), R, rb)])
    assert len(tracks) == 1
    tr = tracks[0]
    np.testing.assert_array_equal(tr.state, [10.0, -5.0, 0.0, 0.0])  # at the sensor, at rest
    assert np.linalg.eigvalsh(tr.covariance)[0] > 0
    # the track stays exactly at the sensor (zero velocity): the Jacobian there is undefined,
    # so it forms no pair with this sensor's detections and counts misses, never nan
    for k in range(1, 4):
        tracks = t.step(float(k), [Detection(np.array([0.0, 0.7]), R, rb)])
        for tr in tracks:
            assert np.isfinite(tr.state).all() and np.isfinite(tr.covariance).all()
    # a 2-D position detection at the sensor position associates normally
    tracks = t.step(4.0, [Detection(np.array([10.0, -5.0]), np.eye(2), H1)])
    assert all(np.isfinite(tr.state).all() for tr in tracks)


# -- 100,000 Kalman updates ----------------------------------------------------------------------
def test_100k_batched_updates_keep_covariances_positive_definite_and_consistent():
    """20 tracks x 5,000 scans = 100,000 predict/update pairs with R from 1e-12 to 1e6 m^2,
    coordinates up to 1e7 m, dt in {0, 1e-3, 0.1, 1, 10} s, 1-D and 2-D detections, q from 0
    to 100. Every covariance stays symmetric with a positive smallest eigenvalue, and the
    filter stays consistent: the mean NEES of the truth is chi-square with 4 dof (mean 4).
    (Positive definiteness is read from the correlation matrix's eigenvalues: eigvalsh on P
    itself has an absolute error of eps * 1e9 when one variance grows to 1e9.)"""
    rng = np.random.default_rng(2024)
    n, steps = 20, 5000
    qs = np.array([0.0, 1e-6, 1e-3, 1.0, 100.0] * 4)
    r_scale = np.array([1e-12, 1e-6, 1.0, 1e4, 1e6] * 4)[rng.permutation(n)]
    dts = np.array([0.0, 1e-3, 0.1, 1.0, 10.0])
    models = [ConstantVelocity(q=float(q)) for q in qs]
    FQ = [(ConstantVelocity(q=1.0).F(dt), np.stack([m.Q(dt) for m in models])) for dt in dts]
    LQ = [
        np.stack(
            [
                np.linalg.cholesky(Q + 1e-300 * np.eye(4)) if q > 0 else np.zeros((4, 4))
                for Q, q in zip(Qs, qs, strict=True)
            ]
        )
        for _, Qs in FQ
    ]
    truth = np.zeros((n, 4))
    truth[:, 0] = rng.choice([0.0, 1e3, 1e7, -1e7], n)
    truth[:, 1] = rng.choice([0.0, 1e3, 1e7, -1e7], n)
    truth[:, 2:] = rng.normal(size=(n, 2))
    P = np.broadcast_to(np.diag([1e4, 1e4, 10.0, 10.0]), (n, 4, 4)).copy()
    x = truth + np.einsum("nij,nj->ni", np.linalg.cholesky(P), rng.standard_normal((n, 4)))
    one_d = np.arange(n) % 4 == 3
    H2d = np.broadcast_to(H1.H, (n, 2, 4))
    H1d = np.broadcast_to(H11.H, (n, 1, 4))
    min_eig, nees = np.inf, []
    for k in range(steps):
        c = rng.integers(len(dts))
        F, Q = FQ[c]
        truth = truth @ F.T + np.einsum("nij,nj->ni", LQ[c], rng.standard_normal((n, 4)))
        x, P = kalman.predict(x, P, F, Q)
        A = rng.normal(size=(n, 2, 2))
        R = (A @ np.swapaxes(A, 1, 2) + 0.05 * np.eye(2)) * r_scale[:, None, None]
        z = np.einsum("nij,nj->ni", H2d, truth)
        z += np.einsum("nij,nj->ni", np.linalg.cholesky(R), rng.standard_normal((n, 2)))
        m2, m1 = ~one_d, one_d
        x[m2], P[m2] = kalman.update(x[m2], P[m2], z[m2] - x[m2, :2], H2d[m2], R[m2])
        x[m1], P[m1] = kalman.update(x[m1], P[m1], z[m1, :1] - x[m1, :1], H1d[m1], R[m1, :1, :1])
        assert np.array_equal(P, np.swapaxes(P, 1, 2))
        if k % 50 == 0:
            # eigenvalues of the correlation matrix D^-1 P D^-1 (a congruence: positive
            # definite iff P is), which eigvalsh resolves even when the variances span 1e-12
            # to 1e9 (an unobserved axis without process noise grows without bound)
            d = np.sqrt(np.diagonal(P, axis1=1, axis2=2))
            ev = np.linalg.eigvalsh(P / (d[:, :, None] * d[:, None, :]))
            min_eig = min(min_eig, float(ev[:, 0].min()))
            assert (ev[:, 0] > 0).all(), (k, ev[:, 0])
            np.linalg.cholesky(P)  # LAPACK agrees: positive definite
            e = truth - x
            nees.append(np.einsum("ni,ni->n", e, np.linalg.solve(P, e[..., None])[..., 0]))
    assert min_eig > 0
    # consistency where double precision can hold it: with q = 0 and R = 1e-12 the claimed
    # position std falls below 1e-8 m, under the rounding of a coordinate of 1e7 m (ulp 1.9e-9
    # m, docs/reliability.md), so those tracks are overconfident by construction
    nees = np.stack(nees)[:, qs > 0]
    assert 3.6 < nees.mean() < 4.4, nees.mean()  # E[chi2_4] = 4


def test_entries_whose_products_overflow_are_rejected_with_the_detection_index():
    """R near the float maximum passes every other check, but H P H^T + R and the Joseph form
    would overflow to inf and NaN: the scan is refused, naming the detection."""
    from tracker import Detection, Tracker
    from tracker.errors import DetectionError
    from tracker.scan import MAX_MAGNITUDE

    t = Tracker()
    ok = Detection.make([0.0, 0.0], np.eye(2))
    for R in (np.eye(2) * 1e300, np.eye(2) * MAX_MAGNITUDE * 2):
        with pytest.raises(DetectionError, match=r"^detection 1: z or R has an entry beyond"):
            t.step(0.0, [ok, Detection.make([0.0, 0.0], R)])
    with pytest.raises(DetectionError, match=r"^detection 0: "):
        t.step(0.0, [Detection.make([1e200, 0.0], np.eye(2))])
    assert t.time is None and t.tracks == []
    t.step(0.0, [Detection.make([0.0, 0.0], np.eye(2) * MAX_MAGNITUDE)])  # at the limit: accepted


def test_a_non_finite_update_is_never_kept_or_returned():
    """A motion model whose process noise overflows over a long gap (q dt^3 / 3 beyond the float
    maximum): the step that would make a track's covariance inf or NaN raises, and the tracker
    keeps its last finite state."""
    from tracker import ConstantVelocity, Detection, Tracker
    from tracker.errors import InputError

    t = Tracker(motion=ConstantVelocity(q=1e300))
    scan = [Detection.make([0.0, 0.0], np.eye(2))]
    last = t.step(0.0, scan)
    with (
        np.errstate(over="ignore", invalid="ignore"),  # Q(dt) itself overflows
        pytest.raises(InputError, match=r"^scan: the prediction of track \d+ is not finite"),
    ):
        t.step(1e4, scan)
    assert t.time == 0.0 and [u.id for u in t.tracks] == [u.id for u in last]
    for tr in t.tracks:
        assert np.isfinite(tr.state).all() and np.isfinite(tr.covariance).all()
