"""The truth population of a simulation: every target's id, lifetime, initial state and motion.

All targets (explicit and drawn from random groups) are drawn before the first frame, as arrays
with one row per target, so that the frame loop is vectorised over targets.

Ids: explicit targets keep their ids; random-group targets get the ids after the largest
explicit id, in order of birth frame (then group, then draw order); no id is ever reused.

States are in the scenario's truth layout (``Scenario.truth_state``): ``[x, y, vx, vy]`` in 2-D,
``[x, y, z, vx, vy, vz]`` in 3-D.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tracker.simulation import streams
from tracker.simulation.scenario import Scenario
from tracker.simulation.targets import (
    NEVER,
    AccelerationNoise,
    GroupSpec,
    Motion,
    RandomMotion,
    SegmentMotion,
    motion_noise,
)


@dataclass(frozen=True, eq=False)
class Population:
    """One row per target.

    ids (N,); birth (N,) first frame alive; death (N,) first frame not alive (``NEVER``);
    x0 (N, d) state at the birth frame (d = 4 in 2-D, 6 in 3-D); q (N,) spectral density of a
    continuous-noise model (nan for a V model); LV (N, a, a) a factor of the acceleration
    covariance V of a V model (L L^T = V; zero for a q model; a = d / 2 spatial axes);
    plan (N,) the index in ``plans`` of the target's segment motion (-1: none, straight on).
    """

    ids: NDArray[np.int64]
    birth: NDArray[np.int64]
    death: NDArray[np.int64]
    x0: NDArray[np.float64]
    q: NDArray[np.float64]
    LV: NDArray[np.float64]
    plan: NDArray[np.int64] | None = None
    plans: tuple[SegmentMotion, ...] = ()

    @property
    def size(self) -> int:
        """The number of targets."""
        return int(self.ids.shape[0])


def psd_factor(Q: NDArray[np.float64]) -> NDArray[np.float64]:
    """A factor L with L L^T = Q for a symmetric positive semi-definite Q."""
    w, U = np.linalg.eigh(0.5 * (Q + Q.T))
    return U * np.sqrt(np.clip(w, 0.0, None))


def _motion_arrays(
    motion: Motion, n: int, rng: np.random.Generator, axes: int = 2
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(q (n,), LV (n, a, a)) for n targets of one motion's noise (random V drawn from rng)."""
    noise = motion_noise(motion)
    q = np.full(n, np.nan)
    LV = np.zeros((n, axes, axes))
    if isinstance(noise, RandomMotion):
        _, LV = noise.V.sample(rng, n)
        return q, np.array(LV)
    assert isinstance(noise, AccelerationNoise)
    if noise.V is not None:
        LV[:] = psd_factor(noise.V)
    else:
        q[:] = float(noise.q)  # type: ignore[arg-type]
    return q, LV


def _group_draws(
    group: GroupSpec, seed: int, axes: int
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
    x0 = lo + (hi - lo) * rng.random((n, 2 * axes))
    if group.survival < 1.0:
        # frames alive L >= 1 with P(L = l) = s^(l-1) (1 - s)
        death = birth + rng.geometric(1.0 - group.survival, size=n).astype(np.int64)
    else:
        death = np.full(n, NEVER, np.int64)
    q, LV = _motion_arrays(group.motion, n, rng, axes)
    return birth, death, x0, q, LV


def _plan_index(motion: Motion, plans: list[SegmentMotion]) -> int:
    """The index of ``motion`` in ``plans`` (appended), -1 for a motion without segments."""
    if not isinstance(motion, SegmentMotion):
        return -1
    for i, p in enumerate(plans):
        if p is motion:
            return i
    plans.append(motion)
    return len(plans) - 1


def draw_population(scenario: Scenario, seed: int) -> Population:
    """Every target of ``scenario`` for ``seed`` (explicit targets first, then the groups')."""
    axes = len(scenario.truth_state.axes)
    d = scenario.truth_state.dim
    explicit = scenario.targets
    plans: list[SegmentMotion] = []
    ids = [np.array([t.id for t in explicit], np.int64)]
    birth = [np.array([t.birth_frame for t in explicit], np.int64)]
    death = [
        np.array([NEVER if t.death_frame is None else t.death_frame for t in explicit], np.int64)
    ]
    x0 = [np.array([t.state for t in explicit], float).reshape(len(explicit), d)]
    plan = [np.array([_plan_index(t.motion, plans) for t in explicit], np.int64)]
    qs, LVs = [], []
    for j, t in enumerate(explicit):
        rng = streams.stream(seed, streams.target_key(j))
        q, LV = _motion_arrays(t.motion, 1, rng, axes)
        qs.append(q)
        LVs.append(LV)
    qs.append(np.zeros(0))
    LVs.append(np.zeros((0, axes, axes)))

    draws = [_group_draws(g, seed, axes) for g in scenario.groups]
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
        g_plan = np.array([_plan_index(g.motion, plans) for g in scenario.groups], np.int64)
        plan.append(g_plan[g_index][order])
    return Population(
        ids=np.concatenate(ids),
        birth=np.concatenate(birth),
        death=np.concatenate(death),
        x0=np.concatenate(x0),
        q=np.concatenate(qs),
        LV=np.concatenate(LVs),
        plan=np.concatenate(plan),
        plans=tuple(plans),
    )
