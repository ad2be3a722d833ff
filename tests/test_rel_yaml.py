"""Reliability, YAML merge keys (docs/reliability.md, "Scenario files"): ``<<`` merges as YAML
1.1 defines it (https://yaml.org/type/merge.html): the mapping's own keys override the merged
ones, of several merged mappings the earlier wins; a key given twice explicitly stays an error
naming file:line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tracker.errors import ScenarioError
from tracker.simulation.scenario import load_scenario, scenario_from_text
from tracker.simulation.simulate import simulate
from tracker.yamlio import load_yaml_text

ROOT = Path(__file__).resolve().parents[1]
CROSSING = ROOT / "scenarios" / "crossing.yaml"


def test_override_of_a_merged_key():
    data, _ = load_yaml_text("base: &b {state: [1, 2], motion: {q: 3}}\nt: {<<: *b, state: [5]}\n")
    assert data["t"] == {"state": [5], "motion": {"q": 3}}
    assert data["base"] == {"state": [1, 2], "motion": {"q": 3}}  # the anchor is unchanged


def test_block_style_override_and_key_order_do_not_matter():
    text = "b: &b\n  x: 1\n  y: 2\nt:\n  y: 9\n  <<: *b\n"
    assert load_yaml_text(text)[0]["t"] == {"x": 1, "y": 9}


def test_several_merged_mappings_the_earlier_wins():
    # the example of the YAML 1.1 merge key specification
    text = (
        "- &CENTER {x: 1, y: 2}\n- &LEFT {x: 0, y: 2}\n- &BIG {r: 10}\n- &SMALL {r: 1}\n"
        "- {x: 1, y: 2, r: 10, label: center/big}\n"
        "- {<<: *CENTER, r: 10, label: center/big}\n"
        "- {<<: [*CENTER, *BIG], label: center/big}\n"
        "- {<<: [*BIG, *LEFT, *SMALL], x: 1, label: center/big}\n"
    )
    data, _ = load_yaml_text(text)
    assert data[4] == data[5] == data[6] == data[7]


def test_nested_merge():
    text = "a: &a {x: 1, y: 1}\nb: &b {<<: *a, y: 2, z: 2}\nc: {<<: *b, z: 3}\n"
    assert load_yaml_text(text)[0]["c"] == {"x": 1, "y": 2, "z": 3}


@pytest.mark.parametrize(
    ("text", "line", "message"),
    [
        ("t: {x: 1, x: 2}\n", 1, "t.x: duplicate key 'x'"),
        ("b: &b {x: 1}\nt:\n  <<: *b\n  y: 1\n  y: 2\n", 5, "t.y: duplicate key 'y'"),
        ("t: {<<: [1, 2]}\n", 1, "a merge key '<<' takes a mapping"),
        ("t: {<<: 5}\n", 1, "a merge key '<<' takes a mapping"),
    ],
)
def test_errors_name_file_line(text, line, message):
    with pytest.raises(ScenarioError) as exc:
        load_yaml_text(text, "m.yaml")
    assert str(exc.value).startswith(f"m.yaml:{line}: ")
    assert message in str(exc.value)


def test_a_scenario_with_merged_targets_equals_the_written_out_one():
    text = CROSSING.read_text()
    merged = text.replace(
        "targets:\n"
        "  - {state: [-300, -300, 10, 10], motion: {q: 0.01}}\n"
        "  - {state: [300, -300, -10, 10], motion: {q: 0.01}}\n",
        "targets:\n"
        "  - &t {state: [-300, -300, 10, 10], motion: {q: 0.01}}\n"
        "  - {<<: *t, state: [300, -300, -10, 10]}\n",
    )
    assert merged != text
    a = scenario_from_text(merged, "merged.yaml")
    b = load_scenario(CROSSING)
    assert len(a.targets) == len(b.targets) == 4
    for ta, tb in zip(a.targets, b.targets, strict=True):
        assert np.array_equal(ta.state, tb.state)
        assert repr(ta.motion) == repr(tb.motion)
    fa, fb = simulate(a, 7), simulate(b, 7)  # the same truth and detections
    for x, y in zip(fa, fb, strict=True):
        assert np.array_equal(x.truth_states, y.truth_states)
        assert all(np.array_equal(p.z, q.z) for p, q in zip(x.scans, y.scans, strict=True))


def test_a_misspelt_group_gets_a_did_you_mean(tmp_path, capsys):
    """A targets item with 'grup' (an explicit target's keys do not include 'group') is
    pointed to 'group', at its line."""
    from tracker.cli import main

    text = (Path(__file__).resolve().parents[1] / "scenarios" / "crossing.yaml").read_text()
    bad = tmp_path / "grup.yaml"
    bad.write_text(text.replace("targets:\n", "targets:\n  - {grup: {count: 3}}\n", 1))
    assert main(["run", str(bad)]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:9: targets[0].grup: unknown key 'grup'; did you mean 'group'?" in err
