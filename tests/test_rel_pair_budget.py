"""Reliability, bounded pairs (docs/reliability.md, "Bounded pairs"): a scan whose candidate
pairs would exhaust memory is refused with a message naming the scan and its size, the tracker
unchanged; below the limit the chunked search gives exactly the pairs of one search."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from tracker import AssociationParams, RangeBearing, Tracker
from tracker.association import candidates
from tracker.association.candidates import PairBudgetError, candidate_pairs
from tracker.filters.measurement import H1

ROOT = Path(__file__).resolve().parents[1]


def dense_scan(n: int, side: float, seed: int) -> SimpleNamespace:
    rng = np.random.default_rng(seed)
    R = np.broadcast_to(25.0 * np.eye(2), (n, 2, 2)).copy()
    return SimpleNamespace(model="H1", z=rng.uniform(0.0, side, (n, 2)), R=R)


def group_inputs(model, n_t: int, m: int, seed: int):
    """Tracks' predicted measurements and their HPH^T, and detections, of one group."""
    rng = np.random.default_rng(seed)
    if model is H1:
        z_pred = rng.uniform(0.0, 400.0, (n_t, 2))
        z = rng.uniform(0.0, 400.0, (m, 2))
    else:  # range, bearing of targets around a sensor at the origin
        z_pred = np.column_stack([rng.uniform(100.0, 8000.0, n_t), rng.uniform(-3.0, 3.0, n_t)])
        z = np.column_stack([rng.uniform(100.0, 8000.0, m), rng.uniform(-3.0, 3.0, m)])
    scale = np.array([1.0, 1.0]) if model is H1 else np.array([1.0, 1e-5])
    HPHt = np.einsum("k,ij->kij", rng.uniform(5.0, 400.0, n_t), np.diag(scale))
    R = np.einsum("k,ij->kij", rng.uniform(1.0, 50.0, m), np.diag(scale))
    return z, R, z_pred, HPHt


@pytest.mark.parametrize("search", ["tree", "all-pairs"])
@pytest.mark.parametrize("which", ["linear", "range-bearing"])
def test_the_chunked_search_gives_the_pairs_of_one_search(monkeypatch, search, which):
    """Chunks of a few tracks each (a limit far below the tracks x detections) give the same
    pairs, in the same order, with the same dz as one search over every track."""
    model = H1 if which == "linear" else RangeBearing(position=(0.0, 0.0))
    if search == "tree" and which == "range-bearing":
        pytest.skip("the k-d tree is for linear models (range-bearing takes all pairs)")
    z, R, z_pred, HPHt = group_inputs(model, 300, 250, seed=1)
    threshold = 9.21
    want = candidate_pairs(model, z, R, z_pred, HPHt, threshold, search)
    n = want[0].size
    assert 100 < n < 300 * 250 // 8  # a gate that keeps some pairs and drops most
    limit = 2 * n  # above the candidates, and chunks of 2 n // 250 tracks: several
    assert 300 // (limit // 250) >= 4
    monkeypatch.setattr(candidates, "MAX_CANDIDATE_PAIRS", limit)
    got = candidate_pairs(model, z, R, z_pred, HPHt, threshold, search)
    for a, b in zip(got, want, strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("search", ["tree", "all-pairs"])
def test_candidates_over_the_limit_are_refused(monkeypatch, search):
    z, R, z_pred, HPHt = group_inputs(H1, 300, 250, seed=1)
    n = candidate_pairs(H1, z, R, z_pred, HPHt, 9.21, search)[0].size
    monkeypatch.setattr(candidates, "MAX_CANDIDATE_PAIRS", n // 2)
    with pytest.raises(PairBudgetError, match=f"among 300 tracks and 250 detections.*{n // 2:,}"):
        candidate_pairs(H1, z, R, z_pred, HPHt, 9.21, search)


def test_a_scan_over_the_limit_is_refused_naming_it_and_changes_nothing(monkeypatch):
    """A dense second scan (every tentative track of the first gates many detections) over a
    lowered limit: InputError naming the scan's time and sizes; the tracker is as before, and
    the same scan under the default limit then steps as a fresh tracker's does."""
    params = AssociationParams(p_d=0.9, beta_fd=1e-6, beta_nt=1e-6)
    first, second = dense_scan(2_000, 400.0, 0), dense_scan(2_000, 400.0, 1)
    tracker = Tracker(strategy="gnn-maha", params=params)
    tracker.step(0.0, first)
    before = [(t.id, t.state.tobytes(), t.covariance.tobytes()) for t in tracker.tracks]
    monkeypatch.setattr(candidates, "MAX_CANDIDATE_PAIRS", 100_000)
    with pytest.raises(PairBudgetError) as err:
        tracker.step(1.0, second)
    assert err.value.where == "scan"
    assert "the scan at t = 1 s" in str(err.value)
    assert "among 2,000 tracks and 2,000 detections" in str(err.value)
    assert [(t.id, t.state.tobytes(), t.covariance.tobytes()) for t in tracker.tracks] == before
    monkeypatch.undo()
    fresh = Tracker(strategy="gnn-maha", params=params)
    fresh.step(0.0, first)
    got, want = tracker.step(1.0, second), fresh.step(1.0, second)
    assert [(t.id, t.state.tobytes()) for t in got] == [(t.id, t.state.tobytes()) for t in want]


_DENSE = textwrap.dedent(
    """
    import numpy as np
    from types import SimpleNamespace
    from tracker import Tracker
    from tracker.errors import InputError

    rng = np.random.default_rng(0)
    n = 100_000
    R = np.broadcast_to(25.0 * np.eye(2), (n, 2, 2)).copy()
    tracker = Tracker(strategy="gnn-maha")
    tracker.step(0.0, SimpleNamespace(model="H1", z=rng.uniform(0, 2000, (n, 2)), R=R))
    try:
        tracker.step(1.0, SimpleNamespace(model="H1", z=rng.uniform(0, 2000, (n, 2)), R=R))
        print("stepped")
    except InputError as exc:
        print("refused:", exc)
    with open("/proc/self/status") as f:
        print(next(line for line in f if line.startswith("VmHWM")).split()[1])
    """
)


@pytest.mark.slow
def test_the_dense_scan_of_the_report_is_refused_in_bounded_memory():
    """One scan of 10^5 detections in a 2 km square after 10^5 births (before: std::bad_alloc
    under gnn-maha): refused, naming the scan, with a peak resident memory under 1 GiB (the
    limit's 2e7 pairs and the search's chunk)."""
    r = subprocess.run(
        [sys.executable, "-c", _DENSE], capture_output=True, text=True, cwd=ROOT, timeout=300
    )
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0].startswith("refused: scan: the scan at t = 1 s: more than 20,000,000")
    assert "among 100,000 tracks and 100,000 detections" in lines[0]
    assert int(lines[1]) / 1024**2 < 1.0  # kB -> GiB (about 0.5 seen)
