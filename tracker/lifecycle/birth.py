"""A new target's state prior in the likelihood: a birth model turns each detection into its
own new-target density.

Reid's joint association probability (the paper's eq_joint_association_probability) multiplies,
per detection j, P_D N(z_j; ...) for a detection of a track, beta_FD for a false one and beta_NT
for a new track's. beta_NT is a density over measurement space, taken uniform: a new target's
detection is as likely anywhere in the region of volume V. With a state prior p_B(x) of a new
target (its detection density lambda_B p_B), the new-track factor of detection j is instead

    beta_NT,j = lambda_B integral p_B(x) N(z_j; H x, R_j) dx
              = beta_NT V integral p_B(x) N(z_j; H x, R_j) dx      (beta_NT = lambda_B / V),

which is beta_NT wherever p_B is uniform over the region. A detection that measures the
velocity (e.g. ``xy-vxvy``) sees the prior's velocity part: with the position uniform over the
region (the position part of V, A) and the velocity v of density q(v) independent of it, the
position's integral is 1 / A (away from the region's edge) and leaves the velocity rows' marginal
N(z_v; v, R_vv) (the measurement's velocity block, whatever its correlation with the position),

    beta_NT,j / beta_NT = V_v integral q(v) N(z_v,j; v, R_vv,j) dv,     V_v = V / A.

:class:`VelocityMixtureBirth` takes q as a mixture: weight w_0 = 1 - sum_k w_k on the uniform
density 1 / V_v over V_v that beta_NT assumes (a ship under way) and Gaussians N(m_k, s_k^2 I)
(a ship at rest: m = 0, s small), so in closed form

    ln(beta_NT,j / beta_NT) = ln( w_0 + sum_k w_k V_v N(z_v,j; m_k, s_k^2 I + R_vv,j) ),

by log-sum-exp. A detection without a velocity part (a position only) keeps beta_NT: 0.

The factor enters where beta_NT does (:meth:`~tracker.association.pairs.ScanPairs.new_costs`):
gnn-assoll's new-track column (-2 ln beta_NT,j), jpda's and the mht's unassigned density
lambda_j = beta_FD,j + beta_NT,j (:meth:`~tracker.association.pairs.ScanPairs.unassigned_shift`)
and the score logic's initial score ln(beta_NT,j / beta_FD,j) (docs/lifecycle.md).

A birth model is anything with ``log_factor(scan) -> (m,)`` (:class:`BirthModel`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from tracker.errors import InputError
from tracker.filters.state import StateLayout
from tracker.linalg import cholesky_lower, log_det_from_cholesky, solve_lower
from tracker.scan import Scan

_LOG_2PI = math.log(2.0 * math.pi)


@runtime_checkable
class BirthModel(Protocol):
    """ln(beta_NT,j / beta_NT) of a scan's detections from a new target's state prior."""

    def log_factor(self, scan: Scan) -> NDArray[np.float64]:
        """The log factor of every detection of ``scan``, shape (scan.size,); 0 where the
        prior says nothing beyond beta_NT's uniform density, -inf where a new target is
        impossible."""


def velocity_rows(model: object, state: StateLayout) -> tuple[int, ...] | None:
    """The rows of a linear measurement model (one with ``H``, bound to ``state``) that measure
    the state's velocity entries, one row per axis in the order of the axes (a row equal to 1
    on that entry and 0 elsewhere); None when the model measures no velocity this way, or when
    another row reads a velocity entry (the velocity is then not a part of the measurement of
    its own)."""
    H = getattr(model, "H", None)
    vel = state.velocity
    if H is None or not vel:
        return None
    H = np.asarray(H, dtype=float)
    if H.ndim != 2 or H.shape[1] != state.dim:
        return None
    rows: list[int] = []
    for c in vel:
        unit = np.zeros(state.dim)
        unit[c] = 1.0
        hit = np.flatnonzero((H == unit).all(axis=1))
        if hit.size == 0:
            return None
        rows.append(int(hit[0]))
    others = np.setdiff1d(np.arange(H.shape[0]), rows)
    if np.any(H[np.ix_(others, np.asarray(vel, dtype=np.intp))]):
        return None
    return tuple(rows)


_ROWS: dict[tuple[object, StateLayout], tuple[int, ...] | None] = {}


def _cached_rows(model: object, state: StateLayout) -> tuple[int, ...] | None:
    """:func:`velocity_rows`, once per (hashable) model and state."""
    try:
        return _ROWS[model, state]
    except KeyError:
        out = _ROWS[model, state] = velocity_rows(model, state)
        return out
    except TypeError:  # a model that cannot be a key
        return velocity_rows(model, state)


def _finite_number(v: object, key: str, low: float, low_open: bool) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise InputError(f"must be a finite number, got {v!r}", key)
    if v < low or (low_open and v == low):
        raise InputError(f"must be {'>' if low_open else '>='} {low:g}, got {v!r}", key)
    return float(v)


@dataclass(frozen=True)
class VelocityMixtureBirth:
    """A new target's velocity prior: weight ``1 - sum(weights)`` on the uniform density over
    ``velocity_volume`` (the (m/s)^d volume beta_NT's density assumes, e.g. 900 for
    [-15, 15]^2 m/s), and Gaussians N(``means[k]``, ``stds[k]``^2 I) of ``weights[k]`` (means
    default to zero: at rest). Its :meth:`log_factor` is the module docstring's closed form.
    """

    velocity_volume: float
    weights: tuple[float, ...]
    stds: tuple[float, ...]
    means: tuple[tuple[float, ...], ...] | None = None

    def __post_init__(self) -> None:
        _finite_number(self.velocity_volume, "velocity_volume", 0.0, True)
        w = tuple(_finite_number(x, "weights", 0.0, False) for x in _seq(self.weights, "weights"))
        s = tuple(_finite_number(x, "stds", 0.0, True) for x in _seq(self.stds, "stds"))
        if not w or len(w) != len(s):
            raise InputError(
                f"needs as many weights as stds, at least one, got {len(w)} and {len(s)}",
                "weights",
            )
        if sum(w) > 1.0 + 1e-12:
            raise InputError(f"the weights must sum to at most 1, got {sum(w):g}", "weights")
        object.__setattr__(self, "weights", w)
        object.__setattr__(self, "stds", s)
        if self.means is not None:
            m = [np.asarray(x, dtype=float) for x in _seq(self.means, "means")]
            if len(m) != len(w) or any(x.ndim != 1 or x.size == 0 for x in m):
                raise InputError("needs one mean vector per weight", "means")
            if len({x.size for x in m}) != 1 or not all(np.isfinite(x).all() for x in m):
                raise InputError("the means must be finite vectors of one length", "means")
            object.__setattr__(self, "means", tuple(tuple(x.tolist()) for x in m))

    @property
    def uniform_weight(self) -> float:
        """w_0 = 1 - sum(weights): the weight of beta_NT's uniform velocity density."""
        return max(0.0, 1.0 - math.fsum(self.weights))

    def log_factor(self, scan: Scan) -> NDArray[np.float64]:
        """ln(beta_NT,j / beta_NT) per detection: ln(w_0 + sum_k w_k V_v N(z_v; m_k, s_k^2 I
        + R_vv)) for a detection whose model measures the velocity (:func:`velocity_rows`), 0
        for one that does not."""
        out = np.zeros(scan.size)
        for g in scan.groups:
            rows = _cached_rows(g.model, scan.state)
            if rows is None or g.index.size == 0:
                continue
            out[g.index] = self.velocity_log_factor(
                g.z[:, rows], g.R[:, rows][:, :, rows], len(rows)
            )
        return out

    def velocity_log_factor(
        self, zv: NDArray[np.float64], Rv: NDArray[np.float64], d: int | None = None
    ) -> NDArray[np.float64]:
        """The log factor of measured velocities ``zv`` (m, d) with covariances ``Rv``
        (m, d, d)."""
        zv = np.asarray(zv, dtype=float)
        Rv = np.asarray(Rv, dtype=float)
        d = zv.shape[-1] if d is None else d
        if self.means is not None and len(self.means[0]) != d:
            raise InputError(
                f"the means have {len(self.means[0])} entries, the measured velocity {d}",
                "means",
            )
        eye = np.eye(d)
        log_v = math.log(self.velocity_volume)
        terms = []
        w0 = self.uniform_weight
        if w0 > 0.0:
            terms.append(np.full(zv.shape[0], math.log(w0)))
        for k, (w, s) in enumerate(zip(self.weights, self.stds, strict=True)):
            if w == 0.0:
                continue
            dz = zv if self.means is None else zv - np.asarray(self.means[k])
            L = cholesky_lower(Rv + (s * s) * eye)
            y = solve_lower(L, dz)
            log_n = -0.5 * (np.einsum("...i,...i->...", y, y) + log_det_from_cholesky(L))
            terms.append(math.log(w) + log_v - 0.5 * d * _LOG_2PI + log_n)
        if not terms:
            return np.full(zv.shape[0], -np.inf)
        stack = np.stack(terms)
        top = stack.max(axis=0)
        with np.errstate(invalid="ignore"):
            out = top + np.log(np.exp(stack - top).sum(axis=0))
        return np.where(np.isneginf(top), -np.inf, out)


def _seq(v: object, key: str) -> tuple:
    if isinstance(v, str) or not isinstance(v, tuple | list):
        raise InputError(f"must be a sequence of numbers, got {v!r}", key)
    return tuple(v)


def new_log_factor(model: BirthModel | None, scan: Scan) -> NDArray[np.float64] | None:
    """ln(beta_NT,j / beta_NT) of the detections of a scan (module docstring), None without a
    model."""
    if model is None:
        return None
    out = np.asarray(model.log_factor(scan), dtype=float)
    if out.shape != (scan.size,) or np.isnan(out).any() or np.isposinf(out).any():
        raise InputError(
            f"the birth model's log_factor gave shape {out.shape} or nan / +inf values for"
            f" {scan.size} detections",
            "birth_model",
        )
    return out
