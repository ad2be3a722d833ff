"""tracker: multi-object tracking with the association log-likelihood distance.

The public API::

    from tracker import Tracker, Detection
    tracker = Tracker(strategy="gnn-assoll")  # or "gnn-maha", "mht"
    tracks = tracker.step(t, [Detection.make(z, R), ...])
"""

from typing import TYPE_CHECKING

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
from tracker.errors import (
    DetectionError,
    InputError,
    NoHypothesisError,
    OptionError,
    ScenarioError,
    TrackerError,
)
from tracker.filters.gaussian import ExtendedKalmanFilter, Filter
from tracker.filters.imm import ImmModels
from tracker.filters.measurement import (
    H1,
    H2,
    H11,
    XYZ,
    LinearMeasurement,
    MeasurementModel,
    RangeAzimuthElevation,
    RangeBearing,
    measurement_model,
)
from tracker.filters.motion import (
    Combined,
    ConstantAcceleration,
    ConstantVelocity,
    CoordinatedTurn,
    KnownTurnRate,
    LinearMotion,
    MotionModel,
    OrnsteinUhlenbeck,
    Singer,
)
from tracker.filters.registry import make_filter
from tracker.filters.state import CV_2D, CV_3D, StateLayout
from tracker.filters.unscented import UnscentedKalmanFilter
from tracker.lifecycle import (
    CovarianceLimit,
    HistoryLogic,
    OnePointInitiation,
    ScoreLogic,
    TwoPointInitiation,
)
from tracker.metrics import GospaResult, gospa, ospa
from tracker.pose import Pose
from tracker.strategies import make_strategy, register_strategy, strategy_names
from tracker.types import CLUTTER, Detection, Track, TrackStatus
from tracker.version import __version__ as __version__

if TYPE_CHECKING:
    from tracker.mht.strategy import MhtStrategy


def __getattr__(name: str) -> object:
    """The MHT strategy's class, imported on first use (``import tracker`` stays light)."""
    if name == "MhtStrategy":
        from tracker.mht.strategy import MhtStrategy

        return MhtStrategy
    raise AttributeError(f"module 'tracker' has no attribute {name!r}")


__all__ = [
    "CLUTTER",
    "CV_2D",
    "CV_3D",
    "FALSE_TRACK",
    "H1",
    "H11",
    "H2",
    "NEW_TRACK",
    "XYZ",
    "Assignment",
    "AssociationParams",
    "AssociationStrategy",
    "Combined",
    "ConstantAcceleration",
    "ConstantVelocity",
    "CoordinatedTurn",
    "CovarianceLimit",
    "Detection",
    "DetectionError",
    "NoHypothesisError",
    "Pose",
    "ExtendedKalmanFilter",
    "Filter",
    "GnnAssoLL",
    "GnnMahalanobis",
    "GospaResult",
    "HistoryLogic",
    "InputError",
    "KnownTurnRate",
    "OptionError",
    "LinearMeasurement",
    "LinearMotion",
    "MeasurementModel",
    "MhtStrategy",
    "MotionModel",
    "ImmModels",
    "OnePointInitiation",
    "RangeAzimuthElevation",
    "RangeBearing",
    "ScenarioError",
    "ScoreLogic",
    "OrnsteinUhlenbeck",
    "Singer",
    "StateLayout",
    "Track",
    "TrackStatus",
    "Tracker",
    "TrackerError",
    "TwoPointInitiation",
    "UnscentedKalmanFilter",
    "asso_ll_sq",
    "full_assoll_matrix",
    "gate_threshold",
    "gospa",
    "k_best_assignments",
    "make_filter",
    "make_strategy",
    "mahalanobis_sq",
    "measurement_model",
    "ospa",
    "register_strategy",
    "strategy_names",
    "truncated_assoll_matrix",
]
