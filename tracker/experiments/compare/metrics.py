"""The comparison's metrics of one (strategy, run): one row per frame and one value per run.

Frame columns (:data:`FRAME_COLUMNS`), on the confirmed tracks against the truth positions (on
the axes both states have, x-y in 2-D and x-y-z in 3-D: ``FrameRecord.axes``), with the
scenario's GOSPA cut-off ``c`` and order ``p`` (OSPA uses the same ``c`` and ``p``):

=========================  =================================================================
gospa                      GOSPA (alpha = 2) [m]
gospa_localisation         its localisation part (p-th power cost, m^p)
gospa_missed, gospa_false  its missed-target and false-track parts (m^p)
ospa                       OSPA [m]
correct_association_rate   see :mod:`tracker.metrics.association` (nan: no eligible detection)
correct_associations       its numerator; ``eligible_associations`` its denominator
own_track_rate             the share of target detections that updated the track started from
                           the target's truth (``tracker.initial_tracks``; nan without):
                           :func:`tracker.metrics.own_track_counts`, the paper's correct
                           assignment rate; ``own_track_hits`` / ``own_track_eligible``
confirmed_tracks           confirmed tracks after the frame
truth_objects              targets alive at the frame
false_tracks               confirmed tracks the GOSPA assignment leaves unassigned
missed_targets             targets the GOSPA assignment leaves unassigned
duplicate_tracks           of the false tracks, those within c (< c) of a target the GOSPA
                           assignment gave to another track (:mod:`tracker.metrics.duplicates`)
id_switches                see :mod:`tracker.metrics.identity`; so are ``fragmentations``,
                           ``targets_born``, ``targets_confirmed``, ``time_to_confirm_sum``
=========================  =================================================================

Run values (:data:`RUN_METRICS`) aggregate the frames of one run: means over frames, totals, or
ratios of totals (correct association rate, time to confirm); with ``mot`` also MOTA, MOTP and
IDF1 (motmetrics). Each run value has a declared range (:data:`METRIC_RANGES`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tracker.experiments.compare.track import FrameRecord
from tracker.metrics import (
    association_counts,
    association_rate,
    clear_mot,
    duplicate_tracks,
    gospa,
    holders,
    identity_events,
    ospa,
    own_track_counts,
)
from tracker.simulation.recorded import truth_positions
from tracker.simulation.scenario import Scenario
from tracker.simulation.simulate import Frame

KEY_COLUMNS = ("strategy", "run", "frame", "time")

FRAME_COLUMNS = (
    "gospa",
    "gospa_localisation",
    "gospa_missed",
    "gospa_false",
    "ospa",
    "correct_association_rate",
    "correct_associations",
    "eligible_associations",
    "own_track_rate",
    "own_track_hits",
    "own_track_eligible",
    "confirmed_tracks",
    "truth_objects",
    "false_tracks",
    "missed_targets",
    "duplicate_tracks",
    "id_switches",
    "fragmentations",
    "targets_born",
    "targets_confirmed",
    "time_to_confirm_sum",
)

#: Run values: name -> (how it aggregates the frames, description).
RUN_METRICS: dict[str, tuple[str, str]] = {
    "gospa": ("mean", "GOSPA [m], mean over frames"),
    "gospa_localisation": ("mean", "GOSPA localisation part [m^p], mean over frames"),
    "gospa_missed": ("mean", "GOSPA missed part [m^p], mean over frames"),
    "gospa_false": ("mean", "GOSPA false part [m^p], mean over frames"),
    "ospa": ("mean", "OSPA [m], mean over frames"),
    "correct_association_rate": ("ratio", "correct association rate over the run"),
    "own_track_rate": ("ratio", "own-track rate over the run (tracks started from the truth)"),
    "confirmed_tracks": ("mean", "confirmed tracks, mean over frames"),
    "false_tracks": ("mean", "false confirmed tracks, mean over frames"),
    "missed_targets": ("mean", "missed targets, mean over frames"),
    "duplicate_tracks": ("mean", "duplicate confirmed tracks, mean over frames"),
    "id_switches": ("sum", "ID switches per run"),
    "fragmentations": ("sum", "track fragmentations per run"),
    "time_to_confirm": ("ratio", "time to confirm [s], mean over acquired targets"),
    "targets_never_confirmed": ("sum", "targets never held by a confirmed track"),
}

#: Run values computed by motmetrics when asked for.
MOT_METRICS: dict[str, tuple[str, str]] = {
    "mota": ("mot", "MOTA (motmetrics)"),
    "motp": ("mot", "MOTP [m], mean matched distance (motmetrics)"),
    "idf1": ("mot", "IDF1 (motmetrics)"),
}

INF = float("inf")
#: The range ``(lo, hi)`` of every run value (and of the frame column of the same name): the
#: summaries' intervals stay inside it (:mod:`~tracker.experiments.compare.stats`). Distances
#: and GOSPA parts are >= 0 (OSPA is also <= c, which the data respect); counts and means of
#: counts are >= 0; rates are in [0, 1]; MOTA = 1 - (misses + false + switches) / objects is
#: <= 1 and unbounded below.
METRIC_RANGES: dict[str, tuple[float, float]] = {
    "gospa": (0.0, INF),
    "gospa_localisation": (0.0, INF),
    "gospa_missed": (0.0, INF),
    "gospa_false": (0.0, INF),
    "ospa": (0.0, INF),
    "correct_association_rate": (0.0, 1.0),
    "own_track_rate": (0.0, 1.0),
    "confirmed_tracks": (0.0, INF),
    "false_tracks": (0.0, INF),
    "missed_targets": (0.0, INF),
    "duplicate_tracks": (0.0, INF),
    "id_switches": (0.0, INF),
    "fragmentations": (0.0, INF),
    "time_to_confirm": (0.0, INF),
    "targets_never_confirmed": (0.0, INF),
    "mota": (-INF, 1.0),
    "motp": (0.0, INF),
    "idf1": (0.0, 1.0),
}


def frame_columns(
    scenario: Scenario, frames: list[Frame], records: list[FrameRecord]
) -> dict[str, list[Any]]:
    """The frame columns (:data:`FRAME_COLUMNS`, ``frame``, ``time``), one entry per frame."""
    c, p = scenario.gospa_c, scenario.gospa_p
    cols: dict[str, list[Any]] = {k: [] for k in ("frame", "time", *FRAME_COLUMNS)}
    holder_ids = []
    own_tracks, own_targets = np.zeros(0, np.int64), np.zeros(0, np.int64)
    for frame, rec in zip(frames, records, strict=True):
        own_tracks = np.concatenate([own_tracks, rec.initial_tracks])
        own_targets = np.concatenate([own_targets, rec.initial_targets])
        truth = truth_positions(frame, rec.axes)
        est = rec.track_positions
        g = gospa(truth, est, c, p)
        hold = holders(truth, est, c, p)
        hid = np.full(hold.shape, -1, np.int64)
        hid[hold >= 0] = rec.track_ids[hold[hold >= 0]]
        holder_ids.append(hid)
        counts = association_counts(
            frame.truth_ids, hid, rec.detection_origins, rec.update_origins, rec.update_tracks
        )
        n_held = int(np.count_nonzero(hold >= 0))
        cols["frame"].append(frame.index)
        cols["time"].append(float(frame.time))
        cols["gospa"].append(g.total)
        cols["gospa_localisation"].append(g.localisation)
        cols["gospa_missed"].append(g.missed)
        cols["gospa_false"].append(g.false)
        cols["ospa"].append(ospa(truth, est, c, p))
        cols["correct_association_rate"].append(counts.rate)
        cols["correct_associations"].append(counts.correct)
        cols["eligible_associations"].append(counts.eligible)
        own = own_track_counts(
            own_tracks,
            own_targets,
            rec.live_tracks,
            rec.detection_origins,
            rec.update_origins,
            rec.update_tracks,
        )
        cols["own_track_rate"].append(own.rate)
        cols["own_track_hits"].append(own.correct)
        cols["own_track_eligible"].append(own.eligible)
        cols["confirmed_tracks"].append(len(rec.track_ids))
        cols["truth_objects"].append(len(frame.truth_ids))
        cols["false_tracks"].append(len(rec.track_ids) - n_held)
        cols["missed_targets"].append(len(frame.truth_ids) - n_held)
        cols["duplicate_tracks"].append(duplicate_tracks(truth, est, c, p))
    ev = identity_events(cols["time"], [f.truth_ids for f in frames], holder_ids)
    cols["id_switches"] = ev.id_switches.tolist()
    cols["fragmentations"] = ev.fragmentations.tolist()
    cols["targets_born"] = ev.targets_born.tolist()
    cols["targets_confirmed"] = ev.targets_confirmed.tolist()
    cols["time_to_confirm_sum"] = ev.time_to_confirm_sum.tolist()
    return cols


def run_values(cols: dict[str, list[Any]]) -> dict[str, float]:
    """The run values of :data:`RUN_METRICS` from one run's frame columns."""

    def mean(key: str) -> float:
        return float(np.mean(cols[key])) if cols[key] else float("nan")

    out: dict[str, float] = {}
    for key, (how, _) in RUN_METRICS.items():
        if how == "mean":
            out[key] = mean(key)
        elif how == "sum":
            out[key] = float(np.sum(cols[key])) if key in cols else float("nan")
    out["correct_association_rate"] = association_rate(
        cols["correct_associations"], cols["eligible_associations"]
    )
    out["own_track_rate"] = association_rate(cols["own_track_hits"], cols["own_track_eligible"])
    confirmed = int(np.sum(cols["targets_confirmed"]))
    out["time_to_confirm"] = (
        float(np.sum(cols["time_to_confirm_sum"])) / confirmed if confirmed else float("nan")
    )
    out["targets_never_confirmed"] = float(
        np.sum(cols["targets_born"]) - np.sum(cols["targets_confirmed"])
    )
    return out


def mot_values(
    scenario: Scenario, frames: list[Frame], records: list[FrameRecord]
) -> dict[str, float]:
    """MOTA, MOTP, IDF1 of one run (motmetrics), matching within the GOSPA cut-off ``c``."""
    r = clear_mot(
        [f.truth_ids for f in frames],
        [truth_positions(f, rec.axes) for f, rec in zip(frames, records, strict=True)],
        [rec.track_ids for rec in records],
        [rec.track_positions for rec in records],
        threshold=scenario.gospa_c,
    )
    return {"mota": r.mota, "motp": r.motp, "idf1": r.idf1}
