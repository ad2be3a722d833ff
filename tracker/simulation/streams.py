"""The random streams of a simulation, one per independent source of randomness.

Every stream is ``numpy.random.default_rng(SeedSequence(seed, spawn_key=key))`` with a fixed
key per source: the same key always gives the same numbers, whatever else the scenario
contains. So adding a sensor does not change the truth or the other sensors, and adding a random
group does not change the explicit targets or the other groups.
"""

from __future__ import annotations

import numpy as np

#: Spawn key of the process noise of every target's motion (one stream for all targets).
TRUTH: tuple[int, ...] = (0,)


#: Spawn key of the initial tracks' draws (``tracker.initial_tracks``): their R where a target
#: has no detection to take it from, and the predicted states' noise.
INITIAL_TRACKS: tuple[int, ...] = (0, 3)


def sensor_key(i: int) -> tuple[int, ...]:
    """Sensor i: detection draws, measurement noise, random R, clutter, detection order."""
    return (1 + i,)


def partial_key(i: int) -> tuple[int, ...]:
    """Sensor i's choice of which detections are reduced (``partial``), apart from its other
    draws, so that the share changes no other number of the simulation."""
    return (1 + i, 0)


def score_key(i: int) -> tuple[int, ...]:
    """Sensor i's detection scores (``scores``), apart from its other draws, so that a
    scenario with scores has the same detections as one without."""
    return (1 + i, 1)


def group_key(g: int) -> tuple[int, ...]:
    """Random group g: births, initial states, lifetimes, random process-noise covariances."""
    return (0, 1, g)


def target_key(j: int) -> tuple[int, ...]:
    """Explicit target j: its random process-noise covariance (when its motion has one)."""
    return (0, 2, j)


def stream(seed: int, key: tuple[int, ...]) -> np.random.Generator:
    """The generator of the stream with spawn key ``key`` for ``seed``.

    The truth and sensor keys are those of ``SeedSequence(seed).spawn(1 + n_sensors)``.
    """
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=key))
