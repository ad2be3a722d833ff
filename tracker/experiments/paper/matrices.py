"""Distance matrices between predicted tracks (rows) and measurements (columns).

d2_Maha and d2_AssoLL with P_D = 1 (eq_d_Asso_LL) of every pair come from
:func:`tracker.association.distances.pair_distances`. The mixed matrices ("H1+H11") are the H1
matrices with the odd/odd pairs (1-based) replaced by the 1-D H11 distances
(:mod:`tracker.experiments.paper.inputs`); for d2_AssoLL - n ln 2pi, n is 1 on those pairs and
2 elsewhere. The mixed matrices of the other reading ("H1+H11 per-measurement") replace the
odd columns (every track against an odd measurement) instead. Matrices are computed in chunks
of ``PAIR_CHUNK_SCENARIOS`` scenarios into reused buffers (cache-resident, no page faults from
large temporaries).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from tracker.association.distances import pair_distances
from tracker.experiments.paper.cells import DISTANCES, MIXED_KEYS, PER_MEASUREMENT, PER_PAIR
from tracker.experiments.paper.draws import ScenarioDraw
from tracker.experiments.paper.inputs import ModelInputs, block_inputs
from tracker.experiments.paper.settings import PaperSettings
from tracker.linalg import LOG_2PI

#: Scenarios per call of the pair-distance routine (cache-sized chunks).
PAIR_CHUNK_SCENARIOS = 10

MatrixKey = tuple[str, str, str]


def matrix_keys(inputs: Sequence[ModelInputs]) -> list[MatrixKey]:
    """(covariance, measurement, distance) of every matrix computed from ``inputs``."""
    keys = []
    for inp in inputs:
        keys += [(inp.covariance, inp.measurement, d) for d in ("maha", "asso-ll")]
        if inp.odd is not None:
            keys += [(inp.covariance, MIXED_KEYS[PER_PAIR], d) for d in DISTANCES]
        if inp.odd_measurements is not None:
            keys += [(inp.covariance, MIXED_KEYS[PER_MEASUREMENT], d) for d in DISTANCES]
    return keys


def chunk_matrices(
    inputs: Sequence[ModelInputs],
    sl: slice,
    out: dict[MatrixKey, NDArray[np.float64]],
    work: Sequence[NDArray[np.float64]] | None = None,
) -> None:
    """Distance matrices of the scenarios ``sl`` of a block into ``out[key][: len(sl)]``.

    Every array of ``out`` is C-contiguous with leading dimension >= the chunk size;
    ``work``: optional scratch arrays for :func:`pair_distances`, of the same shape.
    """
    for inp in inputs:
        z_pred, HPHt, z, R = (a[sl] for a in inp.pair)
        B = z_pred.shape[0]
        maha = out[(inp.covariance, inp.measurement, "maha")][:B]
        asso = out[(inp.covariance, inp.measurement, "asso-ll")][:B]
        w = None if work is None else [a[:B] for a in work]
        pair_distances(z_pred, HPHt, z, R, out=(maha, asso), work=w)
        if inp.odd is not None:
            oz_pred, oHPHt, oz, oR = (a[sl] for a in inp.odd)
            odd_maha, odd_asso = pair_distances(oz_pred, oHPHt, oz, oR)
            m_mix = out[(inp.covariance, MIXED_KEYS[PER_PAIR], "maha")][:B]
            a_mix = out[(inp.covariance, MIXED_KEYS[PER_PAIR], "asso-ll")][:B]
            no2pi = out[(inp.covariance, MIXED_KEYS[PER_PAIR], "asso-ll-no-2pi")][:B]
            m_mix[...] = maha
            m_mix[:, ::2, ::2] = odd_maha
            a_mix[...] = asso
            a_mix[:, ::2, ::2] = odd_asso
            np.subtract(asso, 2.0 * LOG_2PI, out=no2pi)
            np.subtract(odd_asso, LOG_2PI, out=no2pi[:, ::2, ::2])
        if inp.odd_measurements is not None:
            oz_pred, oHPHt, oz, oR = (a[sl] for a in inp.odd_measurements)
            odd_maha, odd_asso = pair_distances(oz_pred, oHPHt, oz, oR)
            m_mix = out[(inp.covariance, MIXED_KEYS[PER_MEASUREMENT], "maha")][:B]
            a_mix = out[(inp.covariance, MIXED_KEYS[PER_MEASUREMENT], "asso-ll")][:B]
            no2pi = out[(inp.covariance, MIXED_KEYS[PER_MEASUREMENT], "asso-ll-no-2pi")][:B]
            m_mix[...] = maha
            m_mix[:, :, ::2] = odd_maha
            a_mix[...] = asso
            a_mix[:, :, ::2] = odd_asso
            np.subtract(asso, 2.0 * LOG_2PI, out=no2pi)
            np.subtract(odd_asso, LOG_2PI, out=no2pi[:, :, ::2])


def block_cost_matrices(
    settings: PaperSettings,
    draw: ScenarioDraw,
    wanted: Sequence[tuple[str, str]] | None = None,
) -> dict[MatrixKey, NDArray[np.float64]]:
    """Distance matrices of one block: (covariance, measurement, distance) -> (B, N, N).

    ``wanted`` lists the (covariance, measurement) pairs to compute (default: the six of the
    paper's reading; see :func:`tracker.experiments.paper.inputs.block_inputs`). The
    pairs are computed in chunks of ``PAIR_CHUNK_SCENARIOS`` scenarios, as the run does.
    """
    inputs = block_inputs(settings, draw, wanted)
    B, N = draw.truth.shape[:2]
    out = {key: np.empty((B, N, N)) for key in matrix_keys(inputs)}
    for k in range(0, B, PAIR_CHUNK_SCENARIOS):
        sl = slice(k, k + PAIR_CHUNK_SCENARIOS)
        chunk_matrices(inputs, sl, {key: a[sl] for key, a in out.items()})
    return out
