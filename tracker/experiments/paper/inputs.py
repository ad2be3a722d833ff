"""Per-track inputs of the pair distances of one (covariance, measurement model).

For every track i: its predicted covariance P_i^- (the steady state of the filter,
:func:`tracker.filters.steady_state.steady_state_prediction_cov`, or the arbitrary-shape draw),
the predicted state xhat_i = xi_i + chol(P_i^-) e_i ~ N(xi_i, P_i^-), and the measurement
z_i = H xi_i + chol(R_i) r_i ~ N(H xi_i, R_i) (eq_measurement_equation, eq_measurement_models).

Mixed tables, the paper's reading (``per-pair``): a pair (track i, measurement j) with i and j
both odd (1-based, as in the paper) is scored with the 1-D model H11 on the first component of
z_j and the R_j[0, 0] block; every other pair uses the full 2-D measurement with H1. In 0-based
indices the odd tracks and measurements are 0, 2, 4, ... The other reading
(``per-measurement``): every pair with an odd measurement j is 1-D, whatever the track. Both
readings use the same draws and the same P^- (the steady state of H1, or the arbitrary draw).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tracker.experiments.paper.cells import (
    COVARIANCES,
    MEASUREMENTS,
    MIXED_KEYS,
    PER_MEASUREMENT,
    PER_PAIR,
)
from tracker.experiments.paper.draws import ScenarioDraw
from tracker.experiments.paper.settings import PaperSettings
from tracker.filters.measurement import H1, H2, H11
from tracker.filters.steady_state import steady_state_prediction_cov
from tracker.linalg import cholesky_lower


@dataclass(frozen=True)
class ModelInputs:
    """Block-level inputs of the pair distances of one (covariance, measurement model).

    ``pair`` = (z_pred, HPHt, z, R) of the 2-D model; ``odd`` the same for the 1-D H11 model
    on the odd tracks and measurements (the per-pair mixed matrices; None unless wanted);
    ``odd_measurements`` the 1-D H11 model on every track and the odd measurements (the
    per-measurement mixed matrices; None unless wanted).
    """

    covariance: str
    measurement: str
    pair: tuple[NDArray[np.float64], ...]
    odd: tuple[NDArray[np.float64], ...] | None
    odd_measurements: tuple[NDArray[np.float64], ...] | None = None


def block_inputs(
    settings: PaperSettings, draw: ScenarioDraw, wanted: Sequence[tuple[str, str]] | None
) -> list[ModelInputs]:
    """The inputs of the (covariance, measurement) pairs ``wanted`` (default: the six of the
    paper's reading; a mixed matrix of the other reading is wanted as (covariance,
    ``MIXED_KEYS["per-measurement"]``))."""
    wanted_set = (
        {(c, m) for c in COVARIANCES for m in MEASUREMENTS} if wanted is None else set(wanted)
    )
    truth, R = draw.truth, draw.R
    inputs: list[ModelInputs] = []
    for cov in COVARIANCES:
        for model in (H1, H2):
            mixed = model is H1 and (cov, MIXED_KEYS[PER_PAIR]) in wanted_set
            per_meas = model is H1 and (cov, MIXED_KEYS[PER_MEASUREMENT]) in wanted_set
            if (cov, model.name) not in wanted_set and not mixed and not per_meas:
                continue
            H = model.H
            if cov == "steady-state":
                P = steady_state_prediction_cov(settings.dt, draw.V, R, H)
            else:
                P = draw.P_arbitrary
            x_pred = truth + np.einsum("...ij,...j->...i", cholesky_lower(P), draw.e_state)
            z = truth @ H.T + np.einsum("...ij,...j->...i", cholesky_lower(R), draw.e_meas)
            odd = None
            if mixed:
                # pairs (i, j) both odd in 1-based numbering = 0-based indices 0, 2, 4, ...:
                # 1-D H11 on the first component of z_j, with R_j[0, 0]
                h = H11.H
                odd = (x_pred[:, ::2] @ h.T, h @ P[:, ::2] @ h.T, z[:, ::2, :1], R[:, ::2, :1, :1])
            odd_meas = None
            if per_meas:
                # pairs (i, j) with j odd (1-based), every track i: H11 on z_j[0], R_j[0, 0]
                h = H11.H
                odd_meas = (x_pred @ h.T, h @ P @ h.T, z[:, ::2, :1], R[:, ::2, :1, :1])
            pair = (x_pred @ H.T, H @ P @ H.T, z, R)
            inputs.append(ModelInputs(cov, model.name, pair, odd, odd_meas))
    return inputs
