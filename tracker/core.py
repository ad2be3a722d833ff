"""The tracker, the one scan engine of every strategy: predict -> pairs & gate -> confirmed
tracks, tentative tracks, births -> update -> lifecycle (docs/architecture.md, "One scan").

``Tracker.step(time, detections)`` runs one scan and returns the live (tentative and confirmed)
tracks.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from numbers import Real
from typing import Literal, Protocol

import numpy as np
from numpy.typing import NDArray

from tracker.association.assoll import AssoLLEntries, neg2_log, no_hypothesis_error
from tracker.association.pairs import ScanPairs, scan_pairs
from tracker.association.plan import ScanPlan, SoftUpdate
from tracker.association.strategy import NEW_TRACK, AssociationParams, AssociationStrategy
from tracker.errors import DetectionError, InputError
from tracker.filters.gaussian import Filter, FilterBackend
from tracker.filters.motion import ConstantVelocity, MotionModel, check_motion_model
from tracker.filters.pda import mixture_moments
from tracker.filters.registry import make_filter
from tracker.filters.state import StateLayout
from tracker.lifecycle.history import HistoryLogic
from tracker.lifecycle.initiation import OnePointInitiation
from tracker.linalg import is_positive_definite, symmetrize
from tracker.scan import ArrayScan, Scan, make_scan
from tracker.strategies import make_strategy
from tracker.trackset import CONFIRMED, DELETED, TENTATIVE, TrackList, TrackSet
from tracker.types import Detection, Track, TrackStatus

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
    """

    def initiate(
        self, scan: Scan, det_index: NDArray[np.intp]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
        """The states, covariances and started mask of tracks from the detections ``det_index`` of
        ``scan``."""


def check_scan_time(previous: float | None, time: float) -> None:
    """Scan times must be finite and must not decrease (dt = 0 is allowed)."""
    if not math.isfinite(time):
        raise DetectionError(f"scan time must be finite, got {time}", "scan")
    if previous is not None and time < previous:
        raise DetectionError(
            f"scan time {time} is before the previous scan time {previous}", "scan"
        )


def predict_tracks(tracks: TrackSet, motion: MotionModel, dt: float, filter: Filter) -> None:
    """Predict every track by ``dt`` in place (docs/architecture.md, "One scan", step 2)."""
    if not len(tracks):
        return
    tracks.x, tracks.P = filter.predict(motion, tracks.x, tracks.P, dt)


def prepare_scan(
    tracks: TrackSet,
    previous_time: float | None,
    time: float,
    detections: Sequence[Detection] | ArrayScan,
    motion: MotionModel,
    filter: Filter,
) -> tuple[Scan, TrackSet]:
    """Validate a scan (its measurement models bound to the motion model's state) and predict
    a copy of ``tracks`` to its time (docs/architecture.md, "One scan", steps 1-2). ``tracks``
    itself is left as it is, so a scan that raises later (a bad detection, no possible
    hypothesis, a failing track logic) changes nothing."""
    check_scan_time(previous_time, time)
    scan = make_scan(time, detections, motion.state)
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


def start_tracks(
    initiation: Initiation, scan: Scan, det_index: NDArray[np.intp], first_id: int
) -> TrackSet:
    """Tentative tracks from the detections ``det_index`` that the initiation starts, with ids
    ``first_id, first_id + 1, ...`` in detection order."""
    det_index = np.asarray(det_index, dtype=np.intp)
    x0, P0, started = initiation.initiate(scan, det_index)
    started = np.asarray(started, dtype=bool)
    det = det_index[started]
    ids = np.arange(first_id, first_id + det.size, dtype=np.int64)
    return TrackSet.new(ids, x0[started], P0[started], scan.time, det)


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
    pos = np.empty(scan.size, np.intp)  # of each detection in its group
    for g in groups:
        pos[g.index] = np.arange(g.index.size)
    if len(groups) == 1:  # one model: every pair at once
        g = groups[0]
        n, j = g.model.dim, pos[det]
        return filter.update(
            g.model, x[track], P[track], g.z[j], g.R[j], chol[:, :n, :n], white[:, :n]
        )
    x_new = np.empty((track.size, x.shape[1]))
    P_new = np.empty((track.size, *P.shape[1:]))
    group = np.empty(scan.size, np.intp)
    for gi, g in enumerate(groups):
        group[g.index] = gi
    for gi, g in enumerate(groups):
        sel = np.flatnonzero(group[det] == gi)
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
    hit = np.flatnonzero(det >= 0)
    k = pairs.index(rows[hit], det[hit])
    if np.any(k < 0):
        raise InputError("a track was assigned a detection outside its gate", "strategy")
    loglik = np.full(det.size, np.nan)
    loglik[hit] = -0.5 * pairs.neg_log_likelihood2()[k]
    n_soft = 0 if soft is None else soft.miss.size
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
        track, dets, chol, white = rows[hit], det[hit], pairs.chol[k], pairs.white[k]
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


@dataclass(frozen=True)
class SingleHypothesis:
    """One hypothesis for all confirmed tracks: the strategy's best assignment of a scan.

    The best joint hypothesis of independent clusters is the union of their best ones, so one
    assignment over the whole scan is the per-cluster K = 1 case of hypothesis management
    (:mod:`tracker.mht.clusters`), solved in one call. Every confirmed track is its own cluster.
    """

    strategy: AssociationStrategy

    def plan(
        self, pairs: ScanPairs, params: AssociationParams, ids: NDArray[np.int64]
    ) -> ScanPlan | None:
        """The plan of the strategy's best assignment of the scan (every pool row kept, in
        order)."""
        best = self.strategy.assign(pairs, params, k=1)[0]
        src = np.arange(pairs.n_tracks, dtype=np.intp)
        best_mask = np.ones(pairs.n_tracks, bool)
        return ScanPlan(src, best.track_detection(pairs.n_tracks), best.det_track, [], best_mask)

    def apply(self, plan: ScanPlan, alive: NDArray[np.bool_], n_new: int) -> None:
        """Nothing to keep: the pool is the one hypothesis."""

    def best_rows(self, n_pool: int) -> NDArray[np.intp]:
        """Every pool row: the pool is the one hypothesis."""
        return np.arange(n_pool, dtype=np.intp)


class HypothesisManagement(Protocol):
    """The hypotheses of the confirmed tracks (a pool of distinct track rows) over the scans.

    ``plan(pairs, params, ids)``: the scan's :class:`~tracker.association.plan.ScanPlan` for the
    gated pairs of the pool rows (``ids`` their track ids), or None when no hypothesis is
    possible; ``apply(plan, alive, n_new)`` keeps the plan's rows that survived the lifecycle
    (``alive``) and ``n_new`` tracks confirmed in the scan; ``best_rows(n_pool)`` the pool rows
    of the best hypothesis.
    """

    def plan(
        self, pairs: ScanPairs, params: AssociationParams, ids: NDArray[np.int64]
    ) -> ScanPlan | None:
        """The scan's plan for the gated pairs of the pool rows, or None when no hypothesis is
        possible."""

    def apply(self, plan: ScanPlan, alive: NDArray[np.bool_], n_new: int) -> None:
        """Keep the plan's rows that survived the lifecycle and the ``n_new`` tracks confirmed in
        the scan."""

    def best_rows(self, n_pool: int) -> NDArray[np.intp]:
        """The pool rows of the best hypothesis, in pool order."""


def make_hypotheses(strategy: AssociationStrategy) -> HypothesisManagement:
    """The hypothesis management a strategy asks for (``make_hypotheses``; one hypothesis by
    default)."""
    make = getattr(strategy, "make_hypotheses", None)
    made = make() if callable(make) else None
    return SingleHypothesis(strategy) if made is None else made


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


def _require(obj: object, methods: tuple[str, ...], where: str, what: str) -> None:
    """InputError naming ``where`` unless ``obj`` has the callable ``methods`` of its part."""
    if not all(callable(getattr(obj, m, None)) for m in methods):
        raise InputError(f"must be {what}, got {obj!r}", where)


class Tracker:
    """Multi-object tracker, one target per track.

    Parameters
    ----------
    motion : MotionModel
        Motion model of every track (default: constant velocity, q = 1 m^2/s^3).
    strategy : str or AssociationStrategy
        Association strategy, by name (``"gnn-maha"``, ``"gnn-assoll"``, ``"mht"``,
        ``"jpda"``; :func:`tracker.strategies.strategy_names`) or as an object.
    strategy_options : dict
        Options of a strategy given by name, e.g. ``{"max_hypotheses": 100}`` for ``mht``
        (docs/strategies.md lists each strategy's; :func:`tracker.strategies.option_names`). A
        bad or unknown option raises OptionError naming it.
    params : AssociationParams
        P_D, beta_FD, beta_NT and the gate probability; ``AssociationParams.from_rates(volume,
        false_per_scan, births_per_scan)`` derives the densities from the clutter and birth
        rates of a surveillance region (the defaults, 1e-6 each, suit about one false detection
        and one new target per scan per km^2 of a 2-D position sensor).
    lifecycle : TrackLogic
        Confirmation and deletion (default: 2-of-3 history logic, 5 misses to delete).
    initiation : Initiation
        How a detection starts a track (default: one-point initiation).
    filter_backend : "batched" or "filterpy"
        Batched numpy filter equations (default), or filterpy's KalmanFilter /
        ExtendedKalmanFilter / UnscentedKalmanFilter objects per track (the reference; the same
        results to rounding, slower).
    start_tracks : "unassigned" or "new-track"
        Which detections left over by the confirmed and the tentative tracks start tentative
        tracks: every one (default), or only those the tentative tracks' assignment labels
        ``NEW_TRACK`` (with constant P_D, beta_FD and beta_NT it labels every unassigned
        detection alike: false when beta_FD > beta_NT, so following the label alone starts no
        track in clutter denser than the births; by default the tentative track carries the
        doubt and the track logic decides).
    birth_gate : float
        A detection inside this chi-square gate (probability, at least the assignment gate's) of
        a confirmed track that got no detection in the scan starts no track (default 0.9999): a
        target's own detection that fell just outside the assignment gate must not start a
        duplicate of its track. A confirmed track that got a detection excludes nothing (a
        target gives at most one detection per scan), so a target next to it can start one.
    filter : "ekf", "ukf" or a Filter
        How every track is predicted and updated (:mod:`tracker.filters.gaussian`): the Kalman
        filter, extended with Jacobians where a model is nonlinear (default, exact for linear
        models), or the unscented Kalman filter (sigma points for the nonlinear models).

    One scan (docs/architecture.md, "One scan"): the confirmed tracks take their detections
    first, under the strategy's hypotheses (one for ``gnn-*``, K per cluster for ``mht``); the
    tentative tracks then take theirs from the rest; what is left starts tentative tracks,
    outside the birth gate of every confirmed track left without a detection. A tentative
    track never competes with a confirmed one for a detection, so it cannot steal the
    detections of a target already held.
    """

    def __init__(
        self,
        motion: MotionModel | None = None,
        strategy: str | AssociationStrategy = "gnn-maha",
        params: AssociationParams | None = None,
        lifecycle: TrackLogic | None = None,
        initiation: Initiation | None = None,
        filter_backend: FilterBackend = "batched",
        strategy_options: dict | None = None,
        start_tracks: StartTracks = "unassigned",
        birth_gate: float = 0.9999,
        filter: str | Filter = "ekf",
    ) -> None:
        self.motion: MotionModel = motion if motion is not None else ConstantVelocity(q=1.0)
        _require(
            self.motion,
            ("Q", "f", "jacobian"),
            "motion",
            "a motion model such as ConstantVelocity(q=...)",
        )
        check_motion_model(self.motion, "motion")
        if isinstance(strategy, str):
            if strategy_options is not None and not isinstance(strategy_options, dict):
                raise InputError(
                    f"must be a dict of option names to values, got {strategy_options!r}",
                    "strategy_options",
                )
            self.strategy = make_strategy(strategy, **(strategy_options or {}))
        else:
            _require(strategy, ("assign",), "strategy", "a strategy name or object")
            if strategy_options:
                raise InputError(
                    "options go with a strategy given by name; a strategy object has its own",
                    "strategy_options",
                )
            self.strategy = strategy
        self.params = params if params is not None else AssociationParams()
        if not isinstance(self.params, AssociationParams):
            raise InputError(f"must be an AssociationParams, got {params!r}", "params")
        self.lifecycle: TrackLogic = lifecycle if lifecycle is not None else HistoryLogic()
        _require(self.lifecycle, ("update",), "lifecycle", "a track logic such as HistoryLogic()")
        self.initiation: Initiation = initiation if initiation is not None else OnePointInitiation()
        _require(
            self.initiation,
            ("initiate",),
            "initiation",
            "an initiation such as OnePointInitiation()",
        )
        self.filter: Filter = make_filter(filter, filter_backend)
        self.filter_backend: FilterBackend = filter_backend
        if start_tracks not in ("unassigned", "new-track"):
            raise InputError(
                f"unknown value {start_tracks!r} (known: unassigned, new-track)", "start_tracks"
            )
        self.start_tracks: StartTracks = start_tracks
        if isinstance(birth_gate, bool) or not (
            isinstance(birth_gate, int | float) and 0.0 < birth_gate <= 1.0
        ):
            raise InputError(f"must be a probability in (0, 1], got {birth_gate!r}", "birth_gate")
        self.birth_gate = float(birth_gate)
        self._filter_spec = filter
        self.reset()

    @property
    def layout(self) -> StateLayout:
        """The tracks' state: the motion model's (:attr:`MotionModel.state
        <tracker.filters.motion.MotionModel>`)."""
        return self.motion.state

    def reset(self) -> Tracker:
        """Forget every track, the time and the ids (the next track is id 0 again), the
        hypotheses and an initiation's memory of earlier scans: the tracker is as new, with the
        same configuration. Returns the tracker."""
        self.hypotheses: HypothesisManagement = make_hypotheses(self.strategy)
        forget = getattr(self.initiation, "reset", None)
        if callable(forget):
            forget()
        self.time: float | None = None
        # the confirmed tracks of every hypothesis, once each (the pool: the first _n_pool
        # rows), then the tentative tracks
        self._tracks = TrackSet.empty(self.layout.dim)
        self._n_pool = 0
        # what ``step`` returned: the best hypothesis's tracks
        self.state = TrackSet.empty(self.layout.dim)
        self._snapshot = self.state.snapshot(float("nan"), self.layout)
        self._next_id = 0
        self.last_pairs: ScanPairs | None = None
        self.last_decision: ScanDecision | None = None
        self.deleted_ids: list[int] = []
        return self

    def get_params(self) -> dict[str, object]:
        """The configuration, as the keyword arguments that build an equal tracker:
        ``Tracker(**tracker.get_params())`` (the strategy as its object)."""
        return {
            "motion": self.motion,
            "strategy": self.strategy,
            "params": self.params,
            "lifecycle": self.lifecycle,
            "initiation": self.initiation,
            "filter_backend": self.filter_backend,
            "start_tracks": self.start_tracks,
            "birth_gate": self.birth_gate,
            "filter": self._filter_spec,
        }

    def __repr__(self) -> str:
        shown = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"Tracker({shown})"

    # -- one scan ---------------------------------------------------------------------------
    def step(
        self,
        time: float,
        detections: Sequence[Detection] | ArrayScan,
        params: AssociationParams | None = None,
    ) -> TrackList:
        """Process the detections of one scan at ``time``; return the live tracks.

        ``detections`` is a sequence of :class:`~tracker.types.Detection`, or an array scan
        (an object with ``model``, ``z (m, n)`` and ``R (m, n, n)``, such as a simulated
        ``SensorScan``). ``params`` are this scan's P_D, beta_FD, beta_NT and gate (a sensor's
        own); the tracker's ``params`` by default.

        A scan holds at most one detection per target (one sensor's scan): a track takes at most
        one detection of it. Several sensors at the same time are several calls, dt = 0 apart.
        One scan may still mix measurement models, dimensions and covariances per detection.

        Raises DetectionError for a bad detection (naming its index) or a scan time before the
        previous one. dt = 0 (a second scan at the same time) is allowed: F = I, Q = 0.
        A strategy that finds no possible hypothesis raises InputError (``gnn-assoll`` and
        ``mht`` with P_D = 1 when a track has no detection of its own inside its gate, or with
        beta_FD = beta_NT = 0 when a detection is in no gate). Whatever it raises, a failed
        step changes nothing: the tracker is as before the call, and the caller may skip the
        scan or repeat it with other ``params`` (e.g. P_D < 1).
        """
        params = self.params if params is None else params
        # 1. validate and predict (a copy: a step that raises changes nothing)
        n_pool = self._n_pool
        n_tent = len(self._tracks) - n_pool
        scan, predicted = prepare_scan(
            self._tracks, self.time, time, detections, self.motion, self.filter
        )

        # 2-3. pairs, gated once at the wider of the assignment and birth gates
        wide = max(params.gate_probability, self.birth_gate)
        pairs = scan_pairs(predicted.x, predicted.P, scan, wide, filter=self.filter)
        in_gate = pairs.gated(params.gate_probability)

        # 4a. the confirmed tracks take their detections, under the strategy's hypotheses
        plan = self.hypotheses.plan(in_gate.head(n_pool), params, predicted.id[:n_pool])
        if plan is None:
            raise no_hypothesis_error(
                AssoLLEntries(
                    np.zeros((scan.size, n_pool)),
                    neg2_log(params.beta_fd),
                    neg2_log(params.beta_nt),
                    neg2_log(1.0 - params.p_d),
                ),
                "the confirmed tracks ({n} distinct tracks in all)",
            )
        free = plan.free()

        # 4b. the tentative tracks take theirs from the detections left over
        t_rows = np.arange(n_pool, n_pool + n_tent, dtype=np.intp)
        t_best = self.strategy.assign(in_gate.select(t_rows, free), params, k=1)[0]
        t_det = np.full(n_tent, -1, np.intp)
        t_hit = np.flatnonzero(t_best.det_track >= 0)
        t_det[t_best.det_track[t_hit]] = free[t_hit]

        # 4c. births: what is left, outside the birth gate of every confirmed track that the
        # best hypothesis leaves without a detection (a track that has its detection cannot
        # have another: a target gives at most one detection per scan)
        label = t_best.det_track
        left = free[label == NEW_TRACK] if self.start_tracks == "new-track" else free[label < 0]
        missed = plan.src[plan.best & (plan.det < 0)]
        candidates = pairs.outside_gates(missed, left)
        born = start_tracks(self.initiation, scan, candidates, self._next_id)

        # 5. update: the confirmed tracks' new pool rows, the tentative tracks and the tracks
        # born, in one set (the born ones have no detection to update with); one update call
        # for every strategy (a soft plan's rows take the mixture of their alternatives)
        n_c, n_b = len(plan.src), len(born)
        rows = np.concatenate([plan.src, t_rows])
        same = n_c == n_pool and bool(np.all(plan.src == np.arange(n_pool)))
        kept = predicted if same else predicted.select(rows)  # shared arrays: replaced below
        kept.detection = np.concatenate([plan.det, t_det])
        kept.record_scan(kept.detection >= 0)
        tracks = kept.concat(born)  # new arrays: the update below writes into them
        det = np.concatenate([kept.detection, np.full(n_b, -1, np.intp)])
        rows = np.concatenate([rows, np.full(n_b, -1, np.intp)])
        loglik = update_rows(self.filter, predicted, scan, pairs, rows, det, plan.soft, tracks)

        check_finite(tracks, "update")  # a final guard: no inf or NaN is kept or returned

        # 6. lifecycle: confirm and delete, on every track at once
        self.lifecycle.update(tracks, loglik, params)
        n_t = n_tent + n_b
        status = tracks.status
        dead = status == DELETED
        promoted = np.flatnonzero(status[n_c:] == CONFIRMED) + n_c
        still = np.flatnonzero(status[n_c:] == TENTATIVE) + n_c
        self.hypotheses.apply(plan, ~dead[:n_c], promoted.size)
        reported = np.concatenate([plan.best, np.ones(n_t, bool)])
        self.deleted_ids = sorted(tracks.id[dead & reported].tolist())

        self.time, self._next_id = time, self._next_id + n_b
        alive = np.flatnonzero(~dead[:n_c])
        self._tracks = tracks.select(np.concatenate([alive, promoted, still]))
        self._n_pool = alive.size + promoted.size
        self.last_pairs = pairs
        self.last_decision = _decision(scan.size, tracks, plan, n_c, t_det, born)
        self.state = self._report()
        self._snapshot = self.state.snapshot(time, self.layout)
        return self._snapshot

    def start_confirmed(
        self, time: float, x: NDArray[np.float64], P: NDArray[np.float64]
    ) -> NDArray[np.int64]:
        """Start confirmed tracks with states ``x (k, d)`` and covariances ``P (k, d, d)`` at
        ``time``, before the first scan (a prior given from outside, e.g. the truth of a
        scenario's ``tracker.initial_tracks``, docs/scenarios.md); returns their ids, in order.

        The tracks join the hypotheses as tracks confirmed at ``time`` do (one cluster each
        under ``mht``), count one hit, and have no score yet (a score logic starts them at its
        initial score in the first scan). The first scan predicts them from ``time``.

        Raises InputError when the tracker has already run a scan or holds tracks, for a time
        that is not finite, for shapes other than (k, d) and (k, d, d), for values that are not
        finite, or for a covariance that is not symmetric positive definite (naming the row).
        """
        if self.time is not None or len(self._tracks):
            raise InputError("only before the first scan, on a tracker without tracks", "time")
        if isinstance(time, bool) or not (isinstance(time, Real) and math.isfinite(time)):
            raise InputError(f"must be a finite time, got {time!r}", "time")
        x = np.array(x, dtype=float)
        P = np.array(P, dtype=float)
        k, d = (x.shape[0] if x.ndim == 2 else -1), self.layout.dim
        if x.shape != (k, d) or P.shape != (k, d, d):
            raise InputError(
                f"needs x (k, {d}) and P (k, {d}, {d}) of the state {self.layout}, got "
                f"{x.shape} and {P.shape}",
                "x",
            )
        asym = np.abs(P - np.swapaxes(P, 1, 2)).max(axis=(1, 2), initial=0.0)
        with np.errstate(invalid="ignore"):
            sym = asym <= 1e-9 * np.abs(P).max(axis=(1, 2), initial=0.0)
        bad = ~(np.isfinite(x).all(axis=1) & sym & is_positive_definite(P))
        if bad.any():
            raise InputError(
                "x or P is not finite, or P is not symmetric positive definite",
                f"row {int(np.argmax(bad))}",
            )
        ids = np.arange(k, dtype=np.int64)
        born = TrackSet.new(ids, x, symmetrize(P), float(time), np.full(k, -1, np.intp))
        born.status[:] = TrackStatus.CONFIRMED
        none = np.zeros(0, np.intp)
        nothing = np.zeros(0, bool)
        self.hypotheses.apply(ScanPlan(none, none, none, [], nothing), nothing, k)
        self._tracks, self._n_pool, self.time, self._next_id = born, k, float(time), k
        self.state = self._report()
        self._snapshot = self.state.snapshot(float(time), self.layout)
        return ids.copy()

    def _report(self) -> TrackSet:
        """The best hypothesis's confirmed tracks and the tentative tracks, in id order."""
        n_pool = self._n_pool
        rows = self.hypotheses.best_rows(n_pool)
        whole = rows.size == n_pool and bool(np.all(rows == np.arange(n_pool)))
        out = self._tracks
        if not whole:
            out = out.select(np.concatenate([rows, np.arange(n_pool, len(out), dtype=np.intp)]))
        if out.id.size < 2 or bool(np.all(out.id[1:] > out.id[:-1])):  # ids are distinct
            return out
        return out.select(np.argsort(out.id, kind="stable"))

    @property
    def pool(self) -> TrackSet:
        """The confirmed tracks of every hypothesis, each once (the rows the hypotheses of
        :attr:`hypotheses` index), after the last scan."""
        return self._tracks.select(slice(0, self._n_pool))

    @property
    def tentative(self) -> TrackSet:
        """The tentative tracks after the last scan."""
        return self._tracks.select(slice(self._n_pool, None))

    @property
    def tracks(self) -> TrackList:
        """The live tracks after the last scan (a :class:`~tracker.trackset.TrackList`)."""
        return self._snapshot

    @property
    def confirmed_tracks(self) -> list[Track]:
        """The confirmed tracks after the last scan, as :class:`~tracker.types.Track` values."""
        return [t for t in self.tracks if t.status == TrackStatus.CONFIRMED]


def _decision(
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
    hit = np.flatnonzero(plan.det_label >= 0)
    ids[hit] = tracks.id[plan.det_label[hit]]
    kind[hit] = CONFIRMED_HIT
    t = np.flatnonzero(t_det >= 0)
    ids[t_det[t]] = tracks.id[n_c + t]
    kind[t_det[t]] = TENTATIVE_HIT
    ids[born.detection] = born.id
    kind[born.detection] = STARTED
    return ScanDecision(ids, kind)
