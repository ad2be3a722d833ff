"""Scenario files: the schema, its validation and the resulting :class:`Scenario` value.

A scenario is plain YAML data (no class tags); docs/scenarios.md is the reference. The top-level
keys are ``name``, ``description``, ``seed``, ``timing``, ``region``, ``targets`` (explicit targets
and random groups, :mod:`tracker.simulation.targets`; or ``{from: {...}}``, the trajectories of
a file interpolated to the frames, :mod:`tracker.simulation.trajectories`), ``sensors``
(:mod:`tracker.simulation.sensors`), ``tracker`` and ``metrics``.

A scenario is 2-D (truth ``[x, y, vx, vy]``) or 3-D (truth ``[x, y, z, vx, vy, vz]``, a region
with a z interval), as its targets' states say (:func:`tracker.simulation.targets.scenario_axes`;
with targets from a file, as its region says); ``Scenario.truth_state`` is that layout.

Every mistake raises :class:`~tracker.errors.ScenarioError` naming file:line and the key path.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tracker.association.strategy import AssociationParams
from tracker.config.initial_tracks import InitialTracksSpec
from tracker.config.lifecycle import parse_lifecycle
from tracker.config.tracker_section import TrackerSpec, parse_tracker, per_sensor, tracker_state
from tracker.errors import InputError
from tracker.filters.state import CV_2D, StateLayout
from tracker.nodes import Node
from tracker.simulation.sensors import (
    Region,
    SensorSpec,
    measurement_volume,
    parse_sensor,
)
from tracker.simulation.targets import (
    TRUTH_STATES,
    AccelerationNoise,
    GroupSpec,
    TargetSpec,
    motion_noise,
    parse_targets,
    scenario_axes,
)
from tracker.simulation.trajectories import (
    RecordedTargets,
    is_trajectory_source,
    parse_trajectories,
)
from tracker.yamlio import load_yaml_bytes, load_yaml_text, read_yaml_bytes

__all__ = [
    "GroupSpec",
    "Region",
    "Scenario",
    "SensorSpec",
    "TargetSpec",
    "TrackerSpec",
    "load_scenario",
    "parse_scenario",
    "read_scenario",
    "scenario_from_text",
]


@dataclass(frozen=True)
class Scenario:
    """A validated scenario. ``times (F,)`` are the frame times; each sensor scans at its
    ``scan_frames``; ``targets`` are the explicit targets and ``groups`` the random groups;
    ``truth_state`` is the layout of the truth's states, ``[x, y, vx, vy]`` (2-D) or
    ``[x, y, z, vx, vy, vz]`` (3-D); ``recorded``: the truth of every frame read from a
    trajectory file (``targets: {from: ...}``, :mod:`tracker.simulation.trajectories`), in
    place of targets and groups."""

    name: str
    description: str
    seed: int
    times: NDArray[np.float64]
    region: Region
    targets: tuple[TargetSpec, ...]
    sensors: tuple[SensorSpec, ...]
    tracker: TrackerSpec
    gospa_c: float = 20.0
    gospa_p: float = 2.0
    source: str = "<string>"
    groups: tuple[GroupSpec, ...] = ()
    truth_state: StateLayout = CV_2D
    recorded: RecordedTargets | None = None

    @property
    def frames(self) -> int:
        """The number of frames (scan times of the whole scenario)."""
        return int(self.times.shape[0])

    def sensor(self, name: str | None = None) -> SensorSpec:
        """The sensor called ``name`` (the first sensor for None)."""
        if name is None:
            return self.sensors[0]
        for s in self.sensors:
            if s.name == name:
                return s
        raise KeyError(name)

    def expected_births_per_frame(self) -> float:
        """Expected new targets per frame: explicit targets plus the groups' expected births,
        over the number of frames (at least one target, so that beta_NT is never 0)."""
        total = len(self.targets) + sum(g.expected_births() for g in self.groups)
        if self.recorded is not None:
            total += self.recorded.births
        return max(total, 1.0) / max(self.frames, 1)

    def p_d(self, sensor: str | None = None) -> float:
        """The tracker's P_D for scans of ``sensor``: the tracker section's, else the sensor's."""
        s = self.sensor(sensor)
        v = per_sensor(self.tracker.p_d, s.name)
        return float(v) if v is not None else s.p_d

    def beta_fd(self, sensor: str | None = None) -> float:
        """beta_FD for scans of ``sensor``: the tracker section's, else the sensor's clutter
        rate per scan (at least 1e-3) over its measurement-space volume."""
        s = self.sensor(sensor)
        v = per_sensor(self.tracker.beta_fd, s.name)
        if v is not None:
            return float(v)
        vol = measurement_volume(s, self.region)
        assert vol is not None, "validated when the scenario was parsed"
        return max(s.clutter_rate, 1e-3) / vol

    def beta_nt(self, sensor: str | None = None) -> float:
        """beta_NT for scans of ``sensor``: the tracker section's, else the expected births
        between two of its scans, times its P_D, over its measurement-space volume."""
        s = self.sensor(sensor)
        v = per_sensor(self.tracker.beta_nt, s.name)
        if v is not None:
            return float(v)
        vol = measurement_volume(s, self.region)
        assert vol is not None, "validated when the scenario was parsed"
        frames_per_scan = self.frames / len(s.scan_frames)
        return self.expected_births_per_frame() * frames_per_scan * self.p_d(s.name) / vol

    def association_params(self, sensor: str | None = None) -> AssociationParams:
        """P_D, beta_FD, beta_NT and the gate for the scans of ``sensor``."""
        return AssociationParams(
            p_d=self.p_d(sensor),
            beta_fd=self.beta_fd(sensor),
            beta_nt=self.beta_nt(sensor),
            gate_probability=self.tracker.gate,
        )


MAX_FRAMES = 10_000_000
TOP_KEYS = (
    "name",
    "description",
    "seed",
    "timing",
    "region",
    "targets",
    "sensors",
    "tracker",
    "metrics",
)


def _timing(timing: Node) -> NDArray[np.float64]:
    timing.mapping(("frames", "dt", "times", "start"))
    if timing.has("times"):
        for key in ("frames", "dt", "start"):
            if timing.has(key):
                raise timing.error(f"give either 'times' or 'frames' and 'dt', not '{key}'", key)
        tn = timing.child("times")
        times = tn.array((None,))
        if times.size == 0:
            raise tn.error("needs at least one scan time")
        if times.size > MAX_FRAMES:
            raise tn.error(f"more than {MAX_FRAMES} frames")
        if np.any(np.diff(times) < 0):
            j = int(np.argmax(np.diff(times) < 0)) + 1
            raise tn.error(f"frame times must not decrease (index {j}: {times[j]:g})")
        return times
    if not timing.has("frames"):
        raise timing.error("missing required key 'frames' (give 'frames' and 'dt', or 'times')")
    frames = timing.child("frames").integer(1, MAX_FRAMES)
    dt = timing.child("dt").number(0.0, low_open=True)
    start = timing.child("start", 0.0).number()
    return np.asarray(start + dt * np.arange(frames), dtype=np.float64)


def _resolve_initial_tracks(
    node: Node,
    spec: InitialTracksSpec,
    timing: Node,
    sensors: list[SensorSpec],
    targets: tuple[TargetSpec, ...],
    groups: tuple[GroupSpec, ...],
    tracker: TrackerSpec | None = None,
    truth_state: StateLayout = CV_2D,
) -> InitialTracksSpec:
    """``tracker.initial_tracks`` checked against the other sections, its sensor and dt
    resolved (the tracker's motion model on the truth's state; ``covariance: steady_state``
    needs a 2-D scenario, a 2-D position model H = [T 0] without ``partial``, every target's
    motion with a V, and a dt)."""
    if tracker is not None and tracker.motion.state != truth_state:
        raise node.error(
            f"tracks started from the truth need the tracker's motion model on the truth's "
            f"state {truth_state} (model cv); tracker.motion has the state "
            f"{tracker.motion.state}"
        )
    if not spec.steady_state:
        return spec
    if truth_state != CV_2D:
        raise node.error(
            "steady_state is the paper's 2-D filter; a 3-D scenario gives a 6x6 covariance",
            "covariance",
        )
    sensor = (
        sensors[0] if spec.sensor is None else next(s for s in sensors if s.name == spec.sensor)
    )
    H = getattr(sensor.model, "H", None)
    if (
        H is None
        or H.shape != (2, 4)
        or np.any(H[:, 2:] != 0)
        or abs(np.linalg.det(H[:, :2])) < 1e-12
        or sensor.partial is not None
    ):
        raise node.error(
            f"steady_state needs a sensor with a 2-D position model H = [T 0] (H1, H2) and no "
            f"'partial'; sensor {sensor.name!r} has another (give 'sensor' or a 4x4 covariance)",
            "covariance",
        )
    motions = [(f"target {t.id}", motion_noise(t.motion)) for t in targets]
    motions += [(f"group {g.index}", motion_noise(g.motion)) for g in groups]
    for what, motion in motions:
        if isinstance(motion, AccelerationNoise) and motion.V is None:
            raise node.error(
                f"steady_state needs every target's motion to have a V (Q = G V G^T, the "
                f"paper's model); {what} has q (give a V or a 4x4 covariance)",
                "covariance",
            )
    dt = spec.dt
    if dt is None:
        if not timing.has("dt"):
            raise node.error("steady_state needs 'dt' when the timing has no dt", "covariance")
        dt = timing.child("dt").number()
    return replace(spec, sensor=sensor.name, dt=dt)


def _region(reg: Node, axes: int) -> Region:
    """The ``region``: x and y, and a z interval (the altitude band) in a 3-D scenario."""
    reg.mapping(("x", "y", "z"))
    if axes == 3 and not reg.has("z"):
        raise reg.error(
            "a 3-D scenario (target states [x, y, z, vx, vy, vz]) needs the region's altitude "
            "band 'z: [min, max]'"
        )
    if axes == 2 and reg.has("z"):
        raise reg.error(
            "a 2-D scenario's region has only x and y (3-D targets have states "
            "[x, y, z, vx, vy, vz] and group boxes with z and vz)",
            "z",
        )
    z = reg.child("z").interval() if axes == 3 else None
    return Region(reg.child("x").interval(), reg.child("y").interval(), z)


def _seen(
    states: NDArray[np.float64], truth_state: StateLayout, sensors: list[SensorSpec]
) -> NDArray[np.bool_]:
    """Which truth states are inside some sensor's field of view (a sensor without one sees
    the whole region)."""
    pos = states[:, list(truth_state.position)]
    seen = np.zeros(states.shape[0], bool)
    for sensor in sensors:
        if sensor.fov is None:
            return np.ones(states.shape[0], bool)
        seen |= sensor.fov.contains(pos)
    return seen


def _check_sensors_fit_motion(node: Node, spec: TrackerSpec, sensors: list[SensorSpec]) -> None:
    """Every sensor's model measures entries the tracker's motion model has (by name)."""
    for sensor in sensors:
        try:
            sensor.model.for_state(tracker_state(spec.motion))
        except InputError as exc:
            raise node.error(f"sensor {sensor.name!r}: {exc.detail}", "motion") from None


def parse_scenario(data: Any, marks: dict, file: str = "<string>") -> Scenario:
    """Validate parsed YAML data and build a :class:`Scenario`."""
    root = Node(data, (), marks, file).mapping(TOP_KEYS)
    name = root.child("name", Path(file).stem).string()
    description = root.child("description", "").string()
    seed = root.child("seed", 0).integer(0, 2**128)
    times = _timing(root.child("timing"))

    targets_node = root.child("targets", [])
    reg = root.child("region")
    from_file = is_trajectory_source(targets_node)
    axes = (3 if reg.has("z") else 2) if from_file else scenario_axes(targets_node, reg)
    truth_state = TRUTH_STATES[axes]
    region = _region(reg, axes)

    recorded = None
    targets: tuple[TargetSpec, ...] = ()
    groups: tuple[GroupSpec, ...] = ()
    if from_file:  # targets: {from: {...}}: the truth of a trajectory file
        recorded = parse_trajectories(targets_node, file, times, truth_state, region)
    else:
        targets, groups = parse_targets(targets_node, len(times), axes)

    sensors: list[SensorSpec] = []
    sensors_node = root.child("sensors")
    sensor_items = sensors_node.items()
    if not sensor_items:
        raise sensors_node.error("at least one sensor is needed")
    for i, s in enumerate(sensor_items):
        sensor = parse_sensor(s, i, times, truth_state)
        if any(o.name == sensor.name for o in sensors):
            raise s.error(f"duplicate sensor name {sensor.name!r}", "name")
        sensors.append(sensor)
    names = [s.name for s in sensors]
    if recorded is not None and recorded.spec.clip == "fov":
        recorded = recorded.restricted(_seen(recorded.states, truth_state, sensors))

    tracker_node = root.child("tracker", {})
    spec = parse_tracker(tracker_node, names, truth_state)
    _check_sensors_fit_motion(tracker_node, spec, sensors)
    for spec_s, node in zip(sensors, sensor_items, strict=True):
        if measurement_volume(spec_s, region) is None and (
            per_sensor(spec.beta_fd, spec_s.name) is None
            or per_sensor(spec.beta_nt, spec_s.name) is None
        ):
            raise node.error(
                "cannot derive the clutter density of this measurement model; "
                "give tracker.beta_fd and tracker.beta_nt for it",
                "model",
            )

    initial = spec.initial_tracks
    if initial is not None and initial.steady_state and recorded is not None:
        node = root.child("tracker").child("initial_tracks")
        raise node.error(
            "steady_state needs every target's motion to have a V (the paper's model); targets "
            "from a trajectory file have none (give a covariance)",
            "covariance",
        )
    if spec.initial_tracks is not None:
        spec = replace(
            spec,
            initial_tracks=_resolve_initial_tracks(
                root.child("tracker").child("initial_tracks"),
                spec.initial_tracks,
                root.child("timing"),
                sensors,
                targets,
                groups,
                spec,
                truth_state,
            ),
        )

    met = root.child("metrics", {}).mapping(("gospa",))
    gos = met.child("gospa", {}).mapping(("c", "p"))
    scenario = Scenario(
        name=name,
        description=description,
        seed=seed,
        times=times,
        region=region,
        targets=targets,
        sensors=tuple(sensors),
        tracker=spec,
        gospa_c=gos.child("c", 20.0).number(0.0, low_open=True),
        gospa_p=gos.child("p", 2.0).number(1.0),
        source=file,
        groups=groups,
        truth_state=truth_state,
        recorded=recorded,
    )
    # the track logic reads P_D and the densities (score logic): parsed once they are known
    lifecycle = parse_lifecycle(
        root.child("tracker", {}).child("lifecycle", {}),
        scenario.association_params(),
        tracker_state(spec.motion).position,
    )
    return replace(scenario, tracker=replace(spec, lifecycle=lifecycle))


def load_scenario(path: str | Path) -> Scenario:
    """Load and validate a scenario file (ScenarioError with file:line on any mistake)."""
    return read_scenario(path)[0]


def read_scenario(path: str | Path) -> tuple[Scenario, bytes]:
    """A scenario file, read once (a pipe or FIFO too, within ``tracker.yamlio.MAX_BYTES``),
    validated, and the bytes it was read from (what a study hashes)."""
    raw = read_yaml_bytes(path)
    data, marks = load_yaml_bytes(raw, str(path))
    return parse_scenario(data, marks, str(path)), raw


def scenario_from_text(text: str, file: str = "<string>") -> Scenario:
    """A scenario parsed from YAML text; errors name ``file``:line and the key."""
    data, marks = load_yaml_text(text, file)
    return parse_scenario(data, marks, file)
