"""The candidate pairs of a detection group: the pairs that a conservative trace bound cannot
rule out of the chi-square gate, before any factorisation of S (docs/architecture.md, "One
scan", step 3).

For S = H P H^T + R, d2_Maha = dz^T S^-1 dz >= |dz|^2 / lambda_max(S) >= |dz|^2 / (tr(H P H^T) +
tr(R)), so a pair with |dz|^2 > threshold (tr(H P H^T) + tr(R)) cannot be inside the gate.
The candidates come from every track x detection (:func:`all_pairs_candidates`) or, for a linear
model above :data:`TREE_MIN_PAIRS` pairs, from k-d trees of the predicted measurements and of
the detections (:func:`tree_candidates`): the same pairs in the same order, at a cost that grows
with the tracks, the detections and the candidates instead of their product.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from tracker.errors import InputError
from tracker.filters.measurement import LinearMeasurement
from tracker.lazy import cdist, cKDTree

#: How the candidate pairs of a group are formed before the exact gate: ``"auto"`` (a k-d tree
#: for a linear model above :data:`TREE_MIN_PAIRS` track x detection pairs, all pairs below),
#: ``"all-pairs"`` (the trace bound over every track x detection) or ``"tree"`` (a k-d tree
#: whenever the model allows it). Every choice gives the same pairs with the same values.
Candidates = Literal["auto", "all-pairs", "tree"]

#: Track x detection pairs of a group from which the k-d tree forms the candidates (measured with
#: benchmarks/bench_scale.py --crossover: below, the all-pairs trace bound is as fast or faster).
TREE_MIN_PAIRS = 10_000

#: Relative widening of the k-d tree's search radius: the tree's distance is not computed as
#: the trace bound's |dz|^2, and the tree must return every pair the bound keeps (the bound
#: itself is applied to the tree's candidates, so the widening changes no result).
_RADIUS_SLACK = 1e-6


#: The most candidate pairs that one detection group of a scan may form (while the gate is
#: formed a pair takes about 100 bytes: 2e7 pairs, about 2 GB). The search goes through the
#: tracks in chunks of at most this many track x detection pairs, so that memory stays bounded,
#: and a group whose candidates exceed it is refused (:class:`PairBudgetError`) before they are
#: formed in full: a gate that wide over detections that dense would exhaust memory. A module
#: setting: raise it for a machine with the memory for more.
MAX_CANDIDATE_PAIRS = 20_000_000


class PairBudgetError(InputError):
    """A detection group's candidate pairs exceed :data:`MAX_CANDIDATE_PAIRS`."""


def _over_budget(found: int, n_tracks: int, n_dets: int) -> PairBudgetError:
    return PairBudgetError(
        f"more than {found:,} candidate track-detection pairs among {n_tracks:,} tracks and"
        f" {n_dets:,} detections, over the limit of {MAX_CANDIDATE_PAIRS:,}"
        " (tracker.association.candidates.MAX_CANDIDATE_PAIRS, about 100 bytes a pair): the"
        " detections are too dense for the gates (narrow gate_probability or the birth gate,"
        " or the initiation's velocity_std, or thin the scan)",
        "scan",
    )


#: At most this many track x detection pairs of 2-D detections have their squared distances
#: of the all-pairs bound computed by numpy's broadcast rather than scipy's cdist.
FEW_ALL_PAIRS = 1024


def _row_chunks(n_rows: int, per_row: int) -> Iterator[slice]:
    """Slices of ``n_rows`` rows of at most :data:`MAX_CANDIDATE_PAIRS` pairs each (a row has
    ``per_row`` pairs; at least one row a chunk)."""
    step = max(1, MAX_CANDIDATE_PAIRS // max(per_row, 1))
    for start in range(0, n_rows, step):
        yield slice(start, min(start + step, n_rows))


def all_pairs_candidates(
    model, z: NDArray, z_pred: NDArray, tr_t: NDArray, tr_d: NDArray, threshold: float
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64]]:
    """The trace bound of :func:`candidate_pairs` over every track x detection: (track, det, dz),
    the tracks in chunks of at most :data:`MAX_CANDIDATE_PAIRS` pairs (PairBudgetError when the
    candidates exceed it)."""
    n_t, m = z_pred.shape[0], z.shape[0]
    if n_t * m <= MAX_CANDIDATE_PAIRS:
        return _all_pairs_rows(model, z, z_pred, tr_t, tr_d, threshold)
    if not math.isfinite(threshold):  # no gate: every pair is a candidate
        raise _over_budget(MAX_CANDIDATE_PAIRS, n_t, m)
    parts_t, parts_d, parts_dz = [], [], []
    found = 0
    for rows in _row_chunks(n_t, m):
        ti, mj, dz = _all_pairs_rows(model, z, z_pred[rows], tr_t[rows], tr_d, threshold)
        found += ti.size
        if found > MAX_CANDIDATE_PAIRS:
            raise _over_budget(MAX_CANDIDATE_PAIRS, n_t, m)
        parts_t.append(ti + rows.start)
        parts_d.append(mj)
        parts_dz.append(dz)
    return np.concatenate(parts_t), np.concatenate(parts_d), np.concatenate(parts_dz)


def _all_pairs_rows(
    model, z: NDArray, z_pred: NDArray, tr_t: NDArray, tr_d: NDArray, threshold: float
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64]]:
    """The trace bound over every pair of the tracks ``z_pred`` and the detections ``z``."""
    if isinstance(model, LinearMeasurement) and math.isfinite(threshold):
        # dz = z - H x: |dz|^2 of every pair in one call (a numpy broadcast over the short last
        # axis n costs one inner loop per pair); dz only for the candidates
        if z_pred.shape[0] * z.shape[0] <= FEW_ALL_PAIRS and z.shape[1] == 2:
            # a scan's handful: the two squares written out (cdist's call costs more)
            dx = z_pred[:, None, 0] - z[None, :, 0]
            dy = z_pred[:, None, 1] - z[None, :, 1]
            dist2 = dx * dx + dy * dy
        else:
            dist2 = cdist(z_pred, z, "sqeuclidean")
        ti, mj = np.nonzero(dist2 <= threshold * (tr_t[:, None] + tr_d[None, :]))
        return ti, mj, z.take(mj, axis=0) - z_pred.take(ti, axis=0)  # (take: faster, the same)
    dz_all = model.residual(z[None, :, :], z_pred[:, None, :])  # (N_T, m, n)
    if not np.isfinite(threshold):
        ti, mj = (a.ravel() for a in np.indices(dz_all.shape[:2]))
        return ti, mj, dz_all[ti, mj]
    bound = threshold * (tr_t[:, None] + tr_d[None, :])
    ti, mj = np.nonzero(np.einsum("tmn,tmn->tm", dz_all, dz_all) <= bound)
    return ti, mj, dz_all[ti, mj]


def _bands(radius: NDArray[np.float64]) -> list[NDArray[np.intp]]:
    """The indices of ``radius`` (finite, >= 0) in bands of radii within a factor 2, each band
    in increasing index order."""
    ref = max(float(radius.min()), np.finfo(float).tiny)
    band = np.floor(np.log2(np.maximum(radius / ref, 1.0))).astype(np.intp)
    order = np.argsort(band, kind="stable")
    return np.split(order, np.flatnonzero(np.diff(band[order])) + 1)


def tree_candidates(
    model, z: NDArray, z_pred: NDArray, tr_t: NDArray, tr_d: NDArray, threshold: float
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64]]:
    """The pairs of :func:`all_pairs_candidates`, in the same order, found with k-d trees.

    For a model with dz = z - H x (a plain difference in measurement space), the trace bound
    |dz|^2 <= threshold * (tr(H P_i H^T) + tr(R_j)) keeps a pair only if h(x_i) and z_j are
    within sqrt(threshold * (max_a tr(H P_a H^T) + max_b tr(R_b))) of each other, a over the
    tracks of a set holding i and b over the detections of a set holding j. The tracks are put
    in bands of sqrt(threshold * (tr(H P_i H^T) + min_j tr(R_j))) within a factor 2, and the
    detections in bands of sqrt(threshold * tr(R_j)) (so that a few very uncertain tracks or
    detections do not widen the search of the others); every (track band, detection band) is one
    search of the two bands' k-d trees at that radius (slightly widened), and the trace bound is
    applied to what they return. Tracks with a non-finite h(x) or a non-finite or negative
    tr(H P H^T) (a broken covariance) take the all-pairs bound.
    """
    s_t, s_d = threshold * tr_t, threshold * tr_d
    finite = np.isfinite(s_t) & (s_t >= 0.0) & np.all(np.isfinite(z_pred), axis=1)
    ok = np.flatnonzero(finite)
    parts_t: list[NDArray[np.intp]] = []
    parts_d: list[NDArray[np.intp]] = []
    n_found = 0  # the k-d trees' pairs so far (a superset of the candidates)
    if ok.size:
        det_bands = [
            (cKDTree(z[dets]), dets, float(s_d[dets].max())) for dets in _bands(np.sqrt(s_d))
        ]
        for members in _bands(np.sqrt(s_t[ok] + s_d.min())):
            rows = ok[members]
            if rows.size * z.shape[0] > MAX_CANDIDATE_PAIRS:
                # chunks of neighbouring tracks (strips along the first axis), so that each
                # chunk's search meets only the detections near it
                rows = rows[np.argsort(z_pred[rows, 0], kind="stable")]
            for chunk in _row_chunks(rows.size, z.shape[0]):  # one chunk below the limit
                sub = rows[chunk]
                tree, s_max = cKDTree(z_pred[sub]), float(s_t[sub].max())
                for det_tree, dets, sd_max in det_bands:
                    found = tree.sparse_distance_matrix(
                        det_tree,
                        np.sqrt(s_max + sd_max) * (1.0 + _RADIUS_SLACK),
                        output_type="ndarray",
                    )
                    n_found += found.size
                    if n_found > MAX_CANDIDATE_PAIRS:
                        raise _over_budget(MAX_CANDIDATE_PAIRS, z_pred.shape[0], z.shape[0])
                    parts_t.append(sub[found["i"]])
                    parts_d.append(dets[found["j"]])
    bad = np.flatnonzero(~finite)
    if bad.size:
        bi, bj, _ = all_pairs_candidates(model, z, z_pred[bad], tr_t[bad], tr_d, threshold)
        parts_t.append(bad[bi])
        parts_d.append(bj)
    ti = np.concatenate(parts_t) if parts_t else np.zeros(0, np.intp)
    mj = np.concatenate(parts_d) if parts_d else np.zeros(0, np.intp)
    # rows by numpy's take (faster than indexing for rows of n entries)
    dz = model.residual(np.take(z, mj, axis=0), np.take(z_pred, ti, axis=0))
    keep = np.flatnonzero(np.einsum("kn,kn->k", dz, dz) <= threshold * (tr_t[ti] + tr_d[mj]))
    ti, mj = ti[keep], mj[keep]
    order = np.argsort(ti * z.shape[0] + mj)  # the row-major order of the all-pairs bound
    return ti[order], mj[order], np.take(dz, keep[order], axis=0)


def _trace(A: NDArray[np.float64]) -> NDArray[np.float64]:
    """The trace of every matrix of a stack (..., n, n): for n = 2 the sum of the two diagonal
    entries, written out (einsum's call costs more than its work there)."""
    if A.shape[-1] == 2:
        return A[..., 0, 0] + A[..., 1, 1]
    return np.einsum("...ii->...", A)


def _tree_applies(model, threshold: float) -> bool:
    """The k-d tree needs dz = z - h(x) in a Euclidean measurement space (a linear model) and a
    finite, positive gate."""
    return isinstance(model, LinearMeasurement) and math.isfinite(threshold) and threshold > 0.0


def candidate_pairs(
    model,
    z: NDArray[np.float64],
    R: NDArray[np.float64],
    z_pred: NDArray[np.float64],
    HPHt: NDArray[np.float64],
    threshold: float,
    candidates: Candidates = "auto",
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64]]:
    """The pairs of one detection group inside the trace bound: (track, det-in-group, dz).

    ``z (m, n)``, ``R (m, n, n)`` are the group's detections, ``z_pred (N_T, n)`` and
    ``HPHt (N_T, n, n)`` the tracks' predicted measurements and their covariance without R;
    ``threshold`` is the gate on d2_Maha. ``candidates`` chooses the search (:data:`Candidates`).
    """
    tr_t, tr_d = _trace(HPHt), _trace(R)
    use_tree = (
        candidates != "all-pairs"
        and _tree_applies(model, threshold)
        and (candidates == "tree" or z_pred.shape[0] * z.shape[0] >= TREE_MIN_PAIRS)
        and z_pred.shape[0] > 0
        and z.shape[0] > 0
    )
    find = tree_candidates if use_tree else all_pairs_candidates
    return find(model, z, z_pred, tr_t, tr_d, threshold)
