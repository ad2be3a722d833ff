"""The Filter component: the batched Kalman, extended and unscented filters equal filterpy's
per-track filters (FilterpyFilter, and filterpy objects driven directly) over long runs, on 2-D
and 3-D states, linear and nonlinear motion and measurement models, several tracks at once."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from conftest import random_spd
from filterpy.kalman import ExtendedKalmanFilter as FilterpyEKF
from filterpy.kalman import KalmanFilter as FilterpyKF
from filterpy.kalman import MerweScaledSigmaPoints
from filterpy.kalman import UnscentedKalmanFilter as FilterpyUKF
from scipy.stats import multivariate_normal

from tracker.errors import InputError
from tracker.filters.filterpy_backend import FilterpyFilter
from tracker.filters.gaussian import ExtendedKalmanFilter, Filter
from tracker.filters.measurement import H1, LinearMeasurement, RangeBearing
from tracker.filters.motion import ConstantVelocity
from tracker.filters.registry import make_filter
from tracker.filters.state import CV_2D, StateLayout
from tracker.filters.unscented import UnscentedKalmanFilter, merwe_weights
from tracker.linalg import LOG_2PI, cholesky_lower, log_det_from_cholesky, solve_lower

STEPS = 200
TOL = 1e-9
#: The log-likelihoods are compared with scipy's and filterpy's every LL_EVERY-th step.
LL_EVERY = 10

CV_3D = StateLayout(("x", "y", "z", "vx", "vy", "vz"))
CT_2D = StateLayout(("x", "y", "vx", "vy", "omega"))
CT_3D = StateLayout(("x", "y", "z", "vx", "vy", "vz", "omega"))


def _wrap(a):
    return (np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi


def _white_acceleration(state: StateLayout, dt: float, q: float) -> np.ndarray:
    """Q of continuous white acceleration of density q along every axis of ``state``."""
    Q = np.zeros((state.dim, state.dim))
    blk = q * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
    for p, v in zip(state.position, state.velocity, strict=True):
        Q[np.ix_([p, v], [p, v])] = blk
    return Q


# ---------------------------------------------------------------------------------------------
# Test-local models satisfying the MotionModel / MeasurementModel protocols


@dataclass(frozen=True)
class ConstantVelocity3D:
    """Constant velocity on [x, y, z, vx, vy, vz], white acceleration of density q."""

    q: float = 0.3

    @property
    def state(self) -> StateLayout:
        return CV_3D

    @property
    def linear(self) -> bool:
        return True

    def F(self, dt):
        F = np.eye(6)
        F[0, 3] = F[1, 4] = F[2, 5] = dt
        return F

    def Q(self, dt):
        return _white_acceleration(CV_3D, dt, self.q)

    def f(self, x, dt):
        return np.asarray(x) @ self.F(dt).T

    def jacobian(self, x, dt):
        return np.broadcast_to(self.F(dt), np.shape(x)[:-1] + (6, 6))


@dataclass(frozen=True)
class CoordinatedTurn:
    """Coordinated turn in the x-y plane at the turn rate omega of the state (nonlinear), with
    constant vertical velocity on a 3-D state; white acceleration q, turn-rate noise q_omega."""

    three_d: bool = False
    q: float = 0.2
    q_omega: float = 1e-5

    @property
    def state(self) -> StateLayout:
        return CT_3D if self.three_d else CT_2D

    @property
    def linear(self) -> bool:
        return False

    def F(self, dt):
        raise AssertionError("F of a nonlinear motion model is not used")

    def Q(self, dt):
        s = self.state
        Q = _white_acceleration(s, dt, self.q)
        w = s.index("omega")
        Q[w, w] = self.q_omega * dt
        return Q

    def _idx(self):
        return (0, 1, 3, 4, 6) if self.three_d else (0, 1, 2, 3, 4)

    @staticmethod
    def _coefficients(w, dt):
        """a = sin(w dt) / w, b = (1 - cos(w dt)) / w, their derivatives in w, sin(w dt) and
        cos(w dt); power series for |w dt| < 1e-2, where the closed forms lose digits."""
        if np.ndim(w) == 0:  # one state (filterpy's objects): scalar arithmetic
            return CoordinatedTurn._scalar_coefficients(float(w), dt)
        wt = w * dt
        small = np.abs(wt) < 1e-2
        ws = np.where(small, 1.0, w)
        s, c, h = np.sin(ws * dt), np.cos(ws * dt), 2 * np.sin(ws * dt / 2) ** 2
        u = wt * wt
        a = np.where(small, dt * (1 - u / 6 * (1 - u / 20 * (1 - u / 42))), s / ws)
        b = np.where(small, wt * dt / 2 * (1 - u / 12 * (1 - u / 30 * (1 - u / 56))), h / ws)
        da = np.where(
            small, -w * dt**3 / 3 * (1 - u / 10 * (1 - u / 28)), (ws * dt * c - s) / ws**2
        )
        db = np.where(
            small,
            dt * dt / 2 * (1 - u / 4 * (1 - u / 18 * (1 - u / 40))),
            (ws * dt * s - h) / ws**2,
        )
        return a, b, da, db, np.sin(wt), np.cos(wt)

    @staticmethod
    def _scalar_coefficients(w, dt):
        wt = w * dt
        s, c = math.sin(wt), math.cos(wt)
        if abs(wt) >= 1e-2:
            h = 2 * math.sin(wt / 2) ** 2
            return s / w, h / w, (wt * c - s) / w**2, (wt * s - h) / w**2, s, c
        u = wt * wt
        return (
            dt * (1 - u / 6 * (1 - u / 20 * (1 - u / 42))),
            wt * dt / 2 * (1 - u / 12 * (1 - u / 30 * (1 - u / 56))),
            -w * dt**3 / 3 * (1 - u / 10 * (1 - u / 28)),
            dt * dt / 2 * (1 - u / 4 * (1 - u / 18 * (1 - u / 40))),
            s,
            c,
        )

    def f(self, x, dt):
        x = np.asarray(x, dtype=float)
        ix, iy, ivx, ivy, iw = self._idx()
        vx, vy = x[..., ivx], x[..., ivy]
        a, b, _, _, s, c = self._coefficients(x[..., iw], dt)
        out = x.copy()
        out[..., ix] = x[..., ix] + a * vx - b * vy
        out[..., iy] = x[..., iy] + b * vx + a * vy
        out[..., ivx] = c * vx - s * vy
        out[..., ivy] = s * vx + c * vy
        if self.three_d:
            out[..., 2] = x[..., 2] + dt * x[..., 5]
        return out

    def jacobian(self, x, dt):
        x = np.asarray(x, dtype=float)
        d = self.state.dim
        ix, iy, ivx, ivy, iw = self._idx()
        vx, vy = x[..., ivx], x[..., ivy]
        a, b, da, db, s, c = self._coefficients(x[..., iw], dt)
        J = np.broadcast_to(np.eye(d), x.shape[:-1] + (d, d)).copy()
        J[..., ix, ivx], J[..., ix, ivy], J[..., ix, iw] = a, -b, da * vx - db * vy
        J[..., iy, ivx], J[..., iy, ivy], J[..., iy, iw] = b, a, db * vx + da * vy
        J[..., ivx, ivx], J[..., ivx, ivy], J[..., ivx, iw] = c, -s, -dt * (s * vx + c * vy)
        J[..., ivy, ivx], J[..., ivy, ivy], J[..., ivy, iw] = s, c, dt * (c * vx - s * vy)
        if self.three_d:
            J[..., 2, 5] = dt
        return J


@dataclass(frozen=True)
class RangeAzimuthElevation:
    """A 3-D radar at ``position``: z = [range, azimuth, elevation] (azimuth wrapped)."""

    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    name: str = "range-azimuth-elevation"
    state: StateLayout = CV_3D

    @property
    def dim(self) -> int:
        return 3

    @property
    def linear(self) -> bool:
        return False

    def for_state(self, state):
        return self if state == self.state else RangeAzimuthElevation(self.position, state=state)

    def _delta(self, x):
        x = np.asarray(x, dtype=float)
        return [x[..., self.state.index(a)] - p for a, p in zip("xyz", self.position, strict=True)]

    def h(self, x):
        if np.ndim(x) == 1:  # one state (filterpy's objects): scalar arithmetic
            dx, dy, dz = (float(x[self.state.position[i]]) - self.position[i] for i in range(3))
            rho = math.hypot(dx, dy)
            return np.array([math.hypot(rho, dz), math.atan2(dy, dx), math.atan2(dz, rho)])
        dx, dy, dz = self._delta(x)
        rho = np.hypot(dx, dy)
        return np.stack(
            [np.sqrt(rho * rho + dz * dz), np.arctan2(dy, dx), np.arctan2(dz, rho)], axis=-1
        )

    def jacobian(self, x):
        x = np.asarray(x, dtype=float)
        dx, dy, dz = self._delta(x)
        rho2 = dx * dx + dy * dy
        rho = np.sqrt(rho2)
        r2 = rho2 + dz * dz
        r = np.sqrt(r2)
        ix, iy, iz = (self.state.index(a) for a in "xyz")
        J = np.zeros(x.shape[:-1] + (3, self.state.dim))
        J[..., 0, ix], J[..., 0, iy], J[..., 0, iz] = dx / r, dy / r, dz / r
        J[..., 1, ix], J[..., 1, iy] = -dy / rho2, dx / rho2
        J[..., 2, ix] = -dx * dz / (r2 * rho)
        J[..., 2, iy] = -dy * dz / (r2 * rho)
        J[..., 2, iz] = rho / r2
        return J

    def residual(self, z, z_pred):
        d = np.asarray(z, dtype=float) - np.asarray(z_pred, dtype=float)
        if d.ndim == 1:
            d[1] = (d[1] + math.pi) % (2.0 * math.pi) - math.pi
        else:
            d[..., 1] = _wrap(d[..., 1])
        return d

    def position_guess(self, z):
        z = np.asarray(z, dtype=float)
        r, az, el = z[..., 0], z[..., 1], z[..., 2]
        return np.stack(
            [
                self.position[0] + r * np.cos(el) * np.cos(az),
                self.position[1] + r * np.cos(el) * np.sin(az),
                self.position[2] + r * np.sin(el),
            ],
            axis=-1,
        )


class AsNonlinearMotion:
    """A linear motion model that declares itself nonlinear (the sigma-point path)."""

    def __init__(self, motion):
        self.motion = motion
        self.state = motion.state
        self.linear = False

    def F(self, dt):
        return self.motion.F(dt)

    def Q(self, dt):
        return self.motion.Q(dt)

    def f(self, x, dt):
        return self.motion.f(x, dt)

    def jacobian(self, x, dt):
        return self.motion.jacobian(x, dt)


class AsNonlinearMeasurement:
    """A linear measurement model that declares itself nonlinear (the sigma-point path)."""

    def __init__(self, model):
        self.model = model
        self.name, self.dim, self.state = model.name, model.dim, model.state
        self.linear = False

    def for_state(self, state):
        return AsNonlinearMeasurement(self.model.for_state(state))

    def h(self, x):
        return self.model.h(x)

    def jacobian(self, x):
        return self.model.jacobian(x)

    def residual(self, z, z_pred):
        return self.model.residual(z, z_pred)

    def position_guess(self, z):
        return self.model.position_guess(z)


# ---------------------------------------------------------------------------------------------
# Scenarios: N tracks, their truths, and detections of them, from a seeded Generator

N_TRACKS = 5


@dataclass
class Case:
    motion: object
    model: object
    x0: np.ndarray  # (N, d) initial estimates
    P0: np.ndarray  # (N, d, d)
    zs: np.ndarray  # (STEPS, N, n) detections
    R: np.ndarray  # (N, n, n)
    dt: float
    truth: np.ndarray | None = None  # (N, d) the true states at the last step


def _truth_start(state: StateLayout, rng: np.random.Generator, nonlinear_meas: bool):
    """N starting states: positions a few km from the origin (the sensors' place), two of them
    on the far side where the bearing wraps, speeds of a few m/s, turn rates of a few deg/s."""
    d = state.dim
    x = np.zeros((N_TRACKS, d))
    ang = rng.uniform(-math.pi, math.pi, N_TRACKS)
    ang[:2] = math.pi - np.array([0.002, -0.003])  # near the -x axis: bearing +-pi
    rng_km = rng.uniform(2000.0, 5000.0, N_TRACKS)
    pos = np.stack([rng_km * np.cos(ang), rng_km * np.sin(ang)], axis=-1)
    x[:, state.position[0]] = pos[:, 0]
    x[:, state.position[1]] = pos[:, 1]
    vel = rng.normal(0.0, 3.0, (N_TRACKS, 2))
    vel[:2] = [[0.5, -3.0], [-0.5, 2.5]]  # towards the -x axis: across the wrap
    x[:, state.velocity[0]] = vel[:, 0]
    x[:, state.velocity[1]] = vel[:, 1]
    if state.has("z"):
        x[:, state.index("z")] = rng.uniform(300.0, 3000.0, N_TRACKS)
        x[:, state.index("vz")] = rng.normal(0.0, 1.0, N_TRACKS)
    if state.has("omega"):
        x[:, state.index("omega")] = [0.02, -0.015, 0.0, 0.03, -0.04, 0.01][:N_TRACKS]
    return x


def _make_case(motion_name: str, model_name: str, seed: int) -> Case:
    rng = np.random.default_rng(seed)
    motion = {
        "cv2d": ConstantVelocity(q=0.3),
        "cv3d": ConstantVelocity3D(),
        "ct2d": CoordinatedTurn(),
        "ct3d": CoordinatedTurn(three_d=True),
    }[motion_name]
    state = motion.state
    if model_name == "position":
        H = np.zeros((len(state.axes), state.dim))
        H[range(len(state.axes)), state.position] = 1.0
        model = LinearMeasurement(H, name="position", state=state)
        R = np.diag([25.0] * len(state.axes))
    elif model_name == "H1":
        model = H1.for_state(state)
        R = np.array([[25.0, 4.0], [4.0, 16.0]])
    elif model_name == "range-bearing":
        model = RangeBearing((0.0, 0.0), state=state)
        R = np.diag([10.0**2, 0.004**2])
    else:
        model = RangeAzimuthElevation((0.0, 0.0, 0.0), state=state)
        R = np.diag([10.0**2, 0.004**2, 0.003**2])
    R = R * (1.0 + 0.2 * np.arange(N_TRACKS))[:, None, None]  # a different R per track
    dt = 1.0
    truth = _truth_start(state, rng, not model.linear)
    zs = np.empty((STEPS, N_TRACKS, model.dim))
    noise = rng.standard_normal((STEPS, N_TRACKS, model.dim))
    chol_R = np.linalg.cholesky(R)
    for k in range(STEPS):
        truth = motion.f(truth, dt)
        z = model.h(truth) + np.einsum("nij,nj->ni", chol_R, noise[k])
        if not model.linear:
            z[:, 1] = _wrap(z[:, 1])
        zs[k] = z
    sd0 = np.array(
        [
            {"position": 30.0, "velocity": 3.0, "turn-rate": 0.01}.get(kind, 1.0)
            for kind in state.kinds()
        ]
    )
    P0 = np.broadcast_to(np.diag(sd0**2), (N_TRACKS, state.dim, state.dim)).copy()
    start = _truth_start(state, np.random.default_rng(seed), not model.linear)
    x0 = start + sd0 * rng.standard_normal((N_TRACKS, state.dim))
    return Case(motion, model, x0, P0, zs, R, dt, truth)


# ---------------------------------------------------------------------------------------------
# The engine's use of a filter, and filterpy objects driven directly


def gate(model, z_hat, C, z, R):
    """L and y as the engine forms them: S = C + R, L = chol(S), y = L^-1 residual(z, z_hat)."""
    L = cholesky_lower(C + R)
    return L, solve_lower(L, model.residual(z, z_hat))


def log_likelihood(L, y):
    """ln N(z; z_hat, S) from the gate's factor and whitened innovation."""
    return -0.5 * (np.sum(y * y, axis=-1) + log_det_from_cholesky(L) + y.shape[-1] * LOG_2PI)


def run_filter(filt, case: Case, steps: int = STEPS, scipy_every: int = 0):
    """Predict, project, gate and update every track ``steps`` times; the histories of x, P,
    the log-likelihood from (L, y), (FilterpyFilter) filterpy's own, and every
    ``scipy_every``-th step scipy's logpdf (``ll_scipy``, with ``ll_at`` the same steps')."""
    x, P = case.x0.copy(), case.P0.copy()
    keys = ("x", "P", "ll", "ll_scipy", "ll_at", "ll_filterpy", "x_pred", "P_pred")
    out = {k: [] for k in keys}
    for k in range(steps):
        x, P = filt.predict(case.motion, x, P, case.dt)
        out["x_pred"].append(x)
        out["P_pred"].append(P)
        z = case.zs[k]
        z_hat, C = filt.project(case.model, x, P)
        L, y = gate(case.model, z_hat, C, z, case.R)
        out["ll"].append(log_likelihood(L, y))
        dz = case.model.residual(z, z_hat)
        if scipy_every and k % scipy_every == 0:
            out["ll_scipy"].append(
                [multivariate_normal.logpdf(dz[i], cov=C[i] + case.R[i]) for i in range(len(x))]
            )
            out["ll_at"].append(out["ll"][-1])
        if isinstance(filt, FilterpyFilter) and scipy_every and k % scipy_every == 0:
            x, P, ll = filt.update_rows(case.model, x, P, z, case.R)
            out["ll_filterpy"].append(ll)
        else:
            x, P = filt.update(case.model, x, P, z, case.R, L, y)
        out["x"].append(x)
        out["P"].append(P)
    return {k: np.asarray(v) for k, v in out.items()}


class MotionEKF(FilterpyEKF):
    """filterpy's ExtendedKalmanFilter moving x by a motion model's f (predict_x overridden)."""

    def __init__(self, dim_x, dim_z, motion, dt):
        super().__init__(dim_x, dim_z)
        self.motion, self.dt = motion, dt

    def predict_x(self, u=0):
        self.x = self.motion.f(self.x, self.dt)


def z_mean(model):
    """filterpy z_mean_fn: Z_0 + sum_i Wm_i residual(Z_i, Z_0)."""
    return lambda sigmas, Wm: sigmas[0] + Wm @ model.residual(sigmas, sigmas[0])


def run_filterpy(method: str, case: Case, steps: int = STEPS, alpha=0.5, beta=2.0, kappa=0.0):
    """One filterpy object per track, stepped with predict() and update(z)."""
    motion, model, dt = case.motion, case.model, case.dt
    d, n = motion.state.dim, model.dim
    objs = []
    for i in range(N_TRACKS):
        if method == "ukf":
            f = FilterpyUKF(
                dim_x=d,
                dim_z=n,
                dt=dt,
                hx=model.h,
                fx=motion.f,
                points=MerweScaledSigmaPoints(d, alpha, beta, kappa),
                z_mean_fn=z_mean(model),
                residual_z=model.residual,
            )
        elif motion.linear and model.linear:
            f = FilterpyKF(dim_x=d, dim_z=n)
            f.F, f.H = np.array(motion.F(dt)), np.array(model.jacobian(case.x0[i]))
        else:
            f = MotionEKF(d, n, motion, dt)
        f.x, f.P = case.x0[i].copy(), case.P0[i].copy()
        f.Q, f.R = np.array(motion.Q(dt)), case.R[i].copy()
        objs.append(f)
    out = {k: [] for k in ("x", "P", "ll", "x_pred", "P_pred")}
    for k in range(steps):
        xs, Ps, lls, xp, Pp = [], [], [], [], []
        for i, f in enumerate(objs):
            if isinstance(f, MotionEKF):
                f.F = motion.F(dt) if motion.linear else motion.jacobian(f.x, dt)
            f.predict()
            xp.append(np.ravel(f.x).copy())
            Pp.append(f.P.copy())
            z = case.zs[k, i]
            if isinstance(f, MotionEKF):
                f.update(z, HJacobian=model.jacobian, Hx=model.h, residual=model.residual)
            else:
                f.update(z)
            xs.append(np.ravel(f.x).copy())
            Ps.append(f.P.copy())
            if k % LL_EVERY == 0:  # scipy.stats, the larger part of the time
                lls.append(f.log_likelihood)
        for key, v in zip(out, (xs, Ps, lls, xp, Pp), strict=True):
            if v:
                out[key].append(v)
    return {k: np.asarray(v) for k, v in out.items()}


#: The largest differences seen, per comparison (printed with -s).
MAX_SEEN: dict[str, float] = {}


def assert_close(name, a, b, tol=TOL):
    """|a - b| <= tol * max(1, |b|) element-wise (relative for large entries)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape
    assert np.all(np.isfinite(a)) and np.all(np.isfinite(b))
    err = np.abs(a - b) / np.maximum(1.0, np.abs(b))
    MAX_SEEN[name] = max(MAX_SEEN.get(name, 0.0), float(err.max()))
    assert err.max() <= tol, f"{name}: max scaled difference {err.max():.3g}"


CASES = [
    ("cv2d", "H1"),
    ("cv3d", "position"),
    ("cv2d", "range-bearing"),
    ("cv3d", "range-azimuth-elevation"),
    ("ct2d", "H1"),
    ("ct2d", "range-bearing"),
    ("ct3d", "position"),
    ("ct3d", "range-azimuth-elevation"),
]


#: The cases of the quick loop (``-m "not slow"``); the others (several seconds each, mostly
#: filterpy's per-track unscented filter) run in CI.
QUICK = {("cv2d", "H1"), ("ct2d", "H1")}


@pytest.mark.parametrize("method", ["ekf", "ukf"])
@pytest.mark.parametrize(
    ("motion_name", "model_name"),
    [pytest.param(m, h, marks=() if (m, h) in QUICK else pytest.mark.slow) for m, h in CASES],
)
def test_batched_equals_filterpy(method, motion_name, model_name):
    case = _make_case(motion_name, model_name, seed=CASES.index((motion_name, model_name)))
    batched = make_filter(method)
    got = run_filter(batched, case, scipy_every=LL_EVERY)
    via_backend = run_filter(FilterpyFilter(batched), case, scipy_every=LL_EVERY)
    direct = run_filterpy(method, case)
    for ref_name, ref in (("FilterpyFilter", via_backend), ("filterpy", direct)):
        for key in ("x_pred", "P_pred", "x", "P"):
            assert_close(f"{method} {key} vs {ref_name}", got[key], ref[key])
    assert_close(f"{method} ll vs scipy", got["ll_at"], got["ll_scipy"])
    assert_close(f"{method} ll vs filterpy", got["ll_at"], direct["ll"])
    assert_close(f"{method} ll vs FilterpyFilter", got["ll_at"], via_backend["ll_filterpy"])
    # and the filter tracks: the final positions are within a few standard deviations
    assert np.all(np.linalg.eigvalsh(got["P"][-1]) > 0)
    pos = list(case.motion.state.position)
    err = got["x"][-1][:, pos] - case.truth[:, pos]
    sd = np.sqrt(np.diagonal(got["P"][-1], axis1=-2, axis2=-1)[:, pos])
    assert np.all(np.abs(err) < 6.0 * sd)


def test_bearing_wrap_is_averaged_across_it():
    # a track straddling the -x axis (bearing +-pi) and its mirror image on the +x axis have
    # the same C; their predicted bearings differ by pi
    ukf = UnscentedKalmanFilter()
    model = RangeBearing((0.0, 0.0))
    P = np.diag([100.0, 400.0, 1.0, 1.0])[None]
    far = np.array([[-3000.0, 0.5, 0.0, 0.0]])
    near = np.array([[3000.0, -0.5, 0.0, 0.0]])
    z_far, C_far = ukf.project(model, far, P)
    z_near, C_near = ukf.project(model, near, P)
    np.testing.assert_allclose(C_far, C_near, rtol=1e-9)
    assert C_far[0, 1, 1] < 1e-4  # (20 m / 3 km)^2, not the spread of +-pi
    np.testing.assert_allclose(_wrap(z_far[0, 1] - z_near[0, 1] - math.pi), 0.0, atol=1e-12)
    np.testing.assert_allclose(z_far[0, 0], z_near[0, 0], rtol=1e-12)


@pytest.mark.parametrize("model_name", ["range-bearing", "range-azimuth-elevation", "H1"])
def test_repeated_rows_update_like_one_row_each(model_name):
    # jpda updates one track with several detections: rows repeat a track
    rng = np.random.default_rng(7)
    case = _make_case("cv3d" if model_name[-1] == "n" else "ct2d", model_name, seed=3)
    rows = np.array([0, 0, 1, 3, 3, 3, 4])
    ukf = UnscentedKalmanFilter()
    x, P = ukf.predict(case.motion, case.x0, case.P0, 1.0)
    x, P = x[rows], P[rows]
    R = case.R[rows]
    z_hat, C = ukf.project(case.model, x, P)
    z = z_hat + np.einsum("kij,kj->ki", np.linalg.cholesky(C + R), rng.normal(size=z_hat.shape))
    L, y = gate(case.model, z_hat, C, z, R)
    xu, Pu = ukf.update(case.model, x, P, z, R, L, y)
    xr, Pr, ll = FilterpyFilter(ukf).update_rows(case.model, x, P, z, R)
    assert_close("repeated rows x", xu, xr)
    assert_close("repeated rows P", Pu, Pr)
    assert_close("repeated rows ll", log_likelihood(L, y), ll)
    for k in range(len(rows)):
        one = ukf.update(case.model, x[k : k + 1], P[k : k + 1], z[k : k + 1], R[k : k + 1],
                         L[k : k + 1], y[k : k + 1])  # fmt: skip
        np.testing.assert_allclose(one[0][0], xu[k], rtol=1e-13, atol=1e-9)
        np.testing.assert_allclose(one[1][0], Pu[k], rtol=1e-13, atol=1e-9)


@pytest.mark.parametrize(
    ("motion_name", "model_name", "alpha", "kappa"),
    [
        ("cv2d", "H1", 0.5, 0.0),
        ("cv2d", "H1", 1.0, -1.0),
        ("cv3d", "position", 0.3, 0.0),
        ("cv3d", "position", 0.8, 1.0),
    ],
)
def test_ukf_on_linear_models_equals_kalman_filter(motion_name, model_name, alpha, kappa):
    # the sigma-point path (the models declared nonlinear) gives the Kalman filter's numbers
    case = _make_case(motion_name, model_name, seed=11)
    kf = run_filter(ExtendedKalmanFilter(), case)
    sigma_case = Case(
        AsNonlinearMotion(case.motion),
        AsNonlinearMeasurement(case.model),
        case.x0,
        case.P0,
        case.zs,
        case.R,
        case.dt,
    )
    ukf = run_filter(UnscentedKalmanFilter(alpha=alpha, kappa=kappa), sigma_case)
    for key in ("x_pred", "P_pred", "x", "P", "ll"):
        assert_close(f"ukf (sigma points) {key} vs kf", ukf[key], kf[key])
    # and the ukf on the linear models as they are (their exact path)
    exact = run_filter(UnscentedKalmanFilter(alpha=alpha, kappa=kappa), case)
    for key in ("x", "P", "ll"):
        np.testing.assert_array_equal(exact[key], kf[key])


@pytest.mark.parametrize("d", [1, 2, 4, 5, 6, 7])
def test_unscented_transform_of_linear_function_is_exact(d, rng):
    n = 5
    x = rng.normal(size=(n, d)) * 100.0
    P = random_spd(rng, d, (n,))
    A = rng.normal(size=(3, d))
    b = rng.normal(size=3)
    for ukf in (UnscentedKalmanFilter(), UnscentedKalmanFilter(0.9, 0.0, 3.0 - d)):
        mean, cov = ukf.transform(lambda X: X @ A.T + b, x, P)
        np.testing.assert_allclose(mean, x @ A.T + b, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(cov, A @ P @ A.T, rtol=1e-10, atol=1e-10)
        # and of the identity: the moments themselves
        mean, cov = ukf.transform(lambda X: X, x, P)
        np.testing.assert_allclose(mean, x, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(cov, P, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("d", [1, 2, 3, 4, 5, 6, 7, 9])
@pytest.mark.parametrize(
    ("alpha", "beta", "kappa"), [(0.5, 2.0, 0.0), (1e-3, 2.0, 0.0), (1.0, 0.0, 1.0), (0.3, 1, 2)]
)
def test_sigma_points_and_weights_equal_filterpys(d, alpha, beta, kappa, rng):
    ukf = UnscentedKalmanFilter(alpha, beta, kappa)
    ref = MerweScaledSigmaPoints(d, alpha, beta, kappa)
    Wm, Wc = ukf.weights(d)
    np.testing.assert_allclose(Wm, ref.Wm, rtol=1e-14)
    np.testing.assert_allclose(Wc, ref.Wc, rtol=1e-14)
    n = 5
    x = rng.normal(size=(n, d)) * 10.0
    P = random_spd(rng, d, (n,))
    X = ukf.sigma_points(x, P)
    assert X.shape == (n, 2 * d + 1, d)
    for i in range(n):
        np.testing.assert_allclose(X[i], ref.sigma_points(x[i], P[i]), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("alpha", [0.0, -0.5, math.nan, math.inf, True, "0.5", None])
def test_bad_alpha_is_an_input_error_naming_it(alpha):
    with pytest.raises(InputError) as err:
        UnscentedKalmanFilter(alpha=alpha)
    assert err.value.where == "alpha"


@pytest.mark.parametrize(("key", "value"), [("beta", math.nan), ("beta", math.inf),
                                            ("kappa", -math.inf), ("kappa", "1")])  # fmt: skip
def test_bad_beta_kappa_are_input_errors_naming_them(key, value):
    with pytest.raises(InputError) as err:
        UnscentedKalmanFilter(**{key: value})
    assert err.value.where == key


def test_kappa_too_negative_for_the_state_is_an_input_error():
    ukf = UnscentedKalmanFilter(kappa=-4.0)  # d + kappa = 0 for d = 4
    with pytest.raises(InputError) as err:
        ukf.sigma_points(np.zeros((1, 4)), np.eye(4)[None])
    assert err.value.where == "kappa"
    assert merwe_weights(5, 0.5, 2.0, -4.0)[0].shape == (11,)  # fine for d = 5


def test_make_filter_filterpy_backend():
    f = make_filter("ukf", "filterpy")
    assert isinstance(f, FilterpyFilter) and isinstance(f, Filter)
    assert f.name == "ukf" and isinstance(f.method, UnscentedKalmanFilter)
    g = make_filter("ekf", "filterpy")
    assert isinstance(g, FilterpyFilter) and g.name == "ekf"
    assert make_filter("ukf").name == "ukf"
    assert isinstance(make_filter("ukf"), UnscentedKalmanFilter)
    with pytest.raises(InputError):
        FilterpyFilter(object())  # type: ignore[arg-type]


def test_test_models_jacobians_match_finite_differences(rng):
    # the test-local models' Jacobians (which the EKF uses) are the derivatives of f and h
    def numeric(fn, x, eps=1e-6):
        cols = []
        for j in range(x.shape[-1]):
            e = np.zeros_like(x)
            e[..., j] = eps * max(1.0, abs(x[..., j]).max())
            cols.append((fn(x + e) - fn(x - e)) / (2 * e[..., j][..., None]))
        return np.stack(cols, axis=-1)

    for motion in (CoordinatedTurn(), CoordinatedTurn(three_d=True)):
        s = motion.state
        x = _truth_start(s, rng, True)
        x[2, s.index("omega")] = 1e-8  # the series branch
        np.testing.assert_allclose(
            motion.jacobian(x, 2.0), numeric(lambda v, m=motion: m.f(v, 2.0), x), atol=1e-5
        )
    model = RangeAzimuthElevation((10.0, -20.0, 5.0))
    x = _truth_start(CV_3D, rng, True)
    np.testing.assert_allclose(model.jacobian(x), numeric(model.h, x), atol=1e-8)
    assert RangeBearing().state == CV_2D
