"""Duplicate tracks (tracker.metrics.duplicates): hand-worked cases, a brute-force property test
over every partial assignment, and the new numbers of the comparison's frame columns and of
``tracker run``'s summary on hand-made frames."""

import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import assume, event, given, settings
from hypothesis import strategies as st

from tracker.errors import InputError
from tracker.experiments.compare.metrics import frame_columns, run_values
from tracker.experiments.compare.track import FrameRecord
from tracker.metrics import duplicate_mask, duplicate_tracks
from tracker.runner import RunResult
from tracker.simulation.frames import Frame
from tracker.types import Track, TrackStatus

# --- hand-worked cases ---------------------------------------------------------------------------


def test_two_tracks_one_metre_apart_on_one_target():
    # either track takes the target; the other is 1 m < c from that held target
    assert duplicate_tracks([[0, 0]], [[0, 0], [1, 0]], c=50) == 1


def test_track_beyond_cutoff_is_false_not_duplicate():
    # 60 m >= c = 50: no pair, so the track is false (GOSPA false part c^2 / 2) but not a
    # duplicate, because no target is held
    assert duplicate_tracks([[0, 0]], [[60, 0]], c=50) == 0
    assert duplicate_mask([[0, 0]], [[60, 0]], c=50).tolist() == [False]


def test_three_tracks_on_one_target():
    assert duplicate_tracks([[0, 0]], [[0, 0], [1, 0], [0, 2]], c=50) == 2


def test_two_targets_each_with_two_tracks():
    truth = [[0, 0], [1000, 0]]
    est = [[0, 0], [1, 0], [1000, 0], [1000, 1]]
    assert duplicate_tracks(truth, est, c=50) == 2
    # the closer track of each target is assigned (cost 0 against 1), the other is the duplicate
    assert duplicate_mask(truth, est, c=50).tolist() == [False, True, False, True]


def test_duplicate_and_far_false_track_in_one_frame():
    # held by the track at 0 m; 1 m: duplicate; 60 m from the target: false far from it
    mask = duplicate_mask([[0, 0]], [[0, 0], [1, 0], [60, 0]], c=50)
    assert mask.tolist() == [False, True, False]


def test_more_targets_than_tracks_has_no_duplicate():
    # the single track is assigned (5 m); the other target is missed
    assert duplicate_tracks([[0, 0], [10, 0]], [[5, 0]], c=50) == 0


def test_track_between_two_held_targets():
    # targets 30 m apart, each held exactly; the third track is 15 m from both (< c = 50)
    assert duplicate_tracks([[0, 0], [30, 0]], [[0, 0], [30, 0], [15, 0]], c=50) == 1


@pytest.mark.parametrize(
    ("truth", "est", "m"),
    [
        ([], [], 0),
        (np.zeros((0, 2)), np.zeros((0, 2)), 0),
        ([], [[0, 0], [1, 0]], 2),  # no target: both tracks false, none a duplicate
        (np.zeros((0, 2)), [[0, 0]], 1),
        ([[0, 0], [5, 5]], [], 0),  # no track
        ([[0, 0]], np.zeros((0, 2)), 0),
    ],
)
def test_empty_sets(truth, est, m):
    assert duplicate_tracks(truth, est, c=50) == 0
    mask = duplicate_mask(truth, est, c=50)
    assert mask.dtype == bool
    assert mask.shape == (m,)
    assert not mask.any()


@pytest.mark.parametrize(
    ("x", "expected"),
    [
        (49.999, 1),  # just inside c = 50
        (50.0, 0),  # exactly c: not < c
        (50.001, 0),  # just outside
    ],
)
def test_cutoff_is_strict(x, expected):
    # the track at 0 m is assigned (cost 0 against x^2); the other is x from the held target
    assert duplicate_tracks([[0, 0]], [[0, 0], [x, 0]], c=50) == expected


def test_cutoff_is_strict_in_three_dimensions():
    # 3-4-12 triangle: distance exactly 13
    assert duplicate_tracks([[0, 0, 0]], [[0, 0, 0], [3, 4, 12]], c=13) == 0
    assert duplicate_tracks([[0, 0, 0]], [[0, 0, 0], [3, 4, 12]], c=13.001) == 1


@pytest.mark.parametrize(
    ("truth", "est", "c", "p", "where"),
    [
        ([[0, 0]], [[0, 0, 0]], 10, 2, "estimates"),
        ([[0, np.nan]], [[0, 0]], 10, 2, "truth"),
        ([0, 1, 2], [[0, 0]], 10, 2, "truth"),
        ([[0, 0]], [[0, 0]], 0, 2, "c"),
        ([[0, 0]], [[0, 0]], 10, 0.5, "p"),
    ],
)
def test_bad_input_is_rejected_like_gospa(truth, est, c, p, where):
    with pytest.raises(InputError, match=where):
        duplicate_tracks(truth, est, c, p)
    with pytest.raises(InputError, match=where):
        duplicate_mask(truth, est, c, p)


# --- brute force ---------------------------------------------------------------------------------


def _partial_assignments(n, m, allowed):
    """Every set of pairs (i, j), each i and each j at most once, with allowed[i][j]."""

    def rec(i, used):
        if i == n:
            yield ()
            return
        yield from rec(i + 1, used)  # truth i unassigned
        for j in range(m):
            if j not in used and allowed[i][j]:
                for rest in rec(i + 1, used | {j}):
                    yield ((i, j), *rest)

    yield from rec(0, frozenset())


def _brute_force_duplicates(truth, est, c, p):
    """Duplicates from the optimum found by enumerating every partial assignment; also the gap
    between the best and the second best cost (0 for a tie)."""
    n, m = len(truth), len(est)
    d = [[math.dist(x, y) for y in est] for x in truth]
    allowed = [[d[i][j] < c for j in range(m)] for i in range(n)]
    costs = []
    for gamma in _partial_assignments(n, m, allowed):
        cost = sum(d[i][j] ** p for i, j in gamma) + c**p / 2 * (n + m - 2 * len(gamma))
        costs.append((cost, gamma))
    costs.sort(key=lambda t: t[0])
    gap = costs[1][0] - costs[0][0] if len(costs) > 1 else math.inf
    best = costs[0][1]
    held = {i for i, _ in best}
    assigned = {j for _, j in best}
    # unassigned, and < c from a truth held by some (hence another) track
    dup = [j not in assigned and any(d[i][j] < c for i in held) for j in range(m)]
    return dup, gap, d


_coord = st.floats(-20, 20, allow_nan=False, allow_infinity=False)
_offset = st.floats(-6, 6, allow_nan=False, allow_infinity=False)


@st.composite
def _scenes(draw):
    """Up to 4 targets and up to 5 tracks, about half of the tracks near some target."""
    truth = draw(st.lists(st.tuples(_coord, _coord), max_size=4))
    est = []
    for _ in range(draw(st.integers(0, 5))):
        if truth and draw(st.booleans()):
            x, y = truth[draw(st.integers(0, len(truth) - 1))]
            est.append((x + draw(_offset), y + draw(_offset)))
        else:
            est.append((draw(_coord), draw(_coord)))
    return truth, est


@settings(max_examples=500, deadline=None)
@given(scene=_scenes(), c=st.floats(2, 30), p=st.sampled_from([1.0, 2.0, 3.0]))
def test_matches_brute_force(scene, c, p):
    truth, est = scene
    dup, gap, d = _brute_force_duplicates(truth, est, c, p)
    # general position: a unique optimum, no distance within rounding of the cut-off
    assume(gap > 1e-6 * max(1.0, c**p))
    assume(all(abs(x - c) > 1e-6 * c for row in d for x in row))
    event(f"duplicates: {min(sum(dup), 2)}{'+' if sum(dup) >= 2 else ''}")
    mask = duplicate_mask(np.asarray(truth, float), np.asarray(est, float), c, p)
    assert mask.tolist() == dup
    assert duplicate_tracks(truth, est, c, p) == sum(dup)


def test_brute_force_reference_on_hand_worked_case():
    # the reference itself agrees with the hand-worked answer (three tracks on one target)
    dup, gap, _ = _brute_force_duplicates([(0, 0)], [(0, 0), (1, 0), (0, 2)], 50, 2)
    assert dup == [False, True, True]
    assert gap > 0


# --- the comparison's frame columns and tracker run's summary on hand-made frames ---------------

C, P = 10.0, 1.0
TRUTH_IDS = np.array([1, 2], np.int64)
TRUTH_STATES = np.array([[0.0, 0, 0, 0], [50.0, 0, 0, 0]])
#: confirmed track positions per frame (c = 10):
#: frame 0: (1, 0) holds target 1, (52, 0) holds target 2, (0, 3) is 3 m from target 1:
#:          a duplicate; (-80, -80) is false far from both. 1 duplicate, 2 false, 0 missed.
#: frame 1: (0, 0) holds target 1; (5, 0) and (0, -4) are 5 and 4 m from it: 2 duplicates;
#:          target 2 is 45 m and 50 m away from them, so it is missed. 2 false, 1 missed.
#: frame 2: no track: 0 duplicates, 0 false, 2 missed.
POSITIONS = [
    [[1, 0], [52, 0], [0, 3], [-80, -80]],
    [[0, 0], [5, 0], [0, -4]],
    [],
]
DUPLICATES = [1, 2, 0]
FALSE = [2, 2, 0]
MISSED = [0, 1, 2]


def _frames():
    return [Frame(k, float(k), TRUTH_IDS, TRUTH_STATES) for k in range(3)]


def test_frame_columns_count_duplicates():
    records = [
        FrameRecord(
            np.arange(20, 20 + len(pos), dtype=np.int64),
            np.asarray(pos, float).reshape(-1, 2),
            np.zeros(0, np.int64),
            np.zeros(0, np.int64),
            np.zeros(0, np.int64),
        )
        for pos in POSITIONS
    ]
    cols = frame_columns(SimpleNamespace(gospa_c=C, gospa_p=P), _frames(), records)
    assert cols["duplicate_tracks"] == DUPLICATES
    assert cols["false_tracks"] == FALSE
    assert cols["missed_targets"] == MISSED
    v = run_values(cols)
    assert v["duplicate_tracks"] == pytest.approx(1.0)  # (1 + 2 + 0) / 3


def _track(i, pos, status=TrackStatus.CONFIRMED):
    return Track(
        id=i,
        status=status,
        time=0.0,
        state=np.array([*pos, 0.0, 0.0], float),
        covariance=np.eye(4),
        hits=3,
        misses=0,
        consecutive_misses=0,
        age=3,
    )


def test_run_summary_counts_per_frame():
    tracks = [[_track(i, pos) for i, pos in enumerate(frame)] for frame in POSITIONS]
    # a tentative track on target 2 in frame 1 is not counted (only confirmed tracks are)
    tracks[1].append(_track(9, (50, 0), TrackStatus.TENTATIVE))
    result = RunResult(
        scenario=SimpleNamespace(name="hand-made", gospa_c=C, gospa_p=P),  # type: ignore[arg-type]
        strategy="none",
        frames=_frames(),
        tracks=tracks,
        gospa=[1.0, 2.0, 3.0],
    )
    s = result.summary()
    assert set(s) == {
        "scenario",
        "strategy",
        "strategy_options",
        "seed",
        "version",
        "settings",
        "frames",
        "truth",
        "truth_objects",
        "confirmed_tracks",
        "tracks_confirmed",
        "tentative_tracks_started",
        "id_switches",
        "position_rmse",
        "matched_track_frames",
        "mean_gospa",
        "gospa_c",
        "gospa_p",
        "false_tracks_per_frame",
        "missed_targets_per_frame",
        "duplicate_tracks_per_frame",
    }
    assert s["duplicate_tracks_per_frame"] == pytest.approx(1.0)  # (1 + 2 + 0) / 3
    assert s["false_tracks_per_frame"] == pytest.approx(4 / 3)  # (2 + 2 + 0) / 3
    assert s["missed_targets_per_frame"] == pytest.approx(1.0)  # (0 + 1 + 2) / 3
    # the existing keys on the same frames: matched pairs 1 m, 2 m (frame 0) and 0 m (frame 1)
    assert s["matched_track_frames"] == 3
    assert s["position_rmse"] == pytest.approx(math.sqrt(5 / 3))
    assert s["confirmed_tracks"] == 0
    assert s["tentative_tracks_started"] == 10 and s["id_switches"] == 0
    assert s["tracks_confirmed"] == 4  # ids 0-3 confirmed; 9 stays tentative


def test_run_summary_without_frames():
    s = RunResult(
        scenario=SimpleNamespace(name="empty", gospa_c=C, gospa_p=P),  # type: ignore[arg-type]
        strategy="none",
        frames=[],
        tracks=[],
    ).summary()
    assert s["duplicate_tracks_per_frame"] is None
    assert s["false_tracks_per_frame"] is None
    assert s["missed_targets_per_frame"] is None


def test_run_summary_id_switches_and_a_run_without_truth():
    """Two targets held by tracks 0 and 1, then by 1 and 0 (a swap: two switches, worked by
    hand), then by 1 and 0 again (none); without truth every score is None."""
    frames = _frames()
    held = [[(0, 0), (1, 50)], [(1, 0), (0, 50)], [(1, 0), (0, 50)]]
    tracks = [[_track(i, (x, 0)) for i, x in frame] for frame in held]
    scen = SimpleNamespace(name="swap", gospa_c=C, gospa_p=P)
    s = RunResult(scenario=scen, strategy="none", frames=frames, tracks=tracks).summary()  # type: ignore[arg-type]
    assert s["id_switches"] == 2 and s["tracks_confirmed"] == 2
    assert s["false_tracks_per_frame"] == 0.0 and s["missed_targets_per_frame"] == 0.0
    blind = RunResult(
        scenario=scen,  # type: ignore[arg-type]
        strategy="none",
        frames=frames,
        tracks=tracks,
        gospa=[1.0, 2.0, 3.0],
        has_truth=False,
    ).summary()
    assert blind["truth"] is False
    for key in (
        "id_switches",
        "position_rmse",
        "mean_gospa",
        "truth_objects",
        "false_tracks_per_frame",
        "missed_targets_per_frame",
        "duplicate_tracks_per_frame",
    ):
        assert blind[key] is None, key
    assert blind["confirmed_tracks"] == 2


# --- positions in 3-D ---------------------------------------------------------------------------


def test_duplicates_of_3d_positions_by_hand():
    """c = 10: a track on the target, one 5 m above it (a duplicate) and one 1 m beside and 100 m
    above it (far in 3-D, a duplicate in the x-y plane alone)."""
    truth = [[0.0, 0.0, 0.0]]
    est = [[0.0, 0.0, 0.0], [0.0, 0.0, 5.0], [1.0, 0.0, 100.0]]
    assert duplicate_mask(truth, est, c=10.0).tolist() == [False, True, False]
    assert duplicate_tracks(truth, est, c=10.0) == 1
    flat = [e[:2] for e in est]
    assert duplicate_mask([[0.0, 0.0]], flat, c=10.0).tolist() == [False, True, True]
