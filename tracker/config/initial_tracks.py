"""The ``tracker.initial_tracks`` section of a scenario file: confirmed tracks started from the
truth at the first frame, with a stated prior (docs/scenarios.md, "Initial tracks")::

    initial_tracks:
      from: truth                  # the only source: every target alive at the first frame
      covariance: steady_state     # the paper's steady-state P^- (DARE), or a d x d matrix
      state: draw                  # draw: truth + a draw from N(0, P); truth: the truth itself
      sensor: radar                # steady_state: whose model and R (default: the first sensor)
      dt: 1.0                      # steady_state: the filter's time step (default: timing.dt)

This module checks the section's own keys and values; the scenario checks what needs its other
sections (the sensor's model, the targets' motion, the default dt) and the simulation draws the
tracks (:mod:`tracker.simulation.initial`).

Every mistake raises ScenarioError with file:line and the key path (did-you-mean on a typo).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from tracker.filters.motion import STATE_DIM
from tracker.nodes import Node

INITIAL_TRACKS_KEYS = ("from", "covariance", "state", "sensor", "dt")
SOURCES = ("truth",)
STATES = ("draw", "truth")
STEADY_STATE = "steady_state"


@dataclass(frozen=True, eq=False)
class InitialTracksSpec:
    """Confirmed tracks from the truth of the first frame.

    covariance : ``"steady_state"`` (per target, the steady-state prediction covariance of the
        filter with the target's V, the sensor's model and the R of the target's detection) or
        a fixed (d, d) matrix in the truth's state order (d = 4, or 6 in a 3-D scenario).
    state : ``"draw"`` (x = truth + chol(P) e, e ~ N(0, I), the paper's predicted state) or
        ``"truth"`` (x = truth).
    sensor : for ``steady_state``, the sensor whose model and R the filter had (None: the first).
    dt : for ``steady_state``, the filter's time step (None: the scenario's ``timing.dt``).
    """

    covariance: Literal["steady_state"] | NDArray[np.float64]
    state: Literal["draw", "truth"] = "draw"
    sensor: str | None = None
    dt: float | None = None

    @property
    def steady_state(self) -> bool:
        """Whether P is the steady state (else a fixed matrix)."""
        return isinstance(self.covariance, str)


def parse_initial_tracks(
    node: Node, sensor_names: list[str], dim: int = STATE_DIM
) -> InitialTracksSpec:
    """The ``tracker.initial_tracks`` mapping, for a scenario with sensors ``sensor_names``
    whose truth has ``dim`` entries (4: ``[x, y, vx, vy]``; 6: ``[x, y, z, vx, vy, vz]``)."""
    node.mapping(INITIAL_TRACKS_KEYS)
    node.child("from").string(SOURCES)
    cov = node.child("covariance")
    covariance: Literal["steady_state"] | NDArray[np.float64]
    if isinstance(cov.value, str):
        cov.string([STEADY_STATE])
        covariance = "steady_state"
    elif isinstance(cov.value, list):
        covariance = cov.covariance(dim)
    else:
        order = "[x, y, vx, vy]" if dim == STATE_DIM else "[x, y, z, vx, vy, vz]"
        raise cov.error(
            f"expected '{STEADY_STATE}' or a {dim}x{dim} covariance matrix (state order {order})"
        )
    state = node.child("state", "draw").string(STATES)
    for key in ("sensor", "dt"):
        if node.has(key) and not isinstance(covariance, str):
            raise node.error(f"'{key}' goes with 'covariance: {STEADY_STATE}'", key)
    sensor = node.child("sensor").string(sensor_names) if node.has("sensor") else None
    dt = node.child("dt").number(0.0, low_open=True) if node.has("dt") else None
    return InitialTracksSpec(covariance, state, sensor, dt)  # type: ignore[arg-type]
