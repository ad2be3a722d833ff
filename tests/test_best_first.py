"""The best-first ranking of a cluster's joint hypotheses (tracker.association.best_first)
against brute-force enumeration, Murty's method and a hand-worked case."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from tracker import AssociationParams, ConstantVelocity, Detection, Tracker
from tracker.association.assoll import AssoLLEntries, joint_cost, ranked_hypotheses
from tracker.association.best_first import best_first_hypotheses
from tracker.association.strategy import FALSE_TRACK, NEW_TRACK


def _brute_force(e: AssoLLEntries) -> list[tuple[float, tuple[int, ...]]]:
    """Every possible joint hypothesis of ``e`` with its joint_cost, cheapest first."""
    options = [
        [t for t in range(e.n_tracks) if math.isfinite(e.hit[j, t])]
        + [lab for lab, c in ((FALSE_TRACK, e.false), (NEW_TRACK, e.new)) if math.isfinite(c)]
        for j in range(e.n_dets)
    ]
    out = []
    for labels in itertools.product(*options):
        hits = [t for t in labels if t >= 0]
        if len(hits) != len(set(hits)):
            continue
        cost = joint_cost(e, np.array(labels, np.intp))
        if math.isfinite(cost):
            out.append((cost, tuple(labels)))
    out.sort(key=lambda item: item[0])
    return out


def test_hand_worked_case():
    """Two detections, one track (miss 2, false 5, no new track): det 0 hits (1 + 5 = 6), det 1
    hits (5 + 3 = 8), both false (5 + 5 + 2 = 12)."""
    e = AssoLLEntries(np.array([[1.0], [3.0]]), 5.0, math.inf, 2.0)
    got = best_first_hypotheses(e, 5)
    assert got is not None
    assert [c for c, _ in got] == [6.0, 8.0, 12.0]
    assert [lab.tolist() for _, lab in got] == [[0, FALSE_TRACK], [FALSE_TRACK, 0], [-1, -1]]
    assert all(lab.dtype == np.intp for _, lab in got)


@pytest.mark.parametrize("seed", range(40))
def test_equals_brute_force(seed):
    """Random clusters (0-5 tracks, 1-6 detections, gaps, with and without false and new
    entries): the k cheapest hypotheses of the full enumeration, the same costs to the bit;
    the same label vectors where no two costs are equal."""
    rng = np.random.default_rng(seed)
    n_d, n_t = int(rng.integers(1, 7)), int(rng.integers(0, 6))
    hit = np.where(rng.random((n_d, n_t)) < 0.6, rng.normal(3.0, 6.0, (n_d, n_t)), np.inf)
    false = math.inf if seed % 5 == 4 else float(rng.uniform(0, 15))
    new = math.inf if seed % 3 else float(rng.uniform(0, 15))
    e = AssoLLEntries(hit, false, new, float(rng.uniform(0.1, 6)))
    k = int(rng.integers(1, 40))
    full = _brute_force(e)
    ref = full[:k]
    got = best_first_hypotheses(e, k)
    assert got is not None
    assert [c for c, _ in got] == [c for c, _ in ref]
    costs = [c for c, _ in full[: k + 1]]  # a tie with the next one leaves the k-th open
    if len(set(costs)) == len(costs):
        assert [tuple(lab.tolist()) for _, lab in got] == [lab for _, lab in ref]


def test_ties_give_the_tied_costs_each_hypothesis_once():
    """Every hit 1 (3 detections, 3 tracks, false 1): many hypotheses tie; the costs are the
    enumeration's, every vector a distinct possible hypothesis of its cost."""
    e = AssoLLEntries(np.ones((3, 3)), 1.0, math.inf, 0.5)
    ref = _brute_force(e)
    for k in (1, 5, 17, len(ref), len(ref) + 3):
        got = best_first_hypotheses(e, k)
        assert got is not None
        assert [c for c, _ in got] == [c for c, _ in ref[:k]]
        vectors = [tuple(lab.tolist()) for _, lab in got]
        assert len(set(vectors)) == len(vectors)
        assert all(joint_cost(e, lab) == c for c, lab in got)


@pytest.mark.parametrize("seed", range(8))
def test_equals_murty_on_mht_sized_clusters(seed):
    """Clusters of 6-8 detections and tracks with most pairs gated, a detection a hit or
    false, as in the mht's crowded scans (beyond enumeration): Murty's k best, the same costs
    and labels in order."""
    rng = np.random.default_rng(1000 + seed)
    n_d, n_t = int(rng.integers(6, 9)), int(rng.integers(6, 9))
    hit = np.where(rng.random((n_d, n_t)) < 0.5, rng.uniform(20, 40, (n_d, n_t)), np.inf)
    e = AssoLLEntries(hit, 76.3, math.inf, 6.0)
    got = best_first_hypotheses(e, 10, max_nodes=10**6)
    ref = ranked_hypotheses(e, 10)
    assert got is not None and len(got) == len(ref)
    assert [c for c, _ in got] == [c for c, _ in ref]
    assert [lab.tolist() for _, lab in got] == [lab.tolist() for _, lab in ref]


def test_gives_way_where_it_cannot_bound_or_would_push_too_much():
    """None for an infinite miss cost (P_D = 1) and beyond max_nodes; [] where a detection has
    no possible label."""
    hit = np.array([[1.0, 2.0], [2.0, 1.0]])
    assert best_first_hypotheses(AssoLLEntries(hit, 5.0, math.inf, math.inf), 3) is None
    assert best_first_hypotheses(AssoLLEntries(hit, 5.0, math.inf, 1.0), 3, max_nodes=2) is None
    no_option = np.array([[1.0, np.inf], [np.inf, np.inf]])
    assert best_first_hypotheses(AssoLLEntries(no_option, math.inf, math.inf, 1.0), 3) == []


def _crowded_run(n_targets: int, scans: int) -> list:
    """Every scan's tracks and cluster hypotheses of the mht on targets crowded on a square of
    60 m, seen with 10 m noise: clusters of several detections and tracks."""
    rng = np.random.default_rng(7)
    x = np.concatenate(
        [rng.uniform(0, 60, (n_targets, 2)), rng.uniform(-1, 1, (n_targets, 2))], axis=1
    )
    tr = Tracker(
        motion=ConstantVelocity(q=1.0),
        strategy="mht",
        params=AssociationParams(p_d=0.95, beta_fd=1e-6, beta_nt=1e-6),
    )
    R = 100.0 * np.eye(2)
    out = []
    for k in range(scans):
        x[:, :2] += x[:, 2:]
        seen = x[rng.random(n_targets) < 0.95, :2]
        z = seen + rng.normal(0, 10.0, seen.shape)
        tracks = tr.step(float(k), [Detection.make(p, R) for p in z])
        clusters = [
            [(h.rows.tolist(), h.log_score) for h in cl.hypotheses] for cl in tr.hypotheses.clusters
        ]
        out.append(([(t.id, t.state.tolist()) for t in tracks], clusters))
    return out


def test_mht_children_are_those_of_murty(monkeypatch):
    """A crowded mht run ranks clusters beyond enumeration by best-first search; with Murty's
    method instead, every track, hypothesis and log score is the same to the bit."""
    import tracker.mht.children as children

    calls = []

    def counted(e, k):
        got = best_first_hypotheses(e, k)
        calls.append(got is not None)
        return got

    monkeypatch.setattr(children, "best_first_hypotheses", counted)
    with_search = _crowded_run(8, 15)
    assert sum(calls) > 0  # the search ranked some clusters
    monkeypatch.setattr(children, "best_first_hypotheses", lambda e, k: None)
    assert _crowded_run(8, 15) == with_search
