"""The checks of a :class:`~tracker.core.Tracker`'s arguments, one function per component:
each returns the component (its default for None) or raises InputError naming the argument."""

from __future__ import annotations

import math
from numbers import Real

import numpy as np
from numpy.typing import NDArray

from tracker.association.params import AssociationParams
from tracker.association.strategy import AssociationStrategy
from tracker.core.protocols import Initiation, StartTracks, TrackLogic
from tracker.errors import InputError
from tracker.filters.imm import ImmModels
from tracker.filters.motion import ConstantVelocity, MotionModel, check_motion_model
from tracker.filters.state import StateLayout
from tracker.lifecycle.birth import BirthModel
from tracker.lifecycle.confidence import ScoreModel
from tracker.lifecycle.history import HistoryLogic
from tracker.lifecycle.initiation import OnePointInitiation
from tracker.linalg import is_positive_definite
from tracker.strategies import make_strategy

START_TRACKS: tuple[StartTracks, ...] = ("unassigned", "new-track")


def require(obj: object, methods: tuple[str, ...], where: str, what: str) -> None:
    """InputError naming ``where`` unless ``obj`` has the callable ``methods`` of its part."""
    if not all(callable(getattr(obj, m, None)) for m in methods):
        raise InputError(f"must be {what}, got {obj!r}", where)


def motion_model(motion: MotionModel | ImmModels | None) -> MotionModel | ImmModels:
    """A motion model (default: constant velocity, q = 1 m^2/s^3) whose F, Q, f and Jacobian
    give finite arrays of its state's shape (:func:`check_motion_model`), or an IMM model set
    (:class:`~tracker.filters.imm.ImmModels`, whose models it checked when it was made)."""
    if isinstance(motion, ImmModels):
        return motion
    out = motion if motion is not None else ConstantVelocity(q=1.0)
    require(out, ("Q", "f", "jacobian"), "motion", "a motion model such as ConstantVelocity(q=...)")
    check_motion_model(out, "motion")
    return out


def imm_strategy(models: ImmModels | None, strategy: AssociationStrategy) -> None:
    """IMM tracks of r > 1 models: the ablations ``log_det`` / ``dim_term`` of gnn-assoll and
    the mht leave terms out of one Gaussian's d2_AssoLL, which a mixture's -2 ln p(z) does not
    have (docs/strategies.md, "IMM tracks"): InputError naming the option."""
    if models is None or models.r == 1:
        return
    for key in ("log_det", "dim_term"):
        if getattr(strategy, key, True) is False:
            raise InputError(
                f"{key}=false drops a term of one Gaussian's d2_AssoLL; an IMM track's entry is"
                " -2 ln of its mixture likelihood, which has no such term",
                f"strategy_options.{key}",
            )


def strategy(strategy: str | AssociationStrategy, options: dict | None) -> AssociationStrategy:
    """The strategy of a name with its ``options`` (from the registry), or a strategy object
    (with ``assign`` and ``make_hypotheses``; it has no options here)."""
    if isinstance(strategy, str):
        if options is not None and not isinstance(options, dict):
            raise InputError(
                f"must be a dict of option names to values, got {options!r}", "strategy_options"
            )
        return make_strategy(strategy, **(options or {}))
    require(
        strategy,
        ("assign", "make_hypotheses"),
        "strategy",
        "a strategy name or an object with assign(pairs, params, k) and make_hypotheses()"
        " (None for one hypothesis)",
    )
    if options:
        raise InputError(
            "options go with a strategy given by name; a strategy object has its own",
            "strategy_options",
        )
    return strategy


def association_params(params: AssociationParams | None) -> AssociationParams:
    """The tracker's default P_D, beta_FD, beta_NT and gate (AssociationParams() for None)."""
    out = params if params is not None else AssociationParams()
    if not isinstance(out, AssociationParams):
        raise InputError(f"must be an AssociationParams, got {params!r}", "params")
    return out


def track_logic(lifecycle: TrackLogic | None) -> TrackLogic:
    """A track logic (default: 2-of-3 history logic, 5 misses to delete)."""
    out: TrackLogic = lifecycle if lifecycle is not None else HistoryLogic()
    require(out, ("update",), "lifecycle", "a track logic such as HistoryLogic()")
    return out


def initiation(initiation: Initiation | None, state: StateLayout) -> Initiation:
    """An initiation (default: one-point initiation) whose prior fits the tracks' ``state``
    (an initiation with a ``prior_mean(state)`` is asked for it once here)."""
    out: Initiation = initiation if initiation is not None else OnePointInitiation()
    require(out, ("initiate",), "initiation", "an initiation such as OnePointInitiation()")
    prior_mean = getattr(out, "prior_mean", None)
    if callable(prior_mean):
        try:
            prior_mean(state)
        except InputError as exc:
            raise exc.relocated(f"initiation.{exc.where}") from None
    return out


def start_tracks(value: StartTracks) -> StartTracks:
    """One of :data:`START_TRACKS`."""
    if value not in START_TRACKS:
        raise InputError(
            f"unknown value {value!r} (known: {', '.join(START_TRACKS)})", "start_tracks"
        )
    return value


def birth_gate(value: float | None) -> float | None:
    """A probability in (0, 1], or None (no birth gate)."""
    if value is None:
        return None
    if isinstance(value, bool) or not (isinstance(value, int | float) and 0.0 < value <= 1.0):
        raise InputError(f"must be a probability in (0, 1] or None, got {value!r}", "birth_gate")
    return float(value)


def flag(value: object, key: str) -> bool:
    """A bool (not 0, 1 or a string)."""
    if not isinstance(value, bool):
        raise InputError(f"must be true or false, got {value!r}", key)
    return value


def prior(
    layout: StateLayout, time: float, x: object, P: object
) -> tuple[float, NDArray[np.float64], NDArray[np.float64]]:
    """The time, states ``x (k, d)`` and covariances ``P (k, d, d)`` of confirmed tracks started
    from outside (``Tracker.start_confirmed``): a finite time, finite states, symmetric positive
    definite covariances (InputError naming the first bad row)."""
    if isinstance(time, bool) or not (isinstance(time, Real) and math.isfinite(time)):
        raise InputError(f"must be a finite time, got {time!r}", "time")
    xa = np.array(x, dtype=float)
    Pa = np.array(P, dtype=float)
    k, d = (xa.shape[0] if xa.ndim == 2 else -1), layout.dim
    if xa.shape != (k, d) or Pa.shape != (k, d, d):
        raise InputError(
            f"needs x (k, {d}) and P (k, {d}, {d}) of the state {layout}, got "
            f"{xa.shape} and {Pa.shape}",
            "x",
        )
    asym = np.abs(Pa - np.swapaxes(Pa, 1, 2)).max(axis=(1, 2), initial=0.0)
    with np.errstate(invalid="ignore"):
        sym = asym <= 1e-9 * np.abs(Pa).max(axis=(1, 2), initial=0.0)
    bad = ~(np.isfinite(xa).all(axis=1) & sym & is_positive_definite(Pa))
    if bad.any():
        raise InputError(
            "x or P is not finite, or P is not symmetric positive definite",
            f"row {int(np.argmax(bad))}",
        )
    return float(time), xa, Pa


def score_model(model: ScoreModel | None) -> ScoreModel | None:
    """None, or a score model (an object with ``log_ratio(scores)``)."""
    if model is not None:
        require(model, ("log_ratio",), "score_model", "a score model such as LogisticScore(...)")
    return model


def birth_model(model: BirthModel | None) -> BirthModel | None:
    """None, or a birth model (an object with ``log_factor(scan)``)."""
    if model is not None:
        require(
            model, ("log_factor",), "birth_model", "a birth model such as VelocityMixtureBirth(...)"
        )
    return model


def evidence_has_scores(lifecycle: TrackLogic, model: ScoreModel | None) -> None:
    """A track logic that confirms on score evidence (``confirm_evidence``, possibly inside a
    wrapper's ``logic``) needs a score model: without one every track's evidence stays 0."""
    logic: object = lifecycle
    while logic is not None:
        if getattr(logic, "confirm_evidence", None) is not None and model is None:
            raise InputError(
                "confirm_evidence needs detection scores and a score model (score_model=...)",
                "lifecycle.confirm_evidence",
            )
        logic = getattr(logic, "logic", None)
