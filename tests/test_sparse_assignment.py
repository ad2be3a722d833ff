"""The per-component assignment against the dense solver on the whole matrix: the same optimum
(cost to 1e-9, and the same labels where the optimum is unique), with forbidden pairs, lone
pairs, large components and empty scans."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from tracker.association.assoll import GnnAssoLL, assoll_entries, ranked_hypotheses
from tracker.association.sparse_assignment import (
    assign_by_component,
    assigned_pairs_by_component,
)
from tracker.association.strategy import AssociationParams


def dense_optimum(n_d, n_t, det, track, cost, unassigned):
    mat = np.full((n_d, n_t + n_d), np.inf)
    mat[det, track] = cost
    mat[np.arange(n_d), n_t + np.arange(n_d)] = unassigned
    if n_d == 0:
        return np.zeros(0, np.intp), 0.0
    rows, cols = linear_sum_assignment(mat)
    out = np.where(cols < n_t, cols, -1)
    return out[np.argsort(rows)], float(mat[rows, cols].sum())


@pytest.mark.parametrize("seed", range(40))
def test_equals_the_dense_optimum(seed):
    rng = np.random.default_rng(seed)
    n_d, n_t = int(rng.integers(0, 25)), int(rng.integers(0, 25))
    density = rng.uniform(0.02, 0.4)
    mask = rng.random((n_d, n_t)) < density
    det, track = (a.astype(np.intp) for a in np.nonzero(mask))
    cost = rng.uniform(0.0, 12.0, det.size)
    cost[rng.random(det.size) < 0.05] = np.inf  # a forbidden pair among the listed ones
    unassigned = rng.uniform(4.0, 10.0, n_d)
    got, total = assign_by_component(n_d, n_t, det, track, cost, unassigned)
    ref, ref_total = dense_optimum(n_d, n_t, det, track, cost, unassigned)
    assert total == pytest.approx(ref_total, abs=1e-9)
    # a valid assignment: allowed pairs only, each track at most once
    hit = got >= 0
    assert len(set(got[hit].tolist())) == int(hit.sum())
    allowed = {(int(d), int(t)) for d, t, c in zip(det, track, cost, strict=True) if np.isfinite(c)}
    assert all((int(d), int(got[d])) in allowed for d in np.flatnonzero(hit))
    # with continuous random costs the optimum is unique: the same labels
    np.testing.assert_array_equal(got, ref)
    # the assigned pairs' indices: each detection's pair is (j, its track), none elsewhere
    labels, edge = assigned_pairs_by_component(n_d, n_t, det, track, cost, unassigned)
    np.testing.assert_array_equal(labels, ref)
    np.testing.assert_array_equal(edge >= 0, hit)
    np.testing.assert_array_equal(det[edge[hit]], np.flatnonzero(hit))
    np.testing.assert_array_equal(track[edge[hit]], got[hit])


@pytest.mark.parametrize("seed", range(10))
def test_stars_side_by_side_equal_the_dense_optimum(seed):
    """Components of one detection with several tracks and of one track with several
    detections (decided in closed form), side by side with a wider one: the dense optimum."""
    rng = np.random.default_rng([seed, 31])
    det, track, n_d, n_t = [], [], 0, 0
    for s in range(12):
        k = int(rng.integers(1, 5))
        if s % 3 == 0:  # one detection, k tracks
            det += [n_d] * k
            track += list(range(n_t, n_t + k))
            n_d, n_t = n_d + 1, n_t + k
        elif s % 3 == 1:  # one track, k detections
            det += list(range(n_d, n_d + k))
            track += [n_t] * k
            n_d, n_t = n_d + k, n_t + 1
        else:  # two tracks sharing two detections (not a star)
            det += [n_d, n_d, n_d + 1, n_d + 1]
            track += [n_t, n_t + 1, n_t, n_t + 1]
            n_d, n_t = n_d + 2, n_t + 2
    det, track = np.array(det, np.intp), np.array(track, np.intp)
    cost = rng.uniform(0.0, 12.0, det.size)
    unassigned = rng.uniform(2.0, 8.0, n_d)
    got, total = assign_by_component(n_d, n_t, det, track, cost, unassigned)
    ref, ref_total = dense_optimum(n_d, n_t, det, track, cost, unassigned)
    np.testing.assert_array_equal(got, ref)
    assert total == pytest.approx(ref_total, abs=1e-9)


def test_star_tie_takes_the_first_pair():
    """Detection 0 with tracks 0 and 1 at the same cost, below its unassigned cost: one of them
    (the first listed), never both; a pair that saves nothing (cost = unassigned) is not taken."""
    det = np.array([0, 0, 1], np.intp)
    track = np.array([1, 0, 2], np.intp)
    cost = np.array([3.0, 3.0, 5.0])
    labels, edge = assigned_pairs_by_component(2, 3, det, track, cost, np.array([4.0, 5.0]))
    np.testing.assert_array_equal(labels, [1, -1])
    np.testing.assert_array_equal(edge, [0, -1])


def test_gnn_assoll_best_equals_the_dense_truncated_matrix():
    """Larger scans than the brute-force tests of test_assoll.py (up to 12 x 14, sparse gates):
    the per-component best hypothesis is the dense truncated matrix's, labels and -2 ln P."""
    from test_assoll import Problem  # random innovations, covariances and gates

    rng = np.random.default_rng(7)
    for _ in range(30):
        prob = Problem(rng, int(rng.integers(1, 13)), int(rng.integers(1, 15)), p_gate=0.25)
        params = AssociationParams(p_d=0.8, beta_fd=1e-3, beta_nt=2e-3)
        (best,) = GnnAssoLL().assign(prob.pairs(), params)
        e = assoll_entries(prob.pairs(), params)
        ((cost, labels),) = ranked_hypotheses(e, 1, "truncated")
        assert best.cost == pytest.approx(cost, rel=1e-12, abs=1e-9)
        np.testing.assert_array_equal(best.det_track, labels)


@pytest.mark.parametrize("n_t, n_d", [(4, 3), (0, 5), (3, 0), (0, 0)])
@pytest.mark.parametrize("betas", [(1e-3, 2e-3), (2e-3, 1e-3)])
def test_gnn_assoll_without_pairs_equals_the_dense_truncated_matrix(n_t, n_d, betas):
    """No gated pair: every track missed, every detection false or new (the likelier), with
    the dense truncated matrix's -2 ln P = N_T (-2 ln(1 - P_D)) + N_D (-2 ln max beta)."""
    from test_assoll import Problem

    prob = Problem(np.random.default_rng(1), n_t, n_d, p_gate=0.0)
    params = AssociationParams(p_d=0.8, beta_fd=betas[0], beta_nt=betas[1])
    assert prob.pairs().size == 0
    (best,) = GnnAssoLL().assign(prob.pairs(), params)
    expected = -2 * (n_t * np.log(0.2) + n_d * np.log(max(betas)))
    assert best.cost == pytest.approx(expected, rel=1e-12, abs=1e-12)
    if n_d:
        ((cost, labels),) = ranked_hypotheses(assoll_entries(prob.pairs(), params), 1, "truncated")
        assert best.cost == pytest.approx(cost, rel=1e-12)
        np.testing.assert_array_equal(best.det_track, labels)


@pytest.mark.parametrize("seed", range(3))
def test_a_component_above_the_dense_limit_is_solved_sparsely_to_the_same_optimum(
    seed, monkeypatch
):
    """One connected component of more than DENSE_COMPONENT_MAX detections (a band of gates
    along a row of targets) goes to the sparse solver: the dense optimum, labels and pairs."""
    from tracker.association import sparse_assignment

    rng = np.random.default_rng([seed, 31])
    n_d = n_t = sparse_assignment.DENSE_COMPONENT_MAX + 50
    det = np.repeat(np.arange(n_d), 3)
    track = np.clip(det + np.tile([-1, 0, 1], n_d), 0, n_t - 1)
    det, track = (a.astype(np.intp) for a in np.unique(np.stack([det, track]), axis=1))
    cost = rng.uniform(-3.0, 12.0, det.size)
    unassigned = rng.uniform(4.0, 10.0, n_d)
    calls = []
    real = sparse_assignment.sparse_best_assignment

    def spy(*args):
        calls.append(args[0])
        return real(*args)

    monkeypatch.setattr(sparse_assignment, "sparse_best_assignment", spy)
    got, total = assign_by_component(n_d, n_t, det, track, cost, unassigned)
    labels, edge = assigned_pairs_by_component(n_d, n_t, det, track, cost, unassigned)
    assert calls == [n_d, n_d]  # the component was solved sparsely, once per call
    ref, ref_total = dense_optimum(n_d, n_t, det, track, cost, unassigned)
    np.testing.assert_array_equal(got, ref)
    assert total == pytest.approx(ref_total, abs=1e-9)
    hit = labels >= 0
    np.testing.assert_array_equal(det[edge[hit]], np.flatnonzero(hit))
    np.testing.assert_array_equal(track[edge[hit]], labels[hit])
