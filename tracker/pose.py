"""A sensor's pose in the world frame: where a moving sensor is and how it is turned.

A detection of a sensor on a moving platform (a lidar on a car) is a position in the sensor's
frame. With the pose of the scan, rotation C (s, s) and translation t (s,), the position in
the fixed world frame is ``p_w = C p_s + t`` and its noise covariance ``C R C^T``: a linear
Gaussian change of coordinates, exact, so tracks live in the world frame whatever the sensor
does (``Tracker.step(..., pose=pose)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tracker.errors import InputError

#: How far from orthonormal (max |C^T C - I|) a rotation may be: rounding of a composed or
#: recorded rotation, not a scale or a shear.
ORTHONORMAL_TOLERANCE = 1e-9


@dataclass(frozen=True, eq=False)
class Pose:
    """Rotation ``rotation (s, s)`` (orthonormal, determinant +1) and ``translation (s,)`` of
    the sensor frame in the world frame, s = 2 or 3."""

    rotation: NDArray[np.float64]
    translation: NDArray[np.float64]

    def __post_init__(self) -> None:
        C = np.array(self.rotation, dtype=float)
        t = np.array(self.translation, dtype=float).reshape(-1)
        s = t.size
        if s not in (2, 3) or C.shape != (s, s):
            raise InputError(
                f"needs a rotation (s, s) and a translation (s,) with s = 2 or 3, got "
                f"{C.shape} and {t.shape}",
                "pose",
            )
        if not (np.isfinite(C).all() and np.isfinite(t).all()):
            raise InputError("rotation and translation must be finite", "pose")
        off = float(np.abs(C.T @ C - np.eye(s)).max())
        if off > ORTHONORMAL_TOLERANCE or np.linalg.det(C) < 0.0:
            raise InputError(
                f"the rotation must be orthonormal with determinant +1 (|C^T C - I| = {off:.3g})",
                "pose.rotation",
            )
        C.setflags(write=False)
        t.setflags(write=False)
        object.__setattr__(self, "rotation", C)
        object.__setattr__(self, "translation", t)

    @classmethod
    def planar(cls, x: float, y: float, heading: float) -> Pose:
        """A 2-D pose: the sensor at (x, y) with its x axis at ``heading`` [rad] from the
        world's x axis (counter-clockwise)."""
        c, s = math.cos(heading), math.sin(heading)
        return cls(np.array([[c, -s], [s, c]]), np.array([x, y], dtype=float))

    @classmethod
    def level(cls, x: float, y: float, z: float, heading: float) -> Pose:
        """A 3-D pose turned about the vertical axis only: the sensor at (x, y, z), its x axis
        at ``heading`` [rad] in the horizontal plane."""
        c, s = math.cos(heading), math.sin(heading)
        C = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return cls(C, np.array([x, y, z], dtype=float))

    @property
    def dim(self) -> int:
        """s: the dimension of the positions it moves."""
        return int(self.translation.size)

    def to_world(
        self, z: NDArray[np.float64], R: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Positions ``z (m, s)`` with covariances ``R (m, s, s)`` of the sensor frame in the
        world frame: (z C^T + t, C R C^T), the covariances symmetric."""
        C = self.rotation
        zw = z @ C.T + self.translation
        Rw = C @ R @ C.T
        return zw, 0.5 * (Rw + np.swapaxes(Rw, -1, -2))

    def to_sensor(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        """World positions ``p (m, s)`` in the sensor frame: (p - t) C."""
        return (p - self.translation) @ self.rotation
