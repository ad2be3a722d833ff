"""The Ornstein-Uhlenbeck velocity model against its closed forms in 120-digit arithmetic,
the integral of its Q by scipy's quadrature, the Kalman prediction of the stationary process,
constant velocity at k = 0, and its place in the configuration and an IMM set."""

from __future__ import annotations

from decimal import Decimal, localcontext

import numpy as np
import pytest
from scipy import integrate

from tracker import ConstantVelocity, OrnsteinUhlenbeck
from tracker.errors import InputError, ScenarioError
from tracker.filters.imm import ImmModels
from tracker.filters.motion import check_motion_model
from tracker.filters.motion.ornstein import OU_SERIES_BELOW


def close(a, b, rtol=1e-12):
    np.testing.assert_allclose(a, b, rtol=rtol, atol=0.0)


def _reference(k, dt):
    """F and Q (q = 1) of one axis: the closed forms in 120-digit arithmetic."""
    with localcontext() as ctx:
        ctx.prec = 120
        K, t = Decimal(k), Decimal(dt)
        u = K * t
        e, e2 = (-u).exp(), (-2 * u).exp()
        F = [[1, (1 - e) / K], [0, e]]
        q00 = (u - 2 * (1 - e) + (1 - e2) / 2) / K**3
        q01 = (1 - e) ** 2 / (2 * K**2)
        q11 = (1 - e2) / (2 * K)
        return np.array(F, dtype=float), np.array([[q00, q01], [q01, q11]], dtype=float)


@pytest.mark.parametrize("k", [1e-9, 1e-5, 1e-3, 0.05, 0.5, 3.0, 40.0])
@pytest.mark.parametrize("dt", [1e-3, 0.3, 1.0, 9.0, 1000.0])
def test_f_and_q_keep_their_digits_for_any_k_dt(k, dt):
    """Where the closed form of the position variance cancels (k dt down to 1e-12), F and Q
    are within a few ulps of the exact values."""
    F, Q = _reference(k, dt)
    m = OrnsteinUhlenbeck(k, 0.7, axes="x")
    close(m.F(dt), F, 1e-14)
    close(m.Q(dt), 0.7 * Q, 1e-13)


def test_q_is_the_integral_of_the_noise_gain_by_quadrature():
    """Q = q int_0^dt g(t) g(t)^T dt, g(t) = [(1 - e^-kt)/k, e^-kt] (scipy's quad)."""
    k, q, dt = 0.2, 1.3, 4.0

    def g(t):
        return np.array([-np.expm1(-k * t) / k, np.exp(-k * t)])

    want = np.array(
        [
            [integrate.quad(lambda t, i=i, j=j: q * g(t)[i] * g(t)[j], 0.0, dt)[0] for j in (0, 1)]
            for i in (0, 1)
        ]
    )
    close(OrnsteinUhlenbeck(k, q, axes="x").Q(dt), want, 1e-12)


def test_continuous_across_the_series_threshold_and_constant_velocity_at_k_zero():
    for u in (OU_SERIES_BELOW - 1e-12, OU_SERIES_BELOW + 1e-12):
        F, Q = _reference(u, 1.0)
        close(OrnsteinUhlenbeck(u, 1.0, axes="x").Q(1.0), Q, 1e-14)
        close(OrnsteinUhlenbeck(u, 1.0, axes="x").F(1.0), F, 1e-14)
    for dt in (0.1, 1.0, 7.3):
        cv = ConstantVelocity(q=0.7, axes="xyz")
        close(OrnsteinUhlenbeck(0.0, 0.7, axes="xyz").F(dt), cv.F(dt), 1e-15)
        close(OrnsteinUhlenbeck(0.0, 0.7, axes="xyz").Q(dt), cv.Q(dt), 1e-15)


def test_the_velocity_variance_tends_to_q_over_2k_and_steps_compose():
    """from_speed(tau, sigma): k = 1/tau, q = 2 k sigma^2, and the prediction of any state
    over a long coast has velocity variance sigma^2 (the process's stationary variance)
    where constant velocity's grows as q dt; two steps a and b predict as one of a + b."""
    m = OrnsteinUhlenbeck.from_speed(tau=30.0, sigma=4.0)
    assert m.k == pytest.approx(1.0 / 30.0, rel=1e-15) and m.q == pytest.approx(32.0 / 30.0)
    assert m.state.names == ("x", "y", "vx", "vy")
    P = np.eye(4)
    F, Q = m.F(3000.0), m.Q(3000.0)
    P1 = F @ P @ F.T + Q
    assert P1[2, 2] == pytest.approx(16.0, rel=1e-12) and P1[3, 3] == pytest.approx(16.0)
    # the position's variance grows as 2 sigma^2 tau t for t >> tau
    assert P1[0, 0] == pytest.approx(2 * 16.0 * 30.0 * 3000.0, rel=0.03)
    a, b = 0.7, 11.9
    close(m.F(b) @ m.F(a), m.F(a + b), 1e-14)
    close(m.F(b) @ m.Q(a) @ m.F(b).T + m.Q(b), m.Q(a + b), 1e-13)
    check_motion_model(m)
    assert not m.Q(0.0).any() and np.array_equal(m.F(0.0), np.eye(4))


def test_bad_parameters_name_their_key():
    for kwargs, key in (
        ({"k": -1.0, "q": 1.0}, "k"),
        ({"k": float("nan"), "q": 1.0}, "k"),
        ({"k": 0.1, "q": -1.0}, "q"),
        ({"k": 0.1, "q": 1.0, "axes": "xx"}, "axes"),
    ):
        with pytest.raises(InputError) as err:
            OrnsteinUhlenbeck(**kwargs)
        assert err.value.where == key
    with pytest.raises(InputError, match="tau"):
        OrnsteinUhlenbeck.from_speed(tau=0.0, sigma=1.0)


def test_it_joins_constant_velocity_models_in_an_imm_set_without_a_map():
    models = ImmModels(
        [ConstantVelocity(q=1e-4), OrnsteinUhlenbeck.from_speed(30.0, 5.0)], sojourn=[600, 30]
    )
    assert models.common.names == ("x", "y", "vx", "vy")


SCENARIO = """\
name: ou
seed: 1
timing: {frames: 4, dt: 1.0}
region: {x: [-500, 500], y: [-500, 500]}
targets:
  - {state: [0, 0, 2, 1], motion: {q: 0.01}}
sensors:
  - {name: radar, model: H1, p_d: 0.9, noise: {R: [[4, 0], [0, 4]]}}
tracker:
  strategy: gnn-assoll
  motion: MOTION
"""


def test_a_scenario_tracker_takes_the_model_by_k_and_q_or_tau_and_sigma():
    from tracker.runner.build import build_tracker
    from tracker.simulation.scenario import scenario_from_text

    def built(text):
        return build_tracker(scenario_from_text(SCENARIO.replace("MOTION", text))).motion

    assert built("{model: ou, k: 0.1, q: 0.5}") == OrnsteinUhlenbeck(0.1, 0.5)
    assert built("{model: ou, tau: 20, sigma: 3, axes: xy}") == OrnsteinUhlenbeck.from_speed(
        20.0, 3.0
    )
    for text, key in (
        ("{model: ou, k: 0.1}", "q"),
        ("{model: ou, k: 0.1, q: 1, tau: 3}", "tau"),
        ("{model: ou, tau: 0, sigma: 1}", "tau"),
        ("{model: ou, k: 0.1, q: 1, omega: 2}", "omega"),
    ):
        with pytest.raises(ScenarioError, match=key):
            built(text)
