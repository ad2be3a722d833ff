"""Measurement models: linear H (the paper's H1, H2, H11, 3-D position ``xyz``, 2-D position and
velocity ``xy-vxvy``, or any matrix), range-bearing (2-D) and range-azimuth-elevation (3-D).

Every detection carries its own model and its own covariance R, so one scan may mix 1-D and 2-D
detections and linear and nonlinear sensors (docs/architecture.md, "One scan"). Models are frozen,
hashable values: detections that share a model are grouped and processed as one batch.

All functions are vectorised over leading dimensions of the state ``x (..., d)``. A model is
defined on a state layout (:class:`~tracker.filters.state.StateLayout`; the paper's
``[x, y, vx, vy]`` unless it says otherwise) and is bound to the tracker's own state by
:meth:`MeasurementModel.for_state`: H1 measures the entries named x and y of whatever state
the motion model has, so one detection type serves 2-D and 3-D trackers alike.

Angles are in radians. In 2-D the bearing, and in 3-D the azimuth, is measured from the +x axis
towards +y (counter-clockwise seen from above); the elevation is measured from the horizontal
x-y plane, positive up (+z).

The protocol is in :mod:`~tracker.filters.measurement.protocol`, the linear models in
:mod:`~tracker.filters.measurement.linear`, the range-bearing and range-azimuth-elevation
sensors in :mod:`~tracker.filters.measurement.polar`.
"""

from tracker.filters.measurement.linear import (
    H1,
    H2,
    H11,
    NAMED_MODELS,
    XY_VXVY,
    XYZ,
    LinearMeasurement,
    measurement_model,
)
from tracker.filters.measurement.polar import RangeAzimuthElevation, RangeBearing
from tracker.filters.measurement.protocol import MeasurementModel, is_measurement_model
from tracker.filters.state import CV_2D, CV_3D

__all__ = [
    "CV_2D",
    "CV_3D",
    "H1",
    "H2",
    "H11",
    "NAMED_MODELS",
    "XY_VXVY",
    "XYZ",
    "LinearMeasurement",
    "MeasurementModel",
    "is_measurement_model",
    "RangeAzimuthElevation",
    "RangeBearing",
    "measurement_model",
]
