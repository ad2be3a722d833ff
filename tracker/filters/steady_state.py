"""Closed-form steady-state prediction covariance of the constant-velocity filter.

The paper's section "Comparison of distances" ("State covariance matrix from steady state")
gives every track the predicted covariance P^-_inf that solves the filter's discrete algebraic
Riccati equation, the paper's equation (11) (it has no label in the paper's source; docs/paper.md,
"Paper equations", maps labels and numbers)::

    P = F P F^T - F P H^T (H P H^T + R)^-1 H P F^T + G V G^T

with F = F(dt), G = G(dt) of the appendix model (eq:dynamicalModel, :mod:`tracker.filters.motion`)
and H a 2-D position measurement (eq_measurement_models: H1, H2). ``scipy.linalg.
solve_discrete_are(F.T, H.T, G V G.T, R)`` returns the same matrix one problem at a time;
:func:`steady_state_prediction_cov` solves it in closed form, vectorised over stacks of (V, R).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from tracker.errors import InputError
from tracker.filters.measurement import H1


def _rotation_2d(angle: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation matrices for an array of angles, shape ``angle.shape + (2, 2)``."""
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


def _position_block(H: NDArray[np.float64]) -> NDArray[np.float64]:
    H = np.asarray(H, dtype=float)
    if H.shape != (2, 4) or np.any(H[:, 2:] != 0.0):
        raise InputError(
            f"steady state needs a 2-D position measurement H = [T 0], got {H.tolist()}",
            where="H",
        )
    T = H[:, :2]
    if abs(np.linalg.det(T)) < 1e-12:
        raise InputError(f"position block of H must be invertible, got {T.tolist()}", where="H")
    return T


def _whitened_axes(R_eff: NDArray[np.float64], V: NDArray[np.float64]) -> tuple[NDArray, ...]:
    """The lower Cholesky factor L of ``R_eff`` (entries l00, l10, l11) and the eigen-
    decomposition of W = L^-1 V L^-T (the angle theta of its eigenvectors and the eigenvalues
    q (..., 2)), the 2x2 closed forms of :func:`steady_state_prediction_cov`."""
    l00 = np.sqrt(R_eff[..., 0, 0])
    l10 = R_eff[..., 1, 0] / l00
    l11 = np.sqrt(R_eff[..., 1, 1] - l10 * l10)
    # W = L^-1 V L^-T
    i00, i10, i11 = 1.0 / l00, -l10 / (l00 * l11), 1.0 / l11
    v00, v01, v11 = V[..., 0, 0], 0.5 * (V[..., 0, 1] + V[..., 1, 0]), V[..., 1, 1]
    w00 = i00 * i00 * v00
    w01 = i00 * (i10 * v00 + i11 * v01)
    w11 = i10 * i10 * v00 + 2.0 * i10 * i11 * v01 + i11 * i11 * v11
    # eigen-decomposition of the symmetric 2x2 W
    theta = 0.5 * np.arctan2(2.0 * w01, w00 - w11)
    mean = 0.5 * (w00 + w11)
    q1 = mean + np.hypot(0.5 * (w00 - w11), w01)
    q2 = (w00 * w11 - w01 * w01) / q1
    return l00, l10, l11, theta, np.stack([q1, q2], axis=-1)


def _axis_solution(q: NDArray[np.float64], dt: float) -> tuple[NDArray, NDArray, NDArray]:
    """The entries a, b, c of P^- = [[a, b], [b, c]] of one position-velocity axis with unit
    measurement variance and acceleration variance q (:func:`steady_state_prediction_cov`)."""
    lam = np.sqrt(q) * dt * dt
    s_minus_1 = 0.5 * (0.5 * lam + np.sqrt(lam * (2.0 + 0.25 * lam)))
    s = 1.0 + s_minus_1
    a = s_minus_1 * (s + 1.0)
    b = lam * s / dt
    c = a * b / (s * s * dt) + 0.5 * q * dt * dt
    return a, b, c


def steady_state_prediction_cov(
    dt: float, V: NDArray[np.float64], R: NDArray[np.float64], H: NDArray[np.float64] = H1.H
) -> NDArray[np.float64]:
    """Steady-state prediction covariance P^- of the appendix model, for stacks of (V, R).

    Solves the paper's Riccati equation P = F P F^T - F P H^T (H P H^T + R)^-1 H P F^T +
    G V G^T (equation (11), module docstring) with F = cv_transition(dt), G = cv_noise_gain(dt)
    in closed form, vectorised over the leading dimensions of ``V (..., 2, 2)`` and
    ``R (..., 2, 2)`` (both symmetric positive definite). ``H`` is any position measurement
    [T 0] with T an invertible 2x2 (H1, H2). Raises :class:`InputError` naming ``dt`` or ``H``.

    Method: z = T [I 0] x + r is the measurement [I 0] x + T^-1 r, so R_eff = T^-1 R T^-T.
    F and G act on x and y alike (F = F_1 (x) I_2, G = g_1 (x) I_2), hence for any invertible
    2x2 M, P(M V M^T, M R M^T) = (I_2 (x) M) P(V, R) (I_2 (x) M)^T. With M = L U, L L^T = R_eff
    and U the eigenvectors of L^-1 V L^-T = U diag(q_1, q_2) U^T, the problem splits into two
    one-axis position-velocity DAREs with unit measurement variance and acceleration variance
    q_k, whose solution is closed form in the maneuvering index lam = sqrt(q) dt^2: with
    s + 1/s = 2 + lam/2 (s > 1), the innovation variance is s^2, a = s^2 - 1, b = lam s / dt,
    c = a b / (s^2 dt) + q dt^2 / 2 (P^- = [[a, b], [b, c]]).

    Returns
    -------
    array (..., 4, 4), state order [x, y, vx, vy]
    """
    if not (math.isfinite(dt) and dt > 0):
        raise InputError(f"time step must be > 0, got {dt}", where="dt")
    T = _position_block(H)
    V = np.asarray(V, dtype=float)
    R = np.asarray(R, dtype=float)
    Ti = np.linalg.inv(T)
    R_eff = Ti @ R @ Ti.T
    l00, l10, l11, theta, q = _whitened_axes(R_eff, V)
    a, b, c = _axis_solution(q, dt)
    L = np.zeros(R_eff.shape)
    L[..., 0, 0], L[..., 1, 0], L[..., 1, 1] = l00, l10, l11
    M = L @ _rotation_2d(theta)
    Mt = np.swapaxes(M, -1, -2)
    P = np.empty(R_eff.shape[:-2] + (4, 4))
    P[..., :2, :2] = (M * a[..., None, :]) @ Mt
    P[..., :2, 2:] = (M * b[..., None, :]) @ Mt
    P[..., 2:, :2] = P[..., :2, 2:]
    P[..., 2:, 2:] = (M * c[..., None, :]) @ Mt
    return P


__all__ = ["steady_state_prediction_cov"]
