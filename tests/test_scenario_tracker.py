"""The tracker section of a scenario file: lifecycle, initiation and start_tracks."""

import math
from pathlib import Path

import pytest

from tracker.errors import ScenarioError
from tracker.lifecycle.history import HistoryLogic
from tracker.lifecycle.initiation import OnePointInitiation, TwoPointInitiation
from tracker.lifecycle.score import ScoreLogic
from tracker.runner import build_tracker
from tracker.simulation.scenario import scenario_from_text

CROSSING = (Path(__file__).resolve().parents[1] / "scenarios" / "crossing.yaml").read_text()
OLD_LIFECYCLE = "lifecycle: {confirm: [3, 4], delete_misses: 4}"


def with_tracker_lines(lines: str) -> str:
    assert OLD_LIFECYCLE in CROSSING
    return CROSSING.replace(OLD_LIFECYCLE, lines)


def test_history_logic_from_the_file():
    spec = scenario_from_text(CROSSING).tracker
    logic = spec.lifecycle
    assert isinstance(logic, HistoryLogic)
    assert (logic.confirm_m, logic.confirm_n, logic.delete_misses) == (3, 4, 4)
    assert logic.delete_window in (None, 4)  # 4 of the last 4 scans missed
    assert spec.initiation == OnePointInitiation()
    assert spec.start_tracks == "unassigned"
    assert spec.birth_gate == 0.9999 == build_tracker(scenario_from_text(CROSSING)).birth_gate


def test_score_logic_with_wald_thresholds():
    text = with_tracker_lines(
        "lifecycle: {logic: score, alpha: 1.0e-5, beta: 1.0e-2}\n"
        "  initiation: {method: two-point, max_speed: 30}\n"
        "  start_tracks: new-track\n"
        "  birth_gate: 0.99995"
    )
    sc = scenario_from_text(text)
    logic = sc.tracker.lifecycle
    assert isinstance(logic, ScoreLogic)
    a, b = 1e-5, 1e-2
    assert logic.confirm_threshold == pytest.approx(math.log((1 - b) / a))
    # deletion: a drop of ln((1 - alpha) / beta) below the running maximum
    assert logic.delete_drop == pytest.approx(math.log((1 - a) / b))
    p = sc.association_params()
    assert (logic.p_d, logic.beta_fd, logic.beta_nt) == (p.p_d, p.beta_fd, p.beta_nt)
    init = sc.tracker.initiation
    assert isinstance(init, TwoPointInitiation) and init.max_speed == 30.0
    assert sc.tracker.start_tracks == "new-track"
    tr = build_tracker(sc)
    assert tr.lifecycle is logic and tr.start_tracks == "new-track"
    assert sc.tracker.birth_gate == tr.birth_gate == 0.99995
    assert sc.tracker.reacquire is tr.reacquire is True  # the default
    assert isinstance(tr.initiation, TwoPointInitiation) and tr.initiation is not init


def test_reacquire_from_the_file():
    sc = scenario_from_text(with_tracker_lines(OLD_LIFECYCLE + "\n  reacquire: false"))
    assert sc.tracker.reacquire is False and build_tracker(sc).reacquire is False


@pytest.mark.parametrize(
    ("lines", "message"),
    [
        ("lifecycle: {logic: scor}", "did you mean 'score'"),
        ("lifecycle: {confirm: [3, 2]}", "lifecycle.confirm"),
        ("lifecycle: {logic: score, alpha: 2.0}", "lifecycle.alpha"),
        ("initiation: {method: two-point, max_sped: 3}", "did you mean 'max_speed'"),
        ("start_tracks: every", "known: unassigned, new-track"),
        ("birth_gate: 1.5", "birth_gate"),
        ("reacquire: 1", "reacquire: expected true or false"),
    ],
)
def test_tracker_section_errors_name_file_line_and_key(lines, message):
    with pytest.raises(ScenarioError, match=r"crossing\.yaml:\d+: ") as err:
        scenario_from_text(with_tracker_lines(lines), "crossing.yaml")
    assert message in str(err.value)
