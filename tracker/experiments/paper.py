"""The single-scan association experiment of the paper's section "Comparison of distances".

For every scenario, N ground-truth states are drawn uniformly in the state volume
[-20, 20]^2 m x [-40, 40]^2 m/s; every track i gets a predicted estimate
xhat_i ~ N(xi_i, P_i^-) and a measurement z_i ~ N(H xi_i, R_i). The N x N matrix of a distance
between predicted tracks (rows) and measurements (columns) goes to an exact solver of the linear
assignment problem (the paper uses Munkres' algorithm; every exact solver returns the same
optimum): :mod:`tracker.association.batch_assignment`, a compiled Jonker-Volgenant solver for
a whole batch, or ``scipy.optimize.linear_sum_assignment`` per problem. The correct
assignment rate is the fraction of tracks assigned their own measurement, averaged over all
scenarios of a batch. The paper's four tables (42 cells) are reproduced:

====  ============  ===========  =====================================================
table covariance    measurement  distances
====  ============  ===========  =====================================================
1     steady-state  H1, H2       d2_Maha, d2_AssoLL
2     arbitrary     H1, H2       d2_Maha, d2_AssoLL
3     steady-state  H1 + H11     d2_Maha, d2_AssoLL, d2_AssoLL - n ln 2pi
4     arbitrary     H1 + H11     d2_Maha, d2_AssoLL, d2_AssoLL - n ln 2pi
====  ============  ===========  =====================================================

Model details the paper leaves open are fields of :class:`PaperSettings`; docs/paper.md gives
the reasoning behind the defaults.

* Random covariances (R, V, arbitrary P^-): a diagonal matrix with entries drawn uniformly from
  a range, rotated by an angle uniform in [0, 2 pi). The 4x4 arbitrary P^- is rotated as a frame
  rotation: the same angle rotates the position block and the velocity block, no
  position-velocity correlation (only the position block reaches H1, H2 and H11).
* Steady state: P^- solves the filter DARE of the appendix model (F(dt), G(dt), V_i, R_i, H);
  :func:`steady_state_prediction_cov` solves it in closed form, vectorised over all tracks.
* Mixed tables: a pair (track i, measurement j) with i and j both odd (1-based, as in the paper)
  is scored with the 1-D model H11 on the first component of z_j and the R_j[0, 0] block; every
  other pair uses the full 2-D measurement with H1.

Common random numbers: one scenario draw (ground truth, R, V, arbitrary P^-, noise) serves all
tables and distances, and the N = 10 and N = 30 scenarios are the first N tracks of the N = 50
scenario; every cell is still an unbiased estimate, and differences between cells are paired.

Reproducibility: block b of batch k draws from ``default_rng(SeedSequence(seed,
spawn_key=(k, b)))``, so results depend on the seed only, never on the worker count.

Speed: the pair distances of the 2-D and 1-D models use :func:`pair_distances_fast`, the closed
form of the n <= 2 case (tested equal to the library-based :func:`pair_distances`, which uses
``tracker.association.distances``); about half of the run time is the assignment (42 problems
per scenario, 4.2 million at paper scale), solved one chunk of scenarios per call by the
compiled batch solver. :func:`run_block` computes and solves the matrices in chunks of
``PAIR_CHUNK_SCENARIOS`` scenarios into reused buffers (cache-resident, no page faults from
large temporaries).

Timing of the paper-scale run (10 batches x 10,000 scenarios, all 42 cells)::

    python benchmarks/bench_paper.py --workers 2
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tracker.association.batch_assignment import (
    assign_batch,
    count_diagonal_assignments,
    resolve_solver,
)
from tracker.errors import InputError
from tracker.filters.measurement import H1, H2, H11
from tracker.linalg import LOG_2PI, cholesky_lower, log_det_from_cholesky, solve_lower

# --------------------------------------------------------------------------------------------
# The paper's published values (percent), tables tab_results_* of the .tex.
# --------------------------------------------------------------------------------------------

COVARIANCES = ("steady-state", "arbitrary")
DISTANCES = ("maha", "asso-ll", "asso-ll-no-2pi")
MEASUREMENTS = ("H1", "H2", "H1+H11")

#: (table, n_tracks, measurement, distance) -> published correct assignment rate [%].
PAPER_VALUES: dict[tuple[int, int, str, str], float] = {}


def _fill_paper_values() -> None:
    two_d = {
        1: {
            "maha": (79.3, 79.8, 49.8, 50.9, 34.5, 35.6),
            "asso-ll": (81.9, 82.3, 55.0, 56.0, 40.5, 41.5),
        },
        2: {
            "maha": (72.3, 70.8, 39.2, 37.6, 25.9, 24.7),
            "asso-ll": (72.4, 70.8, 39.4, 37.8, 26.2, 24.9),
        },
    }
    for table, rows in two_d.items():
        for distance, values in rows.items():
            for k, value in enumerate(values):
                n = (10, 30, 50)[k // 2]
                meas = ("H1", "H2")[k % 2]
                PAPER_VALUES[(table, n, meas, distance)] = value
    mixed = {
        3: {
            "maha": (72.1, 40.2, 27.4),
            "asso-ll": (79.8, 53.4, 40.9),
            "asso-ll-no-2pi": (79.0, 51.7, 39.2),
        },
        4: {
            "maha": (65.7, 32.6, 21.4),
            "asso-ll": (73.2, 42.3, 29.4),
            "asso-ll-no-2pi": (72.2, 40.7, 28.2),
        },
    }
    for table, mixed_rows in mixed.items():
        for distance, mixed_values in mixed_rows.items():
            for n, value in zip((10, 30, 50), mixed_values, strict=True):
                PAPER_VALUES[(table, n, "H1+H11", distance)] = value


_fill_paper_values()

TABLE_COVARIANCE = {1: "steady-state", 2: "arbitrary", 3: "steady-state", 4: "arbitrary"}
TABLE_TITLES = {
    1: "Table 1: correct assignment rate [%], tracks in steady state",
    2: "Table 2: correct assignment rate [%], tracks with arbitrary covariance shape",
    3: "Table 3: steady state, one- and two-dimensional measurements (H1, H11)",
    4: "Table 4: arbitrary covariance shape, one- and two-dimensional measurements (H1, H11)",
}


@dataclass(frozen=True, order=True)
class Cell:
    """One cell of the paper's tables."""

    table: int
    n_tracks: int
    measurement: str
    distance: str

    @property
    def covariance(self) -> str:
        return TABLE_COVARIANCE[self.table]

    @property
    def paper_percent(self) -> float | None:
        return PAPER_VALUES.get((self.table, self.n_tracks, self.measurement, self.distance))


def table_cells(n_tracks: Sequence[int] = (10, 30, 50)) -> tuple[Cell, ...]:
    """The cells of the four tables in print order (42 cells for N in {10, 30, 50})."""
    cells: list[Cell] = []
    for table in (1, 2):
        for distance in ("maha", "asso-ll"):
            for n in n_tracks:
                for meas in ("H1", "H2"):
                    cells.append(Cell(table, n, meas, distance))
    for table in (3, 4):
        for distance in DISTANCES:
            for n in n_tracks:
                cells.append(Cell(table, n, "H1+H11", distance))
    return tuple(cells)


# --------------------------------------------------------------------------------------------
# Settings and results
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PaperSettings:
    """Parameters of the experiment. Ranges are closed intervals ``(low, high)`` of variances.

    ``dt`` [s] and ``v_var`` [(m/s^2)^2] enter the steady state only through V dt^4 (the
    position block of P^- depends on the maneuvering index sigma_v dt^2 / sigma_r), so they
    trade off. ``p_vel_var`` [(m/s)^2] does not affect any table (all measurement models see
    position only); it shapes the velocity part of the arbitrary P^- for completeness.
    """

    batches: int = 10
    scenarios_per_batch: int = 10_000
    seed: int = 0
    n_tracks: tuple[int, ...] = (10, 30, 50)
    dt: float = 1.0
    r_var: tuple[float, float] = (0.01, 12.0)
    v_var: tuple[float, float] = (0.001, 4.0)
    p_pos_var: tuple[float, float] = (0.01, 43.0)
    p_vel_var: tuple[float, float] = (0.01, 25.0)
    pos_half_width: float = 20.0
    vel_half_width: float = 40.0
    #: Scenarios drawn from one random stream (a fixed unit: results do not depend on workers).
    rng_block: int = 100

    def validate(self) -> None:
        """Raise :class:`InputError` naming the first bad option."""
        if self.batches < 1:
            raise InputError(f"must be >= 1, got {self.batches}", where="--batches")
        if self.scenarios_per_batch < 1:
            raise InputError(
                f"must be >= 1, got {self.scenarios_per_batch}", where="--scenarios-per-batch"
            )
        if self.seed < 0:
            raise InputError(f"must be >= 0, got {self.seed}", where="--seed")
        if not self.n_tracks or any(n < 2 for n in self.n_tracks):
            raise InputError(f"every N must be >= 2, got {self.n_tracks}", where="--n-tracks")
        if not (math.isfinite(self.dt) and self.dt > 0):
            raise InputError(f"must be a finite number > 0, got {self.dt}", where="--dt")
        for name, rng in (
            ("--r-var", self.r_var),
            ("--v-var", self.v_var),
            ("--p-pos-var", self.p_pos_var),
            ("--p-vel-var", self.p_vel_var),
        ):
            lo, hi = rng
            if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi):
                raise InputError(f"need 0 < LOW <= HIGH (finite), got {lo} {hi}", where=name)
        for name, w in (
            ("--pos-half-width", self.pos_half_width),
            ("--vel-half-width", self.vel_half_width),
        ):
            if not (math.isfinite(w) and w > 0):
                raise InputError(f"must be a finite number > 0, got {w}", where=name)
        if self.rng_block < 1:
            raise InputError(f"must be >= 1, got {self.rng_block}", where="rng_block")

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        for key in ("n_tracks", "r_var", "v_var", "p_pos_var", "p_vel_var"):
            d[key] = list(d[key])
        return d


@dataclass(frozen=True)
class CellResult:
    """Result of one table cell: rates are fractions in [0, 1]."""

    cell: Cell
    correct_rate: float
    batch_std: float
    batch_rates: tuple[float, ...]

    @property
    def paper_percent(self) -> float | None:
        return self.cell.paper_percent

    @property
    def difference_pp(self) -> float | None:
        """Reproduced minus published, in percentage points."""
        p = self.paper_percent
        return None if p is None else 100.0 * self.correct_rate - p

    def record(self) -> dict[str, Any]:
        return {
            "table": self.cell.table,
            "covariance": self.cell.covariance,
            "n_tracks": self.cell.n_tracks,
            "measurement": self.cell.measurement,
            "distance": self.cell.distance,
            "correct_rate": self.correct_rate,
            "batch_std": self.batch_std,
        }


@dataclass(frozen=True)
class PaperResults:
    settings: PaperSettings
    cells: tuple[CellResult, ...]
    elapsed_s: float = 0.0
    workers: int = 1
    solver: str = ""

    def by_cell(self) -> dict[Cell, CellResult]:
        return {c.cell: c for c in self.cells}

    def to_json(self) -> dict[str, Any]:
        return {
            "settings": self.settings.to_dict(),
            "results": [c.record() for c in self.cells],
        }


# --------------------------------------------------------------------------------------------
# Covariances
# --------------------------------------------------------------------------------------------


def rotation_2d(angle: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation matrices for an array of angles, shape ``angle.shape + (2, 2)``."""
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


def rotated_diagonal(variances: NDArray[np.float64], angle: NDArray[np.float64]) -> NDArray:
    """Rot(angle) diag(variances) Rot(angle)^T for stacks: ``variances (..., 2)``."""
    U = rotation_2d(angle)
    return (U * variances[..., None, :]) @ np.swapaxes(U, -1, -2)


def random_covariance_2d(
    rng: np.random.Generator, shape: tuple[int, ...], var_range: tuple[float, float]
) -> NDArray[np.float64]:
    """The paper's random covariance: diagonal entries ~ U(var_range), rotated by U(0, 2 pi)."""
    variances = rng.uniform(var_range[0], var_range[1], size=shape + (2,))
    angle = rng.uniform(0.0, 2.0 * math.pi, size=shape)
    return rotated_diagonal(variances, angle)


def random_state_covariance(
    rng: np.random.Generator,
    shape: tuple[int, ...],
    pos_range: tuple[float, float],
    vel_range: tuple[float, float],
) -> NDArray[np.float64]:
    """Arbitrary-shape 4x4 P^- in state order [x, y, vx, vy], shape ``shape + (4, 4)``.

    diag(p_x, p_y, p_vx, p_vy) with position and velocity variances uniform in their ranges,
    rotated by one frame rotation blkdiag(Rot(phi), Rot(phi)), phi ~ U(0, 2 pi): the position
    block and the velocity block are each rotated by the same angle; no position-velocity
    correlation.
    """
    pos = rng.uniform(pos_range[0], pos_range[1], size=shape + (2,))
    vel = rng.uniform(vel_range[0], vel_range[1], size=shape + (2,))
    angle = rng.uniform(0.0, 2.0 * math.pi, size=shape)
    P = np.zeros(shape + (4, 4))
    P[..., :2, :2] = rotated_diagonal(pos, angle)
    P[..., 2:, 2:] = rotated_diagonal(vel, angle)
    return P


def _inv_2x2(M: NDArray[np.float64]) -> NDArray[np.float64]:
    det = M[..., 0, 0] * M[..., 1, 1] - M[..., 0, 1] * M[..., 1, 0]
    out = np.empty_like(M)
    out[..., 0, 0] = M[..., 1, 1] / det
    out[..., 1, 1] = M[..., 0, 0] / det
    out[..., 0, 1] = -M[..., 0, 1] / det
    out[..., 1, 0] = -M[..., 1, 0] / det
    return out


def _position_block(H: NDArray[np.float64]) -> NDArray[np.float64]:
    H = np.asarray(H, dtype=float)
    if H.shape != (2, 4) or np.any(H[:, 2:] != 0.0):
        raise InputError(
            f"steady state needs a 2-D position measurement H = [T 0], got {H.tolist()}",
            where="H",
        )
    T = H[:, :2]
    if abs(np.linalg.det(T)) < 1e-12:
        raise InputError(f"position block of H must be invertible, got {T.tolist()}", where="H")
    return T


def steady_state_prediction_cov(
    dt: float, V: NDArray[np.float64], R: NDArray[np.float64], H: NDArray[np.float64] = H1.H
) -> NDArray[np.float64]:
    """Steady-state prediction covariance P^- of the appendix model, for stacks of (V, R).

    Solves P = F P F^T - F P H^T (H P H^T + R)^-1 H P F^T + G V G^T with F = cv_transition(dt),
    G = cv_noise_gain(dt) -- what ``scipy.linalg.solve_discrete_are(F.T, H.T, G V G.T, R)``
    returns -- in closed form, vectorised over the leading dimensions of ``V (..., 2, 2)`` and
    ``R (..., 2, 2)`` (both symmetric positive definite). ``H`` is any position measurement
    [T 0] with T an invertible 2x2 (H1, H2).

    Method: z = T [I 0] x + r is the measurement [I 0] x + T^-1 r, so R_eff = T^-1 R T^-T.
    F and G act on x and y alike (F = F_1 (x) I_2, G = g_1 (x) I_2), hence for any invertible
    2x2 M, P(M V M^T, M R M^T) = (I_2 (x) M) P(V, R) (I_2 (x) M)^T. With M = L U, L L^T = R_eff
    and U the eigenvectors of L^-1 V L^-T = U diag(q_1, q_2) U^T, the problem splits into two
    one-axis position-velocity DAREs with unit measurement variance and acceleration variance
    q_k, whose solution is closed form in the maneuvering index lam = sqrt(q) dt^2: with
    s + 1/s = 2 + lam/2 (s > 1), the innovation variance is s^2, a = s^2 - 1, b = lam s / dt,
    c = a b / (s^2 dt) + q dt^2 / 2 (P^- = [[a, b], [b, c]]).

    Returns
    -------
    array (..., 4, 4), state order [x, y, vx, vy]
    """
    if not (math.isfinite(dt) and dt > 0):
        raise InputError(f"time step must be > 0, got {dt}", where="dt")
    T = _position_block(H)
    V = np.asarray(V, dtype=float)
    R = np.asarray(R, dtype=float)
    Ti = np.linalg.inv(T)
    R_eff = Ti @ R @ Ti.T
    # L: lower Cholesky of R_eff (2x2 closed form)
    l00 = np.sqrt(R_eff[..., 0, 0])
    l10 = R_eff[..., 1, 0] / l00
    l11 = np.sqrt(R_eff[..., 1, 1] - l10 * l10)
    # W = L^-1 V L^-T
    i00, i10, i11 = 1.0 / l00, -l10 / (l00 * l11), 1.0 / l11
    v00, v01, v11 = V[..., 0, 0], 0.5 * (V[..., 0, 1] + V[..., 1, 0]), V[..., 1, 1]
    w00 = i00 * i00 * v00
    w01 = i00 * (i10 * v00 + i11 * v01)
    w11 = i10 * i10 * v00 + 2.0 * i10 * i11 * v01 + i11 * i11 * v11
    # eigen-decomposition of the symmetric 2x2 W
    theta = 0.5 * np.arctan2(2.0 * w01, w00 - w11)
    mean = 0.5 * (w00 + w11)
    q1 = mean + np.hypot(0.5 * (w00 - w11), w01)
    q2 = (w00 * w11 - w01 * w01) / q1
    q = np.stack([q1, q2], axis=-1)
    lam = np.sqrt(q) * dt * dt
    s_minus_1 = 0.5 * (0.5 * lam + np.sqrt(lam * (2.0 + 0.25 * lam)))
    s = 1.0 + s_minus_1
    a = s_minus_1 * (s + 1.0)
    b = lam * s / dt
    c = a * b / (s * s * dt) + 0.5 * q * dt * dt
    L = np.zeros(R_eff.shape)
    L[..., 0, 0], L[..., 1, 0], L[..., 1, 1] = l00, l10, l11
    M = L @ rotation_2d(theta)
    Mt = np.swapaxes(M, -1, -2)
    P = np.empty(R_eff.shape[:-2] + (4, 4))
    P[..., :2, :2] = (M * a[..., None, :]) @ Mt
    P[..., :2, 2:] = (M * b[..., None, :]) @ Mt
    P[..., 2:, :2] = P[..., :2, 2:]
    P[..., 2:, 2:] = (M * c[..., None, :]) @ Mt
    return P


# --------------------------------------------------------------------------------------------
# Scenario draws and distance matrices
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ScenarioDraw:
    """One block of scenarios: ``B`` scenarios of ``N`` tracks, arrays with leading (B, N)."""

    truth: NDArray[np.float64]  # (B, N, 4)
    R: NDArray[np.float64]  # (B, N, 2, 2) measurement noise of measurement i
    V: NDArray[np.float64]  # (B, N, 2, 2) process noise of track i
    P_arbitrary: NDArray[np.float64]  # (B, N, 4, 4)
    e_meas: NDArray[np.float64]  # (B, N, 2) standard normal
    e_state: NDArray[np.float64]  # (B, N, 4) standard normal


def draw_scenarios(
    rng: np.random.Generator, settings: PaperSettings, n_scenarios: int, n_tracks: int
) -> ScenarioDraw:
    """Draw every random number of ``n_scenarios`` scenarios at once (fixed order)."""
    shape = (n_scenarios, n_tracks)
    pw, vw = settings.pos_half_width, settings.vel_half_width
    low = np.array([-pw, -pw, -vw, -vw])
    truth = rng.uniform(low, -low, size=shape + (4,))
    R = random_covariance_2d(rng, shape, settings.r_var)
    V = random_covariance_2d(rng, shape, settings.v_var)
    P = random_state_covariance(rng, shape, settings.p_pos_var, settings.p_vel_var)
    e_meas = rng.standard_normal(shape + (2,))
    e_state = rng.standard_normal(shape + (4,))
    return ScenarioDraw(truth, R, V, P, e_meas, e_state)


def pair_distances(
    z_pred: NDArray[np.float64],
    HPHt: NDArray[np.float64],
    z: NDArray[np.float64],
    R: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """d2_Maha and d2_AssoLL (P_D = 1) of every (track i, measurement j) pair, via the library.

    ``z_pred (B, N, n)`` = H xhat_i, ``HPHt (B, N, n, n)``, ``z (B, M, n)``, ``R (B, M, n, n)``;
    dz_ij = z_j - H xhat_i and S_ij = H P_i H^T + R_j. Returns two arrays (B, N, M). One
    Cholesky of each S serves both distances (library ``cholesky_lower``, ``solve_lower``,
    ``log_det_from_cholesky``). The pair arrays are laid out component-major, so that every
    matrix element the library touches is a contiguous array. Any measurement dimension n.
    """
    B, N, n = z_pred.shape
    M = z.shape[1]
    dz_planes = np.empty((n, B, N, M))
    S_planes = np.empty((n, n, B, N, M))
    for a in range(n):
        np.subtract(z[:, None, :, a], z_pred[:, :, None, a], out=dz_planes[a])
        for b in range(n):
            np.add(HPHt[:, :, None, a, b], R[:, None, :, a, b], out=S_planes[a, b])
    dz = np.moveaxis(dz_planes, 0, -1)
    S = np.moveaxis(np.moveaxis(S_planes, 0, -1), 0, -1)
    L = cholesky_lower(S)
    y = solve_lower(L, dz)
    maha = np.einsum("...i,...i->...", y, y)
    asso = maha + log_det_from_cholesky(L) + n * LOG_2PI
    return maha, asso


def pair_distances_fast(
    z_pred: NDArray[np.float64],
    HPHt: NDArray[np.float64],
    z: NDArray[np.float64],
    R: NDArray[np.float64],
    out: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
    work: Sequence[NDArray[np.float64]] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Same as :func:`pair_distances` for n = 1 or 2, in closed form (about 3x faster).

    For the 2x2 S = [[s00, s01], [s01, s11]]: d2_Maha = (s11 dz0^2 - 2 s01 dz0 dz1 + s00 dz1^2)
    / |S| and d2_AssoLL = d2_Maha + ln|S| + 2 ln 2 pi; for n = 1, dz^2 / s + ln s + ln 2 pi.
    The pair structure S_ij = H P_i H^T + R_j is broadcast, never stored as (..., n, n).
    ``out`` = (maha, asso) arrays (B, N, M) to write into; ``work``: six scratch arrays of
    that shape for the n = 2 case (no temporaries are allocated then). Tested equal to the
    library routine (tests/test_paper.py); other n fall back to it.
    """
    n = z_pred.shape[-1]
    shape = (z_pred.shape[0], z_pred.shape[1], z.shape[1])
    maha, asso = out if out is not None else (np.empty(shape), np.empty(shape))
    if n not in (1, 2):
        maha[...], asso[...] = pair_distances(z_pred, HPHt, z, R)
        return maha, asso
    if n == 1:
        s = HPHt[:, :, None, 0, 0] + R[:, None, :, 0, 0]
        d = np.subtract(z[:, None, :, 0], z_pred[:, :, None, 0], out=maha)
        d *= d
        d /= s
        np.log(s, out=asso)
        asso += d
        asso += LOG_2PI
        return maha, asso
    s00, s01, s11, d0, d1, t = work if work is not None else (None,) * 6
    s00 = np.add(HPHt[:, :, None, 0, 0], R[:, None, :, 0, 0], out=s00)
    s01 = np.add(HPHt[:, :, None, 0, 1], R[:, None, :, 0, 1], out=s01)
    s11 = np.add(HPHt[:, :, None, 1, 1], R[:, None, :, 1, 1], out=s11)
    d0 = np.subtract(z[:, None, :, 0], z_pred[:, :, None, 0], out=d0)
    d1 = np.subtract(z[:, None, :, 1], z_pred[:, :, None, 1], out=d1)
    det = np.multiply(s00, s11, out=asso)
    t = np.multiply(s01, s01, out=t)
    det -= t
    np.multiply(d0, d0, out=maha)
    maha *= s11
    np.multiply(d0, d1, out=t)
    t *= s01
    t *= 2.0
    maha -= t
    np.multiply(d1, d1, out=t)
    t *= s00
    maha += t
    maha /= det
    np.log(det, out=asso)
    asso += maha
    asso += 2.0 * LOG_2PI
    return maha, asso


#: Scenarios per call of the pair-distance routine (cache-sized chunks).
PAIR_CHUNK_SCENARIOS = 10


def pair_distances_chunked(
    z_pred: NDArray[np.float64],
    HPHt: NDArray[np.float64],
    z: NDArray[np.float64],
    R: NDArray[np.float64],
    method: str = "fast",
    chunk: int = PAIR_CHUNK_SCENARIOS,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`pair_distances_fast` (``method="fast"``) or the library-based
    :func:`pair_distances` (``method="library"``), over chunks of scenarios."""
    if method not in ("fast", "library"):
        raise InputError(f"unknown distance method {method!r}; known: fast, library")
    B, N = z_pred.shape[:2]
    maha = np.empty((B, N, z.shape[1]))
    asso = np.empty_like(maha)
    for k in range(0, B, chunk):
        sl = slice(k, k + chunk)
        if method == "fast":
            pair_distances_fast(z_pred[sl], HPHt[sl], z[sl], R[sl], out=(maha[sl], asso[sl]))
        else:
            maha[sl], asso[sl] = pair_distances(z_pred[sl], HPHt[sl], z[sl], R[sl])
    return maha, asso


def correct_assignments(costs: NDArray[np.float64], solver: str = "auto") -> NDArray[np.int64]:
    """Number of rows assigned their own column by the optimal assignment, per scenario.

    ``costs (B, N, N)``; ``solver`` as in :func:`tracker.association.batch_assignment.assign_batch`.
    """
    costs = np.asarray(costs, dtype=float)
    cols = assign_batch(costs, solver=solver)
    return np.count_nonzero(cols == np.arange(costs.shape[1]), axis=1)


def correct_rate(costs: NDArray[np.float64]) -> float:
    """Fraction of tracks (rows) assigned their own measurement, over all scenarios."""
    costs = np.asarray(costs, dtype=float)
    if costs.ndim == 2:
        costs = costs[None]
    return float(correct_assignments(costs).sum() / (costs.shape[0] * costs.shape[1]))


def odd_pair_mask(n: int) -> NDArray[np.bool_]:
    """(n, n) mask of the pairs (i, j) with i and j both odd in the paper's 1-based numbering.

    These are the 0-based indices 0, 2, 4, ...: the mixed tables score them with H11.
    """
    odd = np.arange(1, n + 1) % 2 == 1
    return odd[:, None] & odd[None, :]


@dataclass(frozen=True)
class _ModelInputs:
    """Block-level inputs of the pair distances of one (covariance, measurement model).

    ``pair`` = (z_pred, HPHt, z, R) of the 2-D model; ``odd`` the same for the 1-D H11 model
    on the odd tracks and measurements (None unless the mixed matrices are wanted).
    """

    covariance: str
    measurement: str
    pair: tuple[NDArray[np.float64], ...]
    odd: tuple[NDArray[np.float64], ...] | None


def _block_inputs(
    settings: PaperSettings, draw: ScenarioDraw, wanted: Sequence[tuple[str, str]] | None
) -> list[_ModelInputs]:
    wanted_set = (
        {(c, m) for c in COVARIANCES for m in MEASUREMENTS} if wanted is None else set(wanted)
    )
    truth, R = draw.truth, draw.R
    inputs: list[_ModelInputs] = []
    for cov in COVARIANCES:
        for model in (H1, H2):
            mixed = model is H1 and (cov, "H1+H11") in wanted_set
            if (cov, model.name) not in wanted_set and not mixed:
                continue
            H = model.H
            if cov == "steady-state":
                P = steady_state_prediction_cov(settings.dt, draw.V, R, H)
            else:
                P = draw.P_arbitrary
            x_pred = truth + np.einsum("...ij,...j->...i", cholesky_lower(P), draw.e_state)
            z = truth @ H.T + np.einsum("...ij,...j->...i", cholesky_lower(R), draw.e_meas)
            odd = None
            if mixed:
                # pairs (i, j) both odd in 1-based numbering = 0-based indices 0, 2, 4, ...:
                # 1-D H11 on the first component of z_j, with R_j[0, 0]
                h = H11.H
                odd = (x_pred[:, ::2] @ h.T, h @ P[:, ::2] @ h.T, z[:, ::2, :1], R[:, ::2, :1, :1])
            inputs.append(_ModelInputs(cov, model.name, (x_pred @ H.T, H @ P @ H.T, z, R), odd))
    return inputs


def _matrix_keys(inputs: Sequence[_ModelInputs]) -> list[tuple[str, str, str]]:
    keys = []
    for inp in inputs:
        keys += [(inp.covariance, inp.measurement, d) for d in ("maha", "asso-ll")]
        if inp.odd is not None:
            keys += [(inp.covariance, "H1+H11", d) for d in DISTANCES]
    return keys


def _chunk_matrices(
    inputs: Sequence[_ModelInputs],
    sl: slice,
    out: dict[tuple[str, str, str], NDArray[np.float64]],
    method: str = "fast",
    work: Sequence[NDArray[np.float64]] | None = None,
) -> None:
    """Distance matrices of the scenarios ``sl`` of a block into ``out[key][: len(sl)]``.

    Every array of ``out`` is C-contiguous with leading dimension >= the chunk size;
    ``work``: optional scratch arrays for :func:`pair_distances_fast`, of the same shape.
    """
    for inp in inputs:
        z_pred, HPHt, z, R = (a[sl] for a in inp.pair)
        B = z_pred.shape[0]
        maha = out[(inp.covariance, inp.measurement, "maha")][:B]
        asso = out[(inp.covariance, inp.measurement, "asso-ll")][:B]
        if method == "fast":
            w = None if work is None else [a[:B] for a in work]
            pair_distances_fast(z_pred, HPHt, z, R, out=(maha, asso), work=w)
        else:
            maha[...], asso[...] = pair_distances(z_pred, HPHt, z, R)
        if inp.odd is None:
            continue
        oz_pred, oHPHt, oz, oR = (a[sl] for a in inp.odd)
        if method == "fast":
            odd_maha, odd_asso = pair_distances_fast(oz_pred, oHPHt, oz, oR)
        else:
            odd_maha, odd_asso = pair_distances(oz_pred, oHPHt, oz, oR)
        m_mix = out[(inp.covariance, "H1+H11", "maha")][:B]
        a_mix = out[(inp.covariance, "H1+H11", "asso-ll")][:B]
        no2pi = out[(inp.covariance, "H1+H11", "asso-ll-no-2pi")][:B]
        m_mix[...] = maha
        m_mix[:, ::2, ::2] = odd_maha
        a_mix[...] = asso
        a_mix[:, ::2, ::2] = odd_asso
        np.subtract(asso, 2.0 * LOG_2PI, out=no2pi)
        np.subtract(odd_asso, LOG_2PI, out=no2pi[:, ::2, ::2])


def block_cost_matrices(
    settings: PaperSettings,
    draw: ScenarioDraw,
    wanted: Sequence[tuple[str, str]] | None = None,
    method: str = "fast",
) -> dict[tuple[str, str, str], NDArray[np.float64]]:
    """Distance matrices of one block: (covariance, measurement, distance) -> (B, N, N).

    ``wanted`` lists the (covariance, measurement) pairs to compute (default: all six).
    Rows are predicted tracks, columns measurements. The mixed matrices ("H1+H11") are the H1
    matrices with the odd/odd pairs (1-based) replaced by 1-D H11 distances on the first
    measurement component with R_j[0, 0]; for d2_AssoLL - n ln 2pi, n is 1 on those pairs and
    2 elsewhere. ``method`` is "fast" (:func:`pair_distances_fast`) or "library"
    (:func:`pair_distances`); the pairs are computed in chunks of
    ``PAIR_CHUNK_SCENARIOS`` scenarios, exactly as :func:`run_block` does.
    """
    if method not in ("fast", "library"):
        raise InputError(f"unknown distance method {method!r}; known: fast, library")
    inputs = _block_inputs(settings, draw, wanted)
    B, N = draw.truth.shape[:2]
    out = {key: np.empty((B, N, N)) for key in _matrix_keys(inputs)}
    for k in range(0, B, PAIR_CHUNK_SCENARIOS):
        sl = slice(k, k + PAIR_CHUNK_SCENARIOS)
        _chunk_matrices(inputs, sl, {key: a[sl] for key, a in out.items()}, method)
    return out


def _count_correct(mat: NDArray[np.float64], n: int, solver: str = "auto") -> int:
    """Correct assignments of the leading n x n problems of ``mat (B, N, N)``.

    ``solver`` "jv": the compiled batch solver (:mod:`tracker.association.batch_assignment`),
    one call for the whole batch; "scipy": ``linear_sum_assignment`` per problem, each
    column-reduced first (c_ij - min_i c_ij: the optimal assignment is the same and the
    shortest augmenting path search needs about 20 % less time); "auto": jv if numba is
    installed. Every solver returns the optimal assignment, so the counts are the same.
    """
    if resolve_solver(solver) == "jv":
        return count_diagonal_assignments(mat, n, solver="jv")
    sub = mat[:, :n, :n]
    red = sub - sub.min(axis=1, keepdims=True)
    return count_diagonal_assignments(red, n, solver="scipy")


def run_block(
    settings: PaperSettings,
    batch: int,
    block: int,
    cells: Sequence[Cell] | None = None,
    method: str = "fast",
    solver: str = "auto",
) -> NDArray[np.int64]:
    """Correct-assignment counts of every cell for one random block of a batch.

    The distance matrices are computed and solved chunk by chunk (``PAIR_CHUNK_SCENARIOS``
    scenarios), so that they stay in the cache and no large array is allocated per block.
    ``solver``: see :func:`_count_correct`; the counts do not depend on it.
    """
    solver = resolve_solver(solver)
    cells = table_cells(settings.n_tracks) if cells is None else cells
    start = block * settings.rng_block
    count = min(settings.rng_block, settings.scenarios_per_batch - start)
    rng = np.random.default_rng(np.random.SeedSequence(settings.seed, spawn_key=(batch, block)))
    n_max = max(settings.n_tracks)
    draw = draw_scenarios(rng, settings, count, n_max)
    wanted = sorted({(c.covariance, c.measurement) for c in cells})
    inputs = _block_inputs(settings, draw, wanted)
    chunk = PAIR_CHUNK_SCENARIOS
    bufs = {key: np.empty((chunk, n_max, n_max)) for key in _matrix_keys(inputs)}
    work = [np.empty((chunk, n_max, n_max)) for _ in range(6)]
    keys = [(c.covariance, c.measurement, c.distance) for c in cells]
    totals = np.zeros(len(cells), dtype=np.int64)
    for first in range(0, count, chunk):
        sl = slice(first, min(first + chunk, count))
        _chunk_matrices(inputs, sl, bufs, method, work)
        m = sl.stop - sl.start
        for k, (cell, key) in enumerate(zip(cells, keys, strict=True)):
            totals[k] += _count_correct(bufs[key][:m], cell.n_tracks, solver)
    return totals


# --------------------------------------------------------------------------------------------
# Driver
# --------------------------------------------------------------------------------------------


def _run_task(
    settings: PaperSettings, batch: int, blocks: range, solver: str
) -> tuple[int, NDArray]:
    cells = table_cells(settings.n_tracks)
    total = np.zeros(len(cells), dtype=np.int64)
    for block in blocks:
        total += run_block(settings, batch, block, cells, solver=solver)
    return batch, total


def _tasks(settings: PaperSettings, blocks_per_task: int) -> list[tuple[int, range]]:
    n_blocks = -(-settings.scenarios_per_batch // settings.rng_block)
    tasks = []
    for batch in range(settings.batches):
        for first in range(0, n_blocks, blocks_per_task):
            tasks.append((batch, range(first, min(first + blocks_per_task, n_blocks))))
    return tasks


ProgressFn = Callable[[int, int, float], None]


def run_experiment(
    settings: PaperSettings,
    workers: int = 1,
    progress: ProgressFn | None = None,
    blocks_per_task: int = 5,
    solver: str = "auto",
) -> PaperResults:
    """Run all batches; ``progress(batches_done, batches_total, elapsed_s)`` after each batch.

    ``workers > 1`` runs tasks (a few random blocks each) in a process pool. The result depends
    on ``settings`` only, not on ``workers``, ``blocks_per_task`` or ``solver`` ("auto",
    "jv" or "scipy", see :func:`_count_correct`).
    """
    settings.validate()
    solver = resolve_solver(solver)
    if workers < 1:
        raise InputError(f"must be >= 1, got {workers}", where="--workers")
    cells = table_cells(settings.n_tracks)
    t0 = time.perf_counter()
    tasks = _tasks(settings, blocks_per_task)
    remaining = {b: 0 for b in range(settings.batches)}
    for batch, _ in tasks:
        remaining[batch] += 1
    counts = np.zeros((settings.batches, len(cells)), dtype=np.int64)
    done = 0

    def finish(batch: int, total: NDArray) -> None:
        nonlocal done
        counts[batch] += total
        remaining[batch] -= 1
        if remaining[batch] == 0:
            done += 1
            if progress is not None:
                progress(done, settings.batches, time.perf_counter() - t0)

    if workers == 1:
        for batch, blocks in tasks:
            finish(*_run_task(settings, batch, blocks, solver))
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = [pool.submit(_run_task, settings, b, blk, solver) for b, blk in tasks]
            for fut in as_completed(futures):
                finish(*fut.result())
    elapsed = time.perf_counter() - t0
    return summarise(settings, cells, counts, elapsed, workers, solver)


def summarise(
    settings: PaperSettings,
    cells: Sequence[Cell],
    counts: NDArray[np.int64],
    elapsed: float = 0.0,
    workers: int = 1,
    solver: str = "",
) -> PaperResults:
    """Per-cell mean and batch standard deviation from counts ``(batches, cells)``."""
    results = []
    for k, cell in enumerate(cells):
        rates = counts[:, k] / (settings.scenarios_per_batch * cell.n_tracks)
        std = float(np.std(rates, ddof=1)) if len(rates) > 1 else 0.0
        results.append(CellResult(cell, float(rates.mean()), std, tuple(float(r) for r in rates)))
    return PaperResults(settings, tuple(results), elapsed, workers, solver)


# --------------------------------------------------------------------------------------------
# Output
# --------------------------------------------------------------------------------------------


def format_tables(results: PaperResults) -> str:
    """The four tables, each cell: reproduced +- batch std | paper | difference [pp]."""
    by = {
        (c.cell.table, c.cell.n_tracks, c.cell.measurement, c.cell.distance): c
        for c in results.cells
    }
    lines: list[str] = []
    ns = results.settings.n_tracks
    names = {"maha": "d2_Maha", "asso-ll": "d2_AssoLL", "asso-ll-no-2pi": "d2_AssoLL-n ln2pi"}
    for table in (1, 2, 3, 4):
        meas = ("H1", "H2") if table <= 2 else ("H1+H11",)
        dists = ("maha", "asso-ll") if table <= 2 else DISTANCES
        lines.append(TABLE_TITLES[table])
        lines.append("  each cell: reproduced +- batch std (paper, difference) [%, pp]")
        header = f"  {'':<18}" + "".join(f"{f'N={n} {m}':>28}" for n in ns for m in meas)
        lines.append(header)
        for dist in dists:
            row = f"  {names[dist]:<18}"
            for n in ns:
                for m in meas:
                    c = by.get((table, n, m, dist))
                    if c is None:
                        row += f"{'-':>28}"
                        continue
                    txt = f"{100 * c.correct_rate:5.1f}+-{100 * c.batch_std:.1f}"
                    if c.paper_percent is not None:
                        txt += f" ({c.paper_percent:4.1f}, {c.difference_pp:+.1f})"
                    row += f"{txt:>28}"
            lines.append(row)
        lines.append("")
    diffs = [abs(c.difference_pp) for c in results.cells if c.difference_pp is not None]
    if diffs:
        miss = sum(d > 1.0 for d in diffs)
        lines.append(
            f"max |difference| to the paper: {max(diffs):.2f} pp; "
            f"cells off by more than 1.0 pp: {miss} of {len(diffs)}"
        )
    return "\n".join(lines)


__all__ = [
    "Cell",
    "CellResult",
    "PAPER_VALUES",
    "PaperResults",
    "PaperSettings",
    "ScenarioDraw",
    "block_cost_matrices",
    "correct_assignments",
    "correct_rate",
    "draw_scenarios",
    "format_tables",
    "odd_pair_mask",
    "pair_distances",
    "random_covariance_2d",
    "random_state_covariance",
    "rotated_diagonal",
    "run_block",
    "run_experiment",
    "steady_state_prediction_cov",
    "summarise",
    "table_cells",
]
