"""Score (sequential probability ratio) track logic: Blackman's track score.

The score of a track is the log ratio of two hypotheses about its detections: "they come from
one target" against "they are all false detections". With the entries of the paper's assignment
matrix (eq_large_assignment_matrix, V_z cancels) the score is a sum of per-scan increments::

    first detection   initial_score = ln(beta_NT V_z) - ln(beta_FD V_z) = ln(beta_NT / beta_FD)
    hit               hit_increment = ln(P_D N(z; h(x^-), S) V_z) - ln(beta_FD V_z)
                                    = ln P_D + ln N(z; h(x^-), S) - ln beta_FD
    miss              miss_increment = ln(1 - P_D) - 0

(beta_NT includes P_D, as in the paper; MATLAB's ln(beta V P_D / P_FA) is the same quantity
with P_FA = beta_FD V and a new-target density without P_D.) A miss with P_D = 1 is impossible:
its increment is -inf and the track is deleted. docs/lifecycle.md has the derivation.

Decisions: a track is confirmed when its score reaches ``confirm_threshold`` and deleted (either
status) when it falls more than ``delete_drop`` below its running maximum. From the SPRT error
probabilities alpha (false confirmation) and beta (false deletion), Wald's thresholds are
T_confirm = ln((1 - beta) / alpha) and T_delete = ln(beta / (1 - alpha)); ``delete_drop`` is
-T_delete = ln((1 - alpha) / beta).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tracker.errors import InputError
from tracker.trackset import CONFIRMED, DELETED, TENTATIVE, TrackSet

if TYPE_CHECKING:
    from tracker.association.strategy import AssociationParams

#: SPRT error probabilities used when neither thresholds nor alpha, beta are given.
DEFAULT_ALPHA = 1e-6
DEFAULT_BETA = 1e-3


def _log(x: ArrayLike) -> NDArray[np.float64] | float:
    with np.errstate(divide="ignore"):
        out = np.log(np.asarray(x, dtype=float))
    return float(out) if out.ndim == 0 else out


def initial_score(beta_nt: ArrayLike, beta_fd: ArrayLike) -> NDArray[np.float64] | float:
    """ln(beta_NT / beta_FD): new-track against false-detection hypothesis of a first detection.

    -inf when beta_NT = 0 (a new track is impossible).
    """
    return _log(beta_nt) - _log(beta_fd)


def hit_increment(
    loglik: ArrayLike, p_d: ArrayLike, beta_fd: ArrayLike
) -> NDArray[np.float64] | float:
    """ln(P_D N(z; h(x^-), S) / beta_FD) = ln P_D + loglik - ln beta_FD.

    ``loglik`` is ln N(z; h(x^-), S) at the prediction (as ``core.update_tracks`` returns it).
    """
    return _log(p_d) + np.asarray(loglik, dtype=float) - _log(beta_fd)


def miss_increment(p_d: ArrayLike) -> NDArray[np.float64] | float:
    """ln(1 - P_D); -inf for P_D = 1 (a miss is impossible)."""
    with np.errstate(divide="ignore"):
        out = np.log1p(-np.asarray(p_d, dtype=float))
    return float(out) if out.ndim == 0 else out


class _ScanTerms(NamedTuple):
    """The scalars of one scan's increments: ln P_D, ln beta_FD, :func:`miss_increment` and
    :func:`initial_score`, each computed by those functions."""

    log_p_d: float
    log_beta_fd: float
    miss: float
    initial: float


@functools.lru_cache(maxsize=64)
def _scan_terms(p_d: float, beta_fd: float, beta_nt: float) -> _ScanTerms:
    """The :class:`_ScanTerms` of P_D, beta_FD and beta_NT, computed once per parameters (not
    in every scan: a numpy log of a scalar costs more than the scan's vector increments)."""
    return _ScanTerms(
        float(_log(p_d)),
        float(_log(beta_fd)),
        float(miss_increment(p_d)),
        float(initial_score(beta_nt, beta_fd)),
    )


@np.errstate(invalid="ignore")
def _drop(top: NDArray[np.float64], score: NDArray[np.float64]) -> NDArray[np.float64]:
    """How far every score fell below its running maximum (nan where both are -inf)."""
    return top - score


def wald_thresholds(alpha: float, beta: float) -> tuple[float, float]:
    """Wald's SPRT thresholds (T_confirm, T_delete) = (ln((1-beta)/alpha), ln(beta/(1-alpha))).

    ``alpha``: probability of confirming a false track; ``beta``: of deleting a true one.
    Needs 0 < alpha, 0 < beta and alpha + beta < 1 (so that T_delete < 0 < T_confirm).
    """
    for key, v in (("alpha", alpha), ("beta", beta)):
        if not (math.isfinite(v) and 0.0 < v < 1.0):
            raise InputError(f"must be in (0, 1), got {v}", key)
    if not alpha + beta < 1.0:
        raise InputError(f"need alpha + beta < 1, got alpha={alpha}, beta={beta}", "alpha")
    return math.log((1.0 - beta) / alpha), math.log(beta / (1.0 - alpha))


@dataclass(frozen=True)
class ScoreLogic:
    """Track-score (SPRT) confirmation and deletion, vectorised over the TrackSet.

    p_d, beta_fd, beta_nt : the association parameters (``AssociationParams``); beta_fd > 0.
    confirm_threshold : confirm a tentative track when its score >= this.
    delete_drop : delete a track when max_score - score > this (> 0).
    confirm_evidence : None, or confirm only a track whose score evidence (the sum of l over
        its detections' scores, :attr:`TrackSet.evidence <tracker.trackset.TrackSet>`) is also
        >= this: the class test of docs/lifecycle.md ("Detection scores").

    A track arriving with score nan (born this scan) starts at ``initial_score``; every other
    track adds ``hit_increment`` (finite log-likelihood) or ``miss_increment`` (nan = missed).
    With detection scores (a tracker with a score model, :mod:`tracker.lifecycle.confidence`)
    the tracker adds each detection's l = ln g_T(s) / g_F(s) to its log-likelihood and gives a
    track born from it l in place of nan: both increments are then those of the
    per-detection density beta_FD exp(-l).
    """

    p_d: float
    beta_fd: float
    beta_nt: float
    confirm_threshold: float
    delete_drop: float
    confirm_evidence: float | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.p_d) and 0.0 < self.p_d <= 1.0):
            raise InputError(f"p_d must be in (0, 1], got {self.p_d}", "p_d")
        if not (math.isfinite(self.beta_fd) and self.beta_fd > 0.0):
            raise InputError(
                f"the score logic needs a finite beta_fd > 0, got {self.beta_fd}",
                "beta_fd",
            )
        if not (math.isfinite(self.beta_nt) and self.beta_nt >= 0.0):
            raise InputError(f"beta_nt must be finite and >= 0, got {self.beta_nt}", "beta_nt")
        if not math.isfinite(self.confirm_threshold):
            raise InputError(
                f"must be finite, got {self.confirm_threshold}",
                "confirm_threshold",
            )
        if not (math.isfinite(self.delete_drop) and self.delete_drop > 0.0):
            raise InputError(f"must be finite and > 0, got {self.delete_drop}", "delete_drop")
        if self.confirm_evidence is not None and not math.isfinite(self.confirm_evidence):
            raise InputError(
                f"must be finite or None, got {self.confirm_evidence}", "confirm_evidence"
            )

    @classmethod
    def from_params(
        cls,
        params: AssociationParams,
        confirm_threshold: float | None = None,
        delete_drop: float | None = None,
        alpha: float | None = None,
        beta: float | None = None,
        confirm_evidence: float | None = None,
    ) -> ScoreLogic:
        """The logic for ``params`` (p_d, beta_fd, beta_nt).

        A threshold given directly wins; a missing one comes from Wald's formulas with
        ``alpha``, ``beta`` (defaults DEFAULT_ALPHA, DEFAULT_BETA).
        """
        a = DEFAULT_ALPHA if alpha is None else float(alpha)
        b = DEFAULT_BETA if beta is None else float(beta)
        t_confirm, t_delete = wald_thresholds(a, b)
        return cls(
            p_d=float(params.p_d),
            beta_fd=float(params.beta_fd),
            beta_nt=float(params.beta_nt),
            confirm_threshold=t_confirm if confirm_threshold is None else float(confirm_threshold),
            delete_drop=-t_delete if delete_drop is None else float(delete_drop),
            confirm_evidence=None if confirm_evidence is None else float(confirm_evidence),
        )

    @property
    def initial(self) -> float:
        """The score of a track after its first detection, ln(beta_NT / beta_FD)."""
        return float(initial_score(self.beta_nt, self.beta_fd))

    def _params(self, params: AssociationParams | None) -> tuple[float, float, float]:
        if params is None:
            return self.p_d, self.beta_fd, self.beta_nt
        if not params.beta_fd > 0.0:
            raise InputError(f"the score logic needs beta_fd > 0, got {params.beta_fd}", "beta_fd")
        return float(params.p_d), float(params.beta_fd), float(params.beta_nt)

    def advance(
        self,
        tracks: TrackSet,
        log_likelihood: NDArray[np.float64],
        params: AssociationParams | None = None,
    ) -> None:
        """Add this scan's increment to every score and update the running maxima."""
        terms = _scan_terms(*self._params(params))
        new = np.isnan(tracks.score)
        hit = ~np.isnan(log_likelihood)
        # hit_increment and miss_increment with the scan's scalars (the same operations)
        hit_inc = terms.log_p_d + np.where(hit, log_likelihood, 0.0) - terms.log_beta_fd
        inc = np.where(hit, hit_inc, terms.miss)
        # a track born this scan (age 1) may come with the log score ratio of its detection
        # (tracker.lifecycle.confidence) in place of a likelihood: its initial score's factor
        born_ratio = np.where(new & hit & (tracks.age == 1), log_likelihood, 0.0)
        score = np.where(new, terms.initial + born_ratio, tracks.score + inc)
        tracks.score = score
        tracks.max_score = np.where(new, score, np.fmax(tracks.max_score, score))

    def update(
        self,
        tracks: TrackSet,
        log_likelihood: NDArray[np.float64],
        params: AssociationParams | None = None,
    ) -> None:
        """Advance the scores by this scan, then confirm and delete.

        ``log_likelihood`` (N,): ln N(z; h(x^-), S) of each track's detection, nan if missed.
        ``params``: this scan's P_D, beta_FD, beta_NT (a tracker whose sensors differ passes
        the scan's sensor's); None uses the logic's own. A score of -inf (an impossible event)
        deletes the track.
        """
        self.advance(tracks, log_likelihood, params)
        status = tracks.status
        live = status != DELETED
        score, top = tracks.score, tracks.max_score
        drop = _drop(top, score)
        dead = live & ((score == -np.inf) | (drop > self.delete_drop))
        confirm = (status == TENTATIVE) & ~dead & (score >= self.confirm_threshold)
        if self.confirm_evidence is not None:
            confirm &= tracks.evidence >= self.confirm_evidence
        status[confirm] = CONFIRMED
        status[dead] = DELETED
