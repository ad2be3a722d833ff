"""tracker: multi-object tracking with the association log-likelihood distance.

The public API::

    from tracker import Tracker, Detection
    tracker = Tracker(strategy="gnn-assoll")  # or "gnn-maha", "mht"
    tracks = tracker.step(t, [Detection.make(z, R), ...])
"""

from tracker.association.assoll import GnnAssoLL, full_assoll_matrix, truncated_assoll_matrix
from tracker.association.distances import asso_ll_sq, gate_threshold, mahalanobis_sq
from tracker.association.gnn import GnnMahalanobis
from tracker.association.murty import k_best_assignments
from tracker.association.strategy import (
    FALSE_TRACK,
    NEW_TRACK,
    Assignment,
    AssociationParams,
    AssociationStrategy,
)
from tracker.core import Tracker
from tracker.errors import DetectionError, InputError, OptionError, ScenarioError, TrackerError
from tracker.filters.measurement import (
    H1,
    H2,
    H11,
    LinearMeasurement,
    MeasurementModel,
    RangeBearing,
    measurement_model,
)
from tracker.filters.motion import ConstantVelocity
from tracker.lifecycle import (
    CovarianceLimit,
    HistoryLogic,
    OnePointInitiation,
    ScoreLogic,
    TwoPointInitiation,
)
from tracker.metrics import GospaResult, gospa, ospa
from tracker.mht.strategy import MhtStrategy
from tracker.strategies import make_strategy, register_strategy, strategy_names
from tracker.types import CLUTTER, Detection, Track, TrackStatus
from tracker.version import __version__ as __version__

__all__ = [
    "CLUTTER",
    "FALSE_TRACK",
    "H1",
    "H11",
    "H2",
    "NEW_TRACK",
    "Assignment",
    "AssociationParams",
    "AssociationStrategy",
    "ConstantVelocity",
    "CovarianceLimit",
    "Detection",
    "DetectionError",
    "GnnAssoLL",
    "GnnMahalanobis",
    "GospaResult",
    "HistoryLogic",
    "InputError",
    "OptionError",
    "LinearMeasurement",
    "MeasurementModel",
    "MhtStrategy",
    "OnePointInitiation",
    "RangeBearing",
    "ScenarioError",
    "ScoreLogic",
    "Track",
    "TrackStatus",
    "Tracker",
    "TrackerError",
    "TwoPointInitiation",
    "asso_ll_sq",
    "full_assoll_matrix",
    "gate_threshold",
    "gospa",
    "k_best_assignments",
    "make_strategy",
    "mahalanobis_sq",
    "measurement_model",
    "ospa",
    "register_strategy",
    "strategy_names",
    "truncated_assoll_matrix",
]
