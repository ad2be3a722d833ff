"""Detection confidence in the likelihood: a score model turns each detection's score into its
own false-detection density.

Reid's joint association probability (the paper's eq_joint_association_probability) multiplies,
per detection j, P_D N(z_j; ...) for a detection of a track, beta_NT for a new track's and
beta_FD for a false one. A detector's score s_j adds the factor g_T(s_j) (its density for a
detection of a target) to the first two and g_F(s_j) (for a false detection) to the third.
Every hypothesis labels every detection once, so dividing by prod_j g_T(s_j) changes no ranking:
the score enters as a per-detection false-detection density

    beta_FD,j = beta_FD g_F(s_j) / g_T(s_j) = beta_FD exp(-l(s_j)),   l(s) = ln g_T(s) / g_F(s),

in the association-LL matrix's false-track column (-2 ln beta_FD,j), in the score logic's
increments and initial score (docs/lifecycle.md), and in jpda's and the mht's hypotheses alike.
A detection without a score (nan) has l = 0: beta_FD,j = beta_FD.

A score model is anything with ``log_ratio(scores) -> l`` (:class:`ScoreModel`). Built in:
:class:`LogisticScore` (l linear in s: exact when g_T and g_F are normal with one variance, and
the form of a calibrated logit) and :class:`BinnedScore` (l piecewise linear between bin
centres), both fitted from labelled scores by :func:`fit_score_model`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tracker.errors import InputError

#: The largest |l| a score model gives (a factor e^30 between the densities): a detection
#: certain to be a target or certain to be false stays a finite cost, never 0 or inf.
MAX_LOG_RATIO = 30.0


@runtime_checkable
class ScoreModel(Protocol):
    """l(s) = ln g_T(s) / g_F(s) of detection scores (nan for a detection without one)."""

    def log_ratio(self, scores: NDArray[np.float64]) -> NDArray[np.float64]:
        """l(s) per score (m,); 0 where the score is nan."""


def _finish(lr: NDArray[np.float64], scores: NDArray[np.float64]) -> NDArray[np.float64]:
    """l clipped to +-MAX_LOG_RATIO, 0 for a missing (nan) score (np.clip's minimum of the
    maximum, without its wrapper's cost)."""
    clipped = np.minimum(np.maximum(lr, -MAX_LOG_RATIO), MAX_LOG_RATIO)
    return np.where(np.isnan(scores), 0.0, clipped)


@dataclass(frozen=True)
class LogisticScore:
    """l(s) = intercept + slope s."""

    slope: float
    intercept: float

    def __post_init__(self) -> None:
        for key in ("slope", "intercept"):
            v = getattr(self, key)
            if isinstance(v, bool) or not (isinstance(v, int | float) and math.isfinite(v)):
                raise InputError(f"must be a finite number, got {v!r}", key)

    @np.errstate(invalid="ignore")
    def log_ratio(self, scores: NDArray[np.float64]) -> NDArray[np.float64]:
        """intercept + slope s, clipped (:data:`MAX_LOG_RATIO`), 0 for nan."""
        s = np.asarray(scores, dtype=float)
        return _finish(self.intercept + self.slope * s, s)


@dataclass(frozen=True)
class BinnedScore:
    """l at the bin ``centres`` (increasing), linear between them, constant beyond."""

    centres: tuple[float, ...]
    values: tuple[float, ...]

    def __post_init__(self) -> None:
        c = np.asarray(self.centres, dtype=float)
        v = np.asarray(self.values, dtype=float)
        if c.ndim != 1 or c.shape != v.shape or c.size < 2:
            raise InputError("needs as many values as centres, at least two", "centres")
        if not (np.isfinite(c).all() and np.isfinite(v).all() and np.all(np.diff(c) > 0)):
            raise InputError("centres must be finite and increasing, values finite", "centres")

    def log_ratio(self, scores: NDArray[np.float64]) -> NDArray[np.float64]:
        """The interpolated l, clipped, 0 for nan."""
        s = np.asarray(scores, dtype=float)
        return _finish(np.interp(s, self.centres, self.values), s)


def _labelled(true_scores: ArrayLike, false_scores: ArrayLike) -> tuple[NDArray, NDArray]:
    t = np.asarray(true_scores, dtype=float).reshape(-1)
    f = np.asarray(false_scores, dtype=float).reshape(-1)
    if t.size < 2 or f.size < 2:
        raise InputError("needs at least two scores of each kind", "scores")
    if not (np.isfinite(t).all() and np.isfinite(f).all()):
        raise InputError("scores must be finite", "scores")
    return t, f


def _fit_logistic(t: NDArray[np.float64], f: NDArray[np.float64]) -> LogisticScore:
    """Maximum likelihood of P(target | s) = sigma(a + b s) by Newton's method, with the
    classes weighted equally (each kind's weight 1 / its count), so that a + b s estimates
    ln g_T(s) / g_F(s) and not the posterior log-odds of the labelled set's mix."""
    s = np.concatenate([t, f])
    y = np.concatenate([np.ones(t.size), np.zeros(f.size)])
    w = np.concatenate([np.full(t.size, 0.5 / t.size), np.full(f.size, 0.5 / f.size)])
    mu, sd = float(s.mean()), float(s.std()) or 1.0
    u = (s - mu) / sd  # standardised: a well-conditioned Newton step
    X = np.stack([np.ones_like(u), u], axis=1)
    beta = np.zeros(2)
    for _ in range(100):
        p = 1.0 / (1.0 + np.exp(-(X @ beta)))
        grad = X.T @ (w * (y - p))
        hess = (X * (w * p * (1 - p))[:, None]).T @ X + 1e-12 * np.eye(2)
        step = np.linalg.solve(hess, grad)
        beta = beta + step
        if float(np.abs(step).max()) < 1e-12:
            break
    slope = beta[1] / sd
    return LogisticScore(slope=float(slope), intercept=float(beta[0] - slope * mu))


def _fit_binned(t: NDArray[np.float64], f: NDArray[np.float64], bins: int) -> BinnedScore:
    """Histograms of both kinds over common quantile bins of all scores, each with one count
    added per bin (no empty bin gives +-inf), l = ln of the ratio of the normalised counts."""
    edges = np.unique(np.quantile(np.concatenate([t, f]), np.linspace(0.0, 1.0, bins + 1)))
    if edges.size < 3:
        raise InputError("the scores take fewer than three distinct values", "scores")
    nt = np.histogram(t, edges)[0] + 1.0
    nf = np.histogram(f, edges)[0] + 1.0
    lr = np.log(nt / nt.sum()) - np.log(nf / nf.sum())
    centres = 0.5 * (edges[1:] + edges[:-1])
    return BinnedScore(tuple(centres.tolist()), tuple(lr.tolist()))


def fit_score_model(
    true_scores: ArrayLike,
    false_scores: ArrayLike,
    kind: Literal["logistic", "binned"] = "logistic",
    bins: int = 12,
) -> LogisticScore | BinnedScore:
    """The score model of labelled scores: those of detections of targets (``true_scores``)
    and of false detections (``false_scores``), e.g. a training set's detections matched to
    its ground truth. ``kind``: :class:`LogisticScore` (two parameters) or :class:`BinnedScore`
    (``bins`` quantile bins)."""
    t, f = _labelled(true_scores, false_scores)
    if kind == "logistic":
        return _fit_logistic(t, f)
    if kind == "binned":
        if isinstance(bins, bool) or not (isinstance(bins, int) and bins >= 2):
            raise InputError(f"must be an integer >= 2, got {bins!r}", "bins")
        return _fit_binned(t, f, bins)
    raise InputError(f"unknown kind {kind!r} (known: logistic, binned)", "kind")


def false_log_factor(
    model: ScoreModel | None, scores: NDArray[np.float64] | None, n: int
) -> NDArray[np.float64] | None:
    """ln(beta_FD,j / beta_FD) = -l(s_j) of the ``n`` detections of a scan (module docstring),
    None without a model or without scores."""
    if model is None or scores is None:
        return None
    lr = np.asarray(model.log_ratio(np.asarray(scores, dtype=float)), dtype=float)
    if lr.shape != (n,) or not np.isfinite(lr).all():
        raise InputError(
            f"the score model's log_ratio gave shape {lr.shape} or non-finite values for {n}"
            " scores",
            "score_model",
        )
    return -lr
