"""Duplicate tracks: false tracks that sit on a target another track already holds.

Definition: in a frame, take the GOSPA optimal assignment between the truth positions and the
confirmed track positions with cut-off c (:func:`tracker.metrics.gospa_assignment`, alpha = 2).
A confirmed track is a *duplicate* when the assignment leaves it unassigned and it lies within
distance c (strictly less than c, the same cut-off semantics GOSPA uses) of a truth object that
the assignment gave to another track.

An unassigned track within c of an unheld target cannot occur in an optimal assignment (pairing
the two would lower the cost by ``c^p - d^p > 0``), so the duplicates are the false tracks that
sit on a held target; the remaining unassigned tracks are false tracks far from every target.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tracker.metrics.gospa import (
    _as_point_sets,
    _check_cutoff_order,
    _distances,
    gospa_assignment,
)

__all__ = ["duplicate_mask", "duplicate_tracks"]


def duplicate_mask(
    truth: ArrayLike, estimates: ArrayLike, c: float, p: float = 2.0
) -> NDArray[np.bool_]:
    """Boolean mask over the estimates (shape ``(m,)``): True where the track is a duplicate.

    Definition: in a frame, take the GOSPA optimal assignment between the truth positions and
    the confirmed track positions with cut-off c (the existing
    ``tracker.metrics.gospa_assignment(truth, est, c, p)``, alpha = 2). A confirmed track is a
    *duplicate* when the assignment leaves it unassigned and it lies within distance c
    (strictly less than c, the same cut-off semantics GOSPA uses) of a truth object that the
    assignment gave to another track.

    Parameters
    ----------
    truth, estimates:
        Point sets of shapes ``(n, d)`` and ``(m, d)``; ``n`` or ``m`` may be 0 (validated as
        in :func:`tracker.metrics.gospa`). Distances are Euclidean.
    c:
        Cut-off distance, ``c > 0``.
    p:
        GOSPA order, ``1 <= p < inf``; it can change which track the assignment picks.

    Examples
    --------
    >>> duplicate_mask([[0, 0]], [[0, 0], [1, 0], [60, 0]], c=50).tolist()
    [False, True, False]
    """
    X, Y = _as_point_sets(truth, estimates)
    c, p = _check_cutoff_order(c, p)
    mask = np.zeros(Y.shape[0], dtype=bool)
    if X.shape[0] == 0 or Y.shape[0] == 0:
        return mask
    pairs = gospa_assignment(X, Y, c, p)
    if pairs.shape[0] == 0:
        return mask
    D = _distances(X, Y, "euclidean")
    near_held = np.any(D[pairs[:, 0], :] < c, axis=0)
    unassigned = np.ones(Y.shape[0], dtype=bool)
    unassigned[pairs[:, 1]] = False
    mask[:] = unassigned & near_held
    return mask


def duplicate_tracks(truth: ArrayLike, estimates: ArrayLike, c: float, p: float = 2.0) -> int:
    """Number of duplicate tracks in one frame.

    Definition: in a frame, take the GOSPA optimal assignment between the truth positions and
    the confirmed track positions with cut-off c (the existing
    ``tracker.metrics.gospa_assignment(truth, est, c, p)``, alpha = 2). A confirmed track is a
    *duplicate* when the assignment leaves it unassigned and it lies within distance c
    (strictly less than c, the same cut-off semantics GOSPA uses) of a truth object that the
    assignment gave to another track.

    The unassigned tracks that are not duplicates are false tracks far from every target.
    Parameters as in :func:`duplicate_mask`.

    Examples
    --------
    >>> duplicate_tracks([[0, 0]], [[0, 0], [1, 0]], c=50)
    1
    """
    return int(np.count_nonzero(duplicate_mask(truth, estimates, c, p)))
