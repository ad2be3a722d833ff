"""Association and identity metrics on hand-made frame sequences with hand-computed answers,
and MOTA / MOTP / IDF1 through motmetrics on a hand-made case."""

import sys

import numpy as np
import pytest

from tracker.errors import InputError
from tracker.experiments.compare.metrics import frame_columns, run_values
from tracker.experiments.compare.track import FrameRecord
from tracker.metrics import (
    association_counts,
    association_rate,
    holders,
    identity_events,
)
from tracker.simulation.simulate import Frame
from tracker.types import Detection

# --- holders (GOSPA assignment) ----------------------------------------------------------------


def test_holders_pairs_within_cutoff_only():
    # truth 0 -> estimate 0 at 3 m, truth 1 -> estimate 1 at 1 m; estimate 2 is 56 m away.
    h = holders([[0, 0], [10, 0]], [[3, 0], [10, 1], [50, 50]], c=5)
    assert h.tolist() == [0, 1]
    # a single estimate 6 m from the only truth is beyond c = 5: no holder
    assert holders([[0, 0]], [[6, 0]], c=5).tolist() == [-1]
    # no estimates at all
    assert holders([[0, 0], [1, 1]], np.zeros((0, 2)), c=5).tolist() == [-1, -1]


def test_holders_takes_the_globally_best_pairing():
    # Greedy nearest for truth 0 would take estimate 0 (1 m), leaving truth 1 at 4.5 m from
    # estimate 1... but the optimum pairs truth 0-estimate 1 (2 m), truth 1-estimate 0 (1.5 m):
    # squared costs 4 + 2.25 = 6.25 < 1 + 20.25.
    truth = [[0, 0], [2.5, 0]]
    est = [[1, 0], [-2, 0]]
    # distances: t0-e0 1, t0-e1 2, t1-e0 1.5, t1-e1 4.5
    assert holders(truth, est, c=10, p=2).tolist() == [1, 0]


# --- correct association rate ------------------------------------------------------------------


def test_association_counts_hand_made_frame():
    # targets 7 and 8 are held by tracks 100 and 101; target 9 has no holder.
    truth_ids = [7, 8, 9]
    holder_ids = [100, 101, -1]
    # detections of the frame (two sensors): 7 twice, 8 twice, 9 once, one clutter
    origins = [7, 7, 8, 9, -1, 8]
    # updates: 7 -> 100 (correct), 7 -> 102 (wrong track), 8 -> 100 (wrong: 8 is held by 101),
    # 9 -> 103 (target without holder: not eligible), clutter -> 101 (not a target detection);
    # the second detection of 8 updated nothing.
    u_origin = [7, 7, 8, 9, -1]
    u_track = [100, 102, 100, 103, 101]
    counts = association_counts(truth_ids, holder_ids, origins, u_origin, u_track)
    # eligible: the 4 detections of held targets 7, 7, 8, 8; correct: only 7 -> 100
    assert counts == (1, 4)
    assert counts.rate == 0.25


def test_association_counts_no_eligible_detection_is_nan():
    counts = association_counts([1], [-1], [1, -1], [1], [5])
    assert counts == (0, 0)
    assert np.isnan(counts.rate)
    assert np.isnan(association_rate([0, 0], [0, 0]))
    assert association_rate([1, 3], [4, 4]) == 0.5


def test_association_counts_rejects_mismatched_lengths():
    with pytest.raises(InputError, match="holder_ids"):
        association_counts([1, 2], [5], [], [], [])
    with pytest.raises(InputError, match="update_tracks"):
        association_counts([1], [5], [], [1, 1], [5])


# --- ID switches, fragmentations, time to confirm ----------------------------------------------


def test_identity_events_hand_made_sequence():
    times = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    # target 1 alive throughout; target 2 born at frame 2; target 3 born at frame 5, never held
    truth = [[1], [1], [1, 2], [1, 2], [1, 2], [1, 2, 3], [1, 2, 3]]
    hold = [
        [-1],
        [-1],
        [10, -1],  # target 1 acquired by track 10: time to confirm 2 s
        [10, -1],
        [-1, 10],  # target 1 lost; target 2 acquired by track 10 (2 s after its birth)
        [11, 10, -1],  # target 1 back, by track 11: a fragmentation and an ID switch
        [11, -1, -1],  # target 2 lost at the last frame: no fragmentation (never resumed)
    ]
    ev = identity_events(times, truth, hold)
    assert ev.id_switches.tolist() == [0, 0, 0, 0, 0, 1, 0]
    assert ev.fragmentations.tolist() == [0, 0, 0, 0, 0, 1, 0]
    assert ev.targets_born.tolist() == [1, 0, 1, 0, 0, 1, 0]
    assert ev.targets_confirmed.tolist() == [0, 0, 1, 0, 1, 0, 0]
    assert ev.time_to_confirm_sum.tolist() == [0, 0, 2.0, 0, 2.0, 0, 0]
    assert ev.mean_time_to_confirm == 2.0


@pytest.mark.parametrize(
    ("holders_of_one_target", "switches", "fragmentations"),
    [
        ([10, 10, 12], 1, 0),  # handed over without a gap: a switch only
        ([10, 12, 10], 2, 0),  # and back: two switches
        ([10, -1, 10], 0, 1),  # lost and regained by the same track: a fragmentation only
        ([10, -1, 12], 1, 1),  # regained by another track: both
        ([-1, -1, 10], 0, 0),  # first acquisition late: neither
        ([10, -1, -1], 0, 0),  # lost for good: neither
    ],
)
def test_identity_events_single_target(holders_of_one_target, switches, fragmentations):
    ev = identity_events([0, 1, 2], [[5]] * 3, [[h] for h in holders_of_one_target])
    assert int(ev.id_switches.sum()) == switches
    assert int(ev.fragmentations.sum()) == fragmentations


def test_identity_events_time_to_confirm_uses_frame_times():
    # irregular times: born at 0.5 s, first held at the frame at 3.75 s
    ev = identity_events([0.5, 1.0, 3.75], [[4], [4], [4]], [[-1], [-1], [8]])
    assert ev.mean_time_to_confirm == 3.25
    never = identity_events([0.0, 1.0], [[4], [4]], [[-1], [-1]])
    assert np.isnan(never.mean_time_to_confirm)
    assert never.targets_born.sum() == 1 and never.targets_confirmed.sum() == 0


def test_identity_events_rejects_bad_lengths():
    with pytest.raises(InputError, match="one entry per frame"):
        identity_events([0, 1], [[1]], [[1]])
    with pytest.raises(InputError, match="frame 0"):
        identity_events([0], [[1, 2]], [[1]])


# --- the frame columns of the comparison on a hand-made sequence -------------------------------


class GospaSettings:
    """The scenario fields that frame_columns reads."""

    gospa_c = 10.0
    gospa_p = 1.0


def _frame(k, ids, pos, origins):
    states = np.zeros((len(ids), 4))
    states[:, :2] = np.asarray(pos, float).reshape(-1, 2)
    dets = tuple(Detection.make([0, 0], np.eye(2), origin=o) for o in origins)
    return Frame(k, float(k), np.asarray(ids, np.int64), states, dets)


def _record(track_ids, pos, origins, u_origin, u_track):
    return FrameRecord(
        np.asarray(track_ids, np.int64),
        np.asarray(pos, float).reshape(-1, 2),
        np.asarray(origins, np.int64),
        np.asarray(u_origin, np.int64),
        np.asarray(u_track, np.int64),
    )


def test_frame_columns_hand_made():
    scenario = GospaSettings()
    frames = [
        _frame(0, [1, 2], [[0, 0], [50, 0]], [1, 2, -1]),
        _frame(1, [1, 2], [[0, 0], [50, 0]], [1, 2]),
        _frame(2, [1, 2], [[0, 0], [50, 0]], [1, 2]),
    ]
    records = [
        # no confirmed track yet
        _record([], [], [1, 2, -1], [1, 2], [20, 21]),
        # track 20 holds target 1 (3 m off); track 30 is a false track far from everything;
        # target 2 is missed. Detection of 1 updated 20: 1 correct of 1 eligible.
        _record([20, 30], [[3, 0], [-80, -80]], [1, 2], [1, 2], [20, 21]),
        # track 21 now holds target 1 (1 m off) and track 20 holds target 2 (2 m off): an ID
        # switch for target 1; target 2 is acquired. Detection of 1 updated 20 (its old track):
        # wrong; detection of 2 updated 20: correct. 1 of 2.
        _record([20, 21], [[52, 0], [1, 0]], [1, 2], [1, 2], [20, 20]),
    ]
    cols = frame_columns(scenario, frames, records)
    # GOSPA with c = 10, p = 1: frame 0: two missed, 5 + 5; frame 1: 3 + missed 5 + false 5;
    # frame 2: 1 + 2.
    assert cols["gospa"] == pytest.approx([10.0, 13.0, 3.0])
    assert cols["gospa_localisation"] == pytest.approx([0.0, 3.0, 3.0])
    assert cols["gospa_missed"] == pytest.approx([10.0, 5.0, 0.0])
    assert cols["gospa_false"] == pytest.approx([0.0, 5.0, 0.0])
    # OSPA with c = 10, p = 1: frame 0: one set empty -> c; frame 1: (3 + 10 * 1) / 2... the
    # larger set has 2 points: (3 + 10) / 2 = 6.5 (truth 2 pairs with track 30 at > c -> 10,
    # target 1 with 20 at 3 m); frame 2: (1 + 2) / 2.
    assert cols["ospa"] == pytest.approx([10.0, 6.5, 1.5])
    assert cols["correct_associations"] == [0, 1, 1]
    assert cols["eligible_associations"] == [0, 1, 2]
    assert np.isnan(cols["correct_association_rate"][0])
    assert cols["correct_association_rate"][1:] == [1.0, 0.5]
    assert cols["confirmed_tracks"] == [0, 2, 2]
    assert cols["truth_objects"] == [2, 2, 2]
    assert cols["false_tracks"] == [0, 1, 0]
    assert cols["missed_targets"] == [2, 1, 0]
    # the false track of frame 1 is 80+ m from every target: not a duplicate
    assert cols["duplicate_tracks"] == [0, 0, 0]
    assert cols["id_switches"] == [0, 0, 1]
    assert cols["fragmentations"] == [0, 0, 0]
    assert cols["targets_born"] == [2, 0, 0]
    assert cols["targets_confirmed"] == [0, 1, 1]
    assert cols["time_to_confirm_sum"] == [0.0, 1.0, 2.0]
    v = run_values(cols)
    assert v["gospa"] == pytest.approx(26.0 / 3)
    assert v["correct_association_rate"] == pytest.approx(2 / 3)
    assert v["id_switches"] == 1.0
    assert v["time_to_confirm"] == pytest.approx(1.5)
    assert v["false_tracks"] == pytest.approx(1 / 3)
    assert v["missed_targets"] == pytest.approx(1.0)
    assert v["duplicate_tracks"] == 0.0
    assert v["targets_never_confirmed"] == 0.0


# --- CLEAR MOT and IDF1 through motmetrics -----------------------------------------------------


def test_clear_mot_hand_made():
    pytest.importorskip("motmetrics")
    from tracker.metrics import clear_mot

    truth_ids = [[1, 2], [1, 2], [1, 2]]
    truth_pos = [[[0, 0], [10, 0]]] * 3
    track_ids = [[100, 101], [100, 101], [100, 102]]
    track_pos = [
        [[1, 0], [10, 2]],  # both matched: 1 m and 2 m
        [[0, 3], [30, 0]],  # 1 matched at 3 m; track 101 20 m from target 2: FP and miss
        [[0, 0], [10, 1]],  # 1 matched at 0 m; 2 matched by track 102 at 1 m: an ID switch
    ]
    r = clear_mot(truth_ids, truth_pos, track_ids, track_pos, threshold=5.0)
    # 6 truth objects, 5 matches, 1 miss, 1 false positive, 1 switch
    assert (r.objects, r.matches, r.misses, r.false_positives, r.id_switches) == (6, 5, 1, 1, 1)
    assert r.mota == pytest.approx(1 - 3 / 6)
    assert r.motp == pytest.approx((1 + 2 + 3 + 0 + 1) / 5)
    # IDF1: best identity pairing 1<->100 (3 frames within 5 m), 2<->101 (1 frame) or 2<->102
    # (1 frame): IDTP = 4; 6 truth and 6 track detections: 2 * 4 / 12.
    assert r.idf1 == pytest.approx(8 / 12)


def test_clear_mot_without_motmetrics_is_a_clear_input_error(monkeypatch):
    from tracker.metrics import clear_mot

    monkeypatch.setitem(sys.modules, "motmetrics", None)
    with pytest.raises(InputError, match=r"pip install 'tracker\[metrics\]'"):
        clear_mot([[1]], [[[0, 0]]], [[1]], [[[0, 0]]], threshold=1.0)
