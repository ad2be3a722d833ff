"""The ``tracker`` section of a scenario file: strategy and options, gate, P_D and densities per
sensor, the tracker's motion model, initiation, births (docs/scenarios.md, "tracker").

Every mistake raises :class:`~tracker.errors.ScenarioError` naming file:line and the key path;
a strategy's bad option names its own key (``tracker.options.KEY``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from tracker.config.initial_tracks import InitialTracksSpec, parse_initial_tracks
from tracker.config.lifecycle import parse_initiation
from tracker.core import Initiation, StartTracks, TrackLogic
from tracker.errors import InputError, OptionError
from tracker.filters.motion import ConstantVelocity
from tracker.lifecycle.history import HistoryLogic
from tracker.lifecycle.initiation import OnePointInitiation
from tracker.nodes import Node
from tracker.strategies import make_strategy, strategy_names

#: A tracker parameter given for every sensor (a number) or per sensor name.
PerSensor = float | Mapping[str, float] | None


@dataclass(frozen=True)
class TrackerSpec:
    """The tracker section: strategy and its parameters.

    ``p_d``, ``beta_fd`` and ``beta_nt`` are None (derived per sensor from the sensors, see
    :class:`Scenario`), one number for every sensor, or a mapping sensor name -> number.
    """

    strategy: str = "gnn-maha"
    strategy_options: dict[str, Any] = field(default_factory=dict)
    gate: float = 0.999
    p_d: PerSensor = None
    beta_fd: PerSensor = None
    beta_nt: PerSensor = None
    motion: ConstantVelocity = field(default_factory=lambda: ConstantVelocity(q=1.0))
    lifecycle: TrackLogic = field(default_factory=HistoryLogic)
    initiation: Initiation = field(default_factory=OnePointInitiation)
    start_tracks: StartTracks = "unassigned"
    birth_gate: float = 0.9999
    initial_tracks: InitialTracksSpec | None = None


def per_sensor(value: PerSensor, sensor: str) -> float | None:
    """The value of a per-sensor parameter for ``sensor`` (None: not given, derive it)."""
    if value is None or isinstance(value, float | int):
        return value
    return value.get(sensor)


def parse_fixed_motion(node: Node) -> ConstantVelocity:
    """``{model: cv, q: ...}`` or ``{model: cv, V: <2x2 covariance>}``: a motion model with
    fixed parameters, as the tracker needs (targets may also draw theirs at random,
    :func:`tracker.simulation.targets.parse_motion`)."""
    node.mapping(("model", "q", "V"))
    if node.has("model"):
        node.child("model").string(["cv"])
    if node.has("q") == node.has("V"):
        raise node.error("give exactly one of 'q' (spectral density) or 'V' (2x2 covariance)")
    if node.has("q"):
        return ConstantVelocity(q=node.child("q").number(0.0))
    V = node.child("V")
    if isinstance(V.value, dict):
        raise node.error("the tracker's motion model needs a fixed q or V, not a random one", "V")
    return ConstantVelocity(V=V.covariance(2))


def _per_sensor_number(tr: Node, key: str, names: list[str], **bounds: Any) -> PerSensor:
    c = tr.child(key, None)
    if c.value is None:
        return None
    if isinstance(c.value, dict):
        c.mapping(names)
        return {str(k): c.child(k).number(**bounds) for k in c.mapping_keys()}
    return c.number(**bounds)


def parse_tracker(tr: Node, names: list[str]) -> TrackerSpec:
    """The ``tracker`` section of a scenario file, for a scenario with sensors ``names``; the
    track logic (``lifecycle``) is parsed by the scenario, once P_D and the densities are known
    (:func:`tracker.config.lifecycle.parse_lifecycle`)."""
    tr.mapping(
        (
            "strategy",
            "options",
            "gate",
            "p_d",
            "beta_fd",
            "beta_nt",
            "motion",
            "lifecycle",
            "initiation",
            "start_tracks",
            "birth_gate",
            "initial_tracks",
        )
    )
    strategy_node = tr.child("strategy", "gnn-maha")
    strategy = strategy_node.string(strategy_names())
    opts = tr.child("options", {})
    opts.mapping([k for k in opts.mapping_keys() if isinstance(k, str)])
    try:
        make_strategy(strategy, options=opts.value)
    except OptionError as exc:
        raise opts.error(exc.detail, exc.key) from None
    except InputError as exc:
        raise opts.error(exc.detail) from None
    return TrackerSpec(
        strategy=strategy,
        strategy_options=dict(opts.value),
        gate=tr.child("gate", 0.999).number(0.0, 1.0, low_open=True),
        p_d=_per_sensor_number(tr, "p_d", names, low=0.0, high=1.0, low_open=True),
        beta_fd=_per_sensor_number(tr, "beta_fd", names, low=0.0),
        beta_nt=_per_sensor_number(tr, "beta_nt", names, low=0.0),
        motion=parse_fixed_motion(tr.child("motion", {"q": 1.0})),
        initiation=parse_initiation(tr.child("initiation", {})),
        start_tracks=tr.child("start_tracks", "unassigned").string(  # type: ignore[arg-type]
            ("unassigned", "new-track")
        ),
        birth_gate=tr.child("birth_gate", 0.9999).number(0.0, 1.0, low_open=True),
        initial_tracks=(
            parse_initial_tracks(tr.child("initial_tracks"), names)
            if tr.has("initial_tracks")
            else None
        ),
    )
