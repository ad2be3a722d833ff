"""Velocity over ground as a measurement: speed and course to a velocity and its covariance
(against the first-order propagation through a numerical Jacobian and the sample moments of
a random direction), turned into a local frame (against pymap3d's ENU <-> ECEF vector
rotations), and the ``xy-vxvy`` model's Kalman update (against filterpy)."""

from __future__ import annotations

import numpy as np
import pytest

from tracker.errors import InputError
from tracker.filters import kalman
from tracker.filters.measurement import NAMED_MODELS, XY_VXVY, measurement_model
from tracker.formats.surveillance import Reports, ground_velocity
from tracker.geodetic import LocalFrame


def _velocity(s: float, c_deg: float) -> np.ndarray:
    c = np.radians(c_deg)
    return np.array([s * np.sin(c), s * np.cos(c)])


@pytest.mark.parametrize("s, c", [(10.0, 90.0), (3.0, 0.0), (7.5, 233.0), (0.4, 359.0)])
def test_velocity_and_first_order_covariance(s, c):
    s_std, c_std = 0.2, 4.0
    v, C = ground_velocity([s], [c], s_std, c_std)
    np.testing.assert_allclose(v[0], _velocity(s, c), atol=1e-12)
    # first order: J diag(s_std^2, c_std^2) J^T with J the numerical Jacobian of (s, c) -> v,
    # plus the floor s_std^2 across the course
    h = 1e-6
    J = np.stack(
        [
            (_velocity(s + h, c) - _velocity(s - h, c)) / (2 * h),
            (_velocity(s, c + h) - _velocity(s, c - h)) / (2 * h),
        ],
        axis=-1,
    )
    across = np.array([np.cos(np.radians(c)), -np.sin(np.radians(c))])
    want = J @ np.diag([s_std**2, c_std**2]) @ J.T + s_std**2 * np.outer(across, across)
    np.testing.assert_allclose(C[0], want, rtol=1e-7, atol=1e-10)  # central differences


def test_east_at_ninety_degrees_by_hand():
    v, C = ground_velocity([10.0], [90.0], 0.1, 2.0)
    np.testing.assert_allclose(v[0], [10.0, 0.0], atol=1e-12)
    cross = (10.0 * np.radians(2.0)) ** 2 + 0.01
    np.testing.assert_allclose(C[0], [[0.01, 0.0], [0.0, cross]], atol=1e-15)


def test_at_rest_isotropic_and_positive_definite():
    v, C = ground_velocity([0.0, 0.0], [0.0, 271.0], 0.05, 3.0)
    np.testing.assert_array_equal(v, 0.0)
    np.testing.assert_allclose(C, np.broadcast_to(0.05**2 * np.eye(2), (2, 2, 2)), atol=1e-18)
    assert (np.linalg.eigvalsh(C) > 0).all()


def test_no_course_is_a_random_direction():
    s, s_std = 2.0, 0.1
    v, C = ground_velocity([s], [np.nan], s_std, 3.0)
    np.testing.assert_array_equal(v[0], [0.0, 0.0])
    # the second moment of s (sin c, cos c) over directions spaced evenly around the circle
    c = np.linspace(0.0, 360.0, 3600, endpoint=False)
    w = np.stack([_velocity(s, a) for a in c])
    np.testing.assert_allclose(C[0], w.T @ w / len(c) + s_std**2 * np.eye(2), atol=1e-12)


def test_no_speed_is_nan_and_bad_arguments():
    v, C = ground_velocity([np.nan], [10.0], 0.1, 1.0)
    assert np.isnan(v).all() and np.isnan(C).all()
    with pytest.raises(InputError, match="speed_std"):
        ground_velocity([1.0], [1.0], 0.0, 1.0)
    with pytest.raises(InputError, match="course_std"):
        ground_velocity([1.0], [1.0], 0.1, np.nan)
    with pytest.raises(InputError, match="differ"):
        ground_velocity([1.0, 2.0], [1.0], 0.1, 1.0)


@pytest.mark.parametrize("lat0, lon0", [(50.8, -1.2), (-33.9, 151.2), (78.0, 15.0)])
def test_velocity_to_enu_equals_pymap3d(lat0, lon0):
    pm = pytest.importorskip("pymap3d")
    rng = np.random.default_rng(7)
    frame = LocalFrame(lat0, lon0)
    lat = lat0 + rng.uniform(-0.3, 0.3, 20)
    lon = lon0 + rng.uniform(-0.5, 0.5, 20)
    vel = rng.normal(0.0, 10.0, (20, 3))
    got = frame.velocity_to_enu(lat, lon, vel)
    for i in range(20):
        u, v, w = pm.enu2uvw(*vel[i], lat[i], lon[i])
        want = pm.uvw2enu(u, v, w, lat0, lon0)
        np.testing.assert_allclose(got[i], want, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(got, axis=-1), np.linalg.norm(vel, axis=-1))
    # at the origin itself the two frames are the same
    np.testing.assert_allclose(frame.velocity_to_enu(lat0, lon0, vel), vel, atol=1e-12)


def test_reports_ground_velocity_in_a_frame():
    pm = pytest.importorskip("pymap3d")
    frame = LocalFrame(50.80, -1.20)
    lat = np.array([50.80, 50.75, 50.90])
    lon = np.array([-1.20, -1.00, -1.45])
    speed = np.array([5.0, 0.0, np.nan])
    course = np.array([45.0, 0.0, 10.0])
    rep = Reports(
        time=[0.0, 1.0, 2.0], identity=["a", "b", "c"], lat=lat, lon=lon, speed=speed, course=course
    )
    v, C = rep.ground_velocity(frame, 0.1, 2.0)
    v_local, C_local = ground_velocity(speed, course, 0.1, 2.0)
    for i in range(2):
        # the rotation's horizontal block, from pymap3d's unit vectors east and north
        cols = [
            pm.uvw2enu(*pm.enu2uvw(*a, lat[i], lon[i]), frame.lat0, frame.lon0)
            for a in ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0))
        ]
        M = np.array(cols)[:, :2].T
        np.testing.assert_allclose(v[i], M @ v_local[i], atol=1e-12)
        np.testing.assert_allclose(C[i], M @ C_local[i] @ M.T, atol=1e-12)
    np.testing.assert_allclose(v[0], v_local[0], atol=1e-12)  # the origin's own axes
    assert np.isnan(v[2]).all() and np.isnan(C[2]).all()


def test_xy_vxvy_named_and_its_update_equals_filterpy():
    fp = pytest.importorskip("filterpy.kalman")
    assert measurement_model("xy-vxvy") is XY_VXVY and NAMED_MODELS["xy-vxvy"] is XY_VXVY
    np.testing.assert_array_equal(XY_VXVY.H, np.eye(4))
    x = np.array([10.0, -5.0, 2.0, 1.0])
    P = np.diag([25.0, 16.0, 4.0, 1.0])
    P[0, 2] = P[2, 0] = 3.0
    v, Cv = ground_velocity([3.0], [30.0], 0.1, 3.0)
    R = np.zeros((4, 4))
    R[:2, :2] = 4.0 * np.eye(2)
    R[2:, 2:] = Cv[0]
    z = np.r_[12.0, -3.0, v[0]]
    kf = fp.KalmanFilter(dim_x=4, dim_z=4)
    kf.x, kf.P, kf.H, kf.R = x.copy(), P.copy(), np.eye(4), R
    kf.update(z)
    xs, Ps = kalman.update(x[None], P[None], (z - XY_VXVY.h(x))[None], XY_VXVY.H, R[None])
    np.testing.assert_allclose(xs[0], kf.x, atol=1e-12)
    np.testing.assert_allclose(Ps[0], kf.P, atol=1e-12)
