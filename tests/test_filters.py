"""Kalman prediction/update: hand-worked closed form, filterpy equality, motion model forms."""

import numpy as np
import pytest
from conftest import random_spd

from tracker.filters import filterpy_backend, kalman
from tracker.filters.measurement import H1, H2, H11, RangeBearing, measurement_model
from tracker.filters.motion import (
    ConstantVelocity,
    cv_noise_gain,
    cv_process_noise,
    cv_process_noise_continuous,
    cv_transition,
)


def test_hand_worked_predict_and_update():
    # x = [0, 0, 1, 0], P = I, dt = 1, V = I (discrete white-noise acceleration)
    x = np.array([[0.0, 0.0, 1.0, 0.0]])
    P = np.eye(4)[None]
    F, Q = cv_transition(1.0), cv_process_noise(1.0, np.eye(2))
    xp, Pp = kalman.predict(x, P, F, Q)
    np.testing.assert_allclose(xp[0], [1, 0, 1, 0])
    np.testing.assert_allclose(
        Pp[0], [[2.25, 0, 1.5, 0], [0, 2.25, 0, 1.5], [1.5, 0, 2, 0], [0, 1.5, 0, 2]]
    )
    # z = [2, 1], R = 0.75 I -> S = 3 I, K = [[.75, 0], [0, .75], [.5, 0], [0, .5]]
    R = 0.75 * np.eye(2)
    dz = np.array([[2.0, 1.0]]) - H1.h(xp)
    xu, Pu = kalman.update(xp, Pp, dz, H1.jacobian(xp), R[None])
    np.testing.assert_allclose(xu[0], [1.75, 0.75, 1.5, 0.5])
    np.testing.assert_allclose(
        Pu[0],
        [[9 / 16, 0, 3 / 8, 0], [0, 9 / 16, 0, 3 / 8], [3 / 8, 0, 5 / 4, 0], [0, 3 / 8, 0, 5 / 4]],
    )


def test_noise_models_closed_form():
    dt, q = 2.0, 0.05
    blk = q * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
    ref = np.zeros((4, 4))
    for axis in (0, 1):
        idx = np.ix_([axis, axis + 2], [axis, axis + 2])
        ref[idx] = blk
    np.testing.assert_allclose(cv_process_noise_continuous(dt, q), ref)
    G = cv_noise_gain(dt)
    np.testing.assert_allclose(G, [[2, 0], [0, 2], [2, 0], [0, 2]])
    V = np.array([[2.0, 0.5], [0.5, 1.0]])
    np.testing.assert_allclose(cv_process_noise(dt, V), G @ V @ G.T)
    np.testing.assert_allclose(ConstantVelocity(q=0.0).Q(dt), 0.0)
    np.testing.assert_allclose(ConstantVelocity(q=1.0).F(0.0), np.eye(4))


def test_batched_equals_filterpy_linear(rng):
    n = 6
    x = rng.normal(size=(n, 4)) * 10
    P = random_spd(rng, 4, (n,))
    F, Q = cv_transition(0.7), cv_process_noise_continuous(0.7, 0.3)
    a, b = kalman.predict(x, P, F, Q), filterpy_backend.predict(x, P, F, Q)
    np.testing.assert_allclose(a[0], b[0], atol=1e-12)
    np.testing.assert_allclose(a[1], b[1], atol=1e-12)
    for model in (H1, H2, H11, measurement_model([[1.0, 0.5, 0.1, 0.0]])):
        z = rng.normal(size=(n, model.dim))
        R = random_spd(rng, model.dim, (n,))
        xu, Pu = kalman.update(x, P, model.residual(z, model.h(x)), model.jacobian(x), R)
        for i in range(n):
            xr, Pr = filterpy_backend.update_one(x[i], P[i], z[i], R[i], model)
            np.testing.assert_allclose(xu[i], xr, atol=1e-10)
            np.testing.assert_allclose(Pu[i], Pr, atol=1e-10)


def test_batched_equals_filterpy_ekf_range_bearing(rng):
    model = RangeBearing(position=(50.0, -20.0))
    n = 5
    x = rng.normal(size=(n, 4)) * 100
    P = random_spd(rng, 4, (n,))
    z = model.h(x) + rng.normal(size=(n, 2)) * [1.0, 0.01]
    R = np.broadcast_to(np.diag([1.0, 1e-4]), (n, 2, 2))
    xu, Pu = kalman.update(x, P, model.residual(z, model.h(x)), model.jacobian(x), R)
    for i in range(n):
        xr, Pr = filterpy_backend.update_one(x[i], P[i], z[i], R[i], model)
        np.testing.assert_allclose(xu[i], xr, atol=1e-9)
        np.testing.assert_allclose(Pu[i], Pr, atol=1e-9)


def test_range_bearing_jacobian_matches_finite_differences(rng):
    model = RangeBearing(position=(3.0, 4.0))
    x = np.array([10.0, -7.0, 1.0, 2.0])
    eps = 1e-6
    J = np.stack(
        [(model.h(x + eps * e) - model.h(x - eps * e)) / (2 * eps) for e in np.eye(4)], axis=1
    )
    np.testing.assert_allclose(model.jacobian(x), J, atol=1e-8)


def test_bearing_residual_wraps():
    model = RangeBearing()
    d = model.residual(np.array([1.0, np.pi - 0.01]), np.array([1.0, -np.pi + 0.01]))
    assert d[1] == pytest.approx(-0.02)


def test_fifty_cycles_stay_with_filterpy_and_positive_definite(rng):
    """50 predict/update cycles of three tracks stay equal to filterpy's KalmanFilter run on the
    same measurements (which neither batches nor symmetrises), and positive definite."""
    from filterpy.kalman import KalmanFilter

    x = rng.normal(size=(3, 4))
    P = random_spd(rng, 4, (3,))
    F, Q = cv_transition(1.0), cv_process_noise_continuous(1.0, 0.1)
    refs = []
    for i in range(3):
        kf = KalmanFilter(dim_x=4, dim_z=2)
        kf.x, kf.P, kf.F, kf.Q, kf.H, kf.R = (
            x[i].copy(),
            P[i].copy(),
            F,
            Q,
            H1.jacobian(x[i]),
            np.eye(2),
        )
        refs.append(kf)
    for _ in range(50):
        x, P = kalman.predict(x, P, F, Q)
        z = H1.h(x) + rng.normal(size=(3, 2))
        x, P = kalman.update(
            x, P, z - H1.h(x), H1.jacobian(x), np.broadcast_to(np.eye(2), (3, 2, 2))
        )
        for i, kf in enumerate(refs):
            kf.predict()
            kf.update(z[i])
            np.testing.assert_allclose(x[i], kf.x, rtol=1e-9, atol=1e-9)
            np.testing.assert_allclose(P[i], kf.P, rtol=1e-9, atol=1e-12)
        assert np.linalg.eigvalsh(P).min() > 0


@pytest.mark.parametrize("dense_max", [1 << 16, 0])
def test_mixture_moments_hand_worked(dense_max, monkeypatch):
    """Two tracks of one entry: track 0 is 1/2 N(0, 1) + 1/2 N(2, 1/2), whose mean is 1 and
    variance 1/2 (1 + 1) + 1/2 (1/2 + 1) = 1.75; track 1 has no alternative and keeps N(5, 3)
    (the sums as a dense product and as segment sums)."""
    from tracker.filters import pda

    monkeypatch.setattr(pda, "DENSE_WEIGHTS_MAX", dense_max)
    x, P = np.array([[0.0], [5.0]]), np.array([[[1.0]], [[3.0]]])
    xj, Pj = np.array([[2.0]]), np.array([[[0.5]]])
    x_new, P_new = pda.mixture_moments(
        x, P, np.array([0.5, 1.0]), np.array([0]), np.array([0.5]), xj, Pj
    )
    np.testing.assert_allclose(x_new, [[1.0], [5.0]], rtol=0, atol=1e-15)
    np.testing.assert_allclose(P_new, [[[1.75]], [[3.0]]], rtol=0, atol=1e-15)
