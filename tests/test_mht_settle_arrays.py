"""The clusters of several targets settled with array operations (tracker.mht.settle_arrays)
equal those of the settling one cluster at a time in Python (tracker.mht.split._general): the
same tracks, hypotheses (rows, log scores, paths), links and log score, to the bit."""

from __future__ import annotations

import numpy as np
import pytest

import tracker.mht.settle_arrays as settle_arrays
import tracker.mht.split as split
from tracker import AssociationParams, ConstantVelocity, Detection, Tracker

R = np.eye(2)


def _crowded_run(n_targets: int, side: float, scans: int, seed: int, n_scan: int):
    """Every scan's tracks and the clusters' hypotheses (rows, log scores, paths) and links of
    mht on targets and clutter crowded on a square (clusters merge and split)."""
    rng = np.random.default_rng(seed)
    x = np.concatenate(
        [rng.uniform(0, side, (n_targets, 2)), rng.uniform(-5, 5, (n_targets, 2))], axis=1
    )
    params = AssociationParams(p_d=0.9, beta_fd=20 / side**2, beta_nt=1e-6)
    tr = Tracker(
        motion=ConstantVelocity(q=0.5),
        strategy="mht",
        params=params,
        strategy_options={"n_scan": n_scan},
    )
    out = []
    for k in range(scans):
        x[:, :2] += x[:, 2:]
        seen = x[rng.random(n_targets) < 0.9, :2]
        z = np.concatenate([seen + rng.normal(0, 2.0, seen.shape), rng.uniform(0, side, (20, 2))])
        tracks = tr.step(float(k), [Detection.make(p, R) for p in z])
        clusters = [
            ([(h.rows.tolist(), h.log_score, h.path) for h in cl.hypotheses], cl.links)
            for cl in tr.hypotheses.clusters
        ]
        out.append(([(t.id, t.state.tolist()) for t in tracks], clusters, tr.hypotheses.log_score))
    return out


def _python_only(pc, general, alive, row_ids, oldest):
    """Every general cluster left to the settling in Python."""
    got = settle_arrays.settled_arrays(pc, general[:0], alive, row_ids, oldest)
    return settle_arrays.SettledArrays(got.table, got.made, got.settled_at, got.settled, general)


@pytest.mark.parametrize("n_scan", [1, 2, 3])
@pytest.mark.parametrize("seed", range(3))
def test_settled_arrays_equal_the_python_settling(seed, n_scan, monkeypatch):
    """Array settling against the Python one, scan after scan on a crowded load (clusters of
    several targets with several hypotheses, common rows, settled clusters, splits)."""
    fast = _crowded_run(60, 400.0, 10, seed, n_scan)
    with monkeypatch.context() as m:
        m.setattr(split, "settled_arrays", _python_only)
        slow = _crowded_run(60, 400.0, 10, seed, n_scan)
    assert fast == slow
    assert max(len(hyps) for _, scan, _ in slow for hyps, _ in scan) > 1


@pytest.mark.parametrize("seed", range(3))
def test_settled_arrays_with_every_cluster_and_few_bits(seed, monkeypatch):
    """The same with the one-target clusters settled as the others and at most 2 rows per
    cluster settled with arrays (the larger ones left to Python in the same scan)."""
    monkeypatch.setattr(split, "one_target_clusters", lambda n, *a: [False] * n)
    fast = _crowded_run(60, 400.0, 10, seed, 2)
    monkeypatch.setattr(settle_arrays, "MAX_ROWS", 2)
    mixed = _crowded_run(60, 400.0, 10, seed, 2)
    monkeypatch.setattr(split, "settled_arrays", _python_only)
    slow = _crowded_run(60, 400.0, 10, seed, 2)
    assert fast == slow
    assert mixed == slow
