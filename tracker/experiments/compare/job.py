"""One Monte-Carlo run of the comparison: simulate once, track with every strategy, score.

Every strategy of a run sees the same detections: the frames are simulated once with the run's
seed (:func:`run_seed`, from the comparison seed and the run index through
``numpy.random.SeedSequence``), then each strategy tracks those frames. A run's result depends
only on (scenario, strategies, seed, run index), never on which worker computes it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tracker.experiments.compare.metrics import frame_columns, mot_values, run_values
from tracker.experiments.compare.track import track_records
from tracker.simulation.scenario import Scenario
from tracker.simulation.simulate import simulate


def run_seed(seed: int, run: int) -> int:
    """The simulation seed of run ``run``: 128 bits of ``SeedSequence(seed, spawn_key=(run,))``."""
    words = np.random.SeedSequence(seed, spawn_key=(run,)).generate_state(2, np.uint64)
    return int(words[0]) | (int(words[1]) << 64)


def run_job(
    scenario: Scenario, strategies: tuple[str, ...], seed: int, run: int, mot: bool
) -> dict[str, Any]:
    """The result of run ``run``: ``{"run", "seed", "strategies": {name: {"frames", "values"}}}``.

    ``frames`` holds the frame columns (:func:`frame_columns`), ``values`` the run values
    (:func:`run_values`, plus MOTA/MOTP/IDF1 when ``mot``).
    """
    s = run_seed(seed, run)
    frames = simulate(scenario, s)
    out: dict[str, Any] = {"run": run, "seed": str(s), "strategies": {}}
    for name in strategies:
        records = track_records(scenario, frames, name)
        cols = frame_columns(scenario, frames, records)
        values = run_values(cols)
        if mot:
            values.update(mot_values(scenario, frames, records))
        out["strategies"][name] = {"frames": cols, "values": values}
    return out
