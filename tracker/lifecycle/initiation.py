"""Track initiation: the state and covariance of a track born from detections.

Both work on any state (the scan's ``state``, the motion model's): they set the entries that
the layout names as positions and velocities, and give every other entry (accelerations, a
turn rate) a zero mean and its prior standard deviation.

One-point initiation (:class:`OnePointInitiation`): a Kalman update of a wide prior. The prior
is centred on the detection's position guess (the model's inverse: z for H1, the minimum-norm
solution for other linear models, polar-to-Cartesian for range-bearing) with zero velocity,
covariance diag(sigma_p^2 per position, sigma_v^2 per velocity, ...) (for the paper's state
diag(sigma_p^2, sigma_p^2, sigma_v^2, sigma_v^2)); the update with z and R then takes
what the detection measures from it and leaves the unmeasured components (velocity, the unseen
axis of a 1-D detection) at the prior. For range-bearing the update is linearised at the guess,
where the residual is zero; a detection of range 0 (the target at the sensor, where the bearing
and the Jacobian are undefined) starts a track at the sensor position with the prior covariance.

Two-point initiation (:class:`TwoPointInitiation`): velocity from differencing the positions of
two detections of consecutive scans; see its docstring for the exact semantics.
"""

from tracker.lifecycle.one_point import OnePointInitiation
from tracker.lifecycle.prior import prior_variances
from tracker.lifecycle.two_point import (
    TwoPointInitiation,
    pair_by_speed,
    position_estimate,
    two_point_state,
)

__all__ = [
    "OnePointInitiation",
    "TwoPointInitiation",
    "pair_by_speed",
    "position_estimate",
    "prior_variances",
    "two_point_state",
]
