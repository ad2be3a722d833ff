"""What a scan decided about each of its detections (``Tracker.last_decision``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tracker.association.plan import ScanPlan
from tracker.trackset import TrackSet


@dataclass(frozen=True)
class ScanDecision:
    """What the last scan decided, for every strategy (the best hypothesis).

    det_track_id : (N_D,) id of the track each detection updated or started, -1 for none.
    det_kind : (N_D,) ``CONFIRMED_HIT`` (updated a confirmed track), ``TENTATIVE_HIT``,
        ``STARTED`` (started a tentative track) or ``UNUSED`` (false, or inside a confirmed
        track's birth gate).
    """

    det_track_id: NDArray[np.int64]
    det_kind: NDArray[np.int8]


UNUSED, CONFIRMED_HIT, TENTATIVE_HIT, STARTED = 0, 1, 2, 3


def scan_decision(
    n_dets: int,
    tracks: TrackSet,
    plan: ScanPlan,
    n_c: int,
    t_det: NDArray[np.intp],
    born: TrackSet,
) -> ScanDecision:
    """The best hypothesis's use of every detection (see :class:`ScanDecision`)."""
    ids = np.full(n_dets, -1, np.int64)
    kind = np.full(n_dets, UNUSED, np.int8)
    hit = (plan.det_label >= 0).nonzero()[0]
    ids[hit] = tracks.id[plan.det_label[hit]]
    kind[hit] = CONFIRMED_HIT
    t = (t_det >= 0).nonzero()[0]
    ids[t_det[t]] = tracks.id[n_c + t]
    kind[t_det[t]] = TENTATIVE_HIT
    ids[born.detection] = born.id
    kind[born.detection] = STARTED
    return ScanDecision(ids, kind)
