"""Stone Soup interoperability (the ``[stonesoup]`` extra, Stone Soup 1.9.1; docs/interop.md).

Three parts, each usable alone:

* :class:`AssoLLMeasure`, :class:`AssoLLHypothesiser` and :class:`AssoLLPDAHypothesiser`
  score (track, detection) pairs with the association log-likelihood distance
  d2_AssoLL = d2_Maha + ln|S| + n ln(2 pi) - 2 ln P_D (paper eq_inno_based_distance,
  eq_d_Asso_LL; :func:`tracker.association.distances.asso_ll_from_maha`), with the ablation
  flags of ``gnn-assoll`` (``log_det``, ``dim_term``), so that Stone Soup's own
  ``GNNWith2DAssignment`` and ``JPDA`` associate with the paper's distance;
* :class:`EngineTracker`, a Stone Soup ``Tracker`` whose scans run on :class:`tracker.Tracker`:
  it reads a Stone Soup detector and yields Stone Soup ``Track`` objects, so that Stone Soup's
  metric managers and plotters work unchanged;
* :class:`Conversion`, the converters each way of detections, ground truth paths and tracks.

Stone Soup orders a state per axis (``[x, vx, y, vy]`` for a 2-D constant velocity model of
``CombinedLinearGaussianTransitionModel``); this package orders it by kind (``[x, y, vx, vy]``,
:data:`tracker.CV_2D`). :func:`stonesoup_order` gives Stone Soup's order of a layout's entries;
every conversion permutes the entries, which is exact. Times are seconds since an ``epoch``
(a ``datetime``): ``epoch + timedelta(seconds=t)`` gives back every timestamp of whole
microseconds exactly.
"""

from __future__ import annotations

import datetime
import math
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from stonesoup.base import Property
from stonesoup.hypothesiser.base import Hypothesiser
from stonesoup.measures import Measure
from stonesoup.models.measurement.linear import LinearGaussian
from stonesoup.models.measurement.nonlinear import CartesianToBearingRange
from stonesoup.predictor import Predictor
from stonesoup.tracker.base import Tracker as StoneSoupTracker
from stonesoup.types.array import CovarianceMatrix, StateVector
from stonesoup.types.detection import Clutter, MissedDetection
from stonesoup.types.detection import Detection as StoneSoupDetection
from stonesoup.types.groundtruth import GroundTruthPath, GroundTruthState
from stonesoup.types.hypothesis import (
    SingleDistanceHypothesis,
    SingleHypothesis,
    SingleProbabilityHypothesis,
)
from stonesoup.types.multihypothesis import MultipleHypothesis
from stonesoup.types.numeric import Probability
from stonesoup.types.prediction import GaussianStatePrediction
from stonesoup.types.state import GaussianState
from stonesoup.types.track import Track as StoneSoupTrack
from stonesoup.types.update import GaussianStateUpdate
from stonesoup.updater import Updater

from tracker.association.distances import asso_ll_from_maha, gate_threshold, neg2_log
from tracker.association.params import AssociationParams
from tracker.core import Tracker
from tracker.errors import InputError
from tracker.filters.measurement import LinearMeasurement, MeasurementModel, RangeBearing
from tracker.filters.state import CV_2D, StateLayout
from tracker.linalg import log_det_from_cholesky, whitened_innovation
from tracker.types import CLUTTER, Detection, Track, TrackStatus

__all__ = [
    "AssoLLHypothesiser",
    "AssoLLMeasure",
    "AssoLLPDAHypothesiser",
    "Conversion",
    "EngineTracker",
    "LifecycleState",
    "TrackerPrediction",
    "TrackerState",
    "TrackerUpdate",
    "asso_ll_parts",
    "scan_order",
    "stonesoup_order",
]


# -- distances --------------------------------------------------------------------------------
def _floats(vector: Any) -> NDArray[np.float64]:
    """A Stone Soup state vector (its entries may be ``Bearing`` objects) as floats (n,)."""
    return np.array([float(v) for v in np.asarray(vector).ravel()], dtype=float)


def asso_ll_parts(
    measurement_prediction: GaussianState,
    detection: StoneSoupDetection,
) -> tuple[float, float, int]:
    """(d2_Maha, ln|S|, n) of a detection against a Gaussian measurement prediction (its mean
    z^ and covariance S = H P^- H^T + R, as a Stone Soup updater's ``predict_measurement``
    gives it). The innovation z - z^ is taken in Stone Soup's arithmetic, which wraps a
    bearing; d2_Maha and ln|S| come from one Cholesky factor of S
    (:func:`tracker.linalg.whitened_innovation`, :func:`tracker.linalg.log_det_from_cholesky`).
    A covariance that is not positive definite gives nan."""
    dz = _floats(detection.state_vector - measurement_prediction.state_vector)
    S = np.asarray(measurement_prediction.covar, dtype=float)
    y, L = whitened_innovation(dz, S)
    return float(np.dot(y, y)), float(log_det_from_cholesky(L)), int(dz.size)


def _asso_ll(
    d2: float, log_det_s: float, n: int, p_d: float, log_det: bool, dim_term: bool
) -> float:
    """d2_AssoLL of one pair from its parts (:func:`~tracker.association.distances.
    asso_ll_from_maha`, the sum every strategy uses)."""
    total = asso_ll_from_maha(
        np.array(d2), np.array(log_det_s), n, p_d, log_det=log_det, dim_term=dim_term
    )
    return float(total)


class AssoLLMeasure(Measure):
    """The association log-likelihood distance as a Stone Soup ``Measure``:
    ``measure(measurement_prediction, detection)`` is

        d2_AssoLL = d2_Maha + ln|S| + n ln(2 pi) - 2 ln P_D = -2 ln(P_D N(z; z^, S))

    (paper eq_inno_based_distance, eq_d_Asso_LL; the terms summed by
    :func:`tracker.association.distances.asso_ll_from_maha`). ``log_det=False`` leaves out
    ln|S| and ``dim_term=False`` leaves out n ln(2 pi), the ablations of ``gnn-assoll``.
    It fits Stone Soup's ``DistanceHypothesiser``; :class:`AssoLLHypothesiser` adds the gate
    and the false-detection, new-track and missed-detection costs of the association matrix.
    """

    p_d: float = Property(default=1.0, doc="Detection probability P_D (default 1: no term)")
    log_det: bool = Property(default=True, doc="Include ln|S| (default True)")
    dim_term: bool = Property(default=True, doc="Include n ln(2 pi) (default True)")

    def __call__(self, state1: GaussianState, state2: StoneSoupDetection) -> float:
        d2, log_det_s, n = asso_ll_parts(state1, state2)
        return _asso_ll(d2, log_det_s, n, self.p_d, self.log_det, self.dim_term)


class _AssoLLBase(Hypothesiser):
    """What the Asso-LL hypothesisers share: a track's prediction, each detection's
    measurement prediction, its d2_Maha, ln|S| and d2_AssoLL, and the chi-square gate."""

    predictor: Predictor = Property(doc="Predicts the tracks to the detection times")
    updater: Updater = Property(doc="Gives the measurement prediction of each detection's model")
    params: AssociationParams = Property(
        default=None,
        doc="P_D, beta_FD, beta_NT and the gate probability (default AssociationParams())",
    )
    log_det: bool = Property(default=True, doc="Include ln|S| (default True)")
    dim_term: bool = Property(default=True, doc="Include n ln(2 pi) (default True)")

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        if self.params is None:
            self.params = AssociationParams()
        if not isinstance(self.params, AssociationParams):
            raise InputError("params must be a tracker.AssociationParams", "params")

    def _scored(
        self, track: StoneSoupTrack, detections: Iterable[StoneSoupDetection], **kwargs: Any
    ) -> Iterator[tuple[Any, StoneSoupDetection, GaussianState, float]]:
        """(prediction, detection, measurement prediction, d2_AssoLL) of every detection
        inside the gate d2_Maha <= chi2.ppf(P_G, n)."""
        p = self.params
        for detection in detections:
            prediction = self.predictor.predict(track, timestamp=detection.timestamp, **kwargs)
            mp = self.updater.predict_measurement(prediction, detection.measurement_model, **kwargs)
            d2, log_det_s, n = asso_ll_parts(mp, detection)
            if not d2 <= gate_threshold(p.gate_probability, n):  # nan (S not PD) is outside
                continue
            asso = _asso_ll(d2, log_det_s, n, p.p_d, self.log_det, self.dim_term)
            yield prediction, detection, mp, asso


class AssoLLHypothesiser(_AssoLLBase):
    """Distance hypotheses of the association-LL matrix for Stone Soup's
    ``GNNWith2DAssignment`` (docs/strategies.md; :mod:`tracker.association.assoll`).

    Stone Soup's assignment minimises the sum of the chosen hypotheses' distances, one per
    track (a detection or the missed hypothesis); a detection that no track takes costs
    nothing. With

        distance(track i, detection j) = d2_AssoLL_ij - (-2 ln max(beta_FD, beta_NT)),
        missed distance                = -2 ln(1 - P_D),

    every assignment costs -2 ln P(theta) of its joint hypothesis (eq_joint_association_
    probability, V_z = 1, each unassigned detection false or new, whichever is likelier, as in
    ``gnn-assoll``) minus the same constant N_D (-2 ln max(beta_FD, beta_NT)), so Stone Soup's
    GNN finds the hypothesis ``gnn-assoll`` finds. Pairs outside the gate d2_Maha <= chi2.ppf(P_G,
    n) get no hypothesis. ``log_det`` and ``dim_term`` are the ablations of ``gnn-assoll``.
    P_D = 1 makes the missed distance infinite: every track must then take a detection.
    """

    def hypothesise(
        self,
        track: StoneSoupTrack,
        detections: Iterable[StoneSoupDetection],
        timestamp: datetime.datetime,
        **kwargs: Any,
    ) -> MultipleHypothesis:
        p = self.params
        unassigned = neg2_log(max(p.beta_fd, p.beta_nt))
        prediction = self.predictor.predict(track, timestamp=timestamp, **kwargs)
        hypotheses = [
            SingleDistanceHypothesis(
                prediction, MissedDetection(timestamp=timestamp), neg2_log(1.0 - p.p_d)
            )
        ]
        for pred, detection, mp, asso in self._scored(track, detections, **kwargs):
            hypotheses.append(SingleDistanceHypothesis(pred, detection, asso - unassigned, mp))
        return MultipleHypothesis(sorted(hypotheses, reverse=True))


class AssoLLPDAHypothesiser(_AssoLLBase):
    """Probability hypotheses with the association likelihood for Stone Soup's ``JPDA`` (and
    ``PDA``): the weight of "detection j is track i's" is

        P_D N(z_j; z^_i, S_ij) / (beta_FD + beta_NT) = exp(-d2_AssoLL_ij / 2) / (beta_FD + beta_NT)

    and that of "track i is missed" 1 - P_D: the factors of the joint association probability
    (eq_joint_association_probability) that ``jpda`` sums, each unassigned detection false or
    new (docs/strategies.md, "jpda"). Stone Soup's JPDA multiplies them over the tracks, so its
    marginals are those of the joint hypotheses of the gated pairs (d2_Maha <= chi2.ppf(P_G,
    n)). ``log_det=False`` or ``dim_term=False`` give the ablated weights. Each track's
    hypotheses are normalised (Stone Soup's default), which leaves the JPDA marginals
    unchanged.
    """

    normalise: bool = Property(default=True, doc="Normalise each track's hypotheses")

    def hypothesise(
        self,
        track: StoneSoupTrack,
        detections: Iterable[StoneSoupDetection],
        timestamp: datetime.datetime,
        **kwargs: Any,
    ) -> MultipleHypothesis:
        p = self.params
        if p.p_d >= 1.0:
            raise InputError("the JPDA hypotheses need p_d < 1", "p_d")
        log_beta = -0.5 * neg2_log(p.beta_fd + p.beta_nt)
        prediction = self.predictor.predict(track, timestamp=timestamp, **kwargs)
        hypotheses = [
            SingleProbabilityHypothesis(
                prediction, MissedDetection(timestamp=timestamp), Probability(1.0 - p.p_d)
            )
        ]
        for pred, detection, mp, asso in self._scored(track, detections, **kwargs):
            weight = Probability(-0.5 * asso - log_beta, log_value=True)
            hypotheses.append(SingleProbabilityHypothesis(pred, detection, weight, mp))
        return MultipleHypothesis(hypotheses, normalise=self.normalise, total_weight=1)


# -- states and conversions -------------------------------------------------------------------
def stonesoup_order(layout: StateLayout) -> tuple[str, ...]:
    """Stone Soup's order of ``layout``'s entries: per axis (x, y, z) its position, velocity
    and acceleration (``[x, vx, y, vy]`` for :data:`tracker.CV_2D`, the state of
    ``CombinedLinearGaussianTransitionModel([ConstantVelocity(q), ConstantVelocity(q)])``),
    then the other entries (e.g. omega) in the layout's order."""
    out: list[str] = []
    for axis in layout.axes:
        out.extend(n for n in (axis, "v" + axis, "a" + axis) if layout.has(n))
    out.extend(n for n in layout.names if n not in out)
    return tuple(out)


LifecycleState = dict
"""A track snapshot's fields that a Stone Soup state has no place for (status, hits, misses,
consecutive_misses, age, score, detection, birth_time): a dict, the ``lifecycle`` of
:class:`TrackerState`, :class:`TrackerUpdate` and :class:`TrackerPrediction`."""


class TrackerState(GaussianState):
    """A Gaussian state with the track's lifecycle fields (:data:`LifecycleState`)."""

    lifecycle: dict = Property(default=None, doc="The track's lifecycle fields, or None")


class TrackerUpdate(GaussianStateUpdate, TrackerState):
    """A track's state after a scan in which it took a detection (``hypothesis.measurement``),
    with its lifecycle fields."""


class TrackerPrediction(GaussianStatePrediction, TrackerState):
    """A track's state after a scan without a detection (the prediction), with its lifecycle
    fields."""


def _lifecycle(track: Track) -> dict:
    return {
        "status": str(track.status),
        "hits": track.hits,
        "misses": track.misses,
        "consecutive_misses": track.consecutive_misses,
        "age": track.age,
        "score": track.score,
        "detection": track.detection,
        "birth_time": track.birth_time,
    }


_STATUS = {str(s): s for s in TrackStatus}
_MODEL_CACHE = 256  # converted measurement models kept by Conversion


@dataclass(frozen=True)
class Conversion:
    """Converters between this package's and Stone Soup's detections, ground truth and tracks.

    ``layout``: this package's state (default :data:`tracker.CV_2D`); ``stonesoup_state``: the
    names of Stone Soup's entries in its order (default :func:`stonesoup_order`); ``epoch``: the
    datetime of time 0 (a time t here is ``epoch + timedelta(seconds=t)`` there).

    Measurement models: Stone Soup's ``LinearGaussian`` (``mapping``, ``noise_covar``) is a
    :class:`~tracker.filters.measurement.LinearMeasurement` over the mapped entries by name;
    ``CartesianToBearingRange`` (z = [bearing, range], ``translation_offset`` the sensor
    position, ``rotation_offset`` zero) is :class:`~tracker.filters.measurement.RangeBearing`
    (z = [range, bearing]) with z and R permuted. A ``LinearMeasurement`` whose H is not a
    selection of state entries has no ``LinearGaussian`` and raises InputError.
    """

    layout: StateLayout = CV_2D
    stonesoup_state: tuple[str, ...] | None = None
    epoch: datetime.datetime = datetime.datetime(2000, 1, 1)
    _perm: NDArray[np.intp] = field(init=False, repr=False, compare=False)
    _models: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        names = self.stonesoup_state or stonesoup_order(self.layout)
        if sorted(names) != sorted(self.layout.names):
            raise InputError(
                f"stonesoup_state {tuple(names)} must name the entries of {self.layout.names}",
                "stonesoup_state",
            )
        object.__setattr__(self, "stonesoup_state", tuple(names))
        perm = np.array([self.layout.index(n) for n in names], dtype=np.intp)
        object.__setattr__(self, "_perm", perm)
        object.__setattr__(self, "_models", {})

    # times and states
    def seconds(self, timestamp: datetime.datetime) -> float:
        """Seconds since the epoch."""
        return (timestamp - self.epoch).total_seconds()

    def timestamp(self, t: float) -> datetime.datetime:
        """The datetime of ``t`` seconds since the epoch."""
        return self.epoch + datetime.timedelta(seconds=float(t))

    def to_stonesoup_state(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """A state (d,) (or covariance (d, d)) in Stone Soup's order."""
        x = np.asarray(x, dtype=float)
        return x[self._perm] if x.ndim == 1 else x[np.ix_(self._perm, self._perm)]

    def from_stonesoup_state(self, x: Any) -> NDArray[np.float64]:
        """A Stone Soup state vector (d, 1) or (d,) (or covariance (d, d)) in this order."""
        a = np.asarray(x, dtype=float)
        out = np.empty_like(a if a.ndim == 2 and a.shape[0] == a.shape[1] else a.ravel())
        if out.ndim == 1:
            out[self._perm] = a.ravel()
        else:
            out[np.ix_(self._perm, self._perm)] = a
        return out

    # measurement models
    def model_from_stonesoup(self, model: Any) -> tuple[MeasurementModel, NDArray[np.intp]]:
        """This package's model of a Stone Soup measurement model, and the order of this
        model's z in Stone Soup's z (z_here = z_there[order])."""
        key = id(model)
        hit = self._models.get(key)
        if hit is not None and hit[0] is model:
            return hit[1], hit[2]
        names = self.stonesoup_state
        assert names is not None
        if isinstance(model, LinearGaussian):
            H = np.zeros((len(model.mapping), self.layout.dim))
            for row, m in enumerate(model.mapping):
                H[row, self.layout.index(names[m])] = 1.0
            mapped = ",".join(names[m] for m in model.mapping)
            ours: MeasurementModel = LinearMeasurement(H, name=mapped, state=self.layout)
            order = np.arange(len(model.mapping), dtype=np.intp)
        elif isinstance(model, CartesianToBearingRange):
            if np.any(_floats(model.rotation_offset) != 0.0):
                raise InputError(
                    "CartesianToBearingRange with a rotation_offset is not supported",
                    "measurement_model.rotation_offset",
                )
            if tuple(names[m] for m in model.mapping[:2]) != ("x", "y"):
                raise InputError(
                    "CartesianToBearingRange must map the entries x and y",
                    "measurement_model.mapping",
                )
            pos = _floats(model.translation_offset)
            ours = RangeBearing(position=(pos[0], pos[1]), state=self.layout)
            order = np.array([1, 0], dtype=np.intp)
        else:
            raise InputError(
                f"no conversion of the measurement model {type(model).__name__} (known: "
                "LinearGaussian, CartesianToBearingRange)",
                "measurement_model",
            )
        if len(self._models) >= _MODEL_CACHE:  # a detector may make a model per detection
            self._models.clear()
        self._models[key] = (model, ours, order)
        return ours, order

    def model_to_stonesoup(
        self, model: MeasurementModel, R: NDArray[np.float64]
    ) -> tuple[Any, NDArray[np.intp]]:
        """The Stone Soup model of this package's ``model`` with noise ``R``, and the order of
        Stone Soup's z in this z (z_there = z_here[order])."""
        names = self.stonesoup_state
        assert names is not None
        index = {n: i for i, n in enumerate(names)}
        model = model.for_state(self.layout)
        d = self.layout.dim
        if isinstance(model, LinearMeasurement):
            H = np.asarray(model.H)
            cols = np.argmax(H != 0.0, axis=1)
            if not (np.all(H[np.arange(len(H)), cols] == 1.0) and np.count_nonzero(H) == len(H)):
                raise InputError(
                    f"model {model.name!r}: only an H that selects state entries is a "
                    "LinearGaussian",
                    "detection.model",
                )
            mapping = tuple(index[self.layout.names[c]] for c in cols)
            out = LinearGaussian(ndim_state=d, mapping=mapping, noise_covar=CovarianceMatrix(R))
            return out, np.arange(len(mapping), dtype=np.intp)
        if isinstance(model, RangeBearing):
            order = np.array([1, 0], dtype=np.intp)
            out = CartesianToBearingRange(
                ndim_state=d,
                mapping=(index["x"], index["y"]),
                noise_covar=CovarianceMatrix(np.asarray(R)[np.ix_(order, order)]),
                translation_offset=StateVector(list(model.position)),
            )
            return out, order
        raise InputError(
            f"no Stone Soup model for {type(model).__name__} (known: LinearMeasurement, "
            "RangeBearing)",
            "detection.model",
        )

    # detections
    def detection_from_stonesoup(self, detection: StoneSoupDetection) -> Detection:
        """This package's detection of a Stone Soup one: z, R (the model's covariance), the
        model, the time, ``origin`` CLUTTER for Stone Soup's ``Clutter`` (None otherwise) and
        the metadata as ``attributes``."""
        model, order = self.model_from_stonesoup(detection.measurement_model)
        z = _floats(detection.state_vector)[order]
        R = np.asarray(detection.measurement_model.covar(), dtype=float)[np.ix_(order, order)]
        return Detection(
            z,
            R,
            model,
            time=self.seconds(detection.timestamp),
            origin=CLUTTER if isinstance(detection, Clutter) else None,
            attributes=dict(detection.metadata) if detection.metadata else None,
        )

    def detection_to_stonesoup(self, detection: Detection) -> StoneSoupDetection:
        """The Stone Soup detection of this package's one (``Clutter`` for origin CLUTTER), with
        its own measurement model (``noise_covar`` = R) and ``attributes`` as metadata."""
        ss_model, order = self.model_to_stonesoup(detection.model, detection.R)
        kind = Clutter if detection.origin == CLUTTER else StoneSoupDetection
        return kind(
            StateVector(np.asarray(detection.z, dtype=float)[order]),
            timestamp=self.timestamp(detection.time),
            measurement_model=ss_model,
            metadata=dict(detection.attributes) if detection.attributes else {},
        )

    # ground truth
    def truths_from_stonesoup(
        self, paths: Iterable[GroundTruthPath]
    ) -> dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]]:
        """Each path's ``(times (k,), states (k, d))`` by its id, the states in this order."""
        out = {}
        for path in paths:
            times = np.array([self.seconds(s.timestamp) for s in path.states], dtype=float)
            states = np.array([self.from_stonesoup_state(s.state_vector) for s in path.states])
            out[path.id] = (times, states.reshape(len(times), self.layout.dim))
        return out

    def truths_to_stonesoup(
        self, truths: Mapping[str, tuple[NDArray[np.float64], NDArray[np.float64]]]
    ) -> list[GroundTruthPath]:
        """Stone Soup's ground truth paths of ``{id: (times (k,), states (k, d))}``."""
        return [
            GroundTruthPath(
                [
                    GroundTruthState(StateVector(self.to_stonesoup_state(x)), self.timestamp(t))
                    for t, x in zip(times, states, strict=True)
                ],
                id=str(key),
            )
            for key, (times, states) in truths.items()
        ]

    # tracks
    def track_to_stonesoup(self, snapshots: Sequence[Track]) -> StoneSoupTrack:
        """One track's snapshots over time (``Track`` values of one id) as a Stone Soup
        ``Track`` of :class:`TrackerState` (id the track's id as a string)."""
        if not snapshots:
            raise InputError("a track needs at least one snapshot", "snapshots")
        states = [
            TrackerState(
                StateVector(self.to_stonesoup_state(s.state)),
                CovarianceMatrix(self.to_stonesoup_state(s.covariance)),
                timestamp=self.timestamp(s.time),
                lifecycle=_lifecycle(s),
            )
            for s in snapshots
        ]
        return StoneSoupTrack(states, id=str(snapshots[0].id))

    def track_from_stonesoup(self, track: StoneSoupTrack, track_id: int | None = None) -> list:
        """A Stone Soup track's states as this package's ``Track`` snapshots, one a state:
        state, covariance and time from the state, the lifecycle fields from its ``lifecycle``
        (:class:`TrackerState`, :class:`TrackerUpdate`, :class:`TrackerPrediction`; otherwise
        confirmed, counts 0). The id: ``track_id``, else the track's id if it is an integer."""
        if track_id is None:
            try:
                track_id = int(track.id)
            except ValueError:
                raise InputError(
                    f"track id {track.id!r} is not an integer: give track_id", "track_id"
                ) from None
        out = []
        for s in track.states:
            life = getattr(s, "lifecycle", None) or {}
            out.append(
                Track(
                    id=track_id,
                    status=_STATUS[life.get("status", "confirmed")],
                    time=self.seconds(s.timestamp),
                    state=self.from_stonesoup_state(s.state_vector),
                    covariance=self.from_stonesoup_state(s.covar),
                    hits=life.get("hits", 0),
                    misses=life.get("misses", 0),
                    consecutive_misses=life.get("consecutive_misses", 0),
                    age=life.get("age", 0),
                    score=life.get("score", math.nan),
                    detection=life.get("detection", -1),
                    birth_time=life.get("birth_time", math.nan),
                    layout=self.layout,
                )
            )
        return out


def _sort_key(detection: StoneSoupDetection) -> tuple:
    model = detection.measurement_model
    return (type(model).__name__, tuple(_floats(detection.state_vector).tolist()))


def scan_order(detections: Iterable[StoneSoupDetection]) -> list[StoneSoupDetection]:
    """The detections of a scan in the order :class:`EngineTracker` gives them to the engine:
    by model type, then by measurement values (a set's own order depends on the objects'
    addresses; this one makes a run repeatable)."""
    return sorted(detections, key=_sort_key)


# -- the tracker --------------------------------------------------------------------------------
class EngineTracker(StoneSoupTracker):
    """A Stone Soup ``Tracker`` whose scans run on :class:`tracker.Tracker`.

    It reads ``detector`` (an iterable of ``(datetime, set of Detection)``, each detection with
    its measurement model: ``LinearGaussian`` or ``CartesianToBearingRange``) and yields
    ``(datetime, set of Track)`` per scan, as Stone Soup's trackers do. ``engine`` is the
    configured tracker (motion, strategy, params, lifecycle, initiation as this package's
    objects; default ``tracker.Tracker()``). Each scan is one ``engine.step`` at the seconds
    since ``epoch`` (default: the first scan's time), with the detections in
    :func:`scan_order`.

    Each Stone Soup track (id: the engine's track id as a string) holds one state per scan
    from its birth: a :class:`TrackerUpdate` (a ``GaussianStateUpdate``) when the engine
    reports a detection for it (``Track.detection >= 0``), whose ``hypothesis`` names that
    detection and, for a track of an earlier scan, the engine filter's prediction of its
    previous state; a :class:`TrackerPrediction` otherwise. The state is always the engine's
    (under ``jpda`` the soft update). ``tracks`` are the confirmed ones (every live one with
    ``confirmed_only=False``); a track the engine deletes leaves the set. Stone Soup's states
    are in ``stonesoup_state`` order (default :func:`stonesoup_order` of the engine's layout).
    """

    detector: Any = Property(default=None, doc="The detector: (time, set of Detection) per scan")
    engine: Tracker = Property(default=None, doc="The tracker.Tracker that runs the scans")
    stonesoup_state: tuple = Property(default=None, doc="Stone Soup's state entry names")
    epoch: datetime.datetime = Property(default=None, doc="Time 0 (default: the first scan)")
    confirmed_only: bool = Property(default=True, doc="Yield only confirmed tracks")

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        if self.engine is None:
            self.engine = Tracker()
        if not isinstance(self.engine, Tracker):
            raise InputError("engine must be a tracker.Tracker", "engine")
        self._conversion: Conversion | None = None
        self._live: dict[int, StoneSoupTrack] = {}
        self._detector_iter: Iterator | None = None
        self.last_scan: list[StoneSoupDetection] = []

    @property
    def conversion(self) -> Conversion:
        """The :class:`Conversion` of the run (set at the first scan, or from ``epoch``)."""
        if self._conversion is None:
            if self.epoch is None:
                raise InputError("no scan yet and no epoch", "epoch")
            self._conversion = Conversion(self.engine.layout, self.stonesoup_state, self.epoch)
        return self._conversion

    @property
    def tracks(self) -> set[StoneSoupTrack]:
        live = self._live.values()
        if not self.confirmed_only:
            return set(live)
        return {t for t in live if t.state.lifecycle["status"] == "confirmed"}

    def __iter__(self) -> Iterator[tuple[datetime.datetime, set[StoneSoupTrack]]]:
        if self.detector is None:
            raise AttributeError("a detector is needed to iterate over the tracker")
        self._detector_iter = iter(self.detector)
        return self

    def __next__(self) -> tuple[datetime.datetime, set[StoneSoupTrack]]:
        if self._detector_iter is None:
            iter(self)
        assert self._detector_iter is not None
        time, detections = next(self._detector_iter)
        return self.update_tracker(time, detections)

    def update_tracker(
        self, time: datetime.datetime, detections: Iterable[StoneSoupDetection]
    ) -> tuple[datetime.datetime, set[StoneSoupTrack]]:
        """One scan: the detections at ``time`` through the engine; returns (time, tracks)."""
        if self._conversion is None and self.epoch is None:
            self.epoch = time
        conv = self.conversion
        scan = scan_order(detections)
        t = conv.seconds(time)
        ours = [conv.detection_from_stonesoup(d) for d in scan]
        previous = {i: tr.state for i, tr in self._live.items()}
        snapshots = self.engine.step(t, ours)
        live: dict[int, StoneSoupTrack] = {}
        for snap in snapshots:
            sv = StateVector(conv.to_stonesoup_state(snap.state))
            P = CovarianceMatrix(conv.to_stonesoup_state(snap.covariance))
            life = _lifecycle(snap)
            prior = previous.get(snap.id)
            prediction = None if prior is None else self._prediction(prior, t, time)
            if snap.detection >= 0:
                hyp = SingleHypothesis(prediction, scan[snap.detection])
                state: GaussianState = TrackerUpdate(sv, P, hyp, time, lifecycle=life)
            else:
                state = TrackerPrediction(sv, P, timestamp=time, lifecycle=life)
            track = self._live.get(snap.id)
            if track is None:
                track = StoneSoupTrack(id=str(snap.id))
            track.append(state)
            live[snap.id] = track
        self._live = live
        self.last_scan = scan
        return time, self.tracks

    def _prediction(
        self, prior: GaussianState, t: float, time: datetime.datetime
    ) -> GaussianStatePrediction | None:
        """The engine filter's prediction of a track's previous state to ``t`` (None for IMM
        tracks, whose prediction is per model)."""
        engine = self.engine
        if engine.imm is not None:
            return None
        conv = self.conversion
        x = conv.from_stonesoup_state(prior.state_vector)[None]
        P = conv.from_stonesoup_state(prior.covar)[None]
        dt = t - conv.seconds(prior.timestamp)
        xp, Pp = engine.filter.predict(engine.motion, x, P, dt)  # type: ignore[arg-type]
        return GaussianStatePrediction(
            StateVector(conv.to_stonesoup_state(xp[0])),
            CovarianceMatrix(conv.to_stonesoup_state(Pp[0])),
            timestamp=time,
        )
