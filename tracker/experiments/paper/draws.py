"""The random numbers of a block of scenarios, drawn at once in a fixed order.

N ground-truth states uniform in the state volume [-20, 20]^2 m x [-40, 40]^2 m/s
(eq_state_vector order [x, y, vx, vy]); per track the measurement noise R_i and the process
noise V_i, the paper's random covariance (:class:`tracker.simulation.covariance.
RandomRotatedDiagonal`: uniform diagonal entries, rotated by an angle uniform in [0, 2 pi));
the arbitrary-shape P^- (:class:`tracker.simulation.covariance.RandomFrameCovariance`: the
same angle turns the position and the velocity block, no position-velocity correlation); and
the standard normal noise of the predicted states and the measurements.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tracker.experiments.paper.settings import PaperSettings
from tracker.simulation.covariance import RandomFrameCovariance, RandomRotatedDiagonal


@dataclass(frozen=True)
class ScenarioDraw:
    """One block of scenarios: ``B`` scenarios of ``N`` tracks, arrays with leading (B, N)."""

    truth: NDArray[np.float64]  # (B, N, 4)
    R: NDArray[np.float64]  # (B, N, 2, 2) measurement noise of measurement i
    V: NDArray[np.float64]  # (B, N, 2, 2) process noise of track i
    P_arbitrary: NDArray[np.float64]  # (B, N, 4, 4)
    e_meas: NDArray[np.float64]  # (B, N, 2) standard normal
    e_state: NDArray[np.float64]  # (B, N, 4) standard normal


def draw_scenarios(
    rng: np.random.Generator, settings: PaperSettings, n_scenarios: int, n_tracks: int
) -> ScenarioDraw:
    """Draw every random number of ``n_scenarios`` scenarios at once (fixed order: truth, R,
    V, arbitrary P^-, measurement noise, state noise)."""
    shape = (n_scenarios, n_tracks)
    m = n_scenarios * n_tracks
    pw, vw = settings.pos_half_width, settings.vel_half_width
    low = np.array([-pw, -pw, -vw, -vw])
    truth = rng.uniform(low, -low, size=shape + (4,))
    R, _ = RandomRotatedDiagonal(np.array([settings.r_var] * 2)).sample(rng, m)
    V, _ = RandomRotatedDiagonal(np.array([settings.v_var] * 2)).sample(rng, m)
    p_ranges = np.array([[settings.p_pos_var] * 2, [settings.p_vel_var] * 2])
    P, _ = RandomFrameCovariance(p_ranges).sample(rng, m)
    e_meas = rng.standard_normal(shape + (2,))
    e_state = rng.standard_normal(shape + (4,))
    return ScenarioDraw(
        truth,
        R.reshape(shape + (2, 2)),
        V.reshape(shape + (2, 2)),
        P.reshape(shape + (4, 4)),
        e_meas,
        e_state,
    )
