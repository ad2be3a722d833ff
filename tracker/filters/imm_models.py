"""The model set of an interacting multiple model (IMM) filter: r motion models, the common
state they are mixed in, where each model's state sits inside it, and the Markov chain of the
modes (docs/imm.md, "Model set").

Each model moves its own state (``motion.state``): a constant velocity ``[x, y, vx, vy]``,
a coordinated turn ``[x, y, vx, vy, omega]``, a constant acceleration ``[x, y, vx, vy, ax,
ay]``. The IMM keeps every model's estimate in one *common* state, by default the union of the
models' entries in the order in which they first appear; a :class:`StateMap` says where a
model's entries are in it:

* down (:func:`to_model`): the model's entries of a common mean and covariance, the others
  dropped;
* up (:func:`to_common`): the model's mean and covariance put back at their entries, every
  entry the model lacks set to its *fill* prior N(m_e, v_e), uncorrelated with the rest (e.g.
  the turn rate of a constant-velocity model, omega ~ N(0, v_omega); the accelerations of a
  constant-velocity model inside a constant-acceleration state, a ~ N(0, v_a)).

The mode sequence is a Markov chain with p_ij = P(mode j at scan k | mode i at scan k - 1):
a given matrix, or one built from each mode's mean sojourn time (:func:`transition_from_sojourn`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tracker.errors import InputError, did_you_mean
from tracker.filters.motion import MotionModel, check_motion_model
from tracker.filters.state import StateLayout, as_layout, require_tracking_state

Array = NDArray[np.float64]

#: Largest accepted |sum - 1| of a row of the transition matrix or of the initial mode
#: probabilities.
PROBABILITY_SUM_TOL = 1e-9


# ---------------------------------------------------------------------------------------------
# Where a model's state sits in the common state


@dataclass(frozen=True, eq=False)
class StateMap:
    """Where one model's state sits in the common state (module docstring).

    ``index[k]`` is the common index of the model's entry k; ``fill`` the common indices of
    the entries the model lacks, with their prior means ``fill_mean`` and variances
    ``fill_var`` (read-only arrays).
    """

    model: StateLayout
    common: StateLayout
    index: tuple[int, ...]
    fill: tuple[int, ...]
    fill_mean: Array
    fill_var: Array

    @property
    def identity(self) -> bool:
        """Whether the model's state is the common state (no entry moved, none filled)."""
        return self.model == self.common


def _fill_prior(fill: Mapping[str, Any], common: StateLayout) -> dict[str, tuple[float, float]]:
    """The fill priors checked: entries of the common state, (mean, variance) finite with
    variance >= 0; InputError naming ``fill``."""
    if not isinstance(fill, Mapping):
        raise InputError(f"must be a mapping entry -> (mean, variance), got {fill!r}", "fill")
    out = {}
    for name, prior in fill.items():
        if not (isinstance(name, str) and common.has(name)):
            hint = did_you_mean(name, common.names)
            raise InputError(f"{name!r} is not an entry of the state {common}{hint}", "fill")
        try:
            mean, var = (float(v) for v in prior)
        except (TypeError, ValueError):
            raise InputError(
                f"the prior of {name!r} must be (mean, variance), got {prior!r}", "fill"
            ) from None
        if not (math.isfinite(mean) and math.isfinite(var) and var >= 0.0):
            raise InputError(
                f"the prior of {name!r} must have a finite mean and a finite variance >= 0, "
                f"got {prior!r}",
                "fill",
            )
        out[name] = (mean, var)
    return out


def state_map(
    common: StateLayout, model: StateLayout, fill: Mapping[str, tuple[float, float]], label: str
) -> StateMap:
    """The :class:`StateMap` of the state ``model`` inside ``common``; ``label`` names the model
    in messages. InputError naming ``state`` when ``common`` lacks an entry of ``model``, and
    naming ``fill`` when ``model`` lacks an entry of ``common`` that ``fill`` has no prior for.
    """
    missing = [n for n in model.names if not common.has(n)]
    if missing:
        raise InputError(
            f"the common state {common} has no entry {', '.join(map(repr, missing))} of "
            f"{label}'s state {model}",
            "state",
        )
    lacks = [n for n in common.names if not model.has(n)]
    unfilled = [n for n in lacks if n not in fill]
    if unfilled:
        raise InputError(
            f"{label}'s state {model} lacks {', '.join(map(repr, unfilled))} of the common "
            f"state {common}: give each a prior (mean, variance) in fill",
            "fill",
        )
    mean = np.array([fill[n][0] for n in lacks], dtype=float)
    var = np.array([fill[n][1] for n in lacks], dtype=float)
    mean.setflags(write=False)
    var.setflags(write=False)
    index = tuple(common.index(n) for n in model.names)
    return StateMap(model, common, index, tuple(common.index(n) for n in lacks), mean, var)


def _run(m: StateMap) -> slice | None:
    """The model's entries as one slice of the common state when they are a run of it in
    order (a constant velocity inside a coordinated turn: entries 0-3), else None."""
    a = m.index[0] if m.index else 0
    if m.index == tuple(range(a, a + len(m.index))):
        return slice(a, a + len(m.index))
    return None


def to_model(m: StateMap, x: Array, P: Array) -> tuple[Array, Array]:
    """The model's entries of common means ``x (..., d)`` and covariances ``P (..., d, d)``:
    ``(x (..., d_j), P (..., d_j, d_j))`` (down; module docstring); new arrays unless the
    model's state is the common state."""
    if m.identity:
        return x, P
    run = _run(m)
    if run is not None:  # a slice, copied: the layout of the gather below
        return np.ascontiguousarray(x[..., run]), np.ascontiguousarray(P[..., run, run])
    idx = np.asarray(m.index)
    return x[..., idx], P[..., idx[:, None], idx[None, :]]


def model_rows(
    m: StateMap, x: Array, P: Array, rows: NDArray[np.intp], j: int
) -> tuple[Array, Array]:
    """:func:`to_model` of model ``j``'s estimates of tracks ``rows``, ``x[rows, j]`` and
    ``P[rows, j]`` of ``x (N, r, d)``, ``P (N, r, d, d)``, gathered in one step where the
    model's entries are a run of the common state."""
    run = _run(m)
    if m.identity or run is None:  # numpy's take: faster than indexing for rows this short
        return to_model(m, np.take(x[:, j], rows, axis=0), np.take(P[:, j], rows, axis=0))
    return np.take(x[:, j, run], rows, axis=0), np.take(P[:, j, run, run], rows, axis=0)


def to_common_into(m: StateMap, x: Array, P: Array, x_out: Array, P_out: Array) -> None:
    """:func:`to_common` written into ``x_out (..., d)`` and ``P_out (..., d, d)`` (e.g. one
    model's rows of an (N, r, d) array) instead of new arrays."""
    if m.identity:
        x_out[...] = x
        P_out[...] = P
        return
    run = _run(m)
    d = P_out.shape[-1]
    if run is not None and run.start == 0 and run.stop < d:
        # the model's block is written next: zero only the rows and columns after it
        P_out[..., run.stop :, :] = 0.0
        P_out[..., : run.stop, run.stop :] = 0.0
    else:
        P_out[...] = 0.0
    if run is not None:
        x_out[..., run] = x
        P_out[..., run, run] = P
    else:
        idx = np.asarray(m.index)
        x_out[..., idx] = x
        P_out[..., idx[:, None], idx[None, :]] = P
    for e, mean, var in zip(m.fill, m.fill_mean, m.fill_var, strict=True):  # the few entries
        x_out[..., e] = mean
        P_out[..., e, e] = var


def to_common(m: StateMap, x: Array, P: Array) -> tuple[Array, Array]:
    """Model means ``x (..., d_j)`` and covariances ``P (..., d_j, d_j)`` in the common state
    (up; module docstring): ``(x (..., d), P (..., d, d))``, the entries the model lacks at
    their fill prior, uncorrelated with the rest."""
    if m.identity:
        return x, P
    d = m.common.dim
    x_out = np.empty(x.shape[:-1] + (d,))
    P_out = np.empty(P.shape[:-2] + (d, d))
    to_common_into(m, x, P, x_out, P_out)
    return x_out, P_out


def union_state(states: Sequence[StateLayout]) -> StateLayout:
    """Every entry of ``states``, in the order in which they first appear."""
    names: list[str] = []
    for s in states:
        names.extend(n for n in s.names if n not in names)
    return StateLayout(tuple(names))


# ---------------------------------------------------------------------------------------------
# The Markov chain of the modes


def check_transition(T: ArrayLike, r: int, where: str = "transition") -> Array:
    """A transition matrix ``(r, r)`` checked: finite, entries >= 0, every row summing to 1
    within :data:`PROBABILITY_SUM_TOL` (row-stochastic, p_ij = P(j | i)). A read-only copy;
    InputError naming ``where``."""
    try:
        M = np.array(T, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"must be an ({r}, {r}) matrix of numbers, got {T!r}", where) from None
    if M.shape != (r, r):
        raise InputError(f"must have shape ({r}, {r}) for {r} models, got shape {M.shape}", where)
    if not np.all(np.isfinite(M)):
        raise InputError("has entries that are not finite", where)
    if np.any(M < 0.0):
        i, j = (int(v) for v in np.argwhere(M < 0.0)[0])
        raise InputError(f"has the negative entry [{i}][{j}] = {M[i, j]!r}", where)
    sums = M.sum(axis=1)
    bad = np.flatnonzero(np.abs(sums - 1.0) > PROBABILITY_SUM_TOL)
    if bad.size:
        i = int(bad[0])
        raise InputError(
            f"is not row-stochastic: row {i} sums to {float(sums[i])!r}, every row must sum to 1 "
            "(p_ij = P(mode j now | mode i before))",
            where,
        )
    M.setflags(write=False)
    return M


def check_mode_probabilities(mu: ArrayLike, r: int, where: str = "initial") -> Array:
    """Mode probabilities ``(r,)`` checked: finite, >= 0, summing to 1 within
    :data:`PROBABILITY_SUM_TOL`. A read-only copy; InputError naming ``where``."""
    try:
        p = np.array(mu, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"must be {r} probabilities, got {mu!r}", where) from None
    if p.shape != (r,):
        raise InputError(f"must be {r} probabilities (one a model), got shape {p.shape}", where)
    if not np.all(np.isfinite(p)) or np.any(p < 0.0):
        raise InputError(f"must be finite probabilities >= 0, got {p.tolist()}", where)
    if abs(float(p.sum()) - 1.0) > PROBABILITY_SUM_TOL:
        raise InputError(f"must sum to 1, they sum to {float(p.sum())!r}", where)
    p.setflags(write=False)
    return p


def check_sojourn(sojourn: ArrayLike, r: int, where: str = "sojourn") -> Array:
    """Mean sojourn times ``(r,)`` [s] checked: each > 0 (inf: a mode never left)."""
    try:
        tau = np.array(sojourn, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"must be {r} times in seconds, got {sojourn!r}", where) from None
    if tau.shape != (r,):
        raise InputError(f"must be {r} times (one a model), got shape {tau.shape}", where)
    if np.any(np.isnan(tau)) or np.any(tau <= 0.0):
        raise InputError(f"must be times > 0 s (inf: never left), got {tau.tolist()}", where)
    return tau


def check_jumps(jumps: ArrayLike | None, r: int, where: str = "jumps") -> Array:
    """Where a mode jumps when it is left: ``(r, r)`` with a zero diagonal, entries >= 0,
    every row of r > 1 summing to 1; None: uniformly, 1 / (r - 1) to every other mode."""
    if jumps is None:
        J = np.full((r, r), 1.0 / (r - 1)) if r > 1 else np.zeros((1, 1))
        np.fill_diagonal(J, 0.0)
        return J
    try:
        J = np.array(jumps, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"must be an ({r}, {r}) matrix, got {jumps!r}", where) from None
    if J.shape != (r, r) or np.any(np.diag(J) != 0.0):
        raise InputError(
            f"must be an ({r}, {r}) matrix with a zero diagonal, got {J.tolist()}", where
        )
    return check_transition(J, r, where) if r > 1 else J


def transition_from_sojourn(sojourn: ArrayLike, dt: float, jumps: ArrayLike | None = None) -> Array:
    """The transition matrix over ``dt`` of the continuous-time Markov chain in which mode i
    lasts an exponential time of mean ``sojourn[i]`` (tau_i) and then jumps to mode j with
    probability ``jumps[i][j]`` (default 1 / (r - 1) for every j != i):

        G_ii = -1 / tau_i,  G_ij = J_ij / tau_i (j != i),  Pi(dt) = expm(G dt)

    (docs/imm.md, "Transition matrix"). Pi(0) = I; Pi(a + b) = Pi(a) Pi(b), so two scans
    dt/2 apart mix as one scan dt apart; for dt << tau_i, p_ii ~= 1 - dt / tau_i, the discrete
    design rule of an expected sojourn of 1 / (1 - p_ii) scans (Bar-Shalom, Li, Kirubarajan
    2001, sec. 11.6). One mode: Pi = [[1]]. Two modes: with a = 1/tau_1, b = 1/tau_2, s = a + b,
    p_11 = (b + a e^(-s dt)) / s and p_22 = (a + b e^(-s dt)) / s.
    """
    from scipy.linalg import expm

    tau = np.asarray(sojourn, dtype=float)
    r = tau.size
    J = check_jumps(jumps, r)
    rate = 1.0 / tau  # tau = inf: rate 0
    G = rate[:, None] * J
    G[np.diag_indices(r)] = -G.sum(axis=1)  # -1/tau_i, and 0 for one mode (nowhere to go)
    Pi = np.maximum(np.asarray(expm(G * float(dt)), dtype=float), 0.0)
    return Pi


# ---------------------------------------------------------------------------------------------
# The model set


def _log(p: Array) -> Array:
    with np.errstate(divide="ignore"):
        out = np.log(p)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class ImmModels:
    """The IMM's model set (module docstring; docs/imm.md, "Model set").

    ``motions``: r >= 1 motion models (:mod:`tracker.filters.motion`, each its own state).
    Give exactly one of ``transition`` (the (r, r) matrix p_ij = P(mode j | mode i), applied
    at every prediction of dt > 0) and ``sojourn`` (each mode's mean sojourn time [s]; with
    ``jumps``, where a left mode goes: :func:`transition_from_sojourn`). At dt = 0 (a second
    scan at the same time) the modes do not switch: the transition is the identity.

    ``initial``: the mode probabilities of a new track (default 1/r each). ``state``: the
    common state (default: :func:`union_state` of the models' states); ``fill``: the prior
    (mean, variance) of every common entry that some model lacks, by entry name.

    Every mistake is an InputError naming its key: ``motions`` (``motions[j]`` for model j),
    ``transition``, ``sojourn``, ``jumps``, ``initial``, ``state`` (a model's entry the common
    state lacks), ``fill`` (a lacking entry without a prior, a bad prior).
    """

    motions: Sequence[MotionModel]
    transition: ArrayLike | None = None
    sojourn: ArrayLike | None = None
    jumps: ArrayLike | None = None
    initial: ArrayLike | None = None
    state: StateLayout | Sequence[str] | None = None
    fill: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    maps: tuple[StateMap, ...] = field(init=False, repr=False)
    _memo: dict[float, tuple[Array, Array]] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        motions = self.motions
        if isinstance(motions, str) or not isinstance(motions, Sequence) or not motions:
            raise InputError(
                f"must be a non-empty list of motion models, got {motions!r}", "motions"
            )
        motions = tuple(motions)
        for j, m in enumerate(motions):
            check_motion_model(m, f"motions[{j}]")
        r = len(motions)
        if self.state is None:
            common = union_state([m.state for m in motions])
        else:
            common = as_layout(self.state, "state")
        require_tracking_state(common, "state")
        fill = _fill_prior(self.fill, common)
        maps = tuple(
            state_map(common, m.state, fill, f"motions[{j}] ({type(m).__name__})")
            for j, m in enumerate(motions)
        )
        set_ = object.__setattr__
        set_(self, "motions", motions)
        set_(self, "state", common)
        set_(self, "fill", fill)
        set_(self, "maps", maps)
        self._check_chain(r)

    def _check_chain(self, r: int) -> None:
        set_ = object.__setattr__
        T, tau = self.transition, self.sojourn
        if (T is None) == (tau is None):
            raise InputError(
                "give exactly one of transition (a matrix) and sojourn (mean times per mode)",
                "transition",
            )
        if T is not None:
            set_(self, "transition", check_transition(T, r))
            if self.jumps is not None:
                raise InputError("jumps go with sojourn, not with a transition matrix", "jumps")
        elif tau is not None:
            set_(self, "sojourn", check_sojourn(tau, r))
            set_(self, "jumps", check_jumps(self.jumps, r))
        initial = np.full(r, 1.0 / r) if self.initial is None else self.initial
        set_(self, "initial", check_mode_probabilities(initial, r))

    @property
    def r(self) -> int:
        """The number of models."""
        return len(self.motions)

    @property
    def common(self) -> StateLayout:
        """The common state (``state`` as a layout)."""
        assert isinstance(self.state, StateLayout)
        return self.state

    @property
    def log_initial(self) -> Array:
        """ln of :attr:`initial` (-inf for a zero), shape (r,)."""
        return _log(np.asarray(self.initial, dtype=float))

    def transition_matrix(self, dt: float) -> Array:
        """Pi(dt), shape (r, r) (read-only; class docstring)."""
        return self._chain(dt)[0]

    def log_transition(self, dt: float) -> Array:
        """ln Pi(dt), -inf where p_ij = 0 (read-only)."""
        return self._chain(dt)[1]

    def _chain(self, dt: float) -> tuple[Array, Array]:
        dt = float(dt)
        if not (math.isfinite(dt) and dt >= 0.0):
            raise InputError(f"must be a finite time step >= 0, got {dt!r}", "dt")
        hit = self._memo.get(dt)
        if hit is None:
            if dt == 0.0:
                Pi = np.eye(self.r)
            elif self.transition is not None:
                Pi = np.array(self.transition, dtype=float)
            else:
                Pi = transition_from_sojourn(self.sojourn, dt, self.jumps)  # type: ignore[arg-type]
            Pi.setflags(write=False)
            if len(self._memo) >= 8:
                self._memo.clear()
            hit = self._memo[dt] = (Pi, _log(Pi))
        return hit
