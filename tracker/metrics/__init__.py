"""Per-frame and per-sequence multi-object metrics between the truth and the confirmed tracks.

* :func:`gospa` -- generalized optimal sub-pattern assignment metric (Rahmathullah,
  García-Fernández, Svensson 2017), with its split into localisation, missed and false costs
  (:class:`GospaResult`); :func:`gospa_assignment` gives the optimal truth-to-estimate pairs;
  :func:`gospa_sparse` the same value for point sets of any size (alpha = 2, Euclidean), from
  the connected components of the pairs closer than ``c`` (:mod:`tracker.metrics.gospa_sparse`).
* :func:`duplicate_tracks`, :func:`duplicate_mask` -- confirmed tracks the GOSPA assignment
  leaves unassigned within ``c`` of a target it gave to another track
  (:mod:`tracker.metrics.duplicates`).
* :func:`ospa` -- optimal sub-pattern assignment metric (Schuhmacher, Vo, Vo 2008).
* :func:`holders`, :func:`association_counts`, :func:`association_rate` -- which track holds a
  target (GOSPA assignment) and the correct association rate from origin labels
  (:mod:`tracker.metrics.association`); :func:`own_track_counts`, the share of a target's
  detections that updated the track started from its truth (the paper's rate).
* :func:`identity_events` -- ID switches, fragmentations and time to confirm
  (:mod:`tracker.metrics.identity`).
* :func:`clear_mot` -- MOTA, MOTP and IDF1 through motmetrics (optional extra ``[metrics]``,
  :mod:`tracker.metrics.mot`).
"""

from tracker.metrics.association import (
    AssociationCounts,
    association_counts,
    association_rate,
    holders,
    own_track_counts,
)
from tracker.metrics.duplicates import duplicate_mask, duplicate_tracks
from tracker.metrics.gospa import GospaResult, gospa, gospa_assignment
from tracker.metrics.gospa_sparse import gospa_sparse
from tracker.metrics.identity import IdentityEvents, identity_events
from tracker.metrics.mot import MotResult, clear_mot
from tracker.metrics.ospa import ospa

__all__ = [
    "AssociationCounts",
    "GospaResult",
    "IdentityEvents",
    "MotResult",
    "association_counts",
    "association_rate",
    "clear_mot",
    "duplicate_mask",
    "duplicate_tracks",
    "gospa",
    "gospa_assignment",
    "gospa_sparse",
    "holders",
    "identity_events",
    "ospa",
    "own_track_counts",
]
