"""The tracker, the one scan engine of every strategy: predict -> pairs & gate -> confirmed
tracks, tentative tracks, births -> update -> lifecycle (docs/architecture.md, "One scan").

``Tracker.step(time, detections)`` runs one scan and returns the live (tentative and confirmed)
tracks.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import NDArray

import tracker.core.checks as checks
from tracker.arrays import filled
from tracker.association.candidates import PairBudgetError
from tracker.association.pairs import ScanPairs, scan_pairs
from tracker.association.params import AssociationParams
from tracker.association.plan import HypothesisManagement, ScanPlan
from tracker.association.strategy import (
    NEW_TRACK,
    AssociationStrategy,
    OneHypothesis,
    hypotheses_of,
)
from tracker.core.decision import ScanDecision, scan_decision
from tracker.core.imm_steps import imm_of, imm_pairs, imm_update_rows, start_modes
from tracker.core.protocols import Initiation, StartTracks, TrackLogic
from tracker.core.steps import (
    check_finite,
    initiate_tracks,
    prepare_scan,
    reacquire_missed,
    take_detection_extras,
    update_rows,
)
from tracker.errors import InputError
from tracker.filters.gaussian import Filter, FilterBackend
from tracker.filters.imm import ImmModels, combine
from tracker.filters.imm_likelihood import ImmProjection
from tracker.filters.motion import MotionModel
from tracker.filters.registry import make_filter
from tracker.filters.state import StateLayout
from tracker.lifecycle.birth import BirthModel, new_log_factor
from tracker.lifecycle.confidence import ScoreModel, false_log_factor
from tracker.linalg import symmetrize
from tracker.pose import Pose
from tracker.scan import ArrayScan, Scan
from tracker.trackset import CONFIRMED, DELETED, TENTATIVE, TrackList, TrackSet
from tracker.types import Detection, Track, TrackStatus


class Tracker:
    """Multi-object tracker, one target per track.

    Parameters
    ----------
    motion : MotionModel or ImmModels
        Motion model of every track (default: constant velocity, q = 1 m^2/s^3), or an
        :class:`~tracker.filters.imm.ImmModels` model set: every track is then an interacting
        multiple model (IMM) track, its models and mode probabilities kept through the scan
        (docs/imm.md, "Inside the tracker"; its state is the set's common state, reported as
        the moment-matched combination, ``Track.mode_probabilities`` the modes).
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
    birth_gate : float or None
        A detection inside this chi-square gate (probability, at least the assignment gate's) of
        a confirmed track that got no detection in the scan starts no track (default 0.9999): a
        target's own detection that fell just outside the assignment gate must not start a
        duplicate of its track. A confirmed track that got a detection excludes nothing (a
        target gives at most one detection per scan), so a target next to it can start one.
        None: no birth gate, a detection that the hypotheses leave unexplained starts a track
        wherever it is (and no re-acquisition): whether it is new is the hypotheses'
        comparison of the track's likelihood with beta_NT,j alone, for a birth model
        (``birth_model``) whose beta_NT,j says where new targets are likely (docs/lifecycle.md).
    reacquire : bool
        Under a single-hypothesis strategy (``gnn-maha``, ``gnn-assoll``, a registered strategy
        without hypotheses of its own), a confirmed track that the best assignment leaves
        without a detection takes a detection that no confirmed track took from inside its
        birth gate, by the strategy's assignment of those tracks and detections (default
        True; docs/lifecycle.md, "Re-acquisition"). Without it a detection between a missed
        track's assignment gate and its birth gate updates no track and starts none.
        ``mht`` (K > 1; with K = 1 it is a single hypothesis) and ``jpda`` form their
        hypotheses at the assignment gate; for them an assignment gate equal to the birth
        gate closes that gap.
    filter : "ekf", "ukf" or a Filter
        How every track is predicted and updated (:mod:`tracker.filters.gaussian`): the Kalman
        filter, extended with Jacobians where a model is nonlinear (default, exact for linear
        models), or the unscented Kalman filter (sigma points for the nonlinear models).
    score_model : ScoreModel or None
        Turns each detection's confidence (``Detection.score``) into its own false-detection
        density beta_FD exp(-l(s)) (:mod:`tracker.lifecycle.confidence`), in the strategies'
        hypotheses and the score logic's increments. None (default): scores are carried along
        only.
    birth_model : BirthModel or None
        A new target's state prior, which turns each detection into its own new-target density
        beta_NT,j (:mod:`tracker.lifecycle.birth`, e.g. ``VelocityMixtureBirth``: a report at
        rest likelier new than one at speed), in the strategies' hypotheses (gnn-assoll's
        new-track cost, jpda's and the mht's unassigned density) and the score logic's initial
        score. None (default): beta_NT for every detection.

    One scan (docs/architecture.md, "One scan"): the confirmed tracks take their detections
    first, under the strategy's hypotheses (one for ``gnn-*``, K per cluster for ``mht``), and
    under one hypothesis a missed one takes a free detection inside its birth gate; the
    tentative tracks then take theirs from the rest; what is left starts tentative tracks,
    outside the birth gate of every confirmed track left without a detection. A tentative
    track never competes with a confirmed one for a detection, so it cannot steal the
    detections of a target already held.
    """

    def __init__(
        self,
        motion: MotionModel | ImmModels | None = None,
        strategy: str | AssociationStrategy = "gnn-maha",
        params: AssociationParams | None = None,
        lifecycle: TrackLogic | None = None,
        initiation: Initiation | None = None,
        filter_backend: FilterBackend = "batched",
        strategy_options: dict | None = None,
        start_tracks: StartTracks = "unassigned",
        birth_gate: float | None = 0.9999,
        filter: str | Filter = "ekf",
        score_model: ScoreModel | None = None,
        reacquire: bool = True,
        birth_model: BirthModel | None = None,
    ) -> None:
        self.motion: MotionModel | ImmModels = checks.motion_model(motion)
        self.imm: ImmModels | None = self.motion if isinstance(self.motion, ImmModels) else None
        self.strategy: AssociationStrategy = checks.strategy(strategy, strategy_options)
        checks.imm_strategy(self.imm, self.strategy)
        self.params = checks.association_params(params)
        self.lifecycle: TrackLogic = checks.track_logic(lifecycle)
        self.initiation: Initiation = checks.initiation(initiation, self.layout)
        self.filter: Filter = make_filter(filter, filter_backend)
        self.filter_backend: FilterBackend = filter_backend
        self.start_tracks: StartTracks = checks.start_tracks(start_tracks)
        self.birth_gate = checks.birth_gate(birth_gate)
        self.reacquire = checks.flag(reacquire, "reacquire")
        self.score_model = checks.score_model(score_model)
        checks.evidence_has_scores(self.lifecycle, self.score_model)
        self.birth_model = checks.birth_model(birth_model)
        self._filter_spec = filter
        self.reset()

    @property
    def layout(self) -> StateLayout:
        """The tracks' state: the motion model's (:attr:`MotionModel.state
        <tracker.filters.motion.MotionModel>`), or an IMM set's common state."""
        if isinstance(self.motion, ImmModels):
            return self.motion.common
        return self.motion.state

    def reset(self) -> Tracker:
        """Forget every track, the time and the ids (the next track is id 0 again), the
        hypotheses and an initiation's memory of earlier scans: the tracker is as new, with the
        same configuration. Returns the tracker."""
        self.hypotheses: HypothesisManagement = hypotheses_of(self.strategy)
        forget = getattr(self.initiation, "reset", None)
        if callable(forget):
            forget()
        self.time: float | None = None
        # the confirmed tracks of every hypothesis, once each (the pool: the first _n_pool
        # rows), then the tentative tracks
        r = 0 if self.imm is None else self.imm.r
        self._tracks = TrackSet.empty(self.layout.dim, r)
        self._n_pool = 0
        # what ``step`` returned: the best hypothesis's tracks
        self.state = TrackSet.empty(self.layout.dim, r)
        self._snapshot = self.state.snapshot(float("nan"), self.layout)
        self._next_id = 0
        self.last_pairs: ScanPairs | None = None
        self._decision: ScanDecision | None = None
        self._decide: Callable[[], ScanDecision] | None = None  # the last scan's, not made yet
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
            "reacquire": self.reacquire,
            "filter": self._filter_spec,
            "score_model": self.score_model,
            "birth_model": self.birth_model,
        }

    def __repr__(self) -> str:
        shown = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"Tracker({shown})"

    # -- one scan ---------------------------------------------------------------------------
    def step(
        self,
        time: float,
        detections: Sequence[Detection] | ArrayScan | Sequence[ArrayScan],
        params: AssociationParams | None = None,
        pose: Pose | None = None,
    ) -> TrackList:
        """Process the detections of one scan at ``time``; return the live tracks.

        ``detections`` is a sequence of :class:`~tracker.types.Detection`, or an array scan
        (an object with ``model``, ``z (m, n)`` and ``R (m, n, n)``, such as a simulated
        ``SensorScan``), or a list of array scans of different models (one scan's detections
        in their order, e.g. reports with and without a height). ``params`` are this scan's
        P_D, beta_FD, beta_NT and gate (a sensor's own); the tracker's ``params`` by default.
        ``pose`` is the sensor's pose in the world frame (:class:`~tracker.pose.Pose`) when the
        detections are positions in a moving sensor's frame: the tracks stay in the world
        frame.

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
        n_pool = self._n_pool
        n_tent = len(self._tracks) - n_pool
        # 1-2. validate and predict (a copy: a step that raises changes nothing)
        scan, predicted = prepare_scan(
            self._tracks, self.time, time, detections, self.motion, self.filter, pose
        )
        # 3. pairs, gated once at the wider of the assignment and birth gates
        gate = self.birth_gate
        wide = params.gate_probability if gate is None else max(params.gate_probability, gate)
        try:
            if self.imm is None:
                pairs = scan_pairs(predicted.x, predicted.P, scan, wide, filter=self.filter)
                projections = None
            else:  # the mixture's pairs (tracker.association.imm_pairs)
                pairs, projections = imm_pairs(self.imm, self.filter, predicted, scan, wide)
        except PairBudgetError as exc:  # named with its scan
            raise exc.relocated("scan", f"the scan at t = {time:g} s: {exc.detail}") from None
        log_false = false_log_factor(self.score_model, scan.score, scan.size)
        if log_false is not None:  # each detection's own beta_FD (tracker.lifecycle.confidence)
            pairs = pairs.with_log_false(log_false)
        log_new = new_log_factor(self.birth_model, scan)
        if log_new is not None:  # each detection's own beta_NT (tracker.lifecycle.birth)
            pairs = pairs.with_log_new(log_new)
        in_gate = pairs.gated(params.gate_probability)
        # 4a. the confirmed tracks take their detections, under the strategy's hypotheses
        plan = self.hypotheses.plan(in_gate.head(n_pool), params, predicted.id[:n_pool])
        if self.reacquire and gate is not None and isinstance(self.hypotheses, OneHypothesis):
            # 4a'. a confirmed track left without a detection takes one inside its birth gate
            plan = reacquire_missed(self.strategy, plan, pairs, params, gate)
        free = plan.free()
        # 4b. the tentative tracks take theirs from the detections left over
        t_det, t_label = self._tentative(in_gate, params, free, n_pool, n_tent)
        # 4c. births from what is left (an initiation's memory is restored if a later part of
        # the step raises: a failed step changes nothing)
        saved = _memory_of(self.initiation)
        try:
            born = self._births(scan, pairs, plan, free, t_label)
            # 5. update every kept and born row; 6. lifecycle, and the new pool
            tracks, loglik = self._update(predicted, scan, pairs, plan, t_det, born, projections)
            if log_false is not None:  # the score logic's increments with each detection's l
                _add_score_ratio(tracks, loglik, -log_false, len(tracks) - len(born))
            if log_new is not None:  # the born rows' initial scores with each beta_NT,j
                _add_birth_ratio(tracks, loglik, log_new, len(tracks) - len(born))
            self.lifecycle.update(tracks, loglik, params)
        except BaseException:
            if saved is not None:
                self.initiation.restore(saved)  # type: ignore[attr-defined]
            raise
        self._keep(tracks, plan, len(born), n_tent)
        self.time, self._next_id = time, self._next_id + len(born)
        self.last_pairs = pairs
        self._decision = None  # made from these when first asked for (last_decision)
        self._decide = functools.partial(
            scan_decision, scan.size, tracks, plan, len(plan.src), t_det, born
        )
        self.state = self._report()
        self._snapshot = self.state.snapshot(time, self.layout)
        return self._snapshot

    def _tentative(
        self,
        in_gate: ScanPairs,
        params: AssociationParams,
        free: NDArray[np.intp],
        n_pool: int,
        n_tent: int,
    ) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
        """Step 4b: the tentative tracks' best assignment of the ``free`` detections. Returns
        each tentative track's detection (-1: none) and each free detection's label."""
        rows = np.arange(n_pool, n_pool + n_tent, dtype=np.intp)
        best = self.strategy.assign(in_gate.select(rows, free), params, k=1)[0]
        t_det = filled(n_tent, -1, np.intp)
        hit = (best.det_track >= 0).nonzero()[0]
        t_det[best.det_track[hit]] = free[hit]
        return t_det, best.det_track

    def _births(
        self,
        scan: Scan,
        pairs: ScanPairs,
        plan: ScanPlan,
        free: NDArray[np.intp],
        t_label: NDArray[np.intp],
    ) -> TrackSet:
        """Step 4c: tracks from the free detections the tentative tracks left (those labelled
        ``NEW_TRACK`` under ``start_tracks="new-track"``), outside the birth gate of every
        confirmed track that the best hypothesis leaves without a detection (a track that has
        its detection cannot have another: a target gives at most one detection per scan)."""
        left = free[t_label == NEW_TRACK] if self.start_tracks == "new-track" else free[t_label < 0]
        if self.birth_gate is None:  # no birth gate: every detection left starts a track
            return initiate_tracks(self.initiation, scan, left, self._next_id, self.imm)
        missed = plan.src[plan.best & (plan.det < 0)]
        candidates = pairs.outside_gates(missed, left)
        return initiate_tracks(self.initiation, scan, candidates, self._next_id, self.imm)

    def _update(
        self,
        predicted: TrackSet,
        scan: Scan,
        pairs: ScanPairs,
        plan: ScanPlan,
        t_det: NDArray[np.intp],
        born: TrackSet,
        projections: list[ImmProjection] | None = None,
    ) -> tuple[TrackSet, NDArray[np.float64]]:
        """Step 5: the confirmed tracks' new pool rows, the tentative tracks and the tracks born,
        in one set, each row updated with its detection (the born ones have none; a soft
        plan's rows take the mixture of their alternatives). Returns the set and each row's
        ln N(z; h(x^-), S) (:func:`update_rows`; IMM tracks, with the scan's ``projections``:
        :func:`~tracker.core.imm_steps.imm_update_rows` and ln of the mixture)."""
        n_pool, n_tent = self._n_pool, len(self._tracks) - self._n_pool
        t_rows = np.arange(n_pool, n_pool + n_tent, dtype=np.intp)
        rows = np.concatenate([plan.src, t_rows])
        # the plan's rows in order and the born ones, as new arrays (the update below writes
        # into them), the plan's rows with their detections and counters
        detection = np.concatenate([plan.det, t_det])
        if _every_row(plan.src, n_pool):  # every predicted row, in order
            kept = predicted.copy(arrays=False)  # the counters below are new arrays
            _take_detections(kept, detection, scan)
            tracks = kept.concat(born)
        else:
            tracks = predicted.select_concat(rows, born)
            kept = tracks.select(slice(0, rows.size))  # views of the kept rows
            _take_detections(kept, detection, scan)
            tracks.write_rows(slice(0, rows.size), kept)
        n_b = len(born)
        none = filled(n_b, -1, np.intp)  # the born rows: no predicted row, no detection
        det = np.concatenate([kept.detection, none])
        rows = np.concatenate([rows, none])
        if self.imm is None:
            loglik = update_rows(self.filter, predicted, scan, pairs, rows, det, plan.soft, tracks)
        else:
            assert projections is not None
            loglik = imm_update_rows(
                self.imm,
                self.filter,
                predicted,
                scan,
                projections,
                pairs,
                rows,
                det,
                plan.soft,
                tracks,
            )
        check_finite(tracks, "update")  # a final guard: no inf or NaN is kept or returned
        return tracks, loglik

    def _keep(self, tracks: TrackSet, plan: ScanPlan, n_born: int, n_tent: int) -> None:
        """Step 6's outcome: the rows the lifecycle left alive become the pool (the plan's
        surviving rows, then the tracks confirmed in the scan) and the tentative tracks;
        ``deleted_ids`` the deleted tracks of the best hypothesis."""
        n_c = len(plan.src)
        status = tracks.status
        if len(tracks) <= FEW_ROWS:
            alive, promoted, still, self.deleted_ids = _few_fates(
                status.tolist(), tracks.id.tolist(), plan.best.tolist(), n_c
            )
            self.hypotheses.apply(plan, status[:n_c] != DELETED, len(promoted))
            rows = np.array(alive + promoted + still, np.intp)
        else:
            dead = status == DELETED
            promoted_rows = (status[n_c:] == CONFIRMED).nonzero()[0] + n_c
            still_rows = (status[n_c:] == TENTATIVE).nonzero()[0] + n_c
            self.hypotheses.apply(plan, ~dead[:n_c], promoted_rows.size)
            reported = np.concatenate([plan.best, np.ones(n_tent + n_born, bool)])
            self.deleted_ids = sorted(tracks.id[dead & reported].tolist())
            alive_rows = (~dead[:n_c]).nonzero()[0]
            rows = np.concatenate([alive_rows, promoted_rows, still_rows])
            alive, promoted = alive_rows.tolist(), promoted_rows.tolist()
        # every row in order (nothing deleted or moved): the new set itself, no copy of it
        self._tracks = tracks if _every_row(rows, len(tracks)) else tracks.select(rows)
        self._n_pool = len(alive) + len(promoted)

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
        time, x, P = checks.prior(self.layout, time, x, P)
        k = x.shape[0]
        ids = np.arange(k, dtype=np.int64)
        P = symmetrize(P)
        modes = None if self.imm is None else start_modes(self.imm, x, P)
        born = TrackSet.new(ids, x, P, time, np.full(k, -1, np.intp), modes=modes)
        if self.imm is not None and self.imm.r > 1:  # x and P: the models' combination
            born.x, born.P = combine(imm_of(born))
        born.status[:] = TrackStatus.CONFIRMED
        none = np.zeros(0, np.intp)
        nothing = np.zeros(0, bool)
        self.hypotheses.apply(ScanPlan(none, none, none, [], nothing), nothing, k)
        self._tracks, self._n_pool, self.time, self._next_id = born, k, time, k
        self.state = self._report()
        self._snapshot = self.state.snapshot(time, self.layout)
        return ids.copy()

    def _report(self) -> TrackSet:
        """The best hypothesis's confirmed tracks and the tentative tracks, in id order."""
        n_pool = self._n_pool
        rows = self.hypotheses.best_rows(n_pool)
        tracks = self._tracks
        index = None  # every row, in order
        if not _every_row(rows, n_pool):
            index = np.concatenate([rows, np.arange(n_pool, len(tracks), dtype=np.intp)])
        ids = tracks.id if index is None else tracks.id[index]
        if ids.size < 2 or bool((ids[1:] > ids[:-1]).all()):  # ids are distinct
            return tracks if index is None else tracks.select(index)
        order = np.argsort(ids, kind="stable")  # one copy of the rows, in id order
        return tracks.select(order if index is None else index[order])

    @property
    def last_decision(self) -> ScanDecision | None:
        """What the last scan decided about each of its detections
        (:class:`~tracker.core.decision.ScanDecision`; None before the first scan), made when
        first asked for: a caller that never asks pays nothing for it."""
        if self._decide is not None:
            self._decision, self._decide = self._decide(), None
        return self._decision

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


#: Up to this many rows :func:`_every_row` compares Python lists (numpy's calls cost more than
#: the comparison of a few rows), above it arrays.
FEW_ROWS = 64


def _take_detections(kept: TrackSet, detection: NDArray[np.intp], scan: Scan) -> None:
    """The kept rows' detections of the scan (-1: none), their hit/miss counters and the
    attributes and scores of the detections they took, as new arrays."""
    kept.detection = detection
    kept.record_scan(detection >= 0)
    take_detection_extras(kept, scan)


def _every_row(rows: NDArray[np.intp], n: int) -> bool:
    """Whether ``rows`` is every row 0 .. n - 1, in order."""
    if rows.size != n:
        return False
    if n <= FEW_ROWS:
        return rows.tolist() == list(range(n))
    return bool((rows == np.arange(n)).all())


def _few_fates(
    status: list[int], ids: list[int], best: list[bool], n_c: int
) -> tuple[list[int], list[int], list[int], list[int]]:
    """:meth:`Tracker._keep`'s rows of a few tracks, in Python scalars, from every row's
    ``status`` after the lifecycle and ``ids`` (the plan's ``n_c`` rows, whose ``best`` says
    which the best hypothesis holds, then the tentative and born rows): the plan's rows still
    alive, the later rows confirmed in the scan, those still tentative, and the sorted ids of
    the deleted rows that the best hypothesis holds (every later row)."""
    rows = range(len(status))
    alive = [r for r in rows[:n_c] if status[r] != DELETED]
    promoted = [r for r in rows[n_c:] if status[r] == CONFIRMED]
    still = [r for r in rows[n_c:] if status[r] == TENTATIVE]
    deleted = sorted(ids[r] for r in rows if status[r] == DELETED and (r >= n_c or best[r]))
    return alive, promoted, still, deleted


def _add_score_ratio(
    tracks: TrackSet,
    loglik: NDArray[np.float64],
    ratio: NDArray[np.float64],
    n_kept: int,
) -> None:
    """Every kept row with a detection j adds l_j = ``ratio[j]`` to its log-likelihood
    (in place) and to its evidence, every row born from detection j (the rows from ``n_kept``
    on) takes l_j as both (:class:`~tracker.lifecycle.score.ScoreLogic`); the evidence is a
    new array (a shallow copy keeps the old one)."""
    detection = tracks.detection
    hit = (detection[:n_kept] >= 0).nonzero()[0]
    l_hit, l_born = ratio[detection[hit]], ratio[detection[n_kept:]]
    loglik[hit] += l_hit
    loglik[n_kept:] = l_born
    evidence = tracks.evidence.copy()
    evidence[hit] += l_hit
    evidence[n_kept:] = l_born
    tracks.evidence = evidence


def _add_birth_ratio(
    tracks: TrackSet, loglik: NDArray[np.float64], log_new: NDArray[np.float64], n_kept: int
) -> None:
    """Every row born from detection j (the rows from ``n_kept`` on) adds ln(beta_NT,j /
    beta_NT) = ``log_new[j]`` to its log-likelihood (in place; nan, a row without a score
    ratio, counts as 0), which the score logic adds to its initial score
    (:class:`~tracker.lifecycle.score.ScoreLogic`): ln(beta_NT,j / beta_FD,j)."""
    if len(tracks) == n_kept:
        return
    born = loglik[n_kept:]
    loglik[n_kept:] = np.where(np.isnan(born), 0.0, born) + log_new[tracks.detection[n_kept:]]


def _memory_of(initiation: Initiation) -> object | None:
    """A copy of an initiation with a memory of earlier scans (one with ``copy`` and
    ``restore``, :class:`~tracker.core.protocols.Initiation`), None for one without."""
    if callable(getattr(initiation, "restore", None)) and callable(
        getattr(initiation, "copy", None)
    ):
        return initiation.copy()  # type: ignore[attr-defined]
    return None
