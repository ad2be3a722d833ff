"""Association accuracy from origin labels: which track holds a target, and how many of the
target's detections update that track.

Definitions (per frame, after every scan of the frame):

* **The track holding a target** (its *holder*): the confirmed track that the GOSPA assignment
  (:func:`~tracker.metrics.gospa.gospa_assignment`, positions, cut-off ``c``, order ``p``) pairs
  with that target at that frame. A target with no confirmed track within ``c`` has no holder.
* **Correct association rate**: among the target-originated detections of the frame (origin
  label >= 0) whose target has a holder, the share that updated the holder. Detections of targets
  without a holder are left out (missed targets are counted by other metrics), so the rate scores
  association alone; it is ``nan`` in a frame without such detections. Over several frames the
  rate is the ratio of the summed counts (:func:`association_rate`).

* **Own-track rate** (tracks started from the truth, a scenario's ``tracker.initial_tracks``):
  among the target-originated detections of the frame whose target has a live track started
  from it, the share that updated that track (:func:`own_track_counts`). It does not go through
  the GOSPA holder: a track that took another target's detection is wrong even when the
  update moves it next to that target. With P_D = 1 and one scan it is the paper's correct
  assignment rate, the fraction of tracks assigned their own measurement (docs/paper.md).

The tracker never reads origin labels; simulations write them so that these metrics can be
computed.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tracker.errors import InputError
from tracker.metrics.gospa import gospa_assignment

__all__ = [
    "AssociationCounts",
    "association_counts",
    "association_rate",
    "holders",
    "own_track_counts",
]


class AssociationCounts(NamedTuple):
    """``correct`` of ``eligible`` target-originated detections updated the holder."""

    correct: int
    eligible: int

    @property
    def rate(self) -> float:
        """correct / eligible, nan when no detection was eligible."""
        return self.correct / self.eligible if self.eligible else float("nan")


def holders(truth: ArrayLike, estimates: ArrayLike, c: float, p: float = 2) -> NDArray[np.intp]:
    """For each truth ``i`` the index of the estimate GOSPA-assigned to it, -1 if none.

    ``truth`` (n, d) and ``estimates`` (m, d) are positions; pairs at distance >= ``c`` are never
    assigned (see :func:`~tracker.metrics.gospa.gospa_assignment`). Returns shape (n,).
    """
    truth = np.asarray(truth, float)
    pairs = gospa_assignment(truth, estimates, c, p)
    out = np.full(truth.shape[0] if truth.ndim == 2 else 0, -1, dtype=np.intp)
    out[pairs[:, 0]] = pairs[:, 1]
    return out


def _lookup(keys: NDArray[np.int64], values: NDArray[np.int64], query: NDArray[np.int64]):
    """``values[keys == q]`` for each q of ``query``; -1 where q is not a key."""
    if keys.size == 0:
        return np.full(query.shape, -1, np.int64)
    order = np.argsort(keys, kind="stable")
    k, v = keys[order], values[order]
    pos = np.clip(np.searchsorted(k, query), 0, k.size - 1)
    return np.where(k[pos] == query, v[pos], -1)


def association_counts(
    truth_ids: ArrayLike,
    holder_ids: ArrayLike,
    detection_origins: ArrayLike,
    update_origins: ArrayLike,
    update_tracks: ArrayLike,
) -> AssociationCounts:
    """Correct and eligible target-originated detections of one frame.

    Parameters
    ----------
    truth_ids : int array (n,)
        Ids of the targets alive at the frame.
    holder_ids : int array (n,)
        Track id holding each target, -1 for none (e.g. from :func:`holders`).
    detection_origins : int array (k,)
        Origin label of every detection of the frame (truth id, or ``CLUTTER`` = -1).
    update_origins, update_tracks : int arrays (a,)
        One entry per detection that updated (or started) a track in the frame: the detection's
        origin label and that track's id.
    """
    truth_ids = np.asarray(truth_ids, np.int64).reshape(-1)
    holder_ids = np.asarray(holder_ids, np.int64).reshape(-1)
    if truth_ids.shape != holder_ids.shape:
        raise InputError(
            f"truth_ids {truth_ids.shape} and holder_ids {holder_ids.shape} differ in length",
            "holder_ids",
        )
    det = np.asarray(detection_origins, np.int64).reshape(-1)
    u_o = np.asarray(update_origins, np.int64).reshape(-1)
    u_t = np.asarray(update_tracks, np.int64).reshape(-1)
    if u_o.shape != u_t.shape:
        raise InputError("update_origins and update_tracks differ in length", "update_tracks")
    held = holder_ids >= 0
    keys, vals = truth_ids[held], holder_ids[held]
    det = det[det >= 0]
    eligible = int(np.count_nonzero(_lookup(keys, vals, det) >= 0))
    target = u_o >= 0
    h = _lookup(keys, vals, u_o[target])
    correct = int(np.count_nonzero((h >= 0) & (h == u_t[target])))
    return AssociationCounts(correct, eligible)


def own_track_counts(
    own_tracks: ArrayLike,
    own_targets: ArrayLike,
    live_tracks: ArrayLike,
    detection_origins: ArrayLike,
    update_origins: ArrayLike,
    update_tracks: ArrayLike,
) -> AssociationCounts:
    """Correct and eligible target-originated detections of one frame for the own-track rate.

    ``own_tracks (k,)`` are the ids of tracks started from the targets ``own_targets (k,)``
    (distinct targets); ``live_tracks`` the ids of the tracks alive in the frame; the other
    arguments as in :func:`association_counts`. Eligible: a detection whose target has a live
    own track; correct: an update of a target's own track by that target's detection.
    """
    own_t = np.asarray(own_tracks, np.int64).reshape(-1)
    own_o = np.asarray(own_targets, np.int64).reshape(-1)
    if own_t.shape != own_o.shape:
        raise InputError("own_tracks and own_targets differ in length", "own_targets")
    if np.unique(own_o).size != own_o.size:
        raise InputError("a target has two own tracks", "own_targets")
    live = np.isin(own_t, np.asarray(live_tracks, np.int64).reshape(-1))
    keys, vals = own_o[live], own_t[live]
    det = np.asarray(detection_origins, np.int64).reshape(-1)
    u_o = np.asarray(update_origins, np.int64).reshape(-1)
    u_t = np.asarray(update_tracks, np.int64).reshape(-1)
    if u_o.shape != u_t.shape:
        raise InputError("update_origins and update_tracks differ in length", "update_tracks")
    det = det[det >= 0]
    eligible = int(np.count_nonzero(_lookup(keys, vals, det) >= 0))
    target = u_o >= 0
    own = _lookup(keys, vals, u_o[target])
    correct = int(np.count_nonzero((own >= 0) & (own == u_t[target])))
    return AssociationCounts(correct, eligible)


def association_rate(correct: ArrayLike, eligible: ArrayLike) -> float:
    """Correct association rate over several frames: sum(correct) / sum(eligible), nan if 0."""
    total = int(np.sum(eligible))
    return float(np.sum(correct)) / total if total else float("nan")
