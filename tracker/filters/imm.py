"""The interacting multiple model (IMM) filter, batched over tracks (H. A. P. Blom and
Y. Bar-Shalom, "The interacting multiple model algorithm for systems with Markovian switching
coefficients", IEEE Trans. AC 33(8), 1988; Bar-Shalom, Li, Kirubarajan, *Estimation with
Applications to Tracking and Navigation*, 2001, sec. 11.6; docs/imm.md).

A track is r Gaussian estimates, one per motion model of an :class:`ImmModels` set, each kept
in the set's common state, and the probabilities mu_j of the modes (:class:`ImmTracks`, mu as
ln mu). One cycle:

1. **Mixing** (:func:`mixing`, :func:`mix`): c_j = sum_i p_ij mu_i (the predicted mode
   probabilities), mu_{i|j} = p_ij mu_i / c_j, and every model starts from the mixture of all
   models' estimates weighted by mu_{i|j}, with the spread of their means;
2. **Prediction** (:func:`predict_models`): every model's mixed estimate moved down to its own
   state, predicted by the :class:`~tracker.filters.gaussian.Filter` (ekf or ukf) with its own
   motion model, and moved back up; :func:`predict` is 1 then 2;
3. **Projection** (:func:`project`): every model's predicted measurement and covariance
   (:class:`~tracker.filters.imm_likelihood.ImmProjection`); the mixture likelihood of
   detections and the moment-matched measurement follow from it
   (:mod:`tracker.filters.imm_likelihood`);
4. **Update** (:func:`update`): every model updated with the detection by the filter, the
   mode probabilities mu_j proportional to c_j Lambda_j, Lambda_j = N(z; z_j, S_j);
5. **Output** (:func:`combine`): the moment-matched estimate of the mixture.

A scan without a detection for a track leaves it at its prediction: the models' predicted
estimates and the predicted mode probabilities c_j (the miss has the same likelihood
1 - P_D P_G under every mode, so it does not change them; docs/imm.md, "Missed detection").

Shapes: ``x (N, r, d)``, ``P (N, r, d, d)``, ``log_mu (N, r)`` with d the common state's
dimension; K rows of an update, one per (track, detection) pair.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tracker.filters import kalman
from tracker.filters.gaussian import ExtendedKalmanFilter, Filter
from tracker.filters.imm_likelihood import (
    ImmProjection,
    PairLikelihood,
    dense_log_likelihood,
    logsumexp,
    mixture_asso_ll,
    mixture_covariance,
    mode_log_posterior,
    moment_matched_measurement,
    pair_likelihoods,
)
from tracker.filters.imm_models import (
    ImmModels,
    StateMap,
    check_mode_probabilities,
    check_transition,
    model_rows,
    state_map,
    to_common,
    to_common_into,
    to_model,
    transition_from_sojourn,
    union_state,
)
from tracker.filters.measurement import LinearMeasurement, MeasurementModel
from tracker.linalg import symmetrize

__all__ = [
    "ImmModels",
    "ImmProjection",
    "ImmTracks",
    "PairLikelihood",
    "StateMap",
    "check_mode_probabilities",
    "check_transition",
    "combine",
    "dense_log_likelihood",
    "logsumexp",
    "mix",
    "mix_tracks",
    "mixing",
    "mixture_asso_ll",
    "mode_log_posterior",
    "moment_matched_measurement",
    "pair_likelihoods",
    "predict",
    "predict_models",
    "project",
    "start_tracks",
    "state_map",
    "to_common",
    "to_model",
    "transition_from_sojourn",
    "union_state",
    "update",
]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ImmTracks:
    """N IMM tracks: every model's mean ``x (N, r, d)`` and covariance ``P (N, r, d, d)`` in
    the common state, and the mode log-probabilities ``log_mu (N, r)`` (-inf: a mode that is
    impossible)."""

    x: Array
    P: Array
    log_mu: Array

    @property
    def n(self) -> int:
        """The number of tracks N."""
        return int(self.x.shape[0])

    @property
    def r(self) -> int:
        """The number of models r."""
        return int(self.x.shape[1])

    @property
    def mu(self) -> Array:
        """The mode probabilities, shape (N, r)."""
        return np.exp(self.log_mu)

    def take(self, rows: ArrayLike) -> ImmTracks:
        """The tracks ``rows`` (indices or a mask), in that order."""
        rows = np.asarray(rows)
        return ImmTracks(self.x[rows], self.P[rows], self.log_mu[rows])

    def model(self, j: int, models: ImmModels) -> tuple[Array, Array]:
        """Model j's estimates in its own state: ``(x (N, d_j), P (N, d_j, d_j))``."""
        return to_model(models.maps[j], self.x[:, j], self.P[:, j])


def start_tracks(
    models: ImmModels, x: ArrayLike, P: ArrayLike, log_mu: ArrayLike | None = None
) -> ImmTracks:
    """N new IMM tracks from estimates in the common state, ``x (N, d)``, ``P (N, d, d)``
    (an initiation's): every model starts from them, the entries it lacks at their fill prior;
    the mode log-probabilities are ``log_mu`` ((r,) or (N, r)), by default ln of the set's
    ``initial``."""
    x = np.asarray(x, dtype=float)
    P = np.asarray(P, dtype=float)
    per_model = [to_common(m, *to_model(m, x, P)) for m in models.maps]
    lm = models.log_initial if log_mu is None else np.asarray(log_mu, dtype=float)
    return ImmTracks(
        np.stack([p[0] for p in per_model], axis=1),
        np.stack([p[1] for p in per_model], axis=1),
        np.array(np.broadcast_to(lm, (x.shape[0], models.r))),
    )


def mixing(log_mu: Array, log_T: Array) -> tuple[Array, Array]:
    """The mixing of Blom & Bar-Shalom (1988) in the log domain, for mode log-probabilities
    ``log_mu (N, r)`` and ln of the transition matrix ``log_T (r, r)``:
    ``(log_c (N, r), log_w (N, r, r))`` with

        c_j = sum_i p_ij mu_i,  w[n, i, j] = mu_{i|j} = p_ij mu_i / c_j.

    A mode j that nothing can reach (c_j = 0) mixes from itself alone (mu_{i|j} = 1 for i = j,
    0 otherwise), so that its estimate stays defined."""
    a = log_T[None, :, :] + log_mu[:, :, None]  # ln p_ij + ln mu_i
    log_c = logsumexp(a, axis=1)
    with np.errstate(invalid="ignore"):
        log_w = a - log_c[:, None, :]
    dead = np.isneginf(log_c)
    if dead.any():
        with np.errstate(divide="ignore"):
            own = np.log(np.eye(log_T.shape[0]))
        log_w = np.where(dead[:, None, :], own[None], log_w)
    return log_c, log_w


def mix(x: Array, P: Array, log_w: Array) -> tuple[Array, Array]:
    """Every model's mixed estimate (Blom & Bar-Shalom 1988; docs/imm.md, "Mixing"), from
    ``x (N, r, d)``, ``P (N, r, d, d)`` and the mixing weights ``log_w (N, r, r)`` of
    :func:`mixing`:

        x0_j = sum_i mu_{i|j} x_i,
        P0_j = sum_i mu_{i|j} (P_i + (x_i - x0_j)(x_i - x0_j)^T),

    ``(x0 (N, r, d), P0 (N, r, d, d))``, P0 symmetric."""
    w = np.swapaxes(np.exp(log_w), 1, 2)  # (N, j, i): mu_{i|j}
    return w @ x, symmetrize(mixture_covariance(w, P[:, None], x[:, None]))


def mix_tracks(models: ImmModels, tracks: ImmTracks, dt: float) -> ImmTracks:
    """Step 1 of the module docstring over ``dt``: the mixed estimates with the predicted
    mode log-probabilities ln c_j. At dt = 0 the modes do not switch: ``tracks`` itself."""
    if float(dt) == 0.0:
        return tracks
    log_c, log_w = mixing(tracks.log_mu, models.log_transition(dt))
    x0, P0 = mix(tracks.x, tracks.P, log_w)
    return ImmTracks(x0, P0, log_c)


def predict_models(models: ImmModels, filt: Filter, tracks: ImmTracks, dt: float) -> ImmTracks:
    """Step 2 of the module docstring: every model's estimate predicted by ``dt`` with its
    motion model by ``filt``, in its own state; the mode probabilities unchanged."""
    x = np.empty(tracks.x.shape)
    P = np.empty(tracks.P.shape)
    for j, (motion, m) in enumerate(zip(models.motions, models.maps, strict=True)):
        xj, Pj = to_model(m, tracks.x[:, j], tracks.P[:, j])
        xj, Pj = filt.predict(motion, xj, Pj, dt)
        to_common_into(m, xj, Pj, x[:, j], P[:, j])
    return ImmTracks(x, P, tracks.log_mu)


def predict(models: ImmModels, filt: Filter, tracks: ImmTracks, dt: float) -> ImmTracks:
    """The IMM prediction by ``dt``: mixing, then every model's prediction (steps 1-2 of the
    module docstring). Its ``log_mu`` are the predicted ln c_j, which are also the mode
    probabilities after a scan without a detection."""
    return predict_models(models, filt, mix_tracks(models, tracks, dt), dt)


def project(
    models: ImmModels, filt: Filter, meas: MeasurementModel, tracks: ImmTracks
) -> ImmProjection:
    """Every predicted model's measurement by ``filt`` (``meas`` bound to each model's state):
    z_j (N, r, n) and C_j (N, r, n, n) without R, with the tracks' ln c_j (step 3)."""
    z, C = [], []
    for j, (motion, m) in enumerate(zip(models.motions, models.maps, strict=True)):
        xj, Pj = to_model(m, tracks.x[:, j], tracks.P[:, j])
        bound = meas.for_state(motion.state)
        cols = _selected(filt, bound, Pj)
        if cols is None:
            zj, Cj = filt.project(bound, xj, Pj)
        else:  # the ekf's h(x^-) and H P^- H^T, the latter the entries of P^- that H picks
            zj, Cj = bound.h(xj), symmetrize(Pj[..., cols[:, None], cols[None, :]])
        z.append(np.broadcast_to(zj, (tracks.n, meas.dim)))
        C.append(np.broadcast_to(Cj, (tracks.n, meas.dim, meas.dim)))
    return ImmProjection(np.stack(z, axis=1), np.stack(C, axis=1), tracks.log_mu, meas.residual)


def update(
    models: ImmModels,
    filt: Filter,
    meas: MeasurementModel,
    tracks: ImmTracks,
    pairs: PairLikelihood,
    z: ArrayLike,
    R: ArrayLike,
) -> ImmTracks:
    """The update of (track, detection) pairs (step 4): ``tracks`` the predicted tracks,
    ``pairs`` their :func:`~tracker.filters.imm_likelihood.pair_likelihoods` for detections
    ``z (K, n)``, ``R (K, n, n)`` (or one (n, n)). One row per pair: every model updated by
    ``filt`` from the pair's factor of S_j, and ln mu_j = ln c_j + ln Lambda_j - ln sum_i c_i
    Lambda_i (:func:`~tracker.filters.imm_likelihood.mode_log_posterior`)."""
    k = pairs.track.size
    z = np.asarray(z, dtype=float)
    R = np.broadcast_to(np.asarray(R, dtype=float), (k, meas.dim, meas.dim))
    x = np.empty((k,) + tracks.x.shape[1:])
    P = np.empty((k,) + tracks.P.shape[1:])
    for j, (motion, m) in enumerate(zip(models.motions, models.maps, strict=True)):
        xj, Pj = model_rows(m, tracks.x, tracks.P, pairs.track, j)
        bound = meas.for_state(motion.state)
        cols = _selected(filt, bound, Pj)
        if cols is None:
            xj, Pj = filt.update(bound, xj, Pj, z, R, pairs.L[:, j], pairs.y[:, j])
        else:  # the ekf's update, H P and I - K H taken rather than multiplied
            xj, Pj = kalman.update_selected(xj, Pj, cols, R, pairs.L[:, j], pairs.y[:, j])
        to_common_into(m, xj, Pj, x[:, j], P[:, j])
    log_c = np.take(tracks.log_mu, pairs.track, axis=0)
    log_mu = mode_log_posterior(log_c, pairs.log_model, pairs.log_lik)
    return ImmTracks(x, P, log_mu)


def _selected(filt: Filter, meas: MeasurementModel, P: Array) -> NDArray[np.intp] | None:
    """The columns that ``meas`` picks when ``filt`` is the ekf, ``meas`` a linear model whose H
    is a selection matrix (:func:`tracker.filters.kalman.selection`) and the sum of ``P``'s
    entries is finite (so is every entry): then the ekf's products with H are those entries of
    P exactly (each sum has one term that is not a zero), which :func:`project` and
    :func:`update` take instead of multiplying. None otherwise (the filter's own projection
    and update)."""
    if type(filt) is not ExtendedKalmanFilter or not isinstance(meas, LinearMeasurement):
        return None
    cols = kalman.selection(meas.H)
    if cols is None or not np.isfinite(np.sum(P)):  # a sum of finite entries, or not finite
        return None
    return cols


def combine(tracks: ImmTracks) -> tuple[Array, Array]:
    """The moment-matched estimate of every track's mixture (step 5; docs/imm.md,
    "Combination"): x = sum_j mu_j x_j, P = sum_j mu_j (P_j + (x_j - x)(x_j - x)^T),
    ``(x (N, d), P (N, d, d))``, P symmetric. For r = 2 the mean is written out,
    mu_1 x_1 + mu_2 x_2 (the product's terms in its order)."""
    mu = tracks.mu
    if tracks.r == 2:
        x = mu[:, 0, None] * tracks.x[:, 0]
        x += mu[:, 1, None] * tracks.x[:, 1]
    else:
        x = (mu[:, None, :] @ tracks.x)[:, 0]
    return x, symmetrize(mixture_covariance(mu, tracks.P, tracks.x))
