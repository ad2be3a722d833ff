"""Comparing motion models as strategies are compared: variants with motion= and filter=, the
scenario's tracker.motions, and the two scenarios of other worlds (3-D air, maneuvering)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from tracker.errors import InputError
from tracker.filters.motion import Combined, ConstantVelocity, CoordinatedTurn
from tracker.filters.unscented import UnscentedKalmanFilter
from tracker.metrics import gospa_assignment
from tracker.runner.build import build_tracker
from tracker.runner.loop import track_frames
from tracker.runner.variants import parse_variant, parse_variants
from tracker.simulation.scenario import load_scenario, scenario_from_text
from tracker.simulation.simulate import simulate

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
STRATEGIES = ("gnn-maha", "gnn-assoll", "mht", "jpda")

SMALL = """
name: two
seed: 1
timing: {frames: 5, dt: 1.0}
region: {x: [-1000, 1000], y: [-1000, 1000]}
targets:
  - {state: [0, 0, 10, 0]}
sensors:
  - {name: s, model: H1, p_d: 0.9, clutter: {rate: 1}, noise: {R: [25, 25]}}
tracker:
  strategy: gnn-assoll
  motion: {model: cv, q: 1}
  motions:
    ct: {model: ct, q: 1, q_omega: 0.01}
    slow: {model: cv, q: 0.01}
"""


def test_a_variant_names_the_tracker_keys_last_and_round_trips():
    v = parse_variant("gnn-assoll:log_det=false,motion=ct,filter=ukf")
    assert (v.name, dict(v.options), v.motion, v.filter) == (
        "gnn-assoll",
        {"log_det": False},
        "ct",
        "ukf",
    )
    assert v.label == "gnn-assoll:log_det=false,motion=ct,filter=ukf"
    assert parse_variant(v.label) == v
    both = parse_variants("gnn-assoll:motion=ct,gnn-assoll:motion=ct,filter=ukf")
    assert [x.label for x in both] == ["gnn-assoll:motion=ct", "gnn-assoll:motion=ct,filter=ukf"]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("gnn-assoll:filter=kalman", "unknown filter 'kalman'"),
        ("gnn-assoll:motion=ct,motion=cv", "'motion' is given more than once"),
        ("gnn-maha:reacquire=yes", "reacquire must be true or false, got 'yes'"),
    ],
)
def test_bad_tracker_keys_name_the_flag(text, message):
    with pytest.raises(InputError, match=message) as err:
        parse_variant(text)
    assert err.value.where == "--strategies"


def test_build_tracker_takes_the_scenarios_named_motion_model_and_filter():
    sc = scenario_from_text(SMALL)
    assert set(sc.tracker.motions) == {"ct", "slow"}
    base = build_tracker(sc)
    assert base.motion == ConstantVelocity(q=1.0) and base.filter.name == "ekf"
    ct = build_tracker(sc, "gnn-assoll:motion=ct,filter=ukf")
    assert ct.motion == CoordinatedTurn(q=1.0, q_omega=0.01)
    assert isinstance(ct.filter, UnscentedKalmanFilter)
    assert build_tracker(sc, "jpda:motion=slow").motion == ConstantVelocity(q=0.01)
    with pytest.raises(InputError, match=r"no model 'sloow'.*did you mean 'slow'"):
        build_tracker(sc, "gnn-assoll:motion=sloow")


def test_a_variant_turns_reacquisition_off_or_on():
    v = parse_variant("gnn-maha:reacquire=False,motion=ct")
    assert (v.reacquire, v.motion) == (False, "ct")
    assert v.label == "gnn-maha:motion=ct,reacquire=false" and parse_variant(v.label) == v
    sc = scenario_from_text(SMALL)
    assert build_tracker(sc).reacquire is True  # the scenario's default
    assert build_tracker(sc, "gnn-maha:reacquire=false").reacquire is False
    off = scenario_from_text(SMALL + "  reacquire: false\n")
    assert build_tracker(off).reacquire is False
    assert build_tracker(off, "gnn-assoll:reacquire=true").reacquire is True
    assert build_tracker(off, "gnn-assoll").reacquire is False


def test_a_3d_scenarios_tracker_motion_model_is_3d():
    sc = load_scenario(SCENARIOS / "air_3d.yaml")
    tracker = build_tracker(sc)
    assert tracker.layout.axes == ("x", "y", "z")


def _confirmed_positions(tracks, dim):
    conf = [t for t in tracks if t.confirmed]
    return np.array([t.position for t in conf]).reshape(-1, dim)


@pytest.mark.slow
@pytest.mark.parametrize("strategy", STRATEGIES)
def test_every_strategy_tracks_the_3d_air_picture(strategy):
    """air_3d.yaml (3-D radar, clutter, turns and climbs): in the second half of the run, every
    strategy holds at least 90 % of the aircraft within 500 m in 3-D, with few false tracks."""
    sc = load_scenario(SCENARIOS / "air_3d.yaml")
    frames = simulate(sc, 0)
    tracker = build_tracker(sc, strategy)
    held = alive = false = 0
    for tf in track_frames(tracker, sc, frames):
        if tf.frame.index < len(frames) // 2:
            continue
        f = tf.frame
        truth = f.truth_states[:, list(f.truth_state.position)]
        est = _confirmed_positions(tf.tracks, 3)
        pairs = gospa_assignment(truth, est, c=500.0, p=2.0)
        held += len(pairs)
        alive += len(truth)
        false += len(est) - len(pairs)
    assert held >= 0.9 * alive, (held, alive)
    assert false <= 0.1 * alive, (false, alive)


def _turn_errors(scenario, frames, label, threshold=0.02):
    """Squared position errors of the GOSPA-assigned confirmed tracks, in turns and on straight
    legs (the truth's heading rate above ``threshold`` rad/s), and the misses in turns."""
    tracker = build_tracker(scenario, label)
    out = {True: [], False: []}
    missed_in_turns = 0
    heading = [
        {
            int(i): math.atan2(v[1], v[0])
            for i, v in zip(f.truth_ids, f.truth_states[:, 2:4], strict=True)
        }
        for f in frames
    ]
    for tf in track_frames(tracker, scenario, frames):
        f = tf.frame
        k = f.index
        truth = f.truth_states[:, :2]
        est = _confirmed_positions(tf.tracks, 2)
        pairs = gospa_assignment(truth, est, c=scenario.gospa_c, p=scenario.gospa_p)
        assigned = {int(a): int(b) for a, b in pairs}
        for a, i in enumerate(f.truth_ids.tolist()):
            lo, hi = max(k - 1, 0), min(k + 1, len(frames) - 1)
            if i not in heading[lo] or i not in heading[hi] or hi == lo:
                continue
            turn = (heading[hi][i] - heading[lo][i] + math.pi) % (2 * math.pi) - math.pi
            flag = abs(turn) / (frames[hi].time - frames[lo].time) > threshold
            if a in assigned:
                d = truth[a] - est[assigned[a]]
                out[flag].append(float(d @ d))
            elif flag:
                missed_in_turns += 1
    return out, missed_in_turns


@pytest.mark.slow
def test_a_turn_model_tracks_the_turns_better_than_constant_velocity():
    """maneuvering.yaml, the same detections: the coordinated turn (ukf) has a lower position
    RMSE in the turns and loses fewer targets there than constant velocity."""
    sc = load_scenario(SCENARIOS / "maneuvering.yaml")
    frames = simulate(sc, 0)
    cv, cv_missed = _turn_errors(sc, frames, "gnn-assoll:motion=cv")
    ct, ct_missed = _turn_errors(sc, frames, "gnn-assoll:motion=ct,filter=ukf")
    rmse = {name: math.sqrt(np.mean(e[True])) for name, e in (("cv", cv), ("ct", ct))}
    assert rmse["ct"] < rmse["cv"], rmse
    assert ct_missed < cv_missed, (ct_missed, cv_missed)


@pytest.mark.slow
@pytest.mark.parametrize("strategy", STRATEGIES)
def test_every_strategy_tracks_the_maneuvering_targets_with_a_turn_model(strategy):
    """maneuvering.yaml with the coordinated turn (ukf): every strategy holds most targets."""
    sc = load_scenario(SCENARIOS / "maneuvering.yaml")
    frames = simulate(sc, 1)
    tracker = build_tracker(sc, f"{strategy}:motion=ct,filter=ukf")
    assert isinstance(tracker.motion, CoordinatedTurn | Combined)
    held = alive = 0
    for tf in track_frames(tracker, sc, frames):
        if tf.frame.index < 10:
            continue
        truth = tf.frame.truth_states[:, :2]
        pairs = gospa_assignment(truth, _confirmed_positions(tf.tracks, 2), c=100.0, p=2.0)
        held += len(pairs)
        alive += len(truth)
    assert held >= 0.85 * alive, (held, alive)
