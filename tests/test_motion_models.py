"""Motion models (tracker.filters.motion) against independent numbers: Stone Soup 1.9.1's F and
Q (stored fixture tests/data/stonesoup_motion.json, recomputed live where stonesoup is
importable), filterpy's noise matrices, closed forms in 120-digit decimal arithmetic, central
finite differences, scipy's block_diag, and the 2-D constant-velocity formulas as they were."""

from __future__ import annotations

import importlib.util
import json
import math
from decimal import Decimal, localcontext
from pathlib import Path

import numpy as np
import pytest
from filterpy.common import Q_continuous_white_noise, Q_discrete_white_noise
from scipy.linalg import block_diag

from tracker.errors import InputError
from tracker.filters.gaussian import ExtendedKalmanFilter
from tracker.filters.motion import (
    STATE_DIM,
    Combined,
    ConstantAcceleration,
    ConstantVelocity,
    CoordinatedTurn,
    KnownTurnRate,
    LinearMotion,
    OrnsteinUhlenbeck,
    Singer,
    check_motion_model,
    cv_noise_gain,
    cv_process_noise,
    cv_process_noise_continuous,
    cv_transition,
    turn_term_derivatives,
)
from tracker.filters.state import CV_2D, StateLayout

ROOT = Path(__file__).resolve().parent.parent
FIXTURE = json.loads((ROOT / "tests" / "data" / "stonesoup_motion.json").read_text())
CASES = {c["name"]: c for c in FIXTURE["cases"]}
HAVE_STONESOUP = importlib.util.find_spec("stonesoup") is not None


def _fixture_script():  # the script that wrote the fixture: it recomputes a case live
    spec = importlib.util.spec_from_file_location(
        "stonesoup_motion_fixture", ROOT / "benchmarks" / "stonesoup_motion_fixture.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def ours(spec):
    """Our model of a fixture spec."""
    kind = spec["kind"]
    if kind == "cv":
        return ConstantVelocity(q=spec["q"], axes=spec["axes"])
    if kind == "ca":
        return ConstantAcceleration(q=spec["q"], axes=spec["axes"])
    if kind == "singer":
        return Singer(alpha=spec["alpha"], q=spec["q"], axes=spec["axes"])
    if kind == "ou":
        return OrnsteinUhlenbeck(k=spec["k"], q=spec["q"], axes=spec["axes"])
    if kind == "ktr":
        return KnownTurnRate(omega=spec["omega"], q=tuple(spec["q"]))
    if kind == "ct":
        return CoordinatedTurn(q=tuple(spec["q"]), q_omega=spec["q_omega"])
    assert kind == "combined"
    return Combined(*(ours(b) for b in spec["blocks"]))


def reference(name):
    """Stone Soup's values of case ``name``: computed now when stonesoup is importable, else
    the stored fixture."""
    if HAVE_STONESOUP:
        return _fixture_script().compute(CASES[name]["spec"])
    return CASES[name]


def close(a, b, rtol=1e-12):
    np.testing.assert_allclose(a, b, rtol=rtol, atol=0.0)


# ---------------------------------------------------------------------------------------------
# Stone Soup


def test_fixture_is_stonesoup_1_9_1():
    assert FIXTURE["stonesoup_version"] == "1.9.1"
    assert [e["dt"] for e in FIXTURE["cases"][0]["dt"]] == [0.1, 1.0, 7.3]


@pytest.mark.parametrize("name", sorted(CASES))
def test_F_and_Q_equal_stonesoup(name):
    """F(dt) and Q(dt) equal Stone Soup's to 1e-12 relative, entry by entry (zeros exactly),
    after the permutation from Stone Soup's order [x, vx, y, vy, ...] to ours."""
    ref = reference(name)
    model = ours(CASES[name]["spec"])
    perm = [model.state.index(n) for n in ref["names"]]
    assert sorted(perm) == list(range(model.state.dim))
    assert model.linear == ref["linear"]
    for entry in ref["dt"]:
        dt, idx = entry["dt"], np.ix_(perm, perm)
        close(model.Q(dt)[idx], entry["Q"])
        if ref["linear"]:
            close(model.F(dt)[idx], entry["F"])
        else:
            with pytest.raises(InputError, match="nonlinear"):
                model.F(dt)
        if "f" in entry:
            xs = np.asarray(entry["x"])
            x = np.empty_like(xs)
            x[:, perm] = xs
            close(model.f(x, dt)[:, perm], entry["f"])


@pytest.mark.skipif(not HAVE_STONESOUP, reason="stonesoup is not installed")
def test_fixture_is_what_stonesoup_computes_now():
    """The stored fixture is Stone Soup's output to a few units in the last place: numpy's and
    scipy's releases round some sums differently (1e-14 relative seen), a formula change is
    many orders above 1e-13."""
    script = _fixture_script()
    for case in FIXTURE["cases"]:
        live = script.compute(case["spec"])
        assert live["names"] == case["names"]
        for a, b in zip(live["dt"], case["dt"], strict=True):
            close(a["Q"], b["Q"], 1e-13)
            if a["F"] is not None:
                close(a["F"], b["F"], 1e-13)


# ---------------------------------------------------------------------------------------------
# filterpy


@pytest.mark.parametrize("axes", ["x", "xy", "xyz", "z", "yz"])
@pytest.mark.parametrize("dt", [0.1, 1.0, 7.3])
def test_noise_equals_filterpy(axes, dt):
    k = len(axes)
    kw = {"block_size": k, "order_by_dim": False}
    close(ConstantVelocity(q=0.3, axes=axes).Q(dt), Q_continuous_white_noise(2, dt, 0.3, **kw))
    close(
        ConstantVelocity(V=2.0 * np.eye(k), axes=axes).Q(dt),
        Q_discrete_white_noise(2, dt, 2.0, **kw),
    )
    close(ConstantAcceleration(q=0.3, axes=axes).Q(dt), Q_continuous_white_noise(3, dt, 0.3, **kw))
    close(
        ConstantAcceleration(V=2.0 * np.eye(k), axes=axes).Q(dt),
        Q_discrete_white_noise(3, dt, 2.0, **kw),
    )


def test_discrete_noise_with_correlated_V_is_G_V_Gt():
    dt, V = 0.7, np.array([[2.0, 0.3, -0.1], [0.3, 1.0, 0.2], [-0.1, 0.2, 0.5]])
    for model, g in (
        (ConstantVelocity, [dt**2 / 2, dt]),
        (ConstantAcceleration, [dt**2 / 2, dt, 1.0]),
    ):
        G = np.vstack([c * np.eye(3) for c in g])
        close(model(V=V, axes="xyz").Q(dt), G @ V @ G.T, 1e-14)
    F = np.eye(9)
    F[:3, 3:6] = F[3:6, 6:] = dt * np.eye(3)
    F[:3, 6:] = dt**2 / 2 * np.eye(3)
    close(ConstantAcceleration(V=V, axes="xyz").F(dt), F, 0)


# ---------------------------------------------------------------------------------------------
# The 2-D constant-velocity model is what it was


def _old_cv_transition(dt):
    F = np.eye(4)
    F[0, 2] = F[1, 3] = dt
    return F


def _old_cv_noise_gain(dt):
    return np.array([[dt * dt / 2.0, 0.0], [0.0, dt * dt / 2.0], [dt, 0.0], [0.0, dt]])


def _old_cv_process_noise(dt, V):
    G = _old_cv_noise_gain(dt)
    Q = G @ np.asarray(V, dtype=float) @ G.T
    return 0.5 * (Q + Q.T)


def _old_cv_process_noise_continuous(dt, q):
    return np.asarray(
        Q_continuous_white_noise(
            dim=2, dt=dt, spectral_density=q, block_size=2, order_by_dim=False
        ),
        dtype=float,
    )


@pytest.mark.parametrize("dt", [0.0, 0.1, 1, 1.0, 0.37, 7.3, 1e-9, 1e4])
def test_2d_constant_velocity_is_bit_identical_to_the_old_formulas(dt):
    V = np.array([[2.0, 0.5], [0.5, 1.0]])
    assert np.array_equal(cv_transition(dt), _old_cv_transition(dt))
    assert np.array_equal(cv_noise_gain(dt), _old_cv_noise_gain(dt))
    assert np.array_equal(cv_process_noise(dt, V), _old_cv_process_noise(dt, V))
    assert np.array_equal(
        cv_process_noise_continuous(dt, 0.3), _old_cv_process_noise_continuous(dt, 0.3)
    )
    for q in (0.3, 1.0, 1e-6):
        m = ConstantVelocity(q=q)
        assert np.array_equal(m.F(dt), _old_cv_transition(dt))
        assert np.array_equal(m.Q(dt), _old_cv_process_noise_continuous(float(dt), q))
    m = ConstantVelocity(V=V)
    assert np.array_equal(m.F(dt), _old_cv_transition(dt))
    assert np.array_equal(m.Q(dt), _old_cv_process_noise(float(dt), V))
    x = np.arange(12.0).reshape(3, 4)
    assert np.array_equal(m.f(x, dt), x @ _old_cv_transition(float(dt)).T)


def test_2d_constant_velocity_state_and_identity():
    m = ConstantVelocity(q=1.0)
    assert m.state is CV_2D and STATE_DIM == 4 and m.axes == "xy"
    assert ConstantVelocity(q=1) == ConstantVelocity(q=1.0) == ConstantVelocity(q=1.0, axes="xy")
    assert hash(ConstantVelocity(q=1)) == hash(ConstantVelocity(q=1.0))
    assert ConstantVelocity(q=1.0) != ConstantVelocity(q=1.0, axes="xyz")
    assert ConstantVelocity(V=np.eye(2)) == ConstantVelocity(V=[[1.0, 0.0], [0.0, 1.0]])
    assert ConstantVelocity(V=np.eye(2)) != ConstantVelocity(q=1.0)
    assert len({ConstantVelocity(q=1.0), ConstantVelocity(q=1), ConstantVelocity(q=2.0)}) == 2


# ---------------------------------------------------------------------------------------------
# States


def test_state_orders():
    names = {
        ConstantVelocity(q=1, axes="x"): "x vx",
        ConstantVelocity(q=1, axes="xyz"): "x y z vx vy vz",
        ConstantVelocity(q=1, axes="z"): "z vz",
        ConstantAcceleration(q=1): "x y vx vy ax ay",
        ConstantAcceleration(q=1, axes="xyz"): "x y z vx vy vz ax ay az",
        Singer(0.5, 1.0, axes="x"): "x vx ax",
        OrnsteinUhlenbeck(0.5, 1.0, axes="xyz"): "x y z vx vy vz",
        KnownTurnRate(0.1, 1.0): "x y vx vy",
        CoordinatedTurn(1.0, 0.01): "x y vx vy omega",
        Combined(ConstantVelocity(q=1, axes="x"), ConstantVelocity(q=1, axes="y")): "x vx y vy",
        Combined(CoordinatedTurn(1.0, 0.01), ConstantVelocity(q=0.1, axes="z")): (
            "x y vx vy omega z vz"
        ),
    }
    for model, expected in names.items():
        assert model.state.names == tuple(expected.split()), model
    s = ConstantAcceleration(q=1, axes="xyz").state
    assert s.position == (0, 1, 2) and s.velocity == (3, 4, 5) and s.acceleration == (6, 7, 8)


# ---------------------------------------------------------------------------------------------
# Singer against 120-digit closed forms


def _singer_reference(alpha, dt):
    """Singer's F and Q (q = 1) of one axis: the closed forms in 120-digit arithmetic."""
    with localcontext() as ctx:
        ctx.prec = 120
        K, t = Decimal(alpha), Decimal(dt)
        a = K * t
        e, e2 = (-a).exp(), (-2 * a).exp()
        F = [[1, t, (a - 1 + e) / K**2], [0, 1, (1 - e) / K], [0, 0, e]]
        q00 = (1 - e2 + 2 * a + 2 * a**3 / 3 - 2 * a**2 - 4 * a * e) / (2 * K**5)
        q01 = (a - 1 + e) ** 2 / (2 * K**4)
        q02 = (1 - e2 - 2 * a * e) / (2 * K**3)
        q11 = (2 * a - 4 * (1 - e) + 1 - e2) / (2 * K**3)
        q12 = (1 - e) ** 2 / (2 * K**2)
        q22 = (1 - e2) / (2 * K)
        Q = [[q00, q01, q02], [q01, q11, q12], [q02, q12, q22]]
        return np.array(F, dtype=float), np.array(Q, dtype=float)


@pytest.mark.parametrize("alpha", [1e-7, 1e-4, 0.01, 0.3, 1.0, 9.0])
@pytest.mark.parametrize("dt", [1e-3, 0.1, 1.0, 7.3])
def test_singer_keeps_its_digits_for_any_alpha_dt(alpha, dt):
    """Even where the closed forms cancel catastrophically (alpha dt down to 1e-10; Stone Soup
    loses 2 digits at alpha dt = 1e-7), F and Q are within a few ulps of the exact values."""
    F, Q = _singer_reference(alpha, dt)
    m = Singer(alpha, 2.0, axes="x")
    close(m.F(dt), F, 1e-14)
    close(m.Q(dt), 2.0 * Q, 1e-14)


def test_singer_is_continuous_across_the_series_threshold():
    for a in (1.0 - 1e-12, 1.0 + 1e-12):
        F, Q = _singer_reference(a, 1.0)
        close(Singer(a, 1.0, axes="x").Q(1.0), Q, 1e-14)
        close(Singer(a, 1.0, axes="x").F(1.0), F, 1e-14)


def test_singer_alpha_zero_is_constant_acceleration_and_from_maneuver():
    for dt in (0.1, 1.0, 7.3):
        close(
            Singer(0.0, 0.7, axes="xyz").F(dt), ConstantAcceleration(q=0.7, axes="xyz").F(dt), 1e-15
        )
        close(
            Singer(0.0, 0.7, axes="xyz").Q(dt), ConstantAcceleration(q=0.7, axes="xyz").Q(dt), 1e-15
        )
    m = Singer.from_maneuver(tau=20.0, sigma=3.0, axes="xy")
    assert (m.alpha, m.axes) == (0.05, "xy") and m.q == pytest.approx(0.9, rel=1e-15)
    # the steady-state acceleration variance of the Gauss-Markov process is sigma^2
    assert Singer(0.05, 0.9, axes="x").Q(1e4)[2, 2] == pytest.approx(9.0, rel=1e-12)


# ---------------------------------------------------------------------------------------------
# Turns


def _dsin_cos(t):
    """sin and cos of a Decimal by their series (|t| <= 4)."""
    s, c, term, n = Decimal(0), Decimal(0), Decimal(1), 0
    while True:
        if n % 2 == 0:
            c += term if n % 4 == 0 else -term
        else:
            s += term if n % 4 == 1 else -term
        n += 1
        term = term * t / n
        if abs(term) < Decimal(10) ** -70:
            return s, c


@pytest.mark.parametrize("theta", [1e-9, -1e-5, 1e-3, 0.2, -0.4999, 0.5001, 1.7, -3.0])
def test_turn_rate_derivatives_against_60_digit_references(theta):
    with localcontext() as ctx:
        ctx.prec = 80
        t = Decimal(theta)
        s, c = _dsin_cos(t)
        g1 = (t * c - s) / t**2
        g2 = (t * s - (1 - c)) / t**2
    a, b = turn_term_derivatives(theta)
    close(a, float(g1), 1e-13)
    close(b, float(g2), 1e-13)


def test_known_turn_rate_zero_is_constant_velocity():
    cv = ConstantVelocity(q=0.4)
    m = KnownTurnRate(0.0, 0.4)
    for dt in (0.0, 0.1, 1.0, 7.3):
        assert np.array_equal(m.F(dt), cv.F(dt))
        close(m.Q(dt), cv.Q(dt), 1e-15)
        assert np.all(np.isfinite(KnownTurnRate(1e-300, 0.4).F(dt)))
        w = 1e-12  # to first order in w dt: a rotation of the velocity by w dt
        first = np.array(
            [[0, 0, 0, -(dt**2) / 2], [0, 0, dt**2 / 2, 0], [0, 0, 0, -dt], [0, 0, dt, 0]]
        )
        close(KnownTurnRate(w, 0.4).F(dt), cv.F(dt) + w * first, 1e-12)


def test_known_turn_rate_turns_the_velocity():
    omega, dt = 0.3, 2.0
    F = KnownTurnRate(omega, 1.0).F(dt)
    R = F[2:, 2:]
    np.testing.assert_allclose(R @ R.T, np.eye(2), rtol=0, atol=1e-15)
    close(math.atan2(R[1, 0], R[0, 0]), omega * dt, 1e-15)
    # the position moves along the arc: radius v / omega about the centre of the turn
    x = np.array([0.0, 0.0, 10.0, 0.0])
    p = F @ x
    close(
        p[:2], [10 / omega * math.sin(omega * dt), 10 / omega * (1 - math.cos(omega * dt))], 1e-14
    )


def _ct_states():
    rng = np.random.default_rng(5)
    x = rng.normal(size=(4, 3, 5)) * [50.0, 50.0, 20.0, 20.0, 0.3]
    x[0, 0, 4] = 0.0
    x[0, 1, 4] = 1e-9
    x[0, 2, 4] = -2e-7
    x[1, 0, 4] = 0.5 / 1.3  # |theta| at the series threshold for dt = 1.3
    return x


@pytest.mark.parametrize("dt", [0.1, 1.3, 7.3])
def test_coordinated_turn_jacobian_is_central_differences(dt):
    m = CoordinatedTurn(1.0, 0.01)
    x = _ct_states()
    J = m.jacobian(x, dt)
    assert J.shape == (4, 3, 5, 5)
    for i in range(5):
        h = 1e-6 * (1.0 if i == 4 else 10.0)
        e = np.zeros(5)
        e[i] = h
        fd = (m.f(x + e, dt) - m.f(x - e, dt)) / (2 * h)
        scale = np.abs(fd).max() + 1.0
        assert np.abs(J[..., :, i] - fd).max() <= 1e-7 * scale * max(dt, 1.0) ** 2, i


def test_coordinated_turn_at_zero_rate():
    m = CoordinatedTurn(1.0, 0.01)
    x = np.array([[1.0, 2.0, 3.0, -4.0, 0.0]])
    dt = 2.0
    assert np.array_equal(m.f(x, dt)[:, :4], x[:, :4] @ ConstantVelocity(q=1.0).F(dt).T)
    J = m.jacobian(x, dt)[0]
    assert np.all(np.isfinite(J))
    close(J[:4, :4], ConstantVelocity(q=1.0).F(dt), 0)
    close(J[:4, 4], [4.0 * dt**2 / 2, 3.0 * dt**2 / 2, 4.0 * dt, 3.0 * dt], 1e-15)
    for w in (1e-300, 1e-12, -1e-9):
        y = x.copy()
        y[0, 4] = w
        close(m.f(y, dt)[:, :4], x[:, :4] @ ConstantVelocity(q=1.0).F(dt).T, 1e-8)


def test_coordinated_turn_f_is_known_turn_rate_F():
    m = CoordinatedTurn(1.0, 0.01)
    x = _ct_states().reshape(-1, 5)
    for dt in (0.1, 1.0, 7.3):
        fx = m.f(x, dt)
        for row, out in zip(x, fx, strict=True):
            close(out[:4], KnownTurnRate(row[4], 1.0).F(dt) @ row[:4], 1e-13)
            assert out[4] == row[4]


def test_coordinated_turn_noise_and_nonlinearity():
    m = CoordinatedTurn((0.5, 0.9), 0.02)
    assert not m.linear
    close(m.Q(3.0)[:4, :4], KnownTurnRate(0.2, (0.5, 0.9)).Q(3.0), 0)
    assert m.Q(3.0)[4, 4] == pytest.approx(0.06) and not m.Q(3.0)[4, :4].any()
    with pytest.raises(InputError, match="no F") as exc:
        m.F(1.0)
    assert exc.value.where == "motion"


# ---------------------------------------------------------------------------------------------
# Combined


def test_combined_is_block_diagonal():
    blocks = (CoordinatedTurn((0.5, 0.9), 0.01), ConstantVelocity(q=0.1, axes="z"))
    m = Combined(*blocks)
    assert not m.linear and m.state.dim == 7
    x = np.random.default_rng(2).normal(size=(3, 7))
    for dt in (0.1, 1.0, 7.3):
        close(m.Q(dt), block_diag(*(b.Q(dt) for b in blocks)), 0)
        close(m.f(x, dt), np.hstack([blocks[0].f(x[:, :5], dt), blocks[1].f(x[:, 5:], dt)]), 0)
        J = m.jacobian(x, dt)
        for i in range(3):
            close(J[i], block_diag(blocks[0].jacobian(x[i : i + 1, :5], dt)[0], blocks[1].F(dt)), 0)
    with pytest.raises(InputError, match="nonlinear block"):
        m.F(1.0)
    lin = Combined(KnownTurnRate(0.2, 1.0), ConstantAcceleration(q=1.0, axes="z"))
    assert lin.linear
    for dt in (0.1, 7.3):
        close(
            lin.F(dt),
            block_diag(KnownTurnRate(0.2, 1.0).F(dt), ConstantAcceleration(q=1.0, axes="z").F(dt)),
            0,
        )
        close(lin.jacobian(x[:, :7], dt)[1], lin.F(dt), 0)
    assert Combined(*blocks) == m and hash(Combined(*blocks)) == hash(m)
    assert m != Combined(blocks[0], ConstantVelocity(q=0.2, axes="z"))
    assert repr(m).startswith("Combined(CoordinatedTurn(")


def test_ekf_predicts_with_nonlinear_and_combined_models():
    m = Combined(CoordinatedTurn(1.0, 0.01), ConstantVelocity(q=0.1, axes="z"))
    x = np.array([[0.0, 0.0, 10.0, 0.0, 0.1, 100.0, 1.0]])
    P = np.eye(7)[None]
    xp, Pp = ExtendedKalmanFilter().predict(m, x, P, 1.0)
    close(xp, m.f(x, 1.0), 0)
    J = m.jacobian(x, 1.0)[0]
    close(Pp[0], J @ J.T + m.Q(1.0), 1e-14)
    check_motion_model(m)


# ---------------------------------------------------------------------------------------------
# Every model


def _all_models():
    return [
        ConstantVelocity(q=0.3),
        ConstantVelocity(V=[[1.0, 0.2], [0.2, 0.5]]),
        ConstantVelocity(q=0.3, axes="xyz"),
        ConstantVelocity(q=0.3, axes="x"),
        ConstantAcceleration(q=0.3),
        ConstantAcceleration(V=np.eye(3), axes="xyz"),
        Singer(0.2, 1.0),
        Singer(0.0, 1.0, axes="xyz"),
        OrnsteinUhlenbeck(0.05, 1.0),
        OrnsteinUhlenbeck(2.0, 0.3, axes="xyz"),
        KnownTurnRate(-0.4, (1.0, 2.0)),
        CoordinatedTurn(1.0, 0.01),
        Combined(ConstantVelocity(q=1, axes="x"), ConstantVelocity(q=1, axes="y")),
        Combined(CoordinatedTurn(1.0, 0.01), ConstantVelocity(q=0.1, axes="z")),
        LinearMotion(ConstantVelocity(q=1.0).F, ConstantVelocity(q=1.0).Q, ("x", "y", "vx", "vy")),
    ]


@pytest.mark.parametrize("model", _all_models(), ids=lambda m: type(m).__name__)
def test_every_model_checks_memoises_and_is_psd(model):
    check_motion_model(model)
    d = model.state.dim
    assert model.Q(0.0).shape == (d, d)
    assert not model.Q(0.0).any()  # a second scan at the same time adds no noise
    np.testing.assert_array_equal(model.jacobian(np.zeros((1, d)), 0.0)[0], np.eye(d))
    for dt in (0.1, 1.0, 7.3):
        Q = model.Q(dt)
        assert Q is model.Q(dt) and not Q.flags.writeable
        assert np.array_equal(Q, Q.T)
        assert np.linalg.eigvalsh(Q).min() >= -1e-12 * np.abs(Q).max()
        if model.linear:
            assert model.F(dt) is model.F(dt) and not model.F(dt).flags.writeable
            x = np.ones((2, d))
            close(model.f(x, dt), x @ model.F(dt).T, 1e-15)
            assert model.jacobian(x, dt).shape == (2, d, d)
    if model.linear:
        close(model.F(0.0), np.eye(d), 0)
    else:
        x = np.linspace(-1.0, 1.0, 3 * d).reshape(3, d)
        close(model.f(x, 0.0), x, 0)
    assert model == model and hash(model) == hash(model)


def test_memo_is_bounded():
    m = ConstantVelocity(q=1.0)
    for i in range(100):
        m.Q(float(i))
    assert len(m._memo) <= 8


# ---------------------------------------------------------------------------------------------
# Mistakes


@pytest.mark.parametrize(
    "make, where, message",
    [
        (lambda: ConstantVelocity(q=-1), "q", "finite and >= 0"),
        (lambda: ConstantVelocity(q=float("nan")), "q", "finite"),
        (lambda: ConstantVelocity(q=float("inf"), axes="xyz"), "q", "finite"),
        (lambda: ConstantVelocity(q=True), "q", "finite"),
        (lambda: ConstantVelocity(q="1"), "q", "finite"),
        (lambda: ConstantVelocity(), "motion", "exactly one of q or V"),
        (lambda: ConstantVelocity(q=1.0, V=np.eye(2)), "motion", "exactly one of q or V"),
        (lambda: ConstantVelocity(V=[[1.0, 0.0]]), "V", "2x2"),
        (lambda: ConstantVelocity(V=np.eye(2), axes="xyz"), "V", "3x3"),
        (lambda: ConstantVelocity(V=[[1.0, float("nan")], [0.0, 1.0]]), "V", "finite"),
        (lambda: ConstantVelocity(q=1.0, axes="xw"), "axes", "unknown axis 'w'"),
        (lambda: ConstantVelocity(q=1.0, axes="xx"), "axes", "'x' repeated"),
        (lambda: ConstantVelocity(q=1.0, axes=""), "axes", "non-empty"),
        (lambda: ConstantVelocity(q=1.0, axes="yx"), "axes", "order x, y, z"),
        (lambda: ConstantVelocity(q=1.0, axes=("x", "y")), "axes", "string"),
        (lambda: ConstantAcceleration(q=-0.1), "q", ">= 0"),
        (lambda: ConstantAcceleration(V=np.eye(2), axes="x"), "V", "1x1"),
        (lambda: ConstantAcceleration(q=1.0, axes="xyzz"), "axes", "repeated"),
        (lambda: Singer(-0.1, 1.0), "alpha", ">= 0"),
        (lambda: Singer(float("inf"), 1.0), "alpha", "finite"),
        (lambda: Singer(0.1, -1.0), "q", ">= 0"),
        (lambda: Singer(0.1, 1.0, axes="q"), "axes", "unknown axis"),
        (lambda: Singer.from_maneuver(0.0, 1.0), "tau", "> 0"),
        (lambda: Singer.from_maneuver(1.0, float("nan")), "sigma", "finite"),
        (lambda: KnownTurnRate(float("inf"), 1.0), "omega", "turn rate must be finite"),
        (lambda: KnownTurnRate(float("nan"), 1.0), "omega", "turn rate must be finite"),
        (lambda: KnownTurnRate(None, 1.0), "omega", "turn rate"),
        (lambda: KnownTurnRate(0.1, -1.0), "q", ">= 0"),
        (lambda: KnownTurnRate(0.1, (1.0, -1.0)), "q", ">= 0"),
        (lambda: KnownTurnRate(0.1, (1.0, 2.0, 3.0)), "q", "pair"),
        (lambda: KnownTurnRate(0.1, "ab"), "q", "pair"),
        (lambda: CoordinatedTurn(-1.0, 0.1), "q", ">= 0"),
        (lambda: CoordinatedTurn(1.0, -0.1), "q_omega", ">= 0"),
        (lambda: CoordinatedTurn(1.0, float("nan")), "q_omega", "finite"),
        (lambda: Combined(), "blocks", "at least one"),
        (lambda: Combined(ConstantVelocity(q=1.0), "cv"), "blocks", "block 1 must be a motion"),
        (
            lambda: Combined(ConstantVelocity(q=1.0), ConstantVelocity(q=1.0, axes="y")),
            "blocks",
            "the entry 'y' is in block 0",
        ),
        (
            lambda: Combined(CoordinatedTurn(1.0, 0.1), KnownTurnRate(0.1, 1.0)),
            "blocks",
            "the entry 'x'",
        ),
        (lambda: LinearMotion(np.eye(4), lambda dt: np.eye(4), CV_2D), "F", "function of dt"),
        (lambda: LinearMotion(lambda dt: np.eye(4), None, CV_2D), "Q", "function of dt"),
        (lambda: LinearMotion(lambda dt: np.eye(4), lambda dt: np.eye(4), "xy"), "state", "entry"),
    ],
)
def test_bad_parameters_name_their_argument(make, where, message):
    with pytest.raises(InputError, match=message) as exc:
        make()
    assert exc.value.where == where


def _user(F, Q, state=CV_2D):
    return LinearMotion(lambda dt: F, lambda dt: Q, state)


class _Nonlinear:
    """A user's nonlinear model with a bad f."""

    state = CV_2D
    linear = False

    def F(self, dt):
        raise InputError("no F", "motion")

    def Q(self, dt):
        return np.eye(4)

    def f(self, x, dt):
        return x[..., :3]

    def jacobian(self, x, dt):
        return np.zeros(x.shape + (4,))


class _Turning(_Nonlinear):
    omega = float("nan")

    def f(self, x, dt):
        return x


def _failing_Q(dt):
    raise ZeroDivisionError("boom")


@pytest.mark.parametrize(
    "model, message",
    [
        ("cv", "must be a motion model"),
        (
            _user(np.eye(4), np.eye(6), StateLayout(("x", "y", "z", "vx", "vy", "vz"))),
            r"F has shape \(4, 4\), the state \[x, y, z, vx, vy, vz\] has 6 entries",
        ),
        (_user(np.eye(4), np.eye(3)), r"Q has shape \(3, 3\), the state \[x, y, vx, vy\] has 4"),
        (_user(np.full((4, 4), np.inf), np.eye(4)), "F has entries that are not finite"),
        (_user(np.eye(4), np.triu(np.ones((4, 4)))), "Q is not symmetric"),
        (_user(np.eye(4), -np.eye(4)), "Q is not positive semi-definite"),
        (_user(np.eye(4), np.diag([1.0, 1.0, np.nan, 1.0])), "Q has entries that are not finite"),
        (LinearMotion(lambda dt: np.eye(4), _failing_Q, CV_2D), "Q.*failed: ZeroDivisionError"),
        (ConstantVelocity(q=1.0, axes="z"), "positions x, x-y or x-y-z"),
        (_Nonlinear(), r"f of states \(2, 4\) must be finite of shape \(2, 4\)"),
        (_Turning(), "turn rate omega must be finite"),
    ],
    ids=lambda v: v if isinstance(v, str) else type(v).__name__,
)
def test_check_motion_model_says_what_is_wrong(model, message):
    with pytest.raises(InputError, match=message) as exc:
        check_motion_model(model, "tracker.motion")
    assert exc.value.where == "tracker.motion"


def test_constant_velocity_and_acceleration_are_values_of_their_own_class():
    """The two models share their parameters (q or V, axes) but not their identity: equal
    parameters of different models are different values, and each names itself."""
    cv, ca = ConstantVelocity(q=1.0), ConstantAcceleration(q=1.0)
    assert cv != ca and cv == ConstantVelocity(q=1.0) and hash(cv) == hash(ConstantVelocity(q=1.0))
    assert repr(cv) == "ConstantVelocity(q=1.0, V=None, axes='xy')"
    assert repr(ca) == "ConstantAcceleration(q=1.0, V=None, axes='xy')"
    assert (cv.state.dim, ca.state.dim) == (4, 6)
    with pytest.raises(InputError, match="ConstantAcceleration needs exactly one of q or V"):
        ConstantAcceleration()
