"""The ``tracker`` section of a scenario file: strategy and options, gate, P_D and densities per
sensor, the tracker's motion model and filter, initiation, births (docs/scenarios.md,
"tracker").

The tracker's motion model (``tracker.motion``) is its own, apart from the truth's::

    motion: {model: cv, q: 1}                   # constant velocity in the scenario's dimension
    motion: {model: ca, q: 0.1}                 # constant acceleration (white jerk)
    motion: {model: singer, tau: 20, sigma: 3}  # Singer (or alpha and q)
    motion: {model: ou, tau: 60, sigma: 5}      # Ornstein-Uhlenbeck velocity (or k and q)
    motion: {model: turn, omega: 0.05, q: 1}    # coordinated turn at a known rate
    motion: {model: ct, q: 1, q_omega: 1.0e-4}  # coordinated turn, omega in the state
    motion: {model: combined, blocks: [{model: ct, q: 1, q_omega: 1.0e-4},
                                       {model: cv, q: 0.1, axes: z}]}
    filter: ekf                                 # or ukf
    motion: {imm: {models: [{model: cv, q: 0.5}, {model: ct, q: 0.5, q_omega: 1.0e-4}],
                   transition: [[0.95, 0.05], [0.05, 0.95]], fill: {omega: [0, 1.0e-4]}}}
                                                # IMM tracks (tracker.config.imm_section)

Every mistake raises :class:`~tracker.errors.ScenarioError` naming file:line and the key path;
a strategy's bad option names its own key (``tracker.options.KEY``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from tracker.config.birth_model import parse_birth_model
from tracker.config.imm_section import parse_imm
from tracker.config.initial_tracks import InitialTracksSpec, parse_initial_tracks
from tracker.config.lifecycle import parse_initiation
from tracker.config.score_model import parse_score_model
from tracker.core import Initiation, StartTracks, TrackLogic
from tracker.errors import InputError, OptionError
from tracker.filters.imm import ImmModels
from tracker.filters.motion import (
    Combined,
    ConstantAcceleration,
    ConstantVelocity,
    CoordinatedTurn,
    KnownTurnRate,
    MotionModel,
    OrnsteinUhlenbeck,
    Singer,
    check_motion_model,
)
from tracker.filters.registry import FILTER_NAMES
from tracker.filters.state import CV_2D, StateLayout
from tracker.lifecycle.birth import BirthModel
from tracker.lifecycle.confidence import ScoreModel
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
    ``motion`` is the tracker's motion model (its own, not the truth's) and ``filter`` the
    name of its Gaussian filter (``"ekf"`` or ``"ukf"``,
    :func:`tracker.filters.registry.make_filter`).
    """

    strategy: str = "gnn-maha"
    strategy_options: dict[str, Any] = field(default_factory=dict)
    gate: float = 0.999
    p_d: PerSensor = None
    beta_fd: PerSensor = None
    beta_nt: PerSensor = None
    motion: MotionModel | ImmModels = field(default_factory=lambda: ConstantVelocity(q=1.0))
    filter: str = "ekf"
    #: further motion models by name (``tracker.motions``), for a comparison over motion
    #: models (``tracker compare --strategies NAME:motion=KEY``)
    motions: dict[str, MotionModel | ImmModels] = field(default_factory=dict)
    lifecycle: TrackLogic = field(default_factory=HistoryLogic)
    initiation: Initiation = field(default_factory=OnePointInitiation)
    start_tracks: StartTracks = "unassigned"
    birth_gate: float | None = 0.9999
    #: a missed confirmed track takes a free detection inside its birth gate (Tracker reacquire)
    reacquire: bool = True
    initial_tracks: InitialTracksSpec | None = None
    #: how a detection's confidence enters the likelihood (tracker.config.score_model)
    score_model: ScoreModel | None = None
    #: a new target's state prior, each detection's own beta_NT (tracker.config.birth_model)
    birth_model: BirthModel | None = None


def tracker_state(motion: MotionModel | ImmModels) -> StateLayout:
    """The state of the tracks of ``motion``: a motion model's, or an IMM set's common state."""
    return motion.common if isinstance(motion, ImmModels) else motion.state


def per_sensor(value: PerSensor, sensor: str) -> float | None:
    """The value of a per-sensor parameter for ``sensor`` (None: not given, derive it)."""
    if value is None or isinstance(value, float | int):
        return value
    return value.get(sensor)


#: The tracker's filters by name (``tracker.filter``; tracker.filters.registry.make_filter).
FILTERS = FILTER_NAMES
#: The tracker's motion models by name (``tracker.motion.model``).
MOTION_MODELS = ("cv", "ca", "singer", "ou", "turn", "ct", "combined")
_MOTION_KEYS = {
    "cv": ("model", "q", "V", "axes"),
    "ca": ("model", "q", "V", "axes"),
    "singer": ("model", "alpha", "tau", "q", "sigma", "axes"),
    "ou": ("model", "k", "tau", "q", "sigma", "axes"),
    "turn": ("model", "omega", "q", "q_z"),
    "ct": ("model", "q", "q_omega", "q_z"),
    "combined": ("model", "blocks"),
}


def _build(node: Node, make: Any) -> Any:
    """``make()``, its InputError as a ScenarioError at ``node`` (naming the key it names)."""
    try:
        return make()
    except InputError as exc:
        key = exc.where if exc.where in (node.value or {}) else None
        raise node.error(exc.detail, key) from None


def _cv_noise(node: Node, k: int, what: str) -> dict[str, Any]:
    """``{q: ...}`` or ``{V: <k x k covariance>}`` of a cv or ca block of k axes."""
    if node.has("q") == node.has("V"):
        raise node.error(f"give exactly one of 'q' (spectral density) or 'V' ({k}x{k} {what})")
    if node.has("q"):
        return {"q": node.child("q").number(0.0)}
    V = node.child("V")
    if isinstance(V.value, dict):
        raise node.error("the tracker's motion model needs a fixed q or V, not a random one", "V")
    return {"V": V.covariance(k)}


def _axes(node: Node, default: str) -> str:
    axes = node.child("axes", default).string()
    if not axes or any(a not in "xyz" for a in axes) or len(set(axes)) != len(axes):
        raise node.error(f"expected axes such as 'xy', 'xyz' or 'z', got {axes!r}", "axes")
    return axes


def _vertical(node: Node, q_default: Any) -> Any:
    """The vertical constant-velocity block [z, vz] of a 3-D turn model (``q_z``, default q)."""
    q = q_default if not node.has("q_z") else node.child("q_z").number(0.0)
    if isinstance(q, tuple):
        q = max(q)
    return _build(node, lambda: ConstantVelocity(q=q, axes="z"))


def _q_pair(node: Node) -> float | tuple[float, float]:
    """``q``: a number, or ``[q_x, q_y]``."""
    q = node.child("q")
    if isinstance(q.value, list):
        a, b = (float(v) for v in q.array((2,)))
        if min(a, b) < 0:
            raise q.error("spectral densities must be >= 0")
        return (a, b)
    return q.number(0.0)


def _rate_and_density(node: Node, rate: str, q_unit: str, sigma_unit: str) -> tuple[float, float]:
    """A Gauss-Markov model's damping and noise density (Singer's ``alpha``, the
    Ornstein-Uhlenbeck model's ``k``): ``rate`` [1/s] or ``tau`` [s] = 1/rate, and ``q`` or
    the stationary std ``sigma`` (q = 2 rate sigma^2)."""
    if node.has(rate) == node.has("tau"):
        raise node.error(f"give exactly one of '{rate}' [1/s] or 'tau' [s] (tau = 1/{rate})")
    if node.has("q") == node.has("sigma"):
        raise node.error(
            f"give exactly one of 'q' [{q_unit}] or 'sigma' [{sigma_unit}] (q = 2 {rate} sigma^2)"
        )
    if node.has("tau"):
        value = 1.0 / node.child("tau").number(0.0, low_open=True)
    else:
        value = node.child(rate).number(0.0)
    if node.has("sigma"):
        sigma = node.child("sigma").number(0.0)
        return value, 2.0 * value * sigma * sigma
    return value, node.child("q").number(0.0)


def parse_motion_model(node: Node, truth_state: StateLayout = CV_2D, whole: bool = True) -> Any:
    """The tracker's motion model of a ``tracker.motion`` mapping (module docstring), in a
    scenario whose truth has the state ``truth_state`` (constant velocity along its axes by
    default: ``[x, y, vx, vy]``, or ``[x, y, z, vx, vy, vz]`` in 3-D); ``whole``: a model of
    its own (checked by ``check_motion_model``), not a block of a combined one. ``{imm:
    {...}}`` is an IMM model set (:func:`tracker.config.imm_section.parse_imm`)."""
    if not isinstance(node.value, dict):
        raise node.error("expected a mapping such as {model: cv, q: 1}")
    if whole and "imm" in node.value:
        node.mapping(("imm",))
        return parse_imm(node.child("imm"), truth_state, parse_motion_model)
    model = node.child("model", "cv").string(MOTION_MODELS)
    node.mapping(_MOTION_KEYS[model])
    axes_default = "".join(truth_state.axes)
    three_d = len(truth_state.axes) == 3
    if model in ("turn", "ct") and not three_d and node.has("q_z"):
        raise node.error("'q_z' is the vertical block's q of a 3-D scenario", "q_z")
    motion: Any
    if model == "cv":
        axes = _axes(node, axes_default)
        kw = _cv_noise(node, len(axes), "covariance")
        if axes == "xy":  # the paper's model: ConstantVelocity's default axes
            motion = _build(node, lambda: ConstantVelocity(**kw))
        else:
            motion = _build(node, lambda: ConstantVelocity(**kw, axes=axes))
    elif model == "ca":
        axes = _axes(node, axes_default)
        kw = _cv_noise(node, len(axes), "covariance of the acceleration increment")
        motion = _build(node, lambda: ConstantAcceleration(**kw, axes=axes))
    elif model == "singer":
        axes = _axes(node, axes_default)
        alpha, q = _rate_and_density(node, "alpha", "m^2/s^5", "m/s^2")
        motion = _build(node, lambda: Singer(alpha=alpha, q=q, axes=axes))
    elif model == "ou":
        axes = _axes(node, axes_default)
        k, q = _rate_and_density(node, "k", "m^2/s^3", "m/s")
        motion = _build(node, lambda: OrnsteinUhlenbeck(k=k, q=q, axes=axes))
    elif model in ("turn", "ct"):
        q_xy = _q_pair(node)
        if model == "turn":
            omega = node.child("omega").number()
            motion = _build(node, lambda: KnownTurnRate(omega=omega, q=q_xy))
        else:
            q_omega = node.child("q_omega").number(0.0)
            motion = _build(node, lambda: CoordinatedTurn(q=q_xy, q_omega=q_omega))
        if three_d:
            vertical = _vertical(node, q_xy)
            motion = _build(node, lambda: Combined(motion, vertical))
    else:
        blocks_node = node.child("blocks")
        items = blocks_node.items()
        if not items:
            raise blocks_node.error("needs at least one block")
        blocks = [parse_motion_block(b, truth_state) for b in items]
        motion = _build(node, lambda: Combined(*blocks))
    if whole:
        _build(node, lambda: check_motion_model(motion, "motion"))
    return motion  # type: ignore[no-any-return]


def parse_motion_block(node: Node, truth_state: StateLayout) -> Any:
    """A block of ``{model: combined, blocks: [...]}``: a motion model of its own axes (a
    turn model is the x-y plane's alone)."""
    model = node.child("model", "cv").string(MOTION_MODELS) if isinstance(node.value, dict) else ""
    if model in ("turn", "ct"):
        return parse_motion_model(node, CV_2D, whole=False)
    return parse_motion_model(node, truth_state, whole=False)


def parse_fixed_motion(node: Node) -> MotionModel:
    """``{model: cv, q: ...}`` or ``{model: cv, V: <2x2 covariance>}`` (or any tracker motion
    model of a 2-D scenario, :func:`parse_motion_model`)."""
    return parse_motion_model(node, CV_2D)


def _named_motions(node: Node, truth_state: StateLayout) -> dict[str, MotionModel | ImmModels]:
    """``tracker.motions``: a mapping of names to motion models of ``tracker.motion``'s form
    (:func:`parse_motion_model`)."""
    if not isinstance(node.value, dict):
        raise node.error("expected a mapping of names to motion models, e.g. {ct: {model: ct}}")
    keys = node.mapping_keys()
    node.mapping([k for k in keys if isinstance(k, str) and k])
    return {str(k): parse_motion_model(node.child(k), truth_state) for k in keys}


def _per_sensor_number(tr: Node, key: str, names: list[str], **bounds: Any) -> PerSensor:
    c = tr.child(key, None)
    if c.value is None:
        return None
    if isinstance(c.value, dict):
        c.mapping(names)
        return {str(k): c.child(k).number(**bounds) for k in c.mapping_keys()}
    return c.number(**bounds)


def parse_tracker(tr: Node, names: list[str], truth_state: StateLayout = CV_2D) -> TrackerSpec:
    """The ``tracker`` section of a scenario file, for a scenario with sensors ``names`` whose
    truth has the state ``truth_state``; the track logic (``lifecycle``) is parsed by the
    scenario, once P_D and the densities are known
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
            "motions",
            "filter",
            "lifecycle",
            "initiation",
            "start_tracks",
            "birth_gate",
            "reacquire",
            "initial_tracks",
            "score_model",
            "birth_model",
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
        motion=parse_motion_model(tr.child("motion", {"q": 1.0}), truth_state),
        motions=_named_motions(tr.child("motions", {}), truth_state),
        filter=tr.child("filter", "ekf").string(FILTERS),
        initiation=parse_initiation(tr.child("initiation", {})),
        start_tracks=tr.child("start_tracks", "unassigned").string(  # type: ignore[arg-type]
            ("unassigned", "new-track")
        ),
        birth_gate=(
            None
            if tr.child("birth_gate", 0.9999).value is None
            else tr.child("birth_gate", 0.9999).number(0.0, 1.0, low_open=True)
        ),
        reacquire=tr.child("reacquire", True).boolean(),
        initial_tracks=(
            parse_initial_tracks(tr.child("initial_tracks"), names, truth_state.dim)
            if tr.has("initial_tracks")
            else None
        ),
        score_model=parse_score_model(tr.child("score_model", None)),
        birth_model=parse_birth_model(tr.child("birth_model", None)),
    )
