"""Simulated or replayed frames: the truth at a frame time and the sensor scans of that frame.

A frame is one instant of the scenario's timeline. Every sensor that scans at that frame
contributes one :class:`SensorScan` (possibly empty), in the scenario's sensor order; the runner
steps the tracker once per scan, dt = 0 apart. Scans hold arrays; the :class:`Detection` objects
the tracker takes are built on first use, so that simulating many frames stays cheap.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tracker.filters.measurement import MeasurementModel
from tracker.filters.state import CV_2D, StateLayout
from tracker.pose import Pose
from tracker.types import Detection

#: Origin value of a recorded detection whose origin is unknown (``Detection.origin`` None).
UNKNOWN_ORIGIN = -2


@dataclass(frozen=True, eq=False)
class SensorScan:
    """One sensor's detections at ``time``: ``z (m, n)``, ``R (m, n, n)``, ``origin (m,)``.

    ``origin`` holds the truth id, ``CLUTTER`` (-1), or ``UNKNOWN_ORIGIN`` (-2). ``pose``: the
    sensor's pose in the world frame for a sensor on a moving platform (z and R are then in
    the sensor's frame), None for a fixed sensor (z and R in the world frame). ``score (m,)``
    the detections' confidences (a sensor with ``scores``, or a recording with them; nan for
    none) and ``attributes`` one mapping (or None) per detection, both None when the scan has
    none.
    """

    sensor: str
    time: float
    model: MeasurementModel
    z: NDArray[np.float64]
    R: NDArray[np.float64]
    origin: NDArray[np.int64]
    pose: Pose | None = None
    score: NDArray[np.float64] | None = None
    attributes: tuple[Mapping[str, Any] | None, ...] | None = None

    def __post_init__(self) -> None:
        extras = () if self.score is None else (self.score,)
        for arr in (self.z, self.R, self.origin, *extras):
            if arr.flags.writeable:
                arr.setflags(write=False)

    @property
    def size(self) -> int:
        """The number of detections of the scan."""
        return int(self.z.shape[0])

    @cached_property
    def detections(self) -> tuple[Detection, ...]:
        """The scan as Detection objects (views of the arrays), built once."""
        model, time, sensor = self.model, self.time, self.sensor
        origin = [None if o == UNKNOWN_ORIGIN else o for o in self.origin.tolist()]
        z, R = self.z, self.R
        m = len(origin)
        score = [float("nan")] * m if self.score is None else self.score.tolist()
        attributes = [None] * m if self.attributes is None else list(self.attributes)
        return tuple(
            Detection(z[k], R[k], model, time, sensor, origin[k], score[k], attributes[k])
            for k in range(m)
        )


@dataclass(frozen=True, eq=False)
class MixedScan:
    """One sensor's detections at ``time`` whose measurement models differ (a sensor with
    ``partial``, docs/scenarios.md): ``parts`` holds one :class:`SensorScan` per model and
    ``index`` the positions of each part's detections in the scan; ``origin (m,)`` is in scan
    order. The tracker takes it as one scan of :class:`Detection` objects (``detections``).
    """

    sensor: str
    time: float
    parts: tuple[SensorScan, ...]
    index: tuple[NDArray[np.intp], ...]
    origin: NDArray[np.int64]

    def __post_init__(self) -> None:
        self.origin.setflags(write=False)

    @property
    def size(self) -> int:
        """The number of detections of the scan."""
        return int(self.origin.shape[0])

    @cached_property
    def detections(self) -> tuple[Detection, ...]:
        """The scan as Detection objects in scan order, built once."""
        out: list[Detection | None] = [None] * self.size
        for part, idx in zip(self.parts, self.index, strict=True):
            for d, k in zip(part.detections, idx.tolist(), strict=True):
                out[k] = d
        return tuple(d for d in out if d is not None)


#: A scan of a frame: one model's arrays, or a scan that mixes models.
AnyScan = SensorScan | MixedScan


@dataclass(frozen=True, eq=False)
class InitialTracks:
    """Confirmed tracks to start at the first frame (``tracker.initial_tracks``): the targets
    ``target_ids (k,)`` they start from, their states ``x (k, d)`` and covariances
    ``P (k, d, d)`` in the truth's layout (d = 4 in 2-D, 6 in 3-D)."""

    target_ids: NDArray[np.int64]
    x: NDArray[np.float64]
    P: NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Frame:
    """Frame ``index`` at ``time``: the truth alive (``truth_ids (N,)``, ``truth_states (N, d)``
    in the layout ``truth_state``: ``[x, y, vx, vy]``, or ``[x, y, z, vx, vy, vz]`` in 3-D) and
    the scans of the sensors that scan at this frame; ``initial``: the tracks to start at this
    frame before its scans (the first frame of a scenario with ``initial_tracks``)."""

    index: int
    time: float
    truth_ids: NDArray[np.int64]
    truth_states: NDArray[np.float64]
    scans: tuple[AnyScan, ...] = ()
    initial: InitialTracks | None = None
    truth_state: StateLayout = CV_2D

    @property
    def detections(self) -> tuple[Detection, ...]:
        """Every detection of the frame, scan after scan."""
        return tuple(d for s in self.scans for d in s.detections)

    @property
    def n_detections(self) -> int:
        """The number of detections of every scan of the frame."""
        return sum(s.size for s in self.scans)
