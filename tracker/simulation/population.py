"""The truth population of a simulation: every target's id, lifetime, initial state and motion.

All targets (explicit and drawn from random groups) are drawn before the first frame, as arrays
with one row per target, so that the frame loop is vectorised over targets.

Ids: explicit targets keep their ids; random-group targets get the ids after the largest
explicit id, in order of birth frame (then group, then draw order); no id is ever reused.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tracker.filters.motion import STATE_DIM, ConstantVelocity
from tracker.simulation import streams
from tracker.simulation.scenario import Scenario
from tracker.simulation.targets import NEVER, GroupSpec, Motion, RandomMotion


@dataclass(frozen=True, eq=False)
class Population:
    """One row per target.

    ids (N,); birth (N,) first frame alive; death (N,) first frame not alive (``NEVER``);
    x0 (N, 4) state at the birth frame; q (N,) spectral density of a continuous-noise model
    (nan for a V model); LV (N, 2, 2) a factor of the acceleration covariance V of a V model
    (L L^T = V; zero for a q model).
    """

    ids: NDArray[np.int64]
    birth: NDArray[np.int64]
    death: NDArray[np.int64]
    x0: NDArray[np.float64]
    q: NDArray[np.float64]
    LV: NDArray[np.float64]

    @property
    def size(self) -> int:
        """The number of targets."""
        return int(self.ids.shape[0])


def psd_factor(Q: NDArray[np.float64]) -> NDArray[np.float64]:
    """A factor L with L L^T = Q for a symmetric positive semi-definite Q."""
    w, U = np.linalg.eigh(0.5 * (Q + Q.T))
    return U * np.sqrt(np.clip(w, 0.0, None))


def _motion_arrays(
    motion: Motion, n: int, rng: np.random.Generator
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(q (n,), LV (n, 2, 2)) for n targets of one motion model (random V drawn from rng)."""
    q = np.full(n, np.nan)
    LV = np.zeros((n, 2, 2))
    if isinstance(motion, RandomMotion):
        _, LV = motion.V.sample(rng, n)
        return q, np.array(LV)
    assert isinstance(motion, ConstantVelocity)
    if motion.V is not None:
        LV[:] = psd_factor(motion.V)
    else:
        q[:] = float(motion.q)  # type: ignore[arg-type]
    return q, LV


def _group_draws(
    group: GroupSpec, seed: int
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64], NDArray, NDArray]:
    """birth, death, x0, q, LV of one group, from the group's own stream.

    Draw order: births (the count, or a Poisson number per birth frame), initial states
    (uniform in the box), lifetimes (geometric, when survival < 1), random V (if any).
    """
    rng = streams.stream(seed, streams.group_key(group.index))
    if group.count is not None:
        birth = np.full(group.count, group.birth_frame, np.int64)
    else:
        frames = np.arange(group.birth_frame, group.last_birth_frame + 1, dtype=np.int64)
        assert group.birth_rate is not None  # a group has a count or a birth rate
        births_per_frame = rng.poisson(group.birth_rate, size=frames.size)
        birth = np.repeat(frames, births_per_frame)
    n = birth.size
    lo, hi = group.box[:, 0], group.box[:, 1]
    x0 = lo + (hi - lo) * rng.random((n, STATE_DIM))
    if group.survival < 1.0:
        # frames alive L >= 1 with P(L = l) = s^(l-1) (1 - s)
        death = birth + rng.geometric(1.0 - group.survival, size=n).astype(np.int64)
    else:
        death = np.full(n, NEVER, np.int64)
    q, LV = _motion_arrays(group.motion, n, rng)
    return birth, death, x0, q, LV


def draw_population(scenario: Scenario, seed: int) -> Population:
    """Every target of ``scenario`` for ``seed`` (explicit targets first, then the groups')."""
    explicit = scenario.targets
    ids = [np.array([t.id for t in explicit], np.int64)]
    birth = [np.array([t.birth_frame for t in explicit], np.int64)]
    death = [
        np.array([NEVER if t.death_frame is None else t.death_frame for t in explicit], np.int64)
    ]
    x0 = [np.array([t.state for t in explicit], float).reshape(len(explicit), STATE_DIM)]
    qs, LVs = [], []
    for j, t in enumerate(explicit):
        rng = streams.stream(seed, streams.target_key(j))
        q, LV = _motion_arrays(t.motion, 1, rng)
        qs.append(q)
        LVs.append(LV)
    qs.append(np.zeros(0))
    LVs.append(np.zeros((0, 2, 2)))

    draws = [_group_draws(g, seed) for g in scenario.groups]
    if draws:
        g_birth = np.concatenate([d[0] for d in draws])
        g_index = np.concatenate([np.full(d[0].size, i) for i, d in enumerate(draws)])
        order = np.lexsort((np.arange(g_birth.size), g_index, g_birth))
        next_id = int(max((t.id for t in explicit), default=-1)) + 1
        ids.append(np.arange(next_id, next_id + order.size, dtype=np.int64))
        birth.append(g_birth[order])
        death.append(np.concatenate([d[1] for d in draws])[order])
        x0.append(np.concatenate([d[2] for d in draws])[order])
        qs.append(np.concatenate([d[3] for d in draws])[order])
        LVs.append(np.concatenate([d[4] for d in draws])[order])
    return Population(
        ids=np.concatenate(ids),
        birth=np.concatenate(birth),
        death=np.concatenate(death),
        x0=np.concatenate(x0),
        q=np.concatenate(qs),
        LV=np.concatenate(LVs),
    )
