"""What ``tracker run`` produces: the tracks of every frame, their summary (``summary.json``)
and their rows (``tracks.csv``, :func:`track_columns`: :data:`TRACK_COLUMNS` for the paper's
state ``[x, y, vx, vy]``).

The metrics compare positions: the truth's (along the axes of the frames' truth state,
``Frame.truth_state``) against the confirmed tracks' (along the axes of the tracker's state),
on the axes both have (:func:`metric_axes`): x-y in 2-D, x-y-z in 3-D.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tracker.errors import InputError
from tracker.filters.state import AXES, CV_2D, StateLayout
from tracker.io import atomic_open_all
from tracker.metrics import duplicate_tracks, gospa_assignment, identity_events
from tracker.runner.columns import covariance_columns, covariance_index
from tracker.runner.geodetic_tracks import geodetic_csv
from tracker.simulation.frames import Frame
from tracker.simulation.recorded import (
    frames_truth_layout,
    scenario_truth_layout,
    truth_positions,
)
from tracker.simulation.scenario import Scenario
from tracker.trackset import TrackList
from tracker.types import Track
from tracker.version import __version__


@dataclass
class RunResult:
    """Tracks of every frame (``tracks[k]`` after frame k) and per-frame scores.

    ``has_truth``: whether the frames carry the truth (a replay without a truth file does not;
    the scores against the truth are then "n/a", None in summary.json). ``seed``: the
    simulation seed (None for a replay). ``options``: the strategy's options. ``state``: the
    tracker's state layout (its motion model's; None: that of the tracks, else ``[x, y, vx,
    vy]``), which names the columns of ``tracks.csv``.
    """

    scenario: Scenario
    strategy: str
    frames: list[Frame]
    tracks: list[Sequence[Track]]
    gospa: list[float] = field(default_factory=list)
    has_truth: bool = True
    seed: int | None = None
    options: dict[str, Any] = field(default_factory=dict)
    state: StateLayout | None = None

    @property
    def layout(self) -> StateLayout:
        """The tracker's state layout (``state``, else that of the first tracks)."""
        if self.state is not None:
            return self.state
        for tracks in self.tracks:
            found = tracks_layout(tracks)
            if found is not None:
                return found
        return CV_2D

    @property
    def truth_state(self) -> StateLayout:
        """The layout of the frames' truth states (the scenario's without frames)."""
        if self.frames:
            return frames_truth_layout(self.frames)
        return scenario_truth_layout(self.scenario)

    def summary(self) -> dict[str, Any]:
        """What the run did (summary.json; docs/scenarios.md, "tracker run").

        Counts of the last frame, of the whole run, and scores over all frames (means over
        frames; None without frames or without truth). Per frame, on the confirmed tracks with
        the scenario's GOSPA ``c`` and ``p``: false tracks and missed targets are those the
        GOSPA assignment leaves unassigned; duplicate tracks are the false tracks within ``c``
        (``< c``) of a target the assignment gave to another track
        (:func:`tracker.metrics.duplicate_tracks`); ID switches are counted on the GOSPA
        holders of the targets (:func:`tracker.metrics.identity_events`). Positions are
        compared on :func:`metric_axes` (x-y, or x-y-z in 3-D); a run of another state than the
        2-D ``[x, y, vx, vy]`` records the states (:func:`_state_keys`).
        """
        last = self.frames[-1] if self.frames else None
        confirmed_last = [t for t in self.tracks[-1] if t.confirmed] if self.tracks else []
        sq_err, n_err = 0.0, 0
        c, p = self.scenario.gospa_c, self.scenario.gospa_p
        false_n: list[int] = []
        missed_n: list[int] = []
        duplicate_n: list[int] = []
        holder_ids: list[np.ndarray] = []
        truth_state, state = self.truth_state, self.layout
        axes = metric_axes(truth_state, state)
        for frame, tracks in zip(self.frames, self.tracks, strict=True):
            conf = [t for t in tracks if t.confirmed]
            est = positions(conf, axes)
            truth = truth_positions(frame, axes)
            pairs = gospa_assignment(truth, est, c=c, p=p)
            if len(pairs):
                d = truth[pairs[:, 0]] - est[pairs[:, 1]]
                sq_err += float(np.sum(d * d))
                n_err += len(pairs)
            false_n.append(len(est) - len(pairs))
            missed_n.append(len(truth) - len(pairs))
            duplicate_n.append(duplicate_tracks(truth, est, c, p))
            ids = np.array([t.id for t in conf], np.int64)
            hold = np.full(len(truth), -1, np.int64)
            if len(pairs):
                hold[pairs[:, 0]] = ids[pairs[:, 1]]
            holder_ids.append(hold)
        scored = self.has_truth and bool(self.frames)

        def per_frame(counts: list[int]) -> float | None:
            return float(np.mean(counts)) if scored else None

        switches = None
        if scored:
            events = identity_events(
                [f.time for f in self.frames], [f.truth_ids for f in self.frames], holder_ids
            )
            switches = int(events.id_switches.sum())
        ever_confirmed = {t.id for ts in self.tracks for t in ts if t.confirmed}
        started = max((t.id for ts in self.tracks for t in ts), default=-1) + 1
        spec = getattr(self.scenario, "tracker", None)
        return {
            "scenario": self.scenario.name,
            "strategy": self.strategy,
            "strategy_options": dict(self.options),
            "seed": self.seed,
            "version": __version__,
            "settings": _settings(self.scenario) if spec is not None else {},
            **_state_keys(state, truth_state, axes),
            "frames": len(self.frames),
            "truth": self.has_truth,
            "truth_objects": int(len(last.truth_ids)) if last is not None and scored else None,
            "confirmed_tracks": len(confirmed_last),
            "tracks_confirmed": len(ever_confirmed),
            "tentative_tracks_started": int(started),
            "id_switches": switches,
            "position_rmse": math.sqrt(sq_err / n_err) if scored and n_err else None,
            "matched_track_frames": n_err if scored else None,
            "mean_gospa": float(np.mean(self.gospa)) if scored and self.gospa else None,
            "gospa_c": c,
            "gospa_p": p,
            "false_tracks_per_frame": per_frame(false_n),
            "missed_targets_per_frame": per_frame(missed_n),
            "duplicate_tracks_per_frame": per_frame(duplicate_n),
            **_identities(self.scenario),
        }

    def tracks_csv(self) -> str:
        """tracks.csv as text: one row per track per frame (columns :func:`track_columns` of
        the tracker's state, ``TRACK_COLUMNS`` for ``[x, y, vx, vy]``), in frame then id
        order."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        layout = self.layout
        extras = any(has_detection_extras(tracks) for tracks in self.tracks)
        w.writerow(track_columns(layout, extras))
        for frame, tracks in zip(self.frames, self.tracks, strict=True):
            w.writerows(track_rows(frame.index, frame.time, tracks, layout, extras))
        return buf.getvalue()

    def to_frame(self) -> Any:
        """The tracks of every frame as a pandas data frame, the tidy form of tracks.csv with
        standard deviations, score evidence and IMM mode probabilities
        (:func:`tracker.runner.tables.tracks_frame`; the ``[pandas]`` extra)."""
        from tracker.runner.tables import tracks_frame

        frames = ((f.index, f.time, t) for f, t in zip(self.frames, self.tracks, strict=True))
        return tracks_frame(frames, self.layout)

    def geodetic_csv(self) -> str | None:
        """``tracks_geodetic.csv`` as text: the tracks in latitude, longitude and height
        (:mod:`tracker.runner.geodetic_tracks`), for a scenario whose truth comes from a
        geodetic trajectory file; None for any other."""
        if not self._geodetic():
            return None
        recorded = self.scenario.recorded
        assert recorded is not None and recorded.frame is not None
        return geodetic_csv(self.frames, self.tracks, self.layout, recorded.frame, recorded.epoch)

    def _geodetic(self) -> bool:
        """Whether the scenario's truth comes from a geodetic trajectory file (a local frame)."""
        recorded = getattr(self.scenario, "recorded", None)
        return recorded is not None and recorded.frame is not None

    def write(self, out_dir: str | Path) -> None:
        """Write ``tracks.csv`` and ``summary.json`` into ``out_dir`` (created), atomically,
        and ``tracks_geodetic.csv`` for a scenario whose truth comes from a geodetic
        trajectory file.

        Every file is written to a temporary file and renamed only when all are complete
        (``tracker.io.atomic_open_all``): an error or an interruption while writing leaves
        every previous file as it was.
        """
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        texts = [self.tracks_csv()]
        geodetic = self.geodetic_csv()
        if geodetic is not None:
            texts.append(geodetic)
        texts.append(json.dumps(self.summary(), indent=2) + "\n")
        with atomic_open_all(*(out / name for name in self.file_names())) as files:
            for f, text in zip(files, texts, strict=True):
                f.write(text)

    def file_names(self) -> list[str]:
        """The files :meth:`write` writes, in order."""
        geodetic = ["tracks_geodetic.csv"] if self._geodetic() else []
        return ["tracks.csv", *geodetic, "summary.json"]


def _identities(scenario: Scenario) -> dict[str, Any]:
    """``truth_identities``: each truth id's identity in the trajectory file (the ICAO address,
    the MMSI) for a scenario whose truth comes from one; nothing for any other."""
    recorded = getattr(scenario, "recorded", None)
    if recorded is None:
        return {}
    return {"truth_identities": {str(k): v for k, v in sorted(recorded.labels.items())}}


#: Columns of ``tracks.csv`` of the paper's state ``[x, y, vx, vy]``: one row per live track per
#: frame (:func:`track_columns` of :data:`~tracker.filters.state.CV_2D`).
TRACK_COLUMNS = (
    "frame",
    "time",
    "track_id",
    "status",
    "x",
    "y",
    "vx",
    "vy",
    "var_x",
    "cov_xy",
    "var_y",
    "hits",
    "misses",
    "detection",
)


#: The columns of ``tracks.csv`` that follow :func:`track_columns` when detections carry a
#: score or attributes: those of the detection each track last took (the attributes as JSON).
EXTRA_COLUMNS = ("detection_score", "attributes")


def track_columns(layout: StateLayout = CV_2D, extras: bool = False) -> tuple[str, ...]:
    """The columns of ``tracks.csv`` for tracks of the state ``layout``: ``frame``, ``time``,
    ``track_id``, ``status``, one column per state entry (its name), the position covariance
    by its upper triangle (``var_x``, ``cov_xy``, ``cov_xz``, ``var_y``, ``cov_yz``, ``var_z``
    for the axes the state has), ``hits``, ``misses``, ``detection``, and with ``extras``
    :data:`EXTRA_COLUMNS`. For ``[x, y, vx, vy]`` these are :data:`TRACK_COLUMNS`."""
    return _columns(layout) + (EXTRA_COLUMNS if extras else ())


def has_detection_extras(tracks: Sequence[Track]) -> bool:
    """Whether a track of ``tracks`` took a detection with a score or attributes."""
    return any(t.attributes is not None or t.detection_score == t.detection_score for t in tracks)


def _extra_cells(t: Track) -> list[str]:
    """A track's :data:`EXTRA_COLUMNS` cells: the score ('' for none), the attributes as
    JSON ('' for none; a value JSON cannot hold is written as its str)."""
    score = "" if t.detection_score != t.detection_score else repr(float(t.detection_score))
    if t.attributes is None:
        return [score, ""]
    return [score, json.dumps(dict(t.attributes), default=str, sort_keys=True)]


@cache
def _columns(layout: StateLayout) -> tuple[str, ...]:
    cov = covariance_columns(layout)
    return (
        "frame",
        "time",
        "track_id",
        "status",
        *layout.names,
        *cov,
        "hits",
        "misses",
        "detection",
    )


def track_rows(
    frame: int,
    time: float,
    tracks: Sequence[Track],
    layout: StateLayout | None = None,
    extras: bool = False,
) -> list[list[Any]]:
    """The ``tracks.csv`` rows (:func:`track_columns` of ``layout``, default the tracks' own:
    :data:`TRACK_COLUMNS` for ``[x, y, vx, vy]``; with ``extras``, :data:`EXTRA_COLUMNS`) of
    the tracks after one frame.

    Floats in repr precision. Written a frame at a time, the rows can be streamed to a file
    (``tracker.io.atomic_open`` and ``csv.writer``) without keeping the tracks in memory.
    """
    if layout is None:
        layout = tracks_layout(tracks) or CV_2D
    cov = covariance_index(layout)
    rows = []
    for t in tracks:
        s, P = t.state, t.covariance
        if len(s) != layout.dim:
            raise InputError(
                f"track {t.id} has {len(s)} state entries, the state {layout} {layout.dim}",
                "tracks.csv",
            )
        rows.append(
            [
                frame,
                repr(float(time)),
                t.id,
                str(t.status),
                *(repr(float(v)) for v in s),
                *(repr(float(P[i, j])) for i, j in cov),
                t.hits,
                t.misses,
                t.detection,
                *(_extra_cells(t) if extras else ()),
            ]
        )
    return rows


def tracks_layout(tracks: Sequence[Track]) -> StateLayout | None:
    """The state layout of a sequence of tracks (a TrackList's, else its first track's)."""
    if isinstance(tracks, TrackList):
        return tracks.layout
    for t in tracks:
        return getattr(t, "layout", CV_2D)
    return None


def metric_axes(truth: StateLayout, state: StateLayout) -> tuple[str, ...]:
    """The axes on which the metrics compare the truth (state ``truth``) with the tracks
    (state ``state``): those both have, in the order x, y, z (x-y in 2-D, x-y-z in 3-D; x-y for
    a 2-D tracker of a 3-D truth). InputError when they share none."""
    axes = tuple(a for a in AXES if a in truth.axes and a in state.axes)
    if not axes:
        raise InputError(
            f"the tracker's state {state} and the truth's {truth} have no position axis in "
            "common to compare",
            "metrics",
        )
    return axes


@cache
def _position_index(layout: StateLayout, axes: tuple[str, ...]) -> list[int]:
    return [layout.index(a, "tracks") for a in axes]


def positions(tracks: Sequence[Track], axes: tuple[str, ...]) -> NDArray[np.float64]:
    """(m, s): the positions of ``tracks`` along ``axes`` (each by its own state layout)."""
    out = np.zeros((len(tracks), len(axes)))
    for k, t in enumerate(tracks):
        out[k] = t.state[_position_index(getattr(t, "layout", CV_2D), axes)]
    return out


def _state_keys(
    state: StateLayout, truth_state: StateLayout, axes: tuple[str, ...]
) -> dict[str, Any]:
    """summary.json's record of the states: the tracker's state (``state``, its entry names),
    the truth's (``truth_state``), the dimension of the truth's positions (``position_dim``)
    and the axes the metrics compare (``metric_axes``). A run of the 2-D ``[x, y, vx, vy]`` on
    a 2-D truth of the same state has none of these keys (its summary.json is as it always
    was): a summary without them is of that state."""
    if state == CV_2D and truth_state == CV_2D:
        return {}
    return {
        "state": list(state.names),
        "truth_state": list(truth_state.names),
        "position_dim": len(truth_state.axes),
        "metric_axes": list(axes),
    }


def _settings(scenario: Scenario) -> dict[str, Any]:
    """The tracker's settings of a run, per sensor where they differ (summary.json)."""
    spec = scenario.tracker
    per_sensor = {s.name: scenario.association_params(s.name) for s in scenario.sensors}
    return {
        "gate": spec.gate,
        "birth_gate": spec.birth_gate,
        "reacquire": spec.reacquire,
        "start_tracks": spec.start_tracks,
        "p_d": {k: v.p_d for k, v in per_sensor.items()},
        "beta_fd": {k: v.beta_fd for k, v in per_sensor.items()},
        "beta_nt": {k: v.beta_nt for k, v in per_sensor.items()},
        "motion": repr(spec.motion),
        "filter": spec.filter,
        "lifecycle": repr(spec.lifecycle),
        "initiation": repr(spec.initiation),
        "score_model": _repr_or_none(spec.score_model),
        "birth_model": _repr_or_none(spec.birth_model),
    }


def _repr_or_none(component: object | None) -> str | None:
    """A component's repr for summary.json, null where there is none."""
    return None if component is None else repr(component)
