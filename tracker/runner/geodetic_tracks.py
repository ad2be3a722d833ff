"""The tracks of a run in latitude, longitude and height, for a map: ``tracks_geodetic.csv``,
written beside tracks.csv when the scenario's truth comes from a geodetic trajectory file
(``targets: {from: ...}`` of an OpenSky, traffic or AIS file; docs/scenarios.md), whose local
east-north-up frame (:class:`tracker.geodetic.LocalFrame`) the tracks live in.

One row per track per frame, in the order of tracks.csv: ``frame``, ``time`` (the scenario's
seconds), ``utc`` (the file's time of that frame, ISO 8601), ``track_id``, ``status``, ``lat``,
``lon`` (WGS84 degrees) and ``height`` (metres above the ellipsoid; for a 2-D scenario the
height of the east-north plane of the frame, up = 0, at that point).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from datetime import UTC, datetime

import numpy as np

from tracker.filters.state import StateLayout
from tracker.geodetic import LocalFrame
from tracker.simulation.frames import Frame
from tracker.types import Track

#: The columns of ``tracks_geodetic.csv``.
GEODETIC_COLUMNS = ("frame", "time", "utc", "track_id", "status", "lat", "lon", "height")


def geodetic_csv(
    frames: Sequence[Frame],
    tracks: Sequence[Sequence[Track]],
    layout: StateLayout,
    local: LocalFrame,
    epoch: float,
) -> str:
    """``tracks_geodetic.csv`` as text: every track's position of ``layout`` (its east, north
    and, in 3-D, up entries) moved from ``local`` to latitude, longitude and height, one
    :meth:`~tracker.geodetic.LocalFrame.to_geodetic` call per frame; ``epoch`` is the file's
    Unix time at the scenario's time 0."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(GEODETIC_COLUMNS)
    position = list(layout.position)
    for frame, frame_tracks in zip(frames, tracks, strict=True):
        if not len(frame_tracks):
            continue
        enu = np.array([t.state[position] for t in frame_tracks], dtype=float)
        lat, lon, height = local.to_geodetic(enu)
        utc = datetime.fromtimestamp(epoch + frame.time, tz=UTC).isoformat(timespec="milliseconds")
        w.writerows(
            [frame.index, repr(float(frame.time)), utc, t.id, str(t.status)]
            + [repr(float(v)) for v in (lat[i], lon[i], height[i])]
            for i, t in enumerate(frame_tracks)
        )
    return buf.getvalue()
