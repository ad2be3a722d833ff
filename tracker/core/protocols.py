"""The Tracker's pluggable lifecycle parts: the track logic and the initiation (one Protocol
each; the built-in ones are in :mod:`tracker.lifecycle`)."""

from __future__ import annotations

from typing import Literal, Protocol

import numpy as np
from numpy.typing import NDArray

from tracker.association.params import AssociationParams
from tracker.scan import Scan
from tracker.trackset import TrackSet

#: Which detections left over by the confirmed and tentative tracks start tentative tracks
#: (``Tracker(start_tracks=...)``).
StartTracks = Literal["unassigned", "new-track"]


class TrackLogic(Protocol):
    """Sets track statuses after a scan (confirm, delete); see :mod:`tracker.lifecycle`.

    ``log_likelihood (N,)`` is ln N(z; h(x^-), S) of each track's detection this scan (nan for a
    missed track, and for the tracks born this scan, which arrive with ``age == 1``);
    ``params`` are this scan's P_D, beta_FD and beta_NT.
    """

    def update(
        self,
        tracks: TrackSet,
        log_likelihood: NDArray[np.float64],
        params: AssociationParams | None = None,
    ) -> None:
        """Set ``tracks.status`` (and a score logic's ``score``) in place after the scan."""


class Initiation(Protocol):
    """State and covariance of tracks born from detections of a scan.

    Called once per scan, also with no detections (an initiation may keep a memory of earlier
    scans). Returns ``(x (k, d), P (k, d, d), started (k,) bool)`` in the scan's state
    (``scan.state``): the rows with ``started[i]`` False start no track (yet).

    An initiation with a memory (:class:`~tracker.lifecycle.two_point.TwoPointInitiation`)
    also has ``copy()`` and ``restore(copy)``: the tracker takes a copy before a scan's births
    and restores it when a later part of the step raises, so that a failed step leaves the
    memory as it was (docs/reliability.md).
    """

    def initiate(
        self, scan: Scan, det_index: NDArray[np.intp]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
        """The states, covariances and started mask of tracks from the detections ``det_index`` of
        ``scan``."""
