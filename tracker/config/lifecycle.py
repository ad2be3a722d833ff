"""The ``tracker.lifecycle`` and ``tracker.initiation`` sections of a scenario file.

History logic (the default)::

    lifecycle:
      logic: history
      confirm: [2, 3]              # M of the last N scans hit
      delete: [5, 5]               # K of the last L scans missed (confirmed tracks)
      tentative_delete: window     # or an integer k: k consecutive misses
      max_position_variance: 1.0e4 # optional, m^2 (largest eigenvalue of the position block)

``delete_misses: K`` is accepted as a short form of ``delete: [K, K]``.

Score logic::

    lifecycle:
      logic: score
      alpha: 1.0e-6                # false-confirmation probability   (Wald thresholds)
      beta: 1.0e-3                 # false-deletion probability
      confirm_threshold: 14.0      # optional, overrides ln((1 - beta) / alpha)
      delete_drop: 7.0             # optional, overrides ln((1 - alpha) / beta)
      confirm_evidence: 2.0        # optional: also needs the detections' summed score ratio
      max_position_variance: 1.0e4

Initiation::

    initiation: {method: one-point, position_std: 1000, velocity_std: 10}
    initiation: {position_std: 1000, velocity_std: 300, acceleration_std: 5, turn_rate_std: 0.1}
    initiation: {method: two-point, max_speed: 50, position_std: 1000, velocity_std: 10}

Every mistake raises ScenarioError with file:line and the key path (did-you-mean on a typo).
"""

from __future__ import annotations

import dataclasses
from typing import Any

from tracker.association.strategy import AssociationParams
from tracker.core import Initiation, TrackLogic
from tracker.errors import InputError
from tracker.lifecycle.history import CovarianceLimit, HistoryLogic
from tracker.lifecycle.initiation import OnePointInitiation, TwoPointInitiation
from tracker.lifecycle.score import ScoreLogic
from tracker.nodes import Node

LOGICS = ("history", "score")
HISTORY_KEYS = (
    "logic",
    "confirm",
    "delete",
    "delete_misses",
    "tentative_delete",
    "max_position_variance",
)
SCORE_KEYS = (
    "logic",
    "confirm_threshold",
    "delete_drop",
    "confirm_evidence",
    "alpha",
    "beta",
    "max_position_variance",
)
METHODS = ("one-point", "two-point")
INITIATION_KEYS = (
    "method",
    "position_std",
    "velocity_std",
    "acceleration_std",
    "turn_rate_std",
    "velocity_mean",
    "max_speed",
)
#: One-point prior standard deviations of the entries other than positions and velocities
#: (a motion model with accelerations or a turn rate), when the initiation has them.
EXTRA_STD = ("acceleration_std", "turn_rate_std")


def _pair(node: Node, what: str) -> tuple[int, int]:
    items = node.items()
    if len(items) != 2:
        raise node.error(f"needs [{what}] (two integers), got {len(items)} values")
    a, b = (c.integer(1, 64) for c in items)
    if a > b:
        raise node.error(f"needs [{what}] with 1 <= {what[0]} <= {what[-1]} <= 64, got [{a}, {b}]")
    return a, b


def parse_lifecycle(
    node: Node,
    params_like: AssociationParams | None = None,
    position: tuple[int, ...] = (0, 1),
) -> TrackLogic:
    """The track logic of a ``tracker.lifecycle`` mapping (a missing section: ``{}``).

    ``params_like`` gives p_d, beta_fd, beta_nt (needed by ``logic: score`` only); ``position``
    the position entries of the tracker's state (``max_position_variance`` bounds their
    covariance).
    """
    if node.value is None:
        node = Node({}, node.path, node.marks, node.file)
    if not isinstance(node.value, dict):
        raise node.error("expected a mapping")
    logic = node.child("logic", "history").string(LOGICS)
    if logic == "history":
        node.mapping(HISTORY_KEYS)
        m, n = _pair(node.child("confirm", [2, 3]), "M, N")
        if node.has("delete") and node.has("delete_misses"):
            raise node.error("give 'delete: [K, L]' or 'delete_misses: K', not both")
        if node.has("delete_misses"):
            k = node.child("delete_misses").integer(1, 64)
            window = k
        else:
            k, window = _pair(node.child("delete", [5, 5]), "K, L")
        tentative = node.child("tentative_delete", "window")
        if isinstance(tentative.value, str):
            tentative.string(["window"])
            tentative_misses = None
        elif isinstance(tentative.value, int) and not isinstance(tentative.value, bool):
            tentative_misses = tentative.integer(1)
        else:
            raise tentative.error("expected 'window' or an integer number of consecutive misses")
        out: TrackLogic = HistoryLogic(m, n, k, window, tentative_misses)
    else:
        node.mapping(SCORE_KEYS)
        if params_like is None:
            raise node.error("the score logic needs p_d, beta_fd and beta_nt")

        def opt(key: str, **kw: Any) -> float | None:
            c = node.child(key, None)
            return None if c.value is None else c.number(**kw)

        alpha = opt("alpha", low=0.0, high=1.0, low_open=True, high_open=True)
        beta = opt("beta", low=0.0, high=1.0, low_open=True, high_open=True)
        confirm = opt("confirm_threshold")
        drop = opt("delete_drop", low=0.0, low_open=True)
        evidence = opt("confirm_evidence")
        if alpha is not None and beta is not None and not alpha + beta < 1.0:
            raise node.error(f"needs alpha + beta < 1, got {alpha} + {beta}", "alpha")

        try:
            out = ScoreLogic.from_params(params_like, confirm, drop, alpha, beta, evidence)
        except InputError as exc:  # e.g. beta_fd = 0 from the tracker section
            raise node.error(f"{exc.detail} (tracker.{exc.where})") from None
    if node.has("max_position_variance"):
        limit = node.child("max_position_variance").number(0.0, low_open=True)
        out = CovarianceLimit(out, limit, position)
    return out


def parse_initiation(node: Node) -> Initiation:
    """The initiation of a ``tracker.initiation`` mapping (a missing section: ``{}``)."""
    if node.value is None:
        node = Node({}, node.path, node.marks, node.file)
    node.mapping(INITIATION_KEYS)
    method = node.child("method", "one-point").string(METHODS)
    sp = node.child("position_std", 1000.0).number(0.0, low_open=True)
    sv = node.child("velocity_std", 10.0).number(0.0, low_open=True)
    extra: dict[str, Any] = {
        k: node.child(k).number(0.0, low_open=True) for k in EXTRA_STD if node.has(k)
    }
    if node.has("velocity_mean"):
        extra["velocity_mean"] = tuple(node.child("velocity_mean").array((None,)).tolist())
    if method == "one-point":
        if node.has("max_speed"):
            raise node.error("'max_speed' is a two-point initiation key", "max_speed")
        known = {f.name for f in dataclasses.fields(OnePointInitiation)}
        for key in extra:
            if key not in known:  # pragma: no cover - an initiation without this field
                raise node.error(f"this version's one-point initiation has no {key}", key)
        return OnePointInitiation(sp, sv, **extra)
    if extra:
        key = next(iter(extra))
        raise node.error(f"'{key}' is a one-point initiation key", key)
    vmax = node.child("max_speed", 50.0).number(0.0, low_open=True)
    return TwoPointInitiation(vmax, sp, sv)
