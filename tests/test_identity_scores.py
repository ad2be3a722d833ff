"""tracker.metrics.identity_scores: purity, completeness, ID switches and fragmentations of
reports with hidden identities, against hand-worked cases and a plain-Python count."""

from __future__ import annotations

from collections import Counter, defaultdict

import numpy as np
import pytest

from tracker.errors import InputError
from tracker.metrics.identity_scores import identity_scores

# identity A's reports in time order go to tracks 1 1 - 1 2 2, B's to 2 3 3 -
A_TRACKS = [1, 1, -1, 1, 2, 2]
B_TRACKS = [2, 3, 3, -1]


def _hand_case():
    ident = ["A"] * 6 + ["B"] * 4
    track = A_TRACKS + B_TRACKS
    time = [0, 1, 2, 3, 4, 5] + [0.5, 1.5, 2.5, 3.5]
    return ident, track, time


def test_hand_worked_case():
    ident, track, time = _hand_case()
    s = identity_scores(ident, track, time)
    # tracks 1: A A A; 2: A A B; 3: B B
    np.testing.assert_array_equal(s.track_ids, [1, 2, 3])
    np.testing.assert_array_equal(s.track_reports, [3, 3, 2])
    np.testing.assert_array_equal(s.identities[s.track_majority], ["A", "A", "B"])
    np.testing.assert_allclose(s.purity, [1.0, 2 / 3, 1.0])
    assert s.overall_purity == pytest.approx(7 / 8)
    # A: 3 of 6 in track 1; B: 2 of 4 in track 3
    np.testing.assert_array_equal(s.identities, ["A", "B"])
    np.testing.assert_array_equal(s.identity_reports, [6, 4])
    np.testing.assert_array_equal(s.unassigned, [1, 1])
    np.testing.assert_array_equal(s.majority_track, [1, 3])
    np.testing.assert_allclose(s.completeness, [0.5, 0.5])
    assert s.overall_completeness == pytest.approx(5 / 10)
    # A: 1 1 (gap) 1 2 2 -> one switch (1 -> 2), two runs -> one fragmentation
    # B: 2 3 3 (gap at the end) -> one switch, one run -> no fragmentation
    np.testing.assert_array_equal(s.id_switches, [1, 1])
    np.testing.assert_array_equal(s.fragmentations, [1, 0])
    assert s.total_id_switches == 2 and s.total_fragmentations == 1


def test_time_orders_the_reports():
    """The same reports shuffled, with their times: the same scores."""
    ident, track, time = _hand_case()
    perm = np.random.default_rng(3).permutation(len(ident))
    s = identity_scores(np.array(ident)[perm], np.array(track)[perm], np.array(time)[perm])
    np.testing.assert_array_equal(s.id_switches, [1, 1])
    np.testing.assert_array_equal(s.fragmentations, [1, 0])
    np.testing.assert_allclose(s.completeness, [0.5, 0.5])
    # without the times the shuffled order is the order: A's sequence is then different
    unordered = identity_scores(np.array(ident)[perm], np.array(track)[perm])
    np.testing.assert_allclose(unordered.purity, s.purity)  # counts do not depend on order


def test_perfect_tracking_and_ties():
    s = identity_scores([7, 7, 8, 8], [0, 0, 1, 1])
    np.testing.assert_allclose(s.purity, [1, 1])
    np.testing.assert_allclose(s.completeness, [1, 1])
    assert s.overall_purity == 1.0 and s.overall_completeness == 1.0
    assert s.total_id_switches == 0 and s.total_fragmentations == 0
    # a tie: track 5 holds one report of each -> the smaller identity; identity 9 is in
    # tracks 7 and 4 once each -> the smaller track
    t = identity_scores([1, 2, 9, 9], [5, 5, 7, 4])
    np.testing.assert_array_equal(t.identities[t.track_majority], [9, 1, 9])  # tracks 4 5 7
    np.testing.assert_array_equal(t.majority_track, [5, 5, 4])
    np.testing.assert_array_equal(t.id_switches, [0, 0, 1])


def test_never_tracked_and_empty():
    s = identity_scores(["x", "x", "y"], [-1, -1, 0])
    np.testing.assert_array_equal(s.majority_track, [-1, 0])
    np.testing.assert_allclose(s.completeness, [0.0, 1.0])
    np.testing.assert_array_equal(s.fragmentations, [0, 0])
    assert s.overall_completeness == pytest.approx(1 / 3)
    e = identity_scores(np.zeros(0, np.int64), np.zeros(0, np.int64))
    assert e.track_ids.size == 0 and e.identities.size == 0
    assert np.isnan(e.overall_purity) and np.isnan(e.overall_completeness)
    u = identity_scores([1, 2], [-1, -1])
    assert np.isnan(u.overall_purity) and u.overall_completeness == 0.0


def _brute(ident, track):
    """Plain-Python counts, report by report, in the order given."""
    by_track = defaultdict(Counter)
    by_ident = defaultdict(Counter)
    seq = defaultdict(list)
    for i, t in zip(ident, track, strict=True):
        by_ident[i][t] += 1
        seq[i].append(t)
        if t >= 0:
            by_track[t][i] += 1
    purity = {t: max(c.values()) / sum(c.values()) for t, c in by_track.items()}
    completeness = {
        i: max([n for t, n in c.items() if t >= 0], default=0) / sum(c.values())
        for i, c in by_ident.items()
    }
    switches, frags = {}, {}
    for i, ts in seq.items():
        held = [t for t in ts if t >= 0]
        switches[i] = sum(1 for a, b in zip(held, held[1:], strict=False) if a != b)
        runs = sum(1 for k, t in enumerate(ts) if t >= 0 and (k == 0 or ts[k - 1] < 0))
        frags[i] = max(runs - 1, 0)
    return purity, completeness, switches, frags


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_against_a_plain_count(seed):
    rng = np.random.default_rng(seed)
    n = 400
    ident = rng.integers(0, 12, n)
    track = np.where(
        rng.random(n) < 0.2, -1, (ident + (rng.random(n) < 0.3) * rng.integers(1, 4, n)) % 9
    )
    s = identity_scores(ident, track)
    purity, completeness, switches, frags = _brute(ident.tolist(), track.tolist())
    assert dict(zip(s.track_ids.tolist(), s.purity.tolist(), strict=True)) == pytest.approx(purity)
    ids = s.identities.tolist()
    assert dict(zip(ids, s.completeness.tolist(), strict=True)) == pytest.approx(completeness)
    assert dict(zip(ids, s.id_switches.tolist(), strict=True)) == switches
    assert dict(zip(ids, s.fragmentations.tolist(), strict=True)) == frags
    held = track >= 0
    best = sum(max(Counter(ident[held & (track == t)].tolist()).values()) for t in set(track[held]))
    assert s.overall_purity == pytest.approx(best / held.sum())


def test_bad_input():
    with pytest.raises(InputError, match="2 track ids for 3"):
        identity_scores([1, 2, 3], [0, 1])
    with pytest.raises(InputError, match="integers"):
        identity_scores([1], [0.5])
    with pytest.raises(InputError, match="-2 < -1"):
        identity_scores([1], [-2])
    with pytest.raises(InputError, match="finite"):
        identity_scores([1], [0], [np.nan])


def test_from_the_tracker_decisions():
    """Two targets far apart, one report each per scan in random order: the detections' track
    ids from ``Tracker.last_decision`` give purity and completeness 1; with the two identities
    exchanged from scan 10 on (as if the labels were swapped), each identity is split 10 / 10
    over the two tracks with one ID switch, and each track holds 10 reports of each."""
    from tracker import H1, AssociationParams, ConstantVelocity, Detection, Tracker

    params = AssociationParams.from_rates(volume=4e6, false_per_scan=1, births_per_scan=0.1)
    mot = Tracker(motion=ConstantVelocity(q=0.05), strategy="gnn-maha", params=params)
    rng = np.random.default_rng(0)
    ident, track, times = [], [], []
    for k in range(20):
        truth = {"a": [10.0 * k, 0.0], "b": [0.0, 500.0 - 8.0 * k]}
        names = list(rng.permutation(["a", "b"]))
        scan = [Detection.make(np.array(truth[n]) + rng.normal(0, 2, 2), 4 * np.eye(2), H1)
                for n in names]  # fmt: skip
        mot.step(float(k), scan)
        ident += names
        track += mot.last_decision.det_track_id.tolist()
        times += [float(k)] * 2
    s = identity_scores(ident, track, times)
    np.testing.assert_array_equal(s.purity, [1.0, 1.0])
    np.testing.assert_array_equal(s.completeness, [1.0, 1.0])
    assert s.total_id_switches == 0 and s.total_fragmentations == 0
    swap = {"a": "b", "b": "a"}
    late = np.array(times) >= 10
    swapped = [swap[i] if w else i for i, w in zip(ident, late, strict=True)]
    s = identity_scores(swapped, track, times)
    np.testing.assert_array_equal(s.purity, [0.5, 0.5])
    np.testing.assert_array_equal(s.completeness, [0.5, 0.5])
    np.testing.assert_array_equal(s.id_switches, [1, 1])
    np.testing.assert_array_equal(s.fragmentations, [0, 0])
