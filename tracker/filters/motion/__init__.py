"""Motion models: Gaussian transition models x(t + dt) = f(x(t), dt) + w, w ~ N(0, Q(dt)), each
a component that declares its state (:class:`~tracker.filters.state.StateLayout`).

Built in (SI units; ``k`` is the number of axes of a model's ``axes`` string, e.g. 2 for
``"xy"``):

* :class:`ConstantVelocity` -- nearly constant velocity (white-noise acceleration), the model of
  the paper's appendix; state ``[positions, velocities]``, e.g. ``[x, y, vx, vy]`` (paper
  eq_state_vector) or ``[x, y, z, vx, vy, vz]``;
* :class:`ConstantAcceleration` -- nearly constant acceleration (white-noise jerk, or the
  discrete Wiener-process acceleration); state ``[positions, velocities, accelerations]``;
* :class:`Singer` -- acceleration as a first-order Gauss-Markov process (Singer 1970); state as
  ConstantAcceleration's;
* :class:`OrnsteinUhlenbeck` -- velocity as a first-order Gauss-Markov process (bounded
  velocity spread over long coasts); state as ConstantVelocity's;
* :class:`KnownTurnRate` -- coordinated turn at a known rate (linear); state ``[x, y, vx, vy]``;
* :class:`CoordinatedTurn` -- coordinated turn with the turn rate in the state (nonlinear);
  state ``[x, y, vx, vy, omega]``;
* :class:`Combined` -- independent blocks side by side (e.g. a turn in x-y with a vertical
  constant-velocity block ``[z, vz]``);
* :class:`LinearMotion` -- a linear model from the user's F(dt) and Q(dt).

All of them are frozen dataclasses, equal and hashed by their parameters, and keep F(dt) and
Q(dt) of the last few dt (read-only arrays): a tracker steps with one or two dt.
:func:`check_motion_model` checks any object that claims to be a motion model (the tracker calls
it once, at construction).

One module a job: :mod:`~tracker.filters.motion.protocol` (:class:`MotionModel`,
:func:`check_motion_model`), :mod:`~tracker.filters.motion.params` (the parameters' checks),
:mod:`~tracker.filters.motion.base` (the F/Q memo and equality), and the models in
:mod:`~tracker.filters.motion.constant` (constant velocity and acceleration),
:mod:`~tracker.filters.motion.singer`, :mod:`~tracker.filters.motion.ornstein`,
:mod:`~tracker.filters.motion.turn` (both turns),
:mod:`~tracker.filters.motion.combined` and :mod:`~tracker.filters.motion.linear`
(:class:`LinearMotion`).

Time steps are ``dt >= 0``. ``dt = 0`` gives F = I and Q = 0 for every built-in model: a second
scan at the same time (another sensor) moves no track and adds no noise. (The discrete
Wiener-process acceleration, ``ConstantAcceleration(V=...)``, adds its increment V at every
step of positive length however short; at dt = 0 there is no step.)

Sources: Y. Bar-Shalom, X. R. Li, T. Kirubarajan, *Estimation with Applications to Tracking and
Navigation* (2001), ch. 6 (white-noise acceleration, Wiener-process acceleration); X. R. Li and
V. P. Jilkov, "Survey of maneuvering target tracking, part I: dynamic models", IEEE Trans. AES
39(4), 2003 (the survey below); R. A. Singer, "Estimating optimal tracking filter performance
for manned maneuvering targets", IEEE Trans. AES 6(4), 1970; Stone Soup 1.9.1
(``stonesoup.models.transition.linear`` and ``.nonlinear``), whose F and Q the tests compare
with ours (tests/test_motion_models.py, fixture tests/data/stonesoup_motion.json).
"""

from tracker.filters.motion.base import MEMO_SIZE
from tracker.filters.motion.combined import Combined
from tracker.filters.motion.constant import (
    STATE_DIM,
    ConstantAcceleration,
    ConstantVelocity,
    ca_transition,
    cv_noise_gain,
    cv_process_noise,
    cv_process_noise_continuous,
    cv_transition,
)
from tracker.filters.motion.linear import LinearMotion
from tracker.filters.motion.ornstein import OU_SERIES_BELOW, OrnsteinUhlenbeck, ou_terms
from tracker.filters.motion.protocol import MotionModel, check_motion_model
from tracker.filters.motion.singer import SINGER_SERIES_BELOW, Singer, singer_terms
from tracker.filters.motion.turn import (
    CT_2D,
    TURN_SERIES_BELOW,
    CoordinatedTurn,
    KnownTurnRate,
    turn_term_derivatives,
    turn_terms,
)

__all__ = [
    "CT_2D",
    "MEMO_SIZE",
    "OU_SERIES_BELOW",
    "SINGER_SERIES_BELOW",
    "STATE_DIM",
    "TURN_SERIES_BELOW",
    "Combined",
    "ConstantAcceleration",
    "ConstantVelocity",
    "CoordinatedTurn",
    "KnownTurnRate",
    "LinearMotion",
    "MotionModel",
    "OrnsteinUhlenbeck",
    "Singer",
    "ca_transition",
    "check_motion_model",
    "cv_noise_gain",
    "cv_process_noise",
    "cv_process_noise_continuous",
    "cv_transition",
    "ou_terms",
    "singer_terms",
    "turn_term_derivatives",
    "turn_terms",
]
