"""The fast paths of a scan of a few tracks and detections against the general ones, bit for
bit: the assignment's loop over a handful of pairs, its components and its bookkeeping in
Python scalars (tracker.association.sparse_assignment, and gnn-assoll's with detection scores
in tracker.association.assoll), the index, selection, first tracks' pairs and detections
outside the gates of a handful of pairs (tracker.association.pairs), a join with no tracks
(tracker.trackset), a shared R tested once (tracker.scan), the components' sorted distinct
nodes (tracker.components), the 2 x 2 trace of the candidate bound
(tracker.association.candidates), the linear model's shared H in the update
(tracker.filters.gaussian), the score logic's scalars made once (tracker.lifecycle.score), and
the tracker's last decision made when asked for, its new set kept without a copy, a few rows
compared as lists and the rows a scan keeps found in Python scalars (tracker.core.tracker)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from tracker import Tracker
from tracker import scan as scan_module
from tracker.association import assoll
from tracker.association import pairs as pairs_module
from tracker.association import sparse_assignment as sa
from tracker.association.assoll import GnnAssoLL
from tracker.association.candidates import _trace
from tracker.association.graph import component_labels
from tracker.association.pairs import ScanPairs
from tracker.association.params import AssociationParams
from tracker.components import unique_inverse
from tracker.core import tracker as tracker_module
from tracker.core.decision import scan_decision
from tracker.errors import DetectionError
from tracker.filters import kalman
from tracker.filters.gaussian import ExtendedKalmanFilter
from tracker.filters.measurement import CV_2D, CV_3D, H1, H2, H11, XYZ
from tracker.lifecycle.one_point import OnePointInitiation
from tracker.lifecycle.score import ScoreLogic, hit_increment, initial_score, miss_increment
from tracker.linalg import cholesky_lower, solve_lower, symmetrize
from tracker.scan import make_array_scan, make_scan
from tracker.trackset import CONFIRMED, DELETED, TENTATIVE, TrackSet
from tracker.types import Detection


def small_problem(rng: np.random.Generator, ties: bool):
    """A random assignment problem of at most FEW_PAIRS pairs: stars and wider components,
    with whole-number costs when ``ties`` (so that equal gains occur)."""
    n_d, n_t = int(rng.integers(1, 9)), int(rng.integers(1, 9))
    mask = rng.random((n_d, n_t)) < rng.uniform(0.1, 0.6)
    mask[rng.integers(n_d), rng.integers(n_t)] = True  # at least one pair
    det, track = (a.astype(np.intp) for a in np.nonzero(mask))
    keep = rng.permutation(det.size)[: sa.FEW_PAIRS]
    det, track = det[np.sort(keep)], track[np.sort(keep)]
    if ties:
        cost = rng.integers(0, 6, det.size).astype(float)
        unassigned = rng.integers(2, 6, n_d).astype(float)
    else:
        cost = rng.uniform(0.0, 12.0, det.size)
        unassigned = rng.uniform(4.0, 10.0, n_d)
    return n_d, n_t, det, track, cost, unassigned


def pairs_of(n_d: int, n_t: int, det, track, d2_maha, **fields) -> ScanPairs:
    """Gated 2-D pairs of ``n_t`` tracks and ``n_d`` detections with the given d2_Maha and
    further fields (``log_det_s`` zeros unless given)."""
    fields.setdefault("log_det_s", np.zeros(det.size))
    return ScanPairs(
        n_tracks=n_t,
        n_dets=n_d,
        track=track,
        det=det,
        d2_maha=d2_maha,
        dim=np.full(det.size, 2, np.intp),
        det_dim=np.full(n_d, 2, np.intp),
        **fields,
    )


@pytest.mark.parametrize("ties", [False, True])
@pytest.mark.parametrize("seed", range(60))
def test_few_pairs_optimum_takes_the_pairs_of_the_components_optimum(seed, ties):
    """The loop over a handful of pairs picks exactly the vectorised path's pairs (a star's
    first pair of least gain on a tie, the same dense problem for a wider component)."""
    rng = np.random.default_rng(seed)
    n_d, n_t, det, track, cost, unassigned = small_problem(rng, ties)
    few = sa._few_pairs_optimum(n_d, n_t, det, track, cost, unassigned)
    general = sa._components_optimum(n_d, n_t, det, track, cost, unassigned)
    assert few.dtype == general.dtype == np.intp
    np.testing.assert_array_equal(np.sort(few), np.sort(general))


def test_few_pairs_optimum_on_hand_made_cases():
    """A star of one detection and three tracks with a tie (the first pair wins), a star whose
    pairs save nothing (none taken), and a 2 x 2 component: the general path's pairs."""
    det = np.array([0, 0, 0, 1, 2, 2, 3, 3], np.intp)
    track = np.array([0, 1, 2, 3, 4, 5, 4, 5], np.intp)
    cost = np.array([1.0, 1.0, 2.0, 9.0, 1.0, 3.0, 3.0, 1.0])
    unassigned = np.array([5.0, 4.0, 6.0, 6.0])
    few = sa._few_pairs_optimum(4, 6, det, track, cost, unassigned)
    general = sa._components_optimum(4, 6, det, track, cost, unassigned)
    np.testing.assert_array_equal(np.sort(few), np.sort(general))
    np.testing.assert_array_equal(np.sort(few), [0, 4, 7])


@pytest.mark.parametrize("seed", range(30))
def test_few_pairs_optimum_of_pairs_sharing_no_node_is_the_general_paths(seed):
    """Pairs of which no two share a detection or a track (each its own component): the pairs
    whose gain is below 0 (not those of gain 0), as the vectorised path's stars take them."""
    rng = np.random.default_rng(seed)
    k = int(rng.integers(1, 8))
    n_d, n_t = k + int(rng.integers(0, 3)), k + int(rng.integers(0, 3))
    det = np.sort(rng.permutation(n_d)[:k]).astype(np.intp)
    track = rng.permutation(n_t)[:k].astype(np.intp)
    unassigned = rng.integers(2, 6, n_d).astype(float)
    cost = unassigned[det] + rng.integers(-2, 3, k)  # gains -2 .. 2, 0 among them
    few = sa._few_pairs_optimum(n_d, n_t, det, track, cost, unassigned)
    general = sa._components_optimum(n_d, n_t, det, track, cost, unassigned)
    assert few.dtype == np.intp
    np.testing.assert_array_equal(np.sort(few), np.sort(general))
    np.testing.assert_array_equal(few, np.flatnonzero(cost - unassigned[det] < 0))


@pytest.mark.parametrize("seed", range(60))
def test_pair_components_group_the_pairs_as_component_labels(seed):
    """The union-find over the pairs' own nodes groups the pairs as the labels of the whole
    graph do, each component's pairs in order and the components by their first pair."""
    rng = np.random.default_rng(seed)
    n_d, n_t, det, track, _, _ = small_problem(rng, ties=False)
    order = rng.permutation(det.size)  # pairs in any order, not only sorted ones
    det, track = det[order], track[order]
    labels = component_labels(n_d + n_t, det, n_d + track)[det].tolist()
    members: dict[int, list[int]] = {}
    for e, c in enumerate(labels):
        members.setdefault(c, []).append(e)
    assert sa._pair_components(n_d, det.tolist(), track.tolist()) == list(members.values())


@pytest.mark.parametrize("seed", range(40))
def test_few_pairs_assigned_is_the_general_paths(seed):
    """The scalar bookkeeping of a handful of pairs (some not allowed: an infinite cost) gives
    the vectorised path's track and pair of every detection."""
    rng = np.random.default_rng(seed)
    n_d, n_t, det, track, cost, unassigned = small_problem(rng, ties=seed % 2 == 0)
    cost[rng.random(cost.size) < 0.2] = np.inf
    few = sa._few_pairs_assigned(n_d, n_t, det, track, cost, unassigned)
    finite = np.isfinite(cost).nonzero()[0]
    out, edge_of = np.full(n_d, -1, np.intp), np.full(n_d, -1, np.intp)
    if finite.size:
        take = sa._components_optimum(
            n_d, n_t, det[finite], track[finite], cost[finite], unassigned
        )
        out[det[finite][take]], edge_of[det[finite][take]] = track[finite][take], finite[take]
    for got, want in zip(few, (out, edge_of), strict=True):
        assert got.dtype == np.intp
        np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("seed", range(40))
def test_few_pairs_index_is_the_binary_searchs(seed):
    """The dictionary of a handful of pairs finds the index of every wanted pair as the binary
    search does, -1 for a pair that is not there, with the pairs in key order (one model) or
    not (several)."""
    rng = np.random.default_rng(seed)
    n_d, n_t, det, track, _, _ = small_problem(rng, ties=False)
    if seed % 2:
        order = rng.permutation(det.size)
        det, track = det[order], track[order]
    m = det.size
    pairs = pairs_of(n_d, n_t, det, track, np.zeros(m))
    want_t = rng.integers(0, n_t, 12).astype(np.intp)
    want_d = rng.integers(0, n_d, 12).astype(np.intp)
    want_t[:m], want_d[:m] = track[:12], det[:12]
    few = pairs.index(want_t, want_d)
    assert few.dtype == np.intp
    np.testing.assert_array_equal(few, pairs._searched_index(want_t, want_d))
    np.testing.assert_array_equal(pairs.index(want_t[:0], want_d[:0]), np.zeros(0, np.intp))


@pytest.mark.parametrize("seed", range(40))
def test_few_pairs_select_is_the_masked_select(seed):
    """The renumbering of a handful of pairs in Python scalars keeps the pairs, order and new
    numbers of the array path, every field of them."""
    rng = np.random.default_rng(seed)
    n_d, n_t, det, track, cost, _ = small_problem(rng, ties=False)
    m = det.size
    pairs = pairs_of(
        n_d,
        n_t,
        det,
        track,
        cost,
        log_det_s=rng.normal(size=m),
        white=rng.normal(size=(m, 2)),
        chol=rng.normal(size=(m, 2, 2)),
        log_false=rng.normal(size=n_d),
    )
    tracks = rng.permutation(n_t)[: rng.integers(0, n_t + 1)].astype(np.intp)
    dets = np.sort(rng.permutation(n_d)[: rng.integers(0, n_d + 1)]).astype(np.intp)
    few, masked = pairs.select(tracks, dets), pairs._masked_select(tracks, dets)
    for name, value in vars(masked).items():
        got = getattr(few, name)
        if isinstance(value, np.ndarray):
            assert got.dtype == value.dtype, name
            np.testing.assert_array_equal(got, value)
        else:
            assert got == value, name


@pytest.mark.parametrize("n", [0, 1, 5, tracker_module.FEW_ROWS, tracker_module.FEW_ROWS + 1, 300])
def test_every_row_of_lists_is_the_arrays(n):
    """A few rows compared as lists, more as arrays: the same answer, in order or not."""
    rows = np.arange(n, dtype=np.intp)
    cases = [rows, rows[:-1], np.concatenate([rows, [n]]).astype(np.intp), rows[::-1].copy()]
    for r in cases:
        want = r.size == n and bool((r == np.arange(n)).all())
        assert tracker_module._every_row(r, n) is want


@pytest.mark.parametrize("seed", range(30))
def test_few_fates_are_the_array_formulas(seed):
    """The rows that a scan keeps, confirms and deletes, in Python scalars for a few tracks:
    those of the array formulas of the general path."""
    rng = np.random.default_rng(seed)
    n, n_c = int(rng.integers(0, 16)), int(rng.integers(0, 8))
    n_c = min(n_c, n)
    status = rng.choice([TENTATIVE, CONFIRMED, DELETED], n).astype(np.int8)
    status[:n_c][status[:n_c] == TENTATIVE] = CONFIRMED  # the plan's rows are confirmed ones
    ids = rng.permutation(100)[:n].astype(np.int64)
    best = rng.random(n_c) < 0.7
    alive, promoted, still, deleted = tracker_module._few_fates(
        status.tolist(), ids.tolist(), best.tolist(), n_c
    )
    dead = status == DELETED
    assert alive == (~dead[:n_c]).nonzero()[0].tolist()
    assert promoted == ((status[n_c:] == CONFIRMED).nonzero()[0] + n_c).tolist()
    assert still == ((status[n_c:] == TENTATIVE).nonzero()[0] + n_c).tolist()
    reported = np.concatenate([best, np.ones(n - n_c, bool)])
    assert deleted == sorted(ids[dead & reported].tolist())


@pytest.mark.parametrize("seed", range(30))
def test_head_of_pairs_in_track_order_is_the_selection(seed):
    """The pairs of the first tracks (views when the pairs are in track order, copies when
    not) are those of the selection of those tracks and every detection, field by field."""
    rng = np.random.default_rng(seed)
    n_d, n_t, det, track, cost, _ = small_problem(rng, ties=False)
    if seed % 3 == 0:
        order = rng.permutation(det.size)
        det, track, cost = det[order], track[order], cost[order]
    m = det.size
    pairs = pairs_of(
        n_d,
        n_t,
        det,
        track,
        cost,
        log_det_s=rng.normal(size=m),
        white=rng.normal(size=(m, 2)),
        chol=rng.normal(size=(m, 2, 2)),
    )
    n = int(rng.integers(0, n_t + 1))
    head = pairs.head(n)
    want = pairs._masked_select(np.arange(n, dtype=np.intp), np.arange(n_d, dtype=np.intp))
    for name, value in vars(want).items():
        if isinstance(value, np.ndarray):
            np.testing.assert_array_equal(getattr(head, name), value)
        elif name != "log_false":
            assert getattr(head, name) == value, name


@pytest.mark.parametrize("seed", range(40))
def test_few_pairs_best_with_scores_is_the_array_paths(seed, monkeypatch):
    """gnn-assoll's best assignment with detection scores, its bookkeeping in Python scalars
    for a handful of pairs: the labels and the cost of the array path, bit for bit."""
    rng = np.random.default_rng(seed)
    n_d, n_t, det, track, cost, _ = small_problem(rng, ties=seed % 2 == 0)
    m = det.size
    pairs = pairs_of(
        n_d,
        n_t,
        det,
        track,
        cost,
        log_det_s=rng.normal(size=m),
        log_false=rng.normal(scale=2.0, size=n_d),
    )
    params = AssociationParams(p_d=0.87, beta_fd=5e-4, beta_nt=1e-5, gate_probability=0.999)
    strategy = GnnAssoLL()
    (few,) = strategy.assign(pairs, params)
    monkeypatch.setattr(assoll, "FEW_PAIRS", -1)  # the array path
    (general,) = strategy.assign(pairs, params)
    assert few.det_track.dtype == general.det_track.dtype
    np.testing.assert_array_equal(few.det_track, general.det_track)
    assert few.cost == general.cost


@pytest.mark.parametrize("seed", range(30))
def test_few_pairs_outside_gates_are_the_array_paths(seed, monkeypatch):
    """The detections in no gate of some tracks, in Python scalars for a handful of pairs:
    those of the array path, in order."""
    rng = np.random.default_rng(seed)
    n_d, n_t, det, track, cost, _ = small_problem(rng, ties=False)
    pairs = pairs_of(n_d, n_t, det, track, cost)
    tracks = rng.permutation(n_t)[: rng.integers(0, n_t + 1)].astype(np.intp)
    dets = np.sort(rng.permutation(n_d)[: rng.integers(0, n_d + 1)]).astype(np.intp)
    few = pairs.outside_gates(tracks, dets)
    monkeypatch.setattr(pairs_module, "FEW_PAIRS", -1)  # the array path
    general = pairs.outside_gates(tracks, dets)
    assert few.dtype == general.dtype
    np.testing.assert_array_equal(few, general)


def test_concat_of_no_tracks_is_a_copy(rng):
    """A set joined with an empty one has the concatenation's arrays, new ones."""
    x = rng.normal(size=(3, 4))
    P = np.broadcast_to(np.eye(4), (3, 4, 4)).copy()
    a = TrackSet.new(np.arange(3), x, P, 1.0, np.array([0, -1, 2], np.intp))
    empty = TrackSet.new(np.zeros(0, np.int64), x[:0], P[:0], 2.0, np.zeros(0, np.intp))
    joined = a.concat(empty)
    for name in a._fields():
        want = np.concatenate([getattr(a, name), getattr(empty, name)])
        got = getattr(joined, name)
        assert got.dtype == want.dtype and got is not getattr(a, name)
        np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("seed", range(20))
def test_unique_inverse_is_numpys(seed):
    a = np.random.default_rng(seed).integers(0, 12, int(seed) + 1).astype(np.intp)
    values, inverse = unique_inverse(a)
    ref_values, ref_inverse = np.unique(a, return_inverse=True)
    np.testing.assert_array_equal(values, ref_values)
    np.testing.assert_array_equal(inverse, ref_inverse)
    assert inverse.dtype == ref_inverse.dtype


def test_2x2_trace_is_einsums(rng):
    A = rng.normal(size=(500, 2, 2)) * np.exp(rng.uniform(-30, 30, size=(500, 1, 1)))
    np.testing.assert_array_equal(_trace(A), np.einsum("...ii->...", A))
    B = rng.normal(size=(7, 3, 3))
    np.testing.assert_array_equal(_trace(B), np.einsum("...ii->...", B))


@pytest.mark.parametrize("model", [H1, H2, H11], ids=lambda m: m.name)
def test_linear_update_with_its_shared_H_is_the_jacobians(rng, model):
    """The EKF's update of a linear model with its one H gives the bits of the update with the
    Jacobian broadcast to every row."""
    n, k = model.dim, 9
    A = rng.normal(size=(k, 4, 4))
    P = A @ A.transpose(0, 2, 1) + np.eye(4)
    x = rng.normal(size=(k, 4))
    R = np.broadcast_to(np.diag([0.015, 0.04])[:n, :n], (k, n, n)).copy()
    z = rng.normal(size=(k, n))
    H = model.jacobian(x)
    L = cholesky_lower(symmetrize(H @ P @ H.swapaxes(-1, -2) + R))
    y = solve_lower(L, z - model.h(x))
    got = ExtendedKalmanFilter().update(model, x, P, z, R, L, y)
    ref = kalman.update_factored(x, P, H, R, L, y)
    for a, b in zip(got, ref, strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("d, n", [(4, 2), (6, 3), (4, 1)])
def test_a_shared_gain_update_is_the_general_update(rng, d, n):
    """The update of rows that share P, H and R from their one gain (what a one-point
    initiation with a configured R does) gives the bits of kalman.update for every row count."""
    H = np.zeros((n, d))
    H[np.arange(n), np.arange(n)] = 1.0
    P0 = np.diag(rng.uniform(1.0, 1e4, d))
    B = rng.normal(size=(n, n))
    R1 = B @ B.T + 0.1 * np.eye(n)
    gain = kalman.shared_gain(P0, H, R1)
    for k in range(1, 15):
        x = rng.normal(size=(k, d))
        dz = rng.normal(size=(k, n)) * 5.0
        got = kalman.update_shared(x, dz, gain)
        ref = kalman.update(x, P0, dz, H, np.broadcast_to(R1, (k, n, n)))
        for a, b in zip(got, ref, strict=True):
            np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("state, model", [(CV_2D, H1), (CV_3D, XYZ)])
def test_one_point_births_with_a_configured_R_are_the_general_updates(rng, state, model):
    """One-point births from detections with one configured R (broadcast: the shared gain,
    made once and reused) give the bits of the update with R per detection."""
    model = model.for_state(state)
    init = OnePointInitiation(position_std=300.0, velocity_std=20.0)
    n = model.dim
    R1 = np.diag(np.linspace(0.5, 2.0, n))
    for k in (1, 3, 1, 7):  # the second call of each row count reuses the gain
        z = rng.normal(size=(k, n)) * 50.0
        R_shared = np.broadcast_to(R1, (k, n, n))
        shared = make_array_scan(0.0, SimpleNamespace(model=model, z=z, R=R_shared), state)
        R_own = np.repeat(R1[None], k, axis=0)
        own = make_array_scan(0.0, SimpleNamespace(model=model, z=z, R=R_own), state)
        got, ref = init.initiate(shared, np.arange(k)), init.initiate(own, np.arange(k))
        for a, b in zip(got, ref, strict=True):
            np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("seed", range(5))
def test_few_all_pairs_bound_is_cdists(seed, monkeypatch):
    """The all-pairs trace bound of a handful of 2-D pairs, its squares written out, finds the
    candidates that scipy's cdist finds, in the same order, with the same dz."""
    from tracker.association import candidates

    rng = np.random.default_rng(seed)
    n_t, m = int(rng.integers(1, 20)), int(rng.integers(1, 20))
    z_pred, z = rng.normal(size=(n_t, 2)) * 30.0, rng.normal(size=(m, 2)) * 30.0
    tr_t, tr_d = rng.uniform(1.0, 200.0, n_t), rng.uniform(0.5, 5.0, m)
    got = candidates._all_pairs_rows(H1, z, z_pred, tr_t, tr_d, 9.21)
    monkeypatch.setattr(candidates, "FEW_ALL_PAIRS", 0)
    ref = candidates._all_pairs_rows(H1, z, z_pred, tr_t, tr_d, 9.21)
    assert ref[0].size  # some pairs inside the bound, some outside
    assert ref[0].size < n_t * m or n_t * m == 1
    for a, b in zip(got, ref, strict=True):
        np.testing.assert_array_equal(a, b)


def test_pairs_made_without_init_are_the_dataclass(rng):
    """Pairs made without the frozen dataclass's __init__ (a selection, scores added) have
    exactly its fields, the optional ones None, and stay frozen."""
    import dataclasses

    n = 6
    track, det = np.arange(n) % 3, np.arange(n)
    made = pairs_module._made_pairs(
        n_tracks=3,
        n_dets=n,
        track=track,
        det=det,
        d2_maha=rng.uniform(0.0, 9.0, n),
        log_det_s=rng.normal(size=n),
        dim=np.full(n, 2),
        det_dim=np.full(n, 2),
    )
    names = {f.name for f in dataclasses.fields(ScanPairs)}
    assert set(vars(made)) == names
    assert made.white is None and made.log_false is None and made.d2_gate is None
    scored = made.with_log_false(np.zeros(n))
    assert set(vars(scored)) == names and scored.log_false is not None
    ref = dataclasses.replace(made, log_false=np.zeros(n))
    for name in names:
        a, b = getattr(scored, name), getattr(ref, name)
        assert (a is None and b is None) or np.array_equal(a, b)
    with pytest.raises(dataclasses.FrozenInstanceError):
        made.n_tracks = 4  # type: ignore[misc]


def test_score_advance_is_the_increments_of_the_module(rng):
    """The scan's scalars made once give the bits of hit_increment, miss_increment and
    initial_score, for the logic's parameters and for a scan's own."""
    logic = ScoreLogic(0.87, 5e-4, 1e-5, 4.0, 12.0)
    n = 12
    for p_d, beta_fd, beta_nt in [(0.87, 5e-4, 1e-5), (0.6, 2e-3, 3e-6)]:
        no_detection = np.full(n, -1, np.intp)
        x, P = np.zeros((n, 4)), np.zeros((n, 4, 4))
        tracks = TrackSet.new(np.arange(n), x, P, 0.0, no_detection)
        tracks.score = np.where(np.arange(n) < 3, np.nan, rng.normal(size=n))
        tracks.max_score = np.fmax(tracks.score, 1.0)
        loglik = np.where(rng.random(n) < 0.5, np.nan, rng.normal(size=n))
        params = None if p_d == 0.87 else AssociationParams(p_d, beta_fd, beta_nt)
        old_score = tracks.score.copy()
        logic.advance(tracks, loglik, params)
        hit = ~np.isnan(loglik)
        inc = np.where(
            hit,
            hit_increment(np.where(hit, loglik, 0.0), p_d, beta_fd),
            miss_increment(p_d),
        )
        new = np.isnan(old_score)
        born = np.where(new & hit, loglik, 0.0)
        ref = np.where(new, initial_score(beta_nt, beta_fd) + born, old_score + inc)
        np.testing.assert_array_equal(tracks.score, ref)


def test_one_group_index_is_every_detection_in_order(rng):
    """The update indexes a scan's one group by the scan's detection numbers: the group of a
    scan of one model holds every detection, 0 .. size - 1."""
    dets = [Detection.make(rng.normal(size=2), 0.1 * np.eye(2)) for _ in range(5)]
    (group,) = make_scan(0.0, dets).groups
    np.testing.assert_array_equal(group.index, np.arange(5))

    class Arrays:
        model, z, R = H1, rng.normal(size=(4, 2)), np.broadcast_to(0.1 * np.eye(2), (4, 2, 2))

    (group,) = make_array_scan(0.0, Arrays()).groups
    np.testing.assert_array_equal(group.index, np.arange(4))


def test_a_shared_R_is_tested_once_and_gives_the_same_scan(rng):
    """A configured R broadcast over the detections passes its tests once; the later scans
    with it test only z, and hold the same arrays (the scan's own copy of the matrix, broadcast)."""
    R_one = np.array([[0.0137, 0.0], [0.0, 0.0391]])  # a matrix no other test shares

    class Arrays:
        model, z = H1, rng.normal(size=(3, 2))
        R = np.broadcast_to(R_one, (3, 2, 2))

    assert not scan_module._is_known_shared_R(Arrays.R)
    (first,) = make_array_scan(0.0, Arrays()).groups
    assert scan_module._is_known_shared_R(Arrays.R)
    (again,) = make_array_scan(1.0, Arrays()).groups
    for group in (first, again):
        np.testing.assert_array_equal(group.R, np.broadcast_to(R_one, (3, 2, 2)))
        np.testing.assert_array_equal(group.z, Arrays.z)
        # the scan's own matrix (not the caller's), broadcast read-only as the caller's was
        assert not np.shares_memory(group.R, R_one) and group.R.strides[0] == 0
        assert not group.R.flags.writeable
    Arrays.z = Arrays.z.copy()
    Arrays.z[1, 0] = np.nan  # z is still tested: the general path names the detection
    with pytest.raises(DetectionError, match="not finite") as err:
        make_array_scan(2.0, Arrays())
    assert err.value.where == "detection 1"


def test_a_shared_R_that_fails_is_refused_every_time(rng):
    """A broadcast R that is not positive definite is not remembered: refused each scan."""

    class Arrays:
        model, z = H1, rng.normal(size=(2, 2))
        R = np.broadcast_to(np.array([[1.0, 2.0], [2.0, 1.0]]), (2, 2, 2))

    for _ in range(2):
        with pytest.raises(DetectionError, match="not positive definite"):
            make_array_scan(0.0, Arrays())
    assert not scan_module._is_known_shared_R(Arrays.R)


def walk(rng: np.random.Generator, frames: int):
    """Scans of a few targets moving on a line with some clutter."""
    for k in range(frames):
        z = [np.array([10.0 * i + 0.5 * k, 2.0 * i]) + 0.05 * rng.normal(size=2) for i in range(4)]
        z += [rng.uniform(-20, 60, size=2) for _ in range(int(rng.integers(0, 3)))]
        yield 0.1 * k, [Detection.make(v, 0.01 * np.eye(2)) for v in z]


def test_last_decision_made_when_asked_is_the_scans(rng):
    """last_decision is what scan_decision gives for the scan's own parts, None after reset."""
    tracker = Tracker(strategy="gnn-assoll")
    for t, dets in walk(rng, 12):
        tracker.step(t, dets)
    decision = tracker.last_decision
    assert decision is not None
    assert tracker.last_decision is decision  # made once
    assert decision.det_track_id.shape == (len(dets),)
    assert tracker.reset().last_decision is None
    expected = []
    for t, dets in walk(np.random.default_rng(7), 6):
        tracker.step(t, dets)
        parts = tracker._decide.args  # type: ignore[union-attr]
        expected.append(scan_decision(*parts))
        got = tracker.last_decision
        assert got is not None
        np.testing.assert_array_equal(got.det_track_id, expected[-1].det_track_id)
        np.testing.assert_array_equal(got.det_kind, expected[-1].det_kind)


def test_returned_tracks_stay_as_returned(rng):
    """A scan's set kept without a copy (nothing deleted or moved) shares nothing that a later
    scan writes into: every returned TrackList keeps its values."""
    tracker = Tracker(strategy="gnn-assoll")
    kept = []
    for t, dets in walk(rng, 25):
        tracks = tracker.step(t, dets)
        kept.append((tracks, tracks.ids.copy(), tracks.states.copy(), tracks.statuses.copy()))
    for tracks, ids, states, statuses in kept:
        np.testing.assert_array_equal(tracks.ids, ids)
        np.testing.assert_array_equal(tracks.states, states)
        np.testing.assert_array_equal(tracks.statuses, statuses)


def test_check_finite_names_the_first_track_not_finite_and_passes_huge_finite_values():
    """An inf or NaN entry of a state or covariance is refused naming its track; huge finite
    entries are not."""
    from tracker.core.steps import check_finite
    from tracker.errors import InputError

    x = np.zeros((3, 4))
    P = np.broadcast_to(np.eye(4), (3, 4, 4)).copy()
    tracks = TrackSet.new(np.array([4, 7, 9]), x, P, 0.0, np.full(3, -1, np.intp))
    check_finite(tracks, "update")
    tracks.x = x.copy()
    tracks.x[1, 2] = np.inf
    with pytest.raises(InputError, match="the update of track 7 is not finite"):
        check_finite(tracks, "update")
    tracks.x = x
    tracks.P = P.copy()
    tracks.P[2, 0, 1] = np.nan
    with pytest.raises(InputError, match="the prediction of track 9 is not finite"):
        check_finite(tracks, "prediction")
    tracks.P = np.full((3, 4, 4), 1e308)
    check_finite(tracks, "update")


def test_scores_with_no_possible_label_name_the_detection():
    """beta_FD = beta_NT = 0 with detection scores: a detection in no gate can be neither false
    nor new, an InputError naming it (the sum test of the unassigned costs finds it)."""
    from tracker.errors import InputError

    pairs = pairs_of(
        2,
        1,
        np.array([1], np.intp),
        np.array([0], np.intp),
        np.array([1.0]),
        log_false=np.array([0.5, -0.5]),
    )
    params = AssociationParams(p_d=0.9, beta_fd=0.0, beta_nt=0.0)
    with pytest.raises(InputError, match="detection 0 can be neither false nor new"):
        GnnAssoLL().assign(pairs, params)


def test_a_scan_without_births_gives_a_new_set_of_no_tracks_each_time(rng):
    """No detection to start from: a set of no tracks of the state's entries, a new object each
    scan (its rows none, so nothing a caller writes reaches another scan's)."""
    from tracker.core.steps import initiate_tracks

    scan = make_array_scan(
        1.0,
        SimpleNamespace(
            model=H1, z=rng.normal(size=(3, 2)), R=np.broadcast_to(np.eye(2), (3, 2, 2))
        ),
    )
    init = OnePointInitiation()
    a = initiate_tracks(init, scan, np.zeros(0, np.intp), 5)
    b = initiate_tracks(init, scan, np.zeros(0, np.intp), 5)
    assert len(a) == len(b) == 0 and a is not b
    assert a.x.shape == (0, 4) and a.P.shape == (0, 4, 4)
    empty = TrackSet.empty(4)
    for name in ("id", "x", "P", "status", "hits", "history", "score", "attributes"):
        assert getattr(a, name).dtype == getattr(empty, name).dtype, name
    born = initiate_tracks(init, scan, np.array([0, 2], np.intp), 5)
    np.testing.assert_array_equal(born.id, [5, 6])
    np.testing.assert_array_equal(born.x[:, :2], scan.groups[0].z[[0, 2]])


@pytest.mark.parametrize("r", [0, 2])
def test_select_of_integer_rows_is_indexing(rng, r):
    """A selection by integer rows (gathered by take for the arrays of several axes) gives
    every field's indexed rows, dtype and layout; a mask and a slice as before."""
    n, d = 7, 4
    modes = None
    if r:
        modes = (rng.normal(size=(n, r, d)), rng.normal(size=(n, r, d, d)), rng.normal(size=(n, r)))
    tracks = TrackSet.new(
        np.arange(n) + 3,
        rng.normal(size=(n, d)),
        rng.normal(size=(n, d, d)),
        1.5,
        rng.integers(-1, 4, n).astype(np.intp),
        score=rng.normal(size=n),
        attributes=np.array([{"k": i} for i in range(n)] + [None], object)[:n],
        modes=modes,
    )
    for index in (np.array([4, 0, 6, 6], np.intp), np.array([-1, 2], np.int64), np.arange(0)):
        part = tracks.select(index)
        for name in tracks._fields():
            want = getattr(tracks, name)[index]
            got = getattr(part, name)
            assert got.dtype == want.dtype and got.shape == want.shape, name
            assert got.flags.c_contiguous, name
            np.testing.assert_array_equal(got, want)
    mask = np.array([True, False, True, True, False, False, True])
    np.testing.assert_array_equal(tracks.select(mask).P, tracks.P[mask])
    assert np.shares_memory(tracks.select(slice(1, 3)).x, tracks.x)
