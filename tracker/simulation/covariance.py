"""Covariance specifications of a scenario: a fixed matrix, or the paper's random covariance.

The paper's random covariance ("Comparison of distances"): a diagonal matrix whose entries are
drawn uniformly from given ranges, rotated by an angle uniform in [0, 2 pi). In YAML::

    R: [[25, 0], [0, 25]]                    # fixed matrix
    R: [25, 25]                              # fixed diagonal
    R: {random: {variances: [0.01, 12]}}     # one range for every diagonal entry
    R: {random: {variances: [[1, 4], [9, 16]], rotate: true}}   # a range per entry

A random covariance is drawn once per use (per detection for measurement noise, per target for
process noise). Dimensions 1 and 2 are supported (1-D: just a uniform variance); ``rotate: false``
keeps the diagonal (for coordinates of different units, e.g. range and bearing).

:class:`RandomFrameCovariance` (no YAML form) draws a block-diagonal covariance of several 2-D
blocks turned by one frame rotation: the paper's arbitrary-shape 4x4 P^-.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tracker.nodes import Node


@dataclass(frozen=True, eq=False)
class FixedCovariance:
    """The same symmetric positive-definite matrix every time."""

    matrix: NDArray[np.float64]

    def __post_init__(self) -> None:
        object.__setattr__(self, "_chol", np.linalg.cholesky(self.matrix))

    @property
    def dim(self) -> int:
        """n, the dimension of the matrix."""
        return int(self.matrix.shape[0])

    def sample(
        self, rng: np.random.Generator, m: int
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``m`` copies: (C (m, n, n), L (m, n, n)) with L L^T = C. Draws nothing."""
        n = self.dim
        C = np.broadcast_to(self.matrix, (m, n, n))
        L = np.broadcast_to(self._chol, (m, n, n))  # type: ignore[attr-defined]
        return C, L


@dataclass(frozen=True, eq=False)
class RandomRotatedDiagonal:
    """Rot(theta) diag(d) Rot(theta)^T with d_i ~ U(low_i, high_i), theta ~ U(0, 2 pi).

    ``ranges (n, 2)`` are the [low, high] of every diagonal entry (0 < low <= high).
    """

    ranges: NDArray[np.float64]
    rotate: bool = True

    @property
    def dim(self) -> int:
        """n, the dimension of the drawn matrices."""
        return int(self.ranges.shape[0])

    def sample(
        self, rng: np.random.Generator, m: int
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``m`` draws: (C (m, n, n), L (m, n, n)) with L L^T = C.

        Draw order: the variances (m, n), then (2-D with rotation only) the angles (m,).
        """
        n = self.dim
        lo, hi = self.ranges[:, 0], self.ranges[:, 1]
        d = lo + (hi - lo) * rng.random((m, n))
        if n == 1 or not self.rotate:
            sd = np.sqrt(d)
            L = np.zeros((m, n, n))
            idx = np.arange(n)
            L[:, idx, idx] = sd
            C = np.zeros((m, n, n))
            C[:, idx, idx] = d
            return C, L
        theta = 2.0 * math.pi * rng.random(m)
        return rotated_diagonal(d, theta)


def rotated_diagonal(
    d: NDArray[np.float64], theta: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Rot(theta) diag(d) Rot(theta)^T and its square root, for stacks.

    ``d (..., 2)`` positive variances, ``theta (...)`` angles [rad]. Returns (C (..., 2, 2),
    L (..., 2, 2)) with L = Rot(theta) diag(sqrt d), L L^T = C.
    """
    d = np.asarray(d, dtype=float)
    theta = np.asarray(theta, dtype=float)
    shape = np.broadcast_shapes(d.shape[:-1], theta.shape)
    sd = np.sqrt(d)
    c, s = np.cos(theta), np.sin(theta)
    L = np.empty(shape + (2, 2))
    L[..., 0, 0] = c * sd[..., 0]
    L[..., 0, 1] = -s * sd[..., 1]
    L[..., 1, 0] = s * sd[..., 0]
    L[..., 1, 1] = c * sd[..., 1]
    C = np.empty(shape + (2, 2))
    C[..., 0, 0] = c * c * d[..., 0] + s * s * d[..., 1]
    C[..., 1, 1] = s * s * d[..., 0] + c * c * d[..., 1]
    C[..., 0, 1] = C[..., 1, 0] = c * s * (d[..., 0] - d[..., 1])
    return C, L


@dataclass(frozen=True, eq=False)
class RandomFrameCovariance:
    """blkdiag(C_1, ..., C_k), C_b = Rot(theta) diag(d_b) Rot(theta)^T, one theta ~ U(0, 2 pi).

    The covariance of a state made of k 2-D blocks (position, velocity, ...) in one rotated
    frame: every block's diagonal entries are uniform in their own ranges, the same frame
    rotation blkdiag(Rot(theta), ..., Rot(theta)) turns every block, and different blocks are
    uncorrelated. The paper's arbitrary-shape 4x4 P^- ("Comparison of distances") is the case
    k = 2 in the state order [x, y, vx, vy] (eq_state_vector).

    ``block_ranges (k, 2, 2)``: block b, diagonal entry i, [low, high] (0 < low <= high).
    """

    block_ranges: NDArray[np.float64]

    @property
    def dim(self) -> int:
        """2k, the dimension of the drawn block-diagonal matrices."""
        return 2 * int(self.block_ranges.shape[0])

    def sample(
        self, rng: np.random.Generator, m: int
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``m`` draws: (C (m, 2k, 2k), L (m, 2k, 2k)) with L L^T = C, L block-diagonal.

        Draw order: the variances (m, 2) of block 1, ..., of block k, then the angles (m,).
        """
        k = self.block_ranges.shape[0]
        ds = []
        for b in range(k):
            lo, hi = self.block_ranges[b, :, 0], self.block_ranges[b, :, 1]
            ds.append(lo + (hi - lo) * rng.random((m, 2)))
        theta = 2.0 * math.pi * rng.random(m)
        C = np.zeros((m, 2 * k, 2 * k))
        L = np.zeros((m, 2 * k, 2 * k))
        for b, d in enumerate(ds):
            blk = slice(2 * b, 2 * b + 2)
            C[:, blk, blk], L[:, blk, blk] = rotated_diagonal(d, theta)
        return C, L


CovarianceSpec = FixedCovariance | RandomRotatedDiagonal


def parse_covariance(node: Node, n: int) -> CovarianceSpec:
    """A fixed n x n covariance (matrix or list of variances) or ``{random: {...}}``."""
    if not isinstance(node.value, dict):
        return FixedCovariance(node.covariance(n))
    node.mapping(("random",))
    rnd = node.child("random").mapping(("variances", "rotate"))
    if n > 2:
        raise rnd.error(f"random covariances are supported in 1 or 2 dimensions, not {n}")
    var = rnd.child("variances")
    v = var.value
    if isinstance(v, list) and v and all(isinstance(e, list) for e in v):
        rows = var.items()
        if len(rows) != n:
            raise var.error(f"needs one [min, max] range per diagonal entry ({n}), got {len(rows)}")
        ranges = np.array([r.interval(positive_width=False) for r in rows])
        bad = [i for i in range(n) if ranges[i, 0] <= 0]
        if bad:
            raise rows[bad[0]].error("variances must be > 0 (min of the range)")
    else:
        lo, hi = var.interval(positive_width=False)
        if lo <= 0:
            raise var.error("variances must be > 0 (min of the range)")
        ranges = np.array([[lo, hi]] * n)
    rotate_node = rnd.child("rotate", True)
    if not isinstance(rotate_node.value, bool):
        raise rotate_node.error("expected true or false")
    return RandomRotatedDiagonal(ranges, bool(rotate_node.value))
