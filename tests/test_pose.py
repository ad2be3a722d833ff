"""A sensor on a moving platform: detections in the sensor's frame with the scan's pose give the
tracks a fixed sensor gives in the world frame (the change of coordinates is exact)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tracker import CV_3D, XYZ, ConstantVelocity, Detection, Pose, Tracker
from tracker.errors import DetectionError, InputError
from tracker.filters.measurement import H1, RangeBearing


def _platform(k: int) -> Pose:
    """A car driving a circle of 200 m radius at 10 m/s, its x axis along its heading."""
    heading = 0.05 * k
    return Pose.planar(200.0 * math.sin(heading), 200.0 * (1 - math.cos(heading)), heading)


def _world_scans(rng: np.random.Generator, n_scans: int = 30):
    targets = np.array([[0.0, 50.0, 5.0, 0.0], [100.0, -40.0, -3.0, 2.0], [60.0, 80.0, 0.0, -4.0]])
    for k in range(n_scans):
        pos = targets[:, :2] + k * targets[:, 2:]
        R = (
            np.array([[[4.0, 1.0], [1.0, 2.0]]] * len(pos))
            * (1 + 0.1 * np.arange(len(pos)))[:, None, None]
        )
        z = pos + np.einsum("mij,mj->mi", np.linalg.cholesky(R), rng.standard_normal(pos.shape))
        yield float(k), z, R


def test_moving_sensor_frame_tracks_equal_the_world_frame_tracks():
    fixed, moving = Tracker(strategy="gnn-assoll"), Tracker(strategy="gnn-assoll")
    for k, (t, z, R) in enumerate(_world_scans(np.random.default_rng(4))):
        pose = _platform(k)
        C, p = pose.rotation, pose.translation
        z_s = (z - p) @ C  # the same detections as the moving sensor sees them
        R_s = np.einsum("ji,mjk,kl->mil", C, R, C)
        a = fixed.step(t, [Detection.make(zz, RR) for zz, RR in zip(z, R, strict=True)])
        b = moving.step(
            t, [Detection.make(zz, RR) for zz, RR in zip(z_s, R_s, strict=True)], pose=pose
        )
        np.testing.assert_array_equal(a.ids, b.ids)
        np.testing.assert_allclose(b.states, a.states, rtol=0, atol=1e-9)
        np.testing.assert_allclose(b.covariances, a.covariances, rtol=1e-9, atol=1e-12)
    assert sum(tr.confirmed for tr in a) == 3


def test_a_3d_pose_moves_xyz_detections():
    pose = Pose.level(10.0, -5.0, 2.0, math.pi / 2)
    t = Tracker(motion=ConstantVelocity(q=1.0, axes="xyz"))
    (track,) = t.step(
        0.0, [Detection.make([1.0, 0.0, 3.0], np.diag([1.0, 4.0, 9.0]), XYZ)], pose=pose
    )
    assert t.layout == CV_3D
    # the sensor's x axis points along the world's y axis: (1, 0, 3) is (10, -4, 5) in the world
    np.testing.assert_allclose(track.position, [10.0, -4.0, 5.0], atol=1e-3)
    var = np.diag(track.covariance)[:3]
    assert var[0] == pytest.approx(4.0, rel=1e-3) and var[1] == pytest.approx(1.0, rel=1e-3)


def test_poses_are_checked():
    with pytest.raises(InputError, match="orthonormal"):
        Pose(np.array([[2.0, 0.0], [0.0, 1.0]]), np.zeros(2))
    with pytest.raises(InputError, match="orthonormal"):
        Pose(np.array([[1.0, 0.0], [0.0, -1.0]]), np.zeros(2))  # a reflection
    with pytest.raises(InputError, match="s = 2 or 3"):
        Pose(np.eye(2), np.zeros(3))
    with pytest.raises(InputError, match="tracker.pose.Pose") as e:
        Tracker().step(0.0, [], pose=(0.0, 0.0))  # type: ignore[arg-type]
    assert e.value.where == "pose"
    bearing = RangeBearing(position=(0.0, 0.0))
    with pytest.raises(DetectionError, match="model 'range-bearing' is not one") as e:
        Tracker().step(
            0.0, [Detection.make([10.0, 0.1], np.eye(2) * 0.01, bearing)], pose=_platform(1)
        )
    assert e.value.where == "detection 0"
    with pytest.raises(DetectionError, match="a 3-D pose"):
        Tracker().step(
            0.0, [Detection.make([1.0, 2.0], np.eye(2), H1)], pose=Pose.level(0, 0, 0, 0)
        )
