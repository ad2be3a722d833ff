"""The steps of one scan that every strategy shares (docs/architecture.md, "One scan"):
validate and predict (1-2), re-acquire detections for missed tracks (4a'), start tracks from
detections (4c), update rows of tracks with their detections (5).
:class:`tracker.core.Tracker` calls them in that order.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Sequence
from numbers import Real

import numpy as np
from numpy.typing import NDArray

from tracker.association.pairs import ScanPairs
from tracker.association.params import AssociationParams
from tracker.association.plan import ScanPlan, SoftUpdate
from tracker.association.strategy import AssociationStrategy
from tracker.core.imm_steps import imm_of, predict_imm, start_modes
from tracker.core.protocols import Initiation
from tracker.errors import DetectionError, InputError
from tracker.filters.gaussian import Filter
from tracker.filters.imm import ImmModels, combine
from tracker.filters.motion import MotionModel
from tracker.filters.pda import mixture_moments
from tracker.pose import Pose
from tracker.scan import ArrayScan, Scan, make_scan, to_world
from tracker.trackset import TrackSet
from tracker.types import Detection


def check_scan_time(previous: float | None, time: float) -> None:
    """Scan times must be real numbers (not a string, None or a bool), finite, and must not
    decrease (dt = 0 is allowed)."""
    if type(time) is not float and (isinstance(time, bool) or not isinstance(time, Real)):
        raise DetectionError(
            f"scan time must be a number (seconds), got {type(time).__name__} {time!r}", "scan"
        )
    if not math.isfinite(time):
        raise DetectionError(f"scan time must be finite, got {time}", "scan")
    if previous is not None and time < previous:
        raise DetectionError(
            f"scan time {time} is before the previous scan time {previous}", "scan"
        )


def predict_tracks(
    tracks: TrackSet, motion: MotionModel | ImmModels, dt: float, filter: Filter
) -> None:
    """Predict every track by ``dt`` in place (docs/architecture.md, "One scan", step 2); the
    IMM prediction of every model for an :class:`~tracker.filters.imm.ImmModels`
    (:func:`tracker.core.imm_steps.predict_imm`)."""
    if not len(tracks):
        return
    if isinstance(motion, ImmModels):
        predict_imm(tracks, motion, dt, filter)
        return
    tracks.x, tracks.P = filter.predict(motion, tracks.x, tracks.P, dt)


def prepare_scan(
    tracks: TrackSet,
    previous_time: float | None,
    time: float,
    detections: Sequence[Detection] | ArrayScan | Sequence[ArrayScan],
    motion: MotionModel | ImmModels,
    filter: Filter,
    pose: Pose | None = None,
) -> tuple[Scan, TrackSet]:
    """Validate a scan (its measurement models bound to the motion model's state) and predict
    a copy of ``tracks`` to its time (docs/architecture.md, "One scan", steps 1-2). ``tracks``
    itself is left as it is, so a scan that raises later (a bad detection, no possible
    hypothesis, a failing track logic) changes nothing. With a sensor ``pose`` the detections
    are moved from the sensor's frame into the world frame first (:func:`tracker.scan.to_world`).
    """
    if pose is not None and not isinstance(pose, Pose):
        raise InputError(f"must be a tracker.pose.Pose, got {type(pose).__name__}", "pose")
    check_scan_time(previous_time, time)
    state = motion.common if isinstance(motion, ImmModels) else motion.state
    scan = make_scan(time, detections, state)
    if pose is not None:
        scan = to_world(scan, pose)
    predicted = tracks.copy(arrays=False)  # the prediction assigns new x and P
    if previous_time is not None:
        predict_tracks(predicted, motion, time - previous_time, filter)
        check_finite(predicted, "prediction")
    return scan, predicted


def check_finite(tracks: TrackSet, what: str) -> None:
    """InputError naming the first track whose state or covariance is not finite: none is ever
    kept or returned (an overflow of a huge motion noise or dt, or of R)."""
    if np.isfinite(tracks.x).all() and np.isfinite(tracks.P).all():
        return
    bad = ~(np.isfinite(tracks.x).all(axis=1) & np.isfinite(tracks.P).all(axis=(1, 2)))
    if bad.any():
        raise InputError(
            f"the {what} of track {int(tracks.id[np.argmax(bad)])} is not finite (its covariance"
            " overflowed: check the magnitudes of the motion model, dt and R)",
            "scan",
        )


def reacquire_missed(
    strategy: AssociationStrategy,
    plan: ScanPlan,
    pairs: ScanPairs,
    params: AssociationParams,
    birth_gate: float,
) -> ScanPlan:
    """Step 4a': the confirmed tracks that a single-hypothesis ``plan`` leaves without a
    detection take the free detections inside their birth gate, by the strategy's best
    assignment of those tracks and detections alone (its costs, with ``birth_gate`` as the
    gate). ``pairs`` are the scan's pairs, formed at the wider of the two gates.

    Without it a detection between a missed track's assignment gate and its birth gate is used
    by nobody: it updates no track and, being inside the birth gate, starts none. That is the
    target's own detection when the track's prediction is off (a velocity estimated from a few
    noisy detections): the track coasts, its covariance grows, the target is started again and
    the coasting track takes a neighbour's detections (docs/lifecycle.md, "Re-acquisition").
    The assignment of the other tracks is kept: only detections that no confirmed track took
    and only tracks that took none are involved, so the plan stays a valid assignment (at most
    one detection per track and one track per detection)."""
    missed = (plan.det < 0).nonzero()[0]
    free = plan.free()
    if birth_gate <= params.gate_probability or not missed.size or not free.size:
        return plan
    # pairs is formed at the wider gate, here the birth gate: no narrowing needed
    near = pairs.select(plan.src[missed], free)
    if not near.size:
        return plan
    wide = dataclasses.replace(params, gate_probability=birth_gate)
    best = strategy.assign(near, wide, k=1)[0]
    taken = (best.det_track >= 0).nonzero()[0]
    if not taken.size:
        return plan
    rows = missed[best.det_track[taken]]
    det, label = plan.det.copy(), plan.det_label.copy()
    det[rows] = free[taken]
    label[free[taken]] = rows
    return dataclasses.replace(plan, det=det, det_label=label)


def initiate_tracks(
    initiation: Initiation,
    scan: Scan,
    det_index: NDArray[np.intp],
    first_id: int,
    models: ImmModels | None = None,
) -> TrackSet:
    """Tentative tracks from the detections ``det_index`` that the initiation starts, with ids
    ``first_id, first_id + 1, ...`` in detection order; IMM tracks (``models``) start every
    model from the initiation's estimate (:func:`tracker.core.imm_steps.start_modes`)."""
    det_index = np.asarray(det_index, dtype=np.intp)
    x0, P0, started = initiation.initiate(scan, det_index)
    started = np.asarray(started, dtype=bool)
    det = det_index
    if not started.all():  # (every detection started: nothing to select)
        det, x0, P0 = det_index[started], x0[started], P0[started]
    if not det.size and models is None:  # no births (most scans): no arrays to make
        return _no_tracks(x0.shape[1]).copy(arrays=False)
    ids = np.arange(first_id, first_id + det.size, dtype=np.int64)
    modes = None if models is None else start_modes(models, x0, P0)
    born = TrackSet.new(ids, x0, P0, scan.time, det, modes=modes)
    if models is not None and models.r > 1:  # x and P: the combination of the models
        born.x, born.P = combine(imm_of(born))
    take_detection_extras(born, scan)
    return born


@functools.lru_cache(maxsize=16)
def _no_tracks(dim: int) -> TrackSet:
    """A set of no single-model tracks of ``dim`` entries, made once per ``dim`` (its arrays
    have no rows: nothing can be written into them; callers get a shallow copy)."""
    return TrackSet.empty(dim)


def take_detection_extras(tracks: TrackSet, scan: Scan) -> None:
    """Every track with a detection of ``scan`` (``tracks.detection >= 0``) takes its
    attributes and score; new arrays are assigned (a shallow copy keeps the old ones), none
    when no track has a detection (nothing changes)."""
    if scan.score is None and scan.attributes is None:
        return
    hit = (tracks.detection >= 0).nonzero()[0]
    if not hit.size:
        return
    det = tracks.detection[hit]
    if scan.score is not None:
        score = tracks.detection_score.copy()
        score[hit] = scan.score[det]
        tracks.detection_score = score
    if scan.attributes is not None:
        given = np.empty(scan.size, object)
        given[:] = scan.attributes  # one object per detection (a mapping is not a sequence)
        attributes = tracks.attributes.copy()
        attributes[hit] = given[det]
        tracks.attributes = attributes


def update_pairs(
    filter: Filter,
    x: NDArray[np.float64],
    P: NDArray[np.float64],
    scan: Scan,
    track: NDArray[np.intp],
    det: NDArray[np.intp],
    chol: NDArray[np.float64],
    white: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The update of row ``track[k]`` of ``x, P`` (predicted) with detection ``det[k]`` for
    every k, from the gate's factor of S (``chol[k]``) and whitened innovation (``white[k]``)
    of that pair (:meth:`Filter.update <tracker.filters.gaussian.Filter.update>`; S is not
    formed again), one call per measurement model of the scan: ``(x_k (K, d), P_k (K, d, d))``.
    A track may appear in several pairs (jpda's alternatives)."""
    groups = scan.groups
    if len(groups) == 1:  # one model: every pair at once (its group's index is 0 .. size - 1)
        g = groups[0]
        n = g.model.dim
        # (rows gathered by take: the same arrays, faster than indexing for a few rows)
        return filter.update(
            g.model,
            x.take(track, axis=0),
            P.take(track, axis=0),
            g.z.take(det, axis=0),
            g.R.take(det, axis=0),
            chol[:, :n, :n],
            white[:, :n],
        )
    pos = np.empty(scan.size, np.intp)  # of each detection in its group
    for g in groups:
        pos[g.index] = np.arange(g.index.size)
    x_new = np.empty((track.size, x.shape[1]))
    P_new = np.empty((track.size, *P.shape[1:]))
    group = np.empty(scan.size, np.intp)
    for gi, g in enumerate(groups):
        group[g.index] = gi
    for gi, g in enumerate(groups):
        sel = (group[det] == gi).nonzero()[0]
        if sel.size == 0:
            continue
        t, n, j = track[sel], g.model.dim, pos[det[sel]]
        x_new[sel], P_new[sel] = filter.update(
            g.model, x[t], P[t], g.z[j], g.R[j], chol[sel, :n, :n], white[sel, :n]
        )
    return x_new, P_new


def update_rows(
    filter: Filter,
    predicted: TrackSet,
    scan: Scan,
    pairs: ScanPairs,
    rows: NDArray[np.intp],
    det: NDArray[np.intp],
    soft: SoftUpdate | None,
    tracks: TrackSet,
) -> NDArray[np.float64]:
    """Step 5 of the scan: every row ``a`` of ``tracks`` (the predicted row ``rows[a]``) is
    updated with its detection ``det[a]`` (-1: none, it keeps its prediction), except the
    first ``soft.miss.size`` rows under a soft plan (jpda: the confirmed tracks' rows), which
    take the moments of the mixture of their alternatives
    (:func:`tracker.filters.pda.mixture_moments`). Every (row, detection) pair involved goes
    through one :func:`update_pairs` call. Writes ``tracks.x``,
    ``tracks.P`` in place; returns ln N(z; h(x^-), S) of each row's detection at the
    prediction (the paper's p(z | theta, Z^{k-1})), nan for a row without one."""
    assert pairs.chol is not None and pairs.white is not None
    hit, k, loglik = pairs.assigned(rows, det)
    n_soft = 0 if soft is None else soft.miss.size
    if n_soft:  # the soft rows take their mixture below, not a hard update
        hard = hit >= n_soft
        hit, k = hit[hard], k[hard]
    alt = None if soft is None else soft.pairs
    src = rows[:n_soft]  # the soft rows' predicted rows
    if alt is not None and alt.size:
        assert alt.chol is not None and alt.white is not None
        track = np.concatenate([src[alt.track], rows[hit]])
        dets = np.concatenate([alt.det, det[hit]])
        chol = np.concatenate([alt.chol, pairs.chol[k]])
        white = np.concatenate([alt.white, pairs.white[k]])
    else:
        track, dets = rows[hit], det[hit]
        chol, white = pairs.chol.take(k, axis=0), pairs.white.take(k, axis=0)
    if track.size:
        x_k, P_k = update_pairs(filter, predicted.x, predicted.P, scan, track, dets, chol, white)
    else:
        x_k, P_k = predicted.x[:0], predicted.P[:0]
    m = 0 if alt is None else alt.size
    if soft is not None and n_soft:
        tracks.x[:n_soft], tracks.P[:n_soft] = mixture_moments(
            predicted.x[src],
            predicted.P[src],
            soft.miss,
            soft.pairs.track,
            soft.beta,
            x_k[:m],
            P_k[:m],
        )
    tracks.x[hit], tracks.P[hit] = x_k[m:], P_k[m:]
    return loglik
