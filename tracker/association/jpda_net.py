"""The exact JPDA marginals of a batch of clusters: forward-backward over the rows of each cluster,
the state being the set of already-used column slots (:mod:`tracker.association.jpda_slots`)
that later rows can still take.

This is the net of efficient hypothesis management (Maskell's EHM), in which the partial
hypotheses of the first r rows are merged when they leave the same columns usable. With tracks
as rows and detections as columns, ``a_rc = P_D,r N(z_c; h(x_r^-), S_rc)``, and the forward
weight ``f_r(m)`` sums every assignment of the first r tracks whose used, still-open detections
are ``m``:

    f'_r(m) = f_r(m) (1 - P_D,r) + sum_{c in m} f_r(m - c) a_rc          (row r: miss or take c)
    f_{r+1}(m) = f'_r(m) (beta_FD + beta_NT) + f'_r(m + c)  for m not containing c
                                                    (c's last row was r: c leaves the state)

with ``f_0 = [m = {}]``; the backward pass ``g`` is the transpose of the same steps, and with
``Z = g_0({})`` and ``gp_r`` the backward weight between the two steps of row r,

    beta_rc          = sum_{m not containing c} f_r(m) a_rc gp_r(m + c) / Z,
    P(row r skipped) = sum_m f_r(m) (1 - P_D,r) gp_r(m) / Z,
    P(column c unused) = 1 - sum_r beta_rc.

When there are fewer tracks than detections the roles swap (detections are rows with the skip
factor beta_FD + beta_NT; tracks are columns with the unused factor 1 - P_D,i). A cluster with
R rows and W slots costs O(R 2^W W) time and O(R 2^W) memory: linear in the length of a chain
of targets (as in formation), against the up to sum_k C(R, k) C! / (C - k)! joint hypotheses
of enumeration.

The states are a dense array over the 2^W masks, vectorised over the masks and over every
cluster of a batch; the loop in Python is over the rows, never over pairs. The passes run in
the linear domain, every row's factors divided by their largest and every layer by its largest
state, the logarithms of the scales kept apart (the scaled forward-backward of hidden Markov
models): sums of products, no exp or log in the loop. A state below 1e-308 of its layer's
largest underflows to 0, far below rounding; a cluster whose normaliser underflows entirely is
recomputed in the log domain (logsumexp), where ``log_domain=True`` runs throughout.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tracker.association.jpda_graph import log_or_minus_inf

Array = NDArray[np.float64]

_NEG_INF = -math.inf


def log_sum_exp(x: Array, axis: int) -> Array:
    """log(sum(exp(x))) along ``axis``; ``-inf`` where every term is ``-inf``."""
    mx = np.max(x, axis=axis, keepdims=True)
    mx = np.where(np.isfinite(mx), mx, 0.0)
    with np.errstate(divide="ignore"):
        out = np.log(np.sum(np.exp(x - mx), axis=axis, keepdims=True)) + mx
    return np.squeeze(out, axis=axis)


_MASKS: dict[int, tuple[NDArray[np.intp], NDArray[np.bool_]]] = {}


def mask_tables(n_cols: int) -> tuple[NDArray[np.intp], NDArray[np.bool_]]:
    """``flip[m, c] = m xor 2^c`` and ``has[m, c] = bit c of m`` for the 2^n_cols masks."""
    tables = _MASKS.get(n_cols)
    if tables is None:
        masks = np.arange(1 << n_cols, dtype=np.intp)
        bit = np.left_shift(1, np.arange(n_cols, dtype=np.intp))
        flip = masks[:, None] ^ bit[None, :]
        has = (masks[:, None] & bit[None, :]) != 0
        tables = (flip, has)
        _MASKS[n_cols] = tables
    return tables


def _sum(x: Array, axis: int) -> Array:
    return np.sum(x, axis=axis)


def _identity(x: Array) -> Array:
    return x


def _rescale_linear(v: Array) -> tuple[Array, Array]:
    mx = v.max(axis=1)
    mx = np.where(mx > 0.0, mx, 1.0)
    return v / mx[:, None], np.log(mx)


def _rescale_log(v: Array) -> tuple[Array, Array]:
    mx = v.max(axis=1)
    mx = np.where(np.isfinite(mx), mx, 0.0)
    return v - mx[:, None], mx


@dataclass(frozen=True, eq=False)
class _Domain:
    """The arithmetic of the passes: the linear domain (products and sums) or the log domain
    (sums and logsumexp). ``rescale`` divides every cluster's layer by its largest state and
    returns the log of that scale; ``from_log`` and ``to_log`` convert a log weight."""

    zero: float
    one: float
    mul: Callable[..., Array]
    add: Callable[..., Array]
    total: Callable[[Array, int], Array]
    from_log: Callable[[Array], Array]
    to_log: Callable[[Array], Array]
    rescale: Callable[[Array], tuple[Array, Array]]


_LINEAR = _Domain(0.0, 1.0, np.multiply, np.add, _sum, np.exp, log_or_minus_inf, _rescale_linear)
_LOG = _Domain(_NEG_INF, 0.0, np.add, np.logaddexp, log_sum_exp, _identity, _identity, _rescale_log)


@dataclass(frozen=True, eq=False)
class _Factors:
    """A batch's factors in the domain of the passes, every row's divided by its largest
    (``row_max``, in logs), and the tables of its masks.

    A (B, R, W): row r takes slot w's column; S (B, R): row r is skipped; U (B, R, W): the
    column leaving slot w after row r is unused; ``closing`` (B, R, W): a column leaves slot w
    after row r; ``slots_closing[r]``: the slots that some cluster's column leaves after row r.
    """

    A: Array
    S: Array
    U: Array
    closing: NDArray[np.bool_]
    slots_closing: list[list[int]]
    row_max: Array
    flip: NDArray[np.intp]
    has: NDArray[np.bool_]

    @classmethod
    def of(cls, a: Array, skip: Array, close: Array, dom: _Domain) -> _Factors:
        n_r, n_w = a.shape[1], a.shape[2]
        flip, has = mask_tables(n_w)
        closing = ~np.isnan(close)
        slots_closing = [np.flatnonzero(closing[:, r, :].any(axis=0)).tolist() for r in range(n_r)]
        row_max = np.maximum(a.max(axis=2, initial=_NEG_INF), skip)
        row_max = np.where(np.isfinite(row_max), row_max, 0.0)
        la = a - row_max[:, :, None]
        lsk = skip - row_max
        lu = np.where(closing, close, _NEG_INF)
        A, S, U = dom.from_log(la), dom.from_log(lsk), dom.from_log(lu)
        return cls(A, S, U, closing, slots_closing, row_max, flip, has)


@dataclass(frozen=True, eq=False)
class _PassWeights:
    """The scaled weights of the two passes: ``f[r]`` before row r (log scale ``cf[r]``),
    ``gp[r]`` between row r's take-or-skip and its columns' leaving (``cgp[r]``), and ``g0``,
    the backward weights before the first row (``cg``)."""

    f: Array
    cf: Array
    gp: Array
    cgp: Array
    g0: Array
    cg: Array


def _forward(fa: _Factors, dom: _Domain) -> tuple[Array, Array]:
    """``f[r]`` and ``cf[r]``: row r takes or skips, then the columns that leave after it are
    summed out (used, or unused with their factor)."""
    n_b, n_r, _ = fa.A.shape
    flip, has = fa.flip, fa.has
    f = np.empty((n_r + 1, n_b, flip.shape[0]))
    cf = np.zeros((n_r + 1, n_b))
    f[0] = dom.zero
    f[0, :, 0] = dom.one
    for r in range(n_r):
        take = dom.total(dom.mul(f[r][:, flip], np.where(has, fa.A[:, r, None, :], dom.zero)), -1)
        v = dom.add(dom.mul(f[r], fa.S[:, r, None]), take)
        for w in fa.slots_closing[r]:
            merged = dom.add(dom.mul(v, fa.U[:, r, w, None]), v[:, flip[:, w]])
            v = np.where(fa.closing[:, r, w, None], np.where(has[:, w], dom.zero, merged), v)
        f[r + 1], lc = dom.rescale(v)
        cf[r + 1] = cf[r] + lc
    return f, cf


def _passes(fa: _Factors, dom: _Domain) -> _PassWeights:
    """The forward pass and the backward pass, its transpose."""
    f, cf = _forward(fa, dom)
    n_b, n_r, _ = fa.A.shape
    flip, has = fa.flip, fa.has
    g = np.full((n_b, flip.shape[0]), dom.zero)
    g[:, 0] = dom.one
    cg = np.zeros(n_b)
    gp = np.empty((n_r, n_b, flip.shape[0]))
    cgp = np.empty((n_r, n_b))
    for r in range(n_r - 1, -1, -1):
        h = g
        for w in fa.slots_closing[r]:
            spread = np.where(has[:, w], h[:, flip[:, w]], dom.mul(h, fa.U[:, r, w, None]))
            h = np.where(fa.closing[:, r, w, None], spread, h)
        gp[r], lc = dom.rescale(h)
        cgp[r] = cg + lc
        take = dom.total(dom.mul(gp[r][:, flip], np.where(has, dom.zero, fa.A[:, r, None, :])), -1)
        g, lc = dom.rescale(dom.add(dom.mul(gp[r], fa.S[:, r, None]), take))
        cg = cgp[r] + lc
    return _PassWeights(f, cf, gp, cgp, g, cg)


def _marginals(fa: _Factors, ps: _PassWeights, dom: _Domain) -> tuple[Array, Array, Array]:
    """beta_rc, P(row r skipped) and ln Z of the passes (module docstring); NaN and ``-inf``
    for a cluster whose normaliser is zero in this domain."""
    n_b, n_r, n_w = fa.A.shape
    flip, has = fa.flip, fa.has
    log_z0 = dom.to_log(ps.g0[:, 0])
    log_z = log_z0 + ps.cg + fa.row_max.sum(axis=1)
    ok = np.isfinite(log_z)
    p_pair = np.empty((n_b, n_r, n_w))
    p_skip = np.empty((n_b, n_r))
    for r in range(n_r):
        shift = np.where(ok, ps.cf[r] + ps.cgp[r] - ps.cg - log_z0, 0.0)
        f, gp = ps.f[r], ps.gp[r]
        both = dom.total(dom.mul(f[:, :, None], np.where(has, dom.zero, gp[:, flip])), 1)
        p_pair[:, r, :] = np.exp(dom.to_log(dom.mul(both, fa.A[:, r, :])) + shift[:, None])
        p_skip[:, r] = np.exp(dom.to_log(dom.mul(dom.total(dom.mul(f, gp), 1), fa.S[:, r])) + shift)
    p_pair[~ok] = np.nan
    p_skip[~ok] = np.nan
    return p_pair, p_skip, log_z


def exact_net(
    a: Array, skip: Array, close: Array, log_domain: bool = False
) -> tuple[Array, Array, Array]:
    """Exact marginals of a batch of B clusters with R rows and W column slots.

    ``a (B, R, W)``: log weight of row r taking the column that holds slot w at row r (-inf: not
    possible); ``skip (B, R)``: log factor of row r left without a column; ``close (B, R, W)``:
    log unused factor of the column that leaves slot w after row r (its last row), NaN where
    no column leaves. A state is the set of occupied slots that are used; a column leaving its
    slot is summed out of the state (used, or unused with its factor), which frees the slot
    for a later column. Returns ``(pair (B, R, W), skip (B, R), log_z (B,))``: the marginal
    probabilities of row r taking slot w's column and of row r being skipped (NaN for a cluster
    without a possible hypothesis), and the log normaliser. ``log_domain``: the passes in the
    log domain throughout (module docstring).
    """
    dom = _LOG if log_domain else _LINEAR
    fa = _Factors.of(a, skip, close, dom)
    with np.errstate(invalid="ignore"):
        p_pair, p_skip, log_z = _marginals(fa, _passes(fa, dom), dom)
    low = ~np.isfinite(log_z)
    if not log_domain and low.any():  # underflow, or no possible hypothesis: log domain
        p_pair[low], p_skip[low], log_z[low] = exact_net(a[low], skip[low], close[low], True)
    return p_pair, p_skip, log_z
