"""Scores of a tracker's assignments against the identities of its reports, when the reports
themselves carry a hidden identity (ADS-B's ICAO address, AIS's MMSI) and there is no separate
ground truth.

The input is, for every report (detection), its identity and the id of the track it was
assigned to, -1 for none (e.g. :attr:`tracker.core.decision.ScanDecision.det_track_id` of
every scan, concatenated), and optionally its time (the order of an identity's reports; the
order given where absent). With n_ti the number of reports of identity i in track t:

* **purity** of track t: max_i n_ti / sum_i n_ti, the share of its reports from its majority
  identity;
* **completeness** of identity i: max_t n_ti / N_i, the share of all N_i of its reports (those
  in no track included) that are in its majority track;
* **overall purity** sum_t max_i n_ti / sum_ti n_ti and **overall completeness**
  sum_i max_t n_ti / sum_i N_i: the per-track and per-identity shares weighted by reports;
* **ID switches** of identity i: the number of its consecutive assigned reports (reports in no
  track skipped, as CLEAR MOT does across a gap) that are in different tracks;
* **fragmentations** of identity i: the number of times its coverage resumes after a report in
  no track, i.e. the runs of consecutive assigned reports minus one (motmetrics'
  ``num_fragmentations``, over reports instead of frames).

A tie for the majority goes to the smallest identity (in ``np.unique`` order) or track id.
Everything is computed with ``np.unique``, ``np.lexsort`` and ``np.bincount``: no Python loop
over reports, tracks or identities.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tracker.errors import InputError

__all__ = ["IdentityScores", "identity_scores"]


@dataclass(frozen=True)
class IdentityScores:
    """The scores of :func:`identity_scores`.

    Per track (sorted ids): ``track_ids`` (T,), ``track_reports`` (T,) its reports,
    ``track_majority`` (T,) the index into ``identities`` of its majority identity,
    ``purity`` (T,). Per identity (sorted, as ``np.unique``): ``identities`` (G,),
    ``identity_reports`` (G,) all its reports, ``unassigned`` (G,) those in no track,
    ``majority_track`` (G,) the id of its majority track (-1 if it is in none),
    ``completeness`` (G,), ``id_switches`` (G,), ``fragmentations`` (G,).
    """

    track_ids: NDArray[np.int64]
    track_reports: NDArray[np.int64]
    track_majority: NDArray[np.int64]
    purity: NDArray[np.float64]
    identities: NDArray[np.generic]
    identity_reports: NDArray[np.int64]
    unassigned: NDArray[np.int64]
    majority_track: NDArray[np.int64]
    completeness: NDArray[np.float64]
    id_switches: NDArray[np.int64]
    fragmentations: NDArray[np.int64]

    @property
    def overall_purity(self) -> float:
        """sum_t max_i n_ti / (reports in a track); nan if no report is in a track."""
        total = int(self.track_reports.sum())
        return float((self.purity * self.track_reports).sum()) / total if total else float("nan")

    @property
    def overall_completeness(self) -> float:
        """sum_i max_t n_ti / (all reports); nan without reports."""
        total = int(self.identity_reports.sum())
        done = (self.completeness * self.identity_reports).sum()
        return float(done) / total if total else float("nan")

    @property
    def total_id_switches(self) -> int:
        return int(self.id_switches.sum())

    @property
    def total_fragmentations(self) -> int:
        return int(self.fragmentations.sum())


def identity_scores(
    identity: ArrayLike, track_id: ArrayLike, time: ArrayLike | None = None
) -> IdentityScores:
    """Purity, completeness, ID switches and fragmentations (module docstring) of reports
    with identities ``identity`` (N,) (any labels numpy can sort) assigned to tracks
    ``track_id`` (N,) (int, -1: none), in the order of ``time`` (N,) if given (stable: reports
    at one time keep their order), else in the order given."""
    ident = np.asarray(identity).reshape(-1)
    track = np.asarray(track_id)
    if track.dtype.kind not in "iu" and track.size:
        raise InputError(f"track ids must be integers, got dtype {track.dtype}", "track_id")
    track = track.astype(np.int64).reshape(-1)
    n = ident.shape[0]
    if track.shape[0] != n:
        raise InputError(f"{track.shape[0]} track ids for {n} identities", "track_id")
    if (track < -1).any():
        raise InputError(f"track id {int(track.min())} < -1 (-1 is no track)", "track_id")
    if time is not None:
        t = np.asarray(time, dtype=float).reshape(-1)
        if t.shape[0] != n:
            raise InputError(f"{t.shape[0]} times for {n} identities", "time")
        if not np.isfinite(t).all():
            raise InputError("times must be finite", "time")
        order = np.argsort(t, kind="stable")
        ident, track = ident[order], track[order]

    identities, g = np.unique(ident, return_inverse=True)
    g = g.reshape(-1).astype(np.int64)
    n_g = identities.shape[0]
    identity_reports = np.bincount(g, minlength=n_g).astype(np.int64)
    assigned = track >= 0
    unassigned = np.bincount(g[~assigned], minlength=n_g).astype(np.int64)

    # counts n_ti of every (track, identity) pair present
    track_ids, t_code = np.unique(track[assigned], return_inverse=True)
    t_code = t_code.reshape(-1).astype(np.int64)
    n_t = track_ids.shape[0]
    pair, count = np.unique(t_code * n_g + g[assigned], return_counts=True)
    pair_t, pair_g = pair // n_g, pair % n_g
    track_reports = np.bincount(pair_t, weights=count, minlength=n_t).astype(np.int64)

    # each track's majority identity: pairs by track, count descending, identity ascending
    by_t = np.lexsort((pair_g, -count, pair_t))
    first_t = by_t[np.r_[True, np.diff(pair_t[by_t]) != 0]] if pair.size else by_t
    track_majority = pair_g[first_t].astype(np.int64)
    purity = count[first_t] / np.maximum(track_reports, 1)

    # each identity's majority track: pairs by identity, count descending, track ascending
    majority_track = np.full(n_g, -1, dtype=np.int64)
    majority_count = np.zeros(n_g, dtype=np.int64)
    by_g = np.lexsort((pair_t, -count, pair_g))
    first_g = by_g[np.r_[True, np.diff(pair_g[by_g]) != 0]] if pair.size else by_g
    majority_track[pair_g[first_g]] = track_ids[pair_t[first_g]]
    majority_count[pair_g[first_g]] = count[first_g]
    completeness = majority_count / np.maximum(identity_reports, 1)

    # an identity's reports in time order (stable: the order above)
    seq = np.argsort(g, kind="stable")
    sg, st = g[seq], track[seq]
    # ID switches: consecutive assigned reports of one identity in different tracks
    a = st >= 0
    ag, at = sg[a], st[a]
    switch = (ag[1:] == ag[:-1]) & (at[1:] != at[:-1])
    id_switches = np.bincount(ag[1:][switch], minlength=n_g).astype(np.int64)
    # fragmentations: runs of assigned reports minus one, per identity
    new_identity = np.r_[True, sg[1:] != sg[:-1]]
    run_start = a & (new_identity | np.r_[True, ~a[:-1]])
    runs = np.bincount(sg[run_start], minlength=n_g)
    fragmentations = np.maximum(runs - 1, 0).astype(np.int64)

    return IdentityScores(
        track_ids=track_ids.astype(np.int64),
        track_reports=track_reports,
        track_majority=track_majority,
        purity=purity.astype(np.float64),
        identities=identities,
        identity_reports=identity_reports,
        unassigned=unassigned,
        majority_track=majority_track,
        completeness=completeness.astype(np.float64),
        id_switches=id_switches,
        fragmentations=fragmentations,
    )
