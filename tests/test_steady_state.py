"""The closed-form steady-state prediction covariance (tracker.filters.steady_state) against
scipy's DARE solver and the Riccati recursion."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import solve_discrete_are

from tracker.errors import InputError
from tracker.filters.measurement import H1, H2
from tracker.filters.motion import cv_noise_gain, cv_transition
from tracker.filters.steady_state import steady_state_prediction_cov


def _rotated(d, angle):
    """Rot(angle) diag(d) Rot(angle)^T by matrix products (independent of the library)."""
    c, s = np.cos(angle), np.sin(angle)
    U = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)
    D = np.zeros(d.shape + (2,))
    D[..., 0, 0], D[..., 1, 1] = d[..., 0], d[..., 1]
    return U @ D @ np.swapaxes(U, -1, -2)


@pytest.mark.parametrize("model", [H1, H2], ids=["H1", "H2"])
def test_steady_state_equals_scipy_dare(model):
    rng = np.random.default_rng(3)
    n = 40
    dts = rng.uniform(0.02, 3.0, n)
    V = _rotated(10.0 ** rng.uniform(-3, 2, (n, 2)), rng.uniform(0, 2 * math.pi, n))
    R = _rotated(10.0 ** rng.uniform(-2, 2, (n, 2)), rng.uniform(0, 2 * math.pi, n))
    H = model.H
    for k in range(n):
        F, G = cv_transition(dts[k]), cv_noise_gain(dts[k])
        ref = solve_discrete_are(F.T, H.T, G @ V[k] @ G.T, R[k])
        got = steady_state_prediction_cov(dts[k], V[k], R[k], H)
        np.testing.assert_allclose(got, ref, rtol=1e-8, atol=1e-10 * np.abs(ref).max())


def test_steady_state_batched_equals_per_track_and_is_a_fixed_point():
    rng = np.random.default_rng(4)
    dt = 1.0
    V = _rotated(rng.uniform(0.001, 4, (3, 5, 2)), rng.uniform(0, 6.3, (3, 5)))
    R = _rotated(rng.uniform(0.01, 12, (3, 5, 2)), rng.uniform(0, 6.3, (3, 5)))
    P = steady_state_prediction_cov(dt, V, R, H2.H)
    assert P.shape == (3, 5, 4, 4)
    F, G, H = cv_transition(dt), cv_noise_gain(dt), H2.H
    for a in range(3):
        for b in range(5):
            p = P[a, b]
            S = H @ p @ H.T + R[a, b]
            nxt = F @ p @ F.T - F @ p @ H.T @ np.linalg.solve(S, H @ p @ F.T) + G @ V[a, b] @ G.T
            np.testing.assert_allclose(nxt, p, rtol=1e-9, atol=1e-12)
            np.testing.assert_allclose(p, steady_state_prediction_cov(dt, V[a, b], R[a, b], H))


def test_steady_state_is_the_limit_of_the_riccati_recursion():
    """Iterating the filter (predict, update) from a large P converges to the closed form."""
    dt, H = 0.5, H1.H
    V, R = np.array([[2.0, 0.3], [0.3, 0.5]]), np.array([[1.0, -0.2], [-0.2, 3.0]])
    F, G = cv_transition(dt), cv_noise_gain(dt)
    P = 1e4 * np.eye(4)
    for _ in range(500):
        S = H @ P @ H.T + R
        K = P @ H.T @ np.linalg.inv(S)
        P = F @ (P - K @ S @ K.T) @ F.T + G @ V @ G.T
    np.testing.assert_allclose(steady_state_prediction_cov(dt, V, R, H), P, rtol=1e-9)


def test_steady_state_names_the_bad_parameter():
    with pytest.raises(InputError) as info:
        steady_state_prediction_cov(1.0, np.eye(2), np.eye(2), np.eye(2, 4, 2))
    assert info.value.where == "H"
    with pytest.raises(InputError) as info:
        steady_state_prediction_cov(0.0, np.eye(2), np.eye(2))
    assert info.value.where == "dt"
