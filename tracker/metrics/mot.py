"""CLEAR MOT (MOTA, MOTP) and IDF1 through the motmetrics library (optional extra ``[metrics]``).

Each frame hands motmetrics the truth ids, the confirmed track ids and the matrix of Euclidean
position distances, with pairs at distance >= ``threshold`` marked as not matchable (nan). Then

* MOTA = 1 - (misses + false positives + ID switches) / number of truth objects over all frames;
* MOTP = mean distance [m] over the matched pairs (motmetrics' convention: lower is better);
* IDF1 = 2 IDTP / (truth objects + track objects), after the global one-to-one identity
  assignment of Ristani et al. 2016.

The matching is motmetrics' own (CLEAR MOT keeps a previous match while it stays within the
threshold), not the per-frame GOSPA assignment of :mod:`tracker.metrics.identity`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from tracker.errors import InputError
from tracker.lazy import cdist

__all__ = ["MotResult", "clear_mot", "require_motmetrics"]

_FIELDS = {
    "mota": "mota",
    "motp": "motp",
    "idf1": "idf1",
    "num_switches": "id_switches",
    "num_misses": "misses",
    "num_false_positives": "false_positives",
    "num_objects": "objects",
    "num_detections": "matches",
}


class MotResult(NamedTuple):
    """The motmetrics summary of one frame sequence (nan where undefined).

    ``matches`` counts every matched (truth, track) pair, ID switches included (motmetrics'
    ``num_detections``); ``objects`` the truth objects over all frames.
    """

    mota: float
    motp: float
    idf1: float
    id_switches: int
    misses: int
    false_positives: int
    objects: int
    matches: int


def require_motmetrics():
    """The motmetrics module, or InputError naming the extra that installs it."""
    try:
        import motmetrics
    except ImportError:
        raise InputError(
            "CLEAR MOT / IDF1 need the motmetrics package: pip install 'tracker[metrics]'",
            "--mot",
        ) from None
    return motmetrics


def clear_mot(
    truth_ids: Sequence[ArrayLike],
    truth_positions: Sequence[ArrayLike],
    track_ids: Sequence[ArrayLike],
    track_positions: Sequence[ArrayLike],
    threshold: float,
) -> MotResult:
    """MOTA, MOTP and IDF1 of a frame sequence (one entry per frame in each argument).

    ``truth_positions[k]`` has shape (n_k, d) matching ``truth_ids[k]`` (n_k,); likewise the
    tracks. ``threshold`` [m] is the largest distance (exclusive) of a match.
    """
    mm = require_motmetrics()
    if not len(truth_ids) == len(truth_positions) == len(track_ids) == len(track_positions):
        raise InputError("every argument needs one entry per frame", "clear_mot")
    if not (np.isfinite(threshold) and threshold > 0):
        raise InputError(f"threshold must be finite and > 0, got {threshold}", "threshold")
    acc = mm.MOTAccumulator(auto_id=True)
    for oid, opos, hid, hpos in zip(
        truth_ids, truth_positions, track_ids, track_positions, strict=True
    ):
        o = np.asarray(oid, np.int64).reshape(-1)
        h = np.asarray(hid, np.int64).reshape(-1)
        if o.size and h.size:
            D = cdist(
                np.asarray(opos, float).reshape(o.size, -1),
                np.asarray(hpos, float).reshape(h.size, -1),
            )
            D[D >= threshold] = np.nan
        else:
            D = np.empty((o.size, h.size))
        acc.update(o.tolist(), h.tolist(), D)
    mh = mm.metrics.create()
    summary = mh.compute(acc, metrics=list(_FIELDS), name="run")
    row = summary.loc["run"]
    values = {_FIELDS[k]: row[k] for k in _FIELDS}
    ints = {"id_switches", "misses", "false_positives", "objects", "matches"}
    typed: dict[str, Any] = {k: int(v) if k in ints else float(v) for k, v in values.items()}
    return MotResult(**typed)
