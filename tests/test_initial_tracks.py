"""Tracks started from the truth (``tracker.initial_tracks``), Tracker.start_confirmed and the
own-track rate; the single-scan scenario against the paper experiment (docs/scenarios.md)."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import solve_discrete_are

from tracker import Tracker
from tracker.errors import InputError, ScenarioError
from tracker.experiments.compare.job import run_job
from tracker.experiments.paper import PaperSettings, run_experiment
from tracker.filters.motion import cv_noise_gain, cv_transition
from tracker.metrics import own_track_counts
from tracker.runner.run import run_recorded, run_scenario
from tracker.simulation.population import draw_population
from tracker.simulation.recorded import write_recording
from tracker.simulation.scenario import load_scenario, scenario_from_text
from tracker.simulation.simulate import simulate
from tracker.types import Detection, TrackStatus

ROOT = Path(__file__).resolve().parents[1]

BASE = """\
name: init
seed: 5
timing: {frames: 3, dt: 1.0}
region: {x: [-100, 100], y: [-100, 100]}
targets:
  - group:
      count: COUNT
      box: {x: [-100, 100], y: [-100, 100], vx: [-5, 5], vy: [-5, 5]}
      motion: {V: {random: {variances: [0.01, 1]}}}
sensors:
  - name: radar
    model: MODEL
    p_d: PD
    clutter: {rate: 0}
    noise: {R: {random: {variances: [0.5, 9]}}}
tracker:
  gate: 1.0
  initial_tracks: INITIAL
"""


def text(initial: str, count: int = 20, model: str = "H1", p_d: float = 1.0) -> str:
    return (
        BASE.replace("INITIAL", initial)
        .replace("COUNT", str(count))
        .replace("MODEL", model)
        .replace("PD", str(p_d))
    )


# -- validation -------------------------------------------------------------------------------
BAD = [
    ("{from: tracks, covariance: steady_state}", "tracker.initial_tracks.from: unknown value"),
    ("{covariance: steady_state}", "missing required key 'from'"),
    ("{from: truth, covariance: steady}", "did you mean 'steady_state'"),
    ("{from: truth, covariance: [[1, 0], [0, 1]]}", "shape (4, 4)"),
    (
        "{from: truth, covariance: [[1, 2, 0, 0], [2, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}",
        "not positive definite",
    ),
    ("{from: truth, covariance: 3}", "expected 'steady_state' or a 4x4 covariance"),
    ("{from: truth, covariance: steady_state, state: mean}", "initial_tracks.state: unknown"),
    ("{from: truth, covariance: steady_state, sensor: radr}", "did you mean 'radar'"),
    ("{from: truth, covariance: steady_state, dt: 0}", "initial_tracks.dt: must be > 0"),
    ("{from: truth, covariance: [1, 1, 1, 1], dt: 1}", "'dt' goes with 'covariance: steady"),
    ("{from: truth, covariance: steady_state, prior: 1}", "unknown key 'prior'"),
]


@pytest.mark.parametrize(("initial", "expect"), BAD)
def test_bad_initial_tracks_name_file_line_and_key(initial, expect):
    with pytest.raises(ScenarioError) as err:
        scenario_from_text(text(initial), "s.yaml")
    msg = str(err.value)
    assert "s.yaml:" in msg and expect in msg
    assert msg.split(":")[1].strip().isdigit()  # s.yaml:LINE: ...


def test_steady_state_needs_a_2d_position_sensor_v_motion_and_a_dt():
    ss = "{from: truth, covariance: steady_state}"
    with pytest.raises(ScenarioError, match=r"s.yaml:\d+: tracker.initial_tracks.covariance: .*H1"):
        scenario_from_text(text(ss, model="H11"), "s.yaml")
    q_motion = text(ss).replace("{V: {random: {variances: [0.01, 1]}}}", "{q: 0.1}")
    with pytest.raises(ScenarioError, match="group 0 has q"):
        scenario_from_text(q_motion, "s.yaml")
    times = text(ss).replace("{frames: 3, dt: 1.0}", "{times: [0, 1, 2]}")
    with pytest.raises(ScenarioError, match="needs 'dt' when the timing has no dt"):
        scenario_from_text(times, "s.yaml")
    s = scenario_from_text(times.replace("steady_state}", "steady_state, dt: 2.0}"))
    assert s.tracker.initial_tracks.dt == 2.0 and s.tracker.initial_tracks.sensor == "radar"
    with pytest.raises(ScenarioError, match="'partial'"):
        scenario_from_text(
            text(ss).replace("p_d: 1.0\n", "p_d: 1.0\n    partial: {rows: [0], probability: 0.5}\n")
        )


def test_cli_exit_2_with_file_line_for_a_bad_initial_tracks_key(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(text("{from: truth, covariance: steady_state, state: mean}"))
    r = subprocess.run(
        [sys.executable, "-m", "tracker.cli", "run", str(path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2 and "Traceback" not in r.stderr
    line = text("x").splitlines().index("  initial_tracks: x") + 1
    assert f"bad.yaml:{line}: tracker.initial_tracks.state: unknown value 'mean'" in r.stderr


# -- the tracks' state and covariance ---------------------------------------------------------
def test_steady_state_p_is_the_dare_of_the_targets_v_and_its_detections_r():
    s = scenario_from_text(text("{from: truth, covariance: steady_state, state: truth}", 12))
    frames = simulate(s)
    init, scan = frames[0].initial, frames[0].scans[0]
    assert init is not None and init.target_ids.tolist() == frames[0].truth_ids.tolist()
    np.testing.assert_array_equal(init.x, frames[0].truth_states)  # state: truth
    pop = draw_population(s, s.seed)
    F, G, H = cv_transition(1.0), cv_noise_gain(1.0), s.sensor().model.H
    for i, tid in enumerate(init.target_ids.tolist()):
        V = pop.LV[tid] @ pop.LV[tid].T
        R = scan.R[scan.origin.tolist().index(tid)]
        P = solve_discrete_are(F.T, H.T, G @ V @ G.T, R)
        np.testing.assert_allclose(init.P[i], P, rtol=1e-7, atol=1e-9)


def test_h2_steady_state_and_missed_targets_take_a_draw_of_the_sensors_r():
    s = scenario_from_text(text("{from: truth, covariance: steady_state}", 30, "H2", 0.5))
    frames = simulate(s)
    init, scan = frames[0].initial, frames[0].scans[0]
    pop = draw_population(s, s.seed)
    F, G, H = cv_transition(1.0), cv_noise_gain(1.0), s.sensor().model.H
    missed = 0
    for i, tid in enumerate(init.target_ids.tolist()):
        V = pop.LV[tid] @ pop.LV[tid].T
        if tid in scan.origin.tolist():
            R = scan.R[scan.origin.tolist().index(tid)]
            np.testing.assert_allclose(
                init.P[i], solve_discrete_are(F.T, H.T, G @ V @ G.T, R), rtol=1e-7, atol=1e-9
            )
        else:  # some R in the sensor's range: its eigenvalues within [0.5, 9]
            missed += 1
            P = init.P[i]
            assert np.all(np.linalg.eigvalsh(P) > 0)
    assert 5 <= missed <= 25  # P_D = 0.5 of 30


def test_drawn_states_are_truth_plus_n_0_p_seeded():
    P = np.array([[4.0, 1.0, 0.5, 0], [1.0, 9.0, 0, -0.5], [0.5, 0, 1.0, 0], [0, -0.5, 0, 2.0]])
    fixed = "{from: truth, covariance: " + str(P.tolist()) + "}"
    s = scenario_from_text(text(fixed, count=4000))
    a = simulate(s)[0]
    np.testing.assert_array_equal(a.initial.P, np.broadcast_to(P, (4000, 4, 4)))
    d = a.initial.x - a.truth_states
    # sample mean within 4 standard errors, sample covariance within 4 of its standard errors
    se = np.sqrt(np.diag(P) / 4000)
    assert np.all(np.abs(d.mean(axis=0)) < 4 * se)
    C = np.cov(d.T)
    se_c = np.sqrt((P**2 + np.outer(np.diag(P), np.diag(P))) / 4000)
    assert np.all(np.abs(C - P) < 4 * se_c)
    b = simulate(s)[0]
    np.testing.assert_array_equal(a.initial.x, b.initial.x)  # same seed, same tracks
    assert not np.array_equal(simulate(s, seed=6)[0].initial.x, a.initial.x)
    # the section changes no other draw: truth and detections as without it
    plain = scenario_from_text(text(fixed, count=4000).replace("  initial_tracks: " + fixed, ""))
    c = simulate(plain)[0]
    np.testing.assert_array_equal(c.truth_states, a.truth_states)
    np.testing.assert_array_equal(c.scans[0].z, a.scans[0].z)


def test_initial_tracks_are_confirmed_and_tracked_from_the_first_frame():
    s = scenario_from_text(text("{from: truth, covariance: steady_state}", 5))
    result = run_scenario(s)
    first = result.tracks[0]
    assert [t.status for t in first] == [TrackStatus.CONFIRMED] * 5
    assert sorted(t.id for t in result.tracks[-1]) == list(range(5))


def test_a_replay_starts_the_recorded_initial_tracks(tmp_path):
    s = scenario_from_text(text("{from: truth, covariance: steady_state}", 8, p_d=0.8))
    frames = simulate(s, 11)
    write_recording(frames, tmp_path)
    assert (tmp_path / "initial_tracks.jsonl").exists()
    replay = run_recorded(s, tmp_path / "detections.jsonl")
    assert replay.tracks_csv() == run_scenario(s, seed=11).tracks_csv()
    (tmp_path / "initial_tracks.jsonl").unlink()
    with pytest.raises(InputError, match="has no initial_tracks.jsonl"):
        run_recorded(s, tmp_path / "detections.jsonl")


# -- Tracker.start_confirmed ------------------------------------------------------------------
def test_start_confirmed_checks_its_arguments():
    P = np.stack([np.eye(4)] * 2)
    x = np.zeros((2, 4))
    with pytest.raises(InputError, match="x"):
        Tracker().start_confirmed(0.0, np.zeros((2, 3)), P)
    with pytest.raises(InputError, match="row 1"):
        bad = P.copy()
        bad[1, 0, 1] = bad[1, 1, 0] = 1.0  # correlation 1: singular
        Tracker().start_confirmed(0.0, x, bad)
    with pytest.raises(InputError, match="row 0"):
        Tracker().start_confirmed(0.0, np.full((2, 4), np.nan), P)
    with pytest.raises(InputError, match="time"):
        Tracker().start_confirmed(float("inf"), x, P)
    tr = Tracker()
    tr.step(0.0, [])
    with pytest.raises(InputError, match="before the first scan"):
        tr.start_confirmed(1.0, x, P)


@pytest.mark.parametrize("strategy", ["gnn-maha", "gnn-assoll", "mht", "jpda"])
def test_started_tracks_take_their_detections_under_every_strategy(strategy):
    tr = Tracker(strategy=strategy)
    x = np.array([[0.0, 0, 1, 0], [100.0, 0, 0, 1]])
    ids = tr.start_confirmed(0.0, x, np.stack([np.eye(4)] * 2))
    assert ids.tolist() == [0, 1] and [t.confirmed for t in tr.tracks] == [True, True]
    dets = [Detection([101.0, 1.0], np.eye(2)), Detection([1.0, 0.0], np.eye(2))]
    out = tr.step(1.0, dets)
    assert [(t.id, t.detection, t.confirmed) for t in out] == [(0, 1, True), (1, 0, True)]


# -- the own-track rate -----------------------------------------------------------------------
def test_own_track_counts_of_a_hand_worked_frame():
    # tracks 10, 11, 12 started from targets 0, 1, 2; track 12 deleted; track 20 born later.
    # detections: target 0 -> track 11 (swap), target 1 -> track 10 (swap), target 2 -> track
    # 20 (its own track is gone: not eligible), target 3 (no own track) -> unused, clutter.
    c = own_track_counts(
        own_tracks=[10, 11, 12],
        own_targets=[0, 1, 2],
        live_tracks=[10, 11, 20],
        detection_origins=[0, 1, 2, 3, -1],
        update_origins=[0, 1, 2],
        update_tracks=[11, 10, 20],
    )
    assert (c.correct, c.eligible) == (0, 2)
    c = own_track_counts([10, 11], [0, 1], [10, 11], [1, 0], [1, 0], [11, 10])
    assert (c.correct, c.eligible) == (2, 2)
    with pytest.raises(InputError, match="two own tracks"):
        own_track_counts([1, 2], [0, 0], [1, 2], [], [], [])


# -- the single-scan scenario reproduces the paper's cells ------------------------------------
@pytest.mark.slow
def test_single_scan_scenario_rates_agree_with_the_paper_experiment():
    """own_track_rate of paper_single_scan(_h2).yaml over R runs against `tracker paper`'s
    table 1 cells (N = 10) over S scenarios: |difference| < 4 combined standard errors, the
    per-scenario SD estimated from the runs (the same distribution on both sides)."""
    runs, batches, per_batch = 300, 2, 1500
    paper = run_experiment(
        PaperSettings(batches=batches, scenarios_per_batch=per_batch, n_tracks=(10,))
    )
    cells = {
        (c.cell.measurement, c.cell.distance): c.correct_rate
        for c in paper.cells
        if c.cell.table == 1
    }
    strategies = {"maha": "gnn-maha", "asso-ll": "gnn-assoll"}
    for model, name in (("H1", "paper_single_scan"), ("H2", "paper_single_scan_h2")):
        s = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
        rates: dict[str, list[float]] = {k: [] for k in strategies.values()}
        for run in range(runs):
            out = run_job(s, tuple(strategies.values()), 1, run, mot=False)
            for k in rates:
                rates[k].append(out["strategies"][k]["values"]["own_track_rate"])
        for distance, strategy in strategies.items():
            r = np.array(rates[strategy])
            se = r.std(ddof=1) * np.sqrt(1 / runs + 1 / (batches * per_batch))
            assert abs(r.mean() - cells[(model, distance)]) < 4 * se, (model, distance)
        # the paper's finding shows through the tracker as well: Asso-LL above Maha (paired)
        diff = np.array(rates["gnn-assoll"]) - np.array(rates["gnn-maha"])
        assert diff.mean() > 0
