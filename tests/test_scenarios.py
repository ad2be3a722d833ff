"""The scenario library and the scenario validation: every file in scenarios/ loads, validates
and runs; every user mistake is a ScenarioError naming file:line and the key path."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tracker.errors import ScenarioError
from tracker.runner import run_scenario
from tracker.simulation.scenario import load_scenario, scenario_from_text
from tracker.simulation.simulate import simulate
from tracker.types import CLUTTER
from tracker.yamlio import MAX_NODES

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.yaml"))


def test_the_library_has_the_documented_scenarios():
    names = {p.stem for p in SCENARIOS}
    assert {
        "crossing",
        "closely_spaced",
        "heterogeneous_sensors",
        "heavy_clutter",
        "births_deaths",
        "paper_single_scan",
        "paper_single_scan_h2",
        "closely_spaced_partial",
        "maneuvering",
        "air_3d",
    } <= names


@pytest.mark.parametrize("name", ["maneuvering", "air_3d"])
def test_the_maneuvering_scenarios_turn_and_cross(name):
    s = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
    frames = simulate(s)
    X = np.stack([f.truth_states for f in frames])  # every target lives all the run
    k = len(s.truth_state.axes)
    assert X.shape[1:] == (len(s.targets), 2 * k) and frames[0].truth_state == s.truth_state
    heading = np.unwrap(np.arctan2(X[..., k + 1], X[..., k]), axis=0)
    assert np.ptp(heading, axis=0).max() > 1.0  # some turn by more than a radian
    speed = np.hypot(X[..., k], X[..., k + 1])
    assert np.allclose(speed, speed[0])  # coordinated turns keep the speed (no noise)
    if k == 3:
        assert np.ptp(X[..., 2], axis=0).max() > 500  # some climb or descend
        assert np.all((X[..., 2] >= 3000) & (X[..., 2] <= 10000))
        assert np.all((speed >= 150) & (speed <= 250))
        (sensor,) = s.sensors
        assert sensor.model.name == "range-azimuth-elevation"
    else:
        g = speed[0] * np.abs(np.diff(heading, axis=0)).max(axis=0) / 9.81  # dt = 1 s
        assert g.max() == pytest.approx(5, rel=1e-6) and g[g > 0.1].min() >= 3 - 1e-6


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_scenario_loads_validates_and_runs(path):
    text = path.read_text()
    assert text.startswith("# "), "each scenario starts with a comment saying what it exercises"
    s = load_scenario(path)
    result = run_scenario(s)
    summary = result.summary()
    assert summary["frames"] == s.frames == len(result.tracks)
    assert summary["scenario"] == s.name
    for f in result.frames:
        alive = set(f.truth_ids.tolist())
        for sc in f.scans:
            o = sc.origin[sc.origin != CLUTTER].tolist()
            assert set(o) <= alive and len(o) == len(set(o))


@pytest.mark.parametrize("name", ["paper_single_scan", "paper_single_scan_h2"])
def test_paper_single_scan_is_the_papers_setup(name):
    s = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
    (f,) = simulate(s)
    assert len(f.truth_ids) == 10
    x = f.truth_states
    assert np.all(np.abs(x[:, :2]) <= 20) and np.all(np.abs(x[:, 2:]) <= 40)
    (sc,) = f.scans
    assert sorted(sc.origin.tolist()) == sorted(f.truth_ids.tolist())  # P_D = 1, no clutter
    w = np.linalg.eigvalsh(sc.R)
    assert np.all((w >= 0.01) & (w <= 12))
    assert len({tuple(r.ravel()) for r in sc.R}) == 10  # one R per detection
    assert f.initial is not None and f.initial.target_ids.tolist() == f.truth_ids.tolist()


def test_heterogeneous_sensors_schedules_and_models():
    s = load_scenario(ROOT / "scenarios" / "heterogeneous_sensors.yaml")
    frames = simulate(s)
    assert [sc.sensor for sc in frames[0].scans] == ["camera", "line"]
    assert [sc.sensor for sc in frames[1].scans] == ["camera", "radar"]
    assert [sc.sensor for sc in frames[4].scans] == ["camera", "line", "radar"]
    assert [sc.z.shape[1] for sc in frames[4].scans] == [2, 1, 2]
    # beta_FD per sensor in its own measurement space
    assert s.beta_fd("camera") == pytest.approx(3 / 4e6)
    assert s.beta_fd("line") == pytest.approx(1 / 2000)
    assert s.beta_fd("radar") == pytest.approx(3 / (4000 * 2.7))


def test_crossing_derived_densities_are_the_clutter_rate_over_the_area():
    s = load_scenario(ROOT / "scenarios" / "crossing.yaml")
    assert s.beta_fd() == pytest.approx(10 / 4e6)
    assert s.beta_nt() == pytest.approx(4 / 60 * 0.9 / 4e6)
    assert s.p_d() == 0.9


# -- validation -------------------------------------------------------------------------------
BASE = """\
name: t
seed: 1
timing: {frames: 10, dt: 1.0}
region: {x: [-100, 100], y: [-100, 100]}
targets:
  - {state: [0, 0, 1, 1], birth_frame: 1, death_frame: 5, motion: {q: 0.1}}
  - group:
      count: 3
      box: {x: [-10, 10], y: [-10, 10], vx: [-1, 1], vy: [-1, 1]}
sensors:
  - name: radar
    model: H1
    p_d: 0.9
    clutter: {rate: 2}
    noise: {R: [[4, 1], [1, 4]]}
tracker:
  strategy: gnn-maha
  gate: 0.99
metrics:
  gospa: {c: 20, p: 2}
"""


def test_base_is_valid():
    s = scenario_from_text(BASE, "t.yaml")
    assert s.frames == 10 and len(s.targets) == 1 and len(s.groups) == 1


def mutate(old: str, new: str) -> str:
    assert old in BASE, old
    return BASE.replace(old, new, 1)


CASES = [
    # unknown keys, with a suggestion
    (mutate("seed: 1", "sed: 1"), "t.yaml:2: sed: unknown key 'sed'; did you mean 'seed'?"),
    (mutate("p_d: 0.9", "pd: 0.9"), "t.yaml:13: sensors[0].pd: unknown key 'pd'; did you mean"),
    (mutate("count: 3", "cout: 3"), "t.yaml:8: targets[1].group.cout: unknown key"),
    # wrong types
    (mutate("seed: 1", "seed: one"), "t.yaml:2: seed: expected an integer, got a string"),
    (mutate("frames: 10", "frames: 2.5"), "t.yaml:3: timing.frames: expected an integer"),
    (mutate("p_d: 0.9", "p_d: [0.9]"), "t.yaml:13: sensors[0].p_d: expected a number, got a list"),
    (mutate("name: radar", "name: 7"), "t.yaml:11: sensors[0].name: expected a string"),
    # shapes
    (mutate("[0, 0, 1, 1]", "[0, 0, 1]"), "t.yaml:6: targets[0].state: expected a numeric array"),
    (mutate("[[4, 1], [1, 4]]", "[[4, 1, 0], [1, 4, 0], [0, 0, 1]]"), "t.yaml:15: sensors[0]"),
    (mutate("x: [-100, 100]", "x: [-100, 0, 100]"), "t.yaml:4: region.x: expected a numeric"),
    # variances, definiteness
    (mutate("[[4, 1], [1, 4]]", "[-4, 4]"), "t.yaml:15: sensors[0].noise.R: variances must be > 0"),
    (mutate("[[4, 1], [1, 4]]", "[[4, 5], [5, 4]]"), "noise.R: matrix is not positive definite"),
    (mutate("[[4, 1], [1, 4]]", "[[-4, 0], [0, 4]]"), "noise.R: negative variance"),
    (mutate("[[4, 1], [1, 4]]", "[[4, 1], [2, 4]]"), "noise.R: matrix is not symmetric"),
    (mutate("q: 0.1", "q: -0.1"), "t.yaml:6: targets[0].motion.q: must be >= 0"),
    (
        mutate("[[4, 1], [1, 4]]", "{random: {variances: [-1, 2]}}"),
        "t.yaml:15: sensors[0].noise.R.random.variances: variances must be > 0",
    ),
    # probabilities
    (mutate("p_d: 0.9", "p_d: 1.5"), "t.yaml:13: sensors[0].p_d: must be <= 1"),
    (mutate("p_d: 0.9", "p_d: 0"), "t.yaml:13: sensors[0].p_d: must be > 0"),
    (mutate("gate: 0.99", "gate: 2"), "t.yaml:18: tracker.gate: must be <= 1"),
    (
        mutate("count: 3", "count: 3\n      survival: -0.1"),
        "targets[1].group.survival: must be >= 0",
    ),
    # lifetimes and frames
    (mutate("death_frame: 5", "death_frame: 1"), "t.yaml:6: targets[0].death_frame: death_frame 1"),
    (mutate("birth_frame: 1", "birth_frame: 10"), "targets[0].birth_frame: birth_frame 10 is not"),
    (mutate("{frames: 10, dt: 1.0}", "{times: [0, 2, 1]}"), "t.yaml:3: timing.times: frame times"),
    (mutate("dt: 1.0", "dt: 0"), "t.yaml:3: timing.dt: must be > 0"),
    # names
    (mutate("strategy: gnn-maha", "strategy: gnn-mah"), "t.yaml:17: tracker.strategy: unknown"),
    (mutate("model: H1", "model: H3"), "t.yaml:12: sensors[0].model: unknown value 'H3'"),
    (mutate("model: H1", "model: {matrx: [[1, 0, 0, 0]]}"), "sensors[0].model.matrx: unknown key"),
    (mutate("motion: {q: 0.1}", "motion: {model: ca, q: 0.1}"), "targets[0].motion.model"),
    # NaN and inf
    (mutate("p_d: 0.9", "p_d: .nan"), "t.yaml:13: sensors[0].p_d: must be finite"),
    (mutate("[0, 0, 1, 1]", "[0, .inf, 1, 1]"), "t.yaml:6: targets[0].state: must be finite"),
    (mutate("rate: 2", "rate: -.inf"), "t.yaml:14: sensors[0].clutter.rate: must be finite"),
    # structure
    (mutate("count: 3\n", "count: 3\n      birth_rate: 1\n"), "give exactly one of 'count'"),
    (BASE.replace("sensors:", "sensorz:"), "t.yaml:10: sensorz: unknown key 'sensorz'"),
    (mutate("noise: {R: [[4, 1], [1, 4]]}", "noise: {}"), "t.yaml:15: sensors[0].noise: missing"),
    (mutate("clutter: {rate: 2}", "clutter: {rate: 2, over: fov}"), "needs a 'fov'"),
    (
        mutate("model: H1", "model: H1\n    scan: {every: 2, times: [1]}"),
        "t.yaml:13: sensors[0].scan: give one of",
    ),
    (mutate("model: H1", "model: H1\n    scan: {times: [0.5]}"), "is not a frame time"),
    (mutate("tracker:\n", "tracker:\n  p_d: {radr: 0.5}\n"), "tracker.p_d.radr: unknown key"),
    (
        mutate("tracker:\n", "tracker:\n  options: {foo: 1}\n"),
        "tracker.options.foo: unknown option 'foo' for strategy 'gnn-maha'",
    ),
    (
        mutate("tracker:\n", "tracker:\n  options: {non_assignment_cost: -1}\n"),
        "tracker.options.non_assignment_cost: non_assignment_cost must be a finite number in (0,",
    ),
    (
        mutate("tracker:\n", "tracker:\n  options: {non_assignment_cost: yes}\n"),
        "tracker.options.non_assignment_cost: non_assignment_cost must be a finite number",
    ),
    (
        mutate("strategy: gnn-maha", "strategy: mht\n  options: {max_hypotheses: 2.5}"),
        "tracker.options.max_hypotheses: max_hypotheses must be an integer >= 1, got 2.5",
    ),
    (
        mutate("strategy: gnn-maha", "strategy: gnn-assoll\n  options: {form: square}"),
        "tracker.options.form: form must be one of truncated, full, got 'square'",
    ),
    (
        mutate("strategy: gnn-maha", "strategy: mht\n  options: {n_scans: 2}"),
        "did you mean 'n_scan'?",
    ),
    (
        mutate("motion: {q: 0.1}", "motion: {q: 0.1, V: [1, 1]}"),
        "targets[0].motion: give exactly one of",
    ),
    (mutate("{c: 20, p: 2}", "{c: 20, p: 0.5}"), "t.yaml:20: metrics.gospa.p: must be >= 1"),
    # YAML problems
    ("a: [1,\n", "t.yaml:2: not valid YAML"),
    ("- 1\n- 2\n", "t.yaml:1: <document>: expected a mapping, got a list"),
    ("just text\n", "t.yaml:1: <document>: expected a mapping, got a string"),
    ("", "t.yaml: the file is empty"),
    ("# only a comment\n", "t.yaml: the file is empty"),
    ("a: 1\na: 2\n", "t.yaml:2: a: duplicate key 'a'"),
    ("a: !!python/object:os.system {}\n", "t.yaml:1: tag 'tag:yaml.org,2002:python/object:os"),
    ("seed: !!python/name:os.system 1\n", "t.yaml:1: unsupported YAML value"),
    (mutate("count: 3", "count: !!int 3"), None),  # a standard tag is fine
    ("seed: " + "9" * 5000 + "\n", "t.yaml:1: unsupported YAML value"),
    ("x: " + "[" * 5000 + "]" * 5000 + "\n", "nested too deeply"),
    ("x: &a [*a]\n", "t.yaml:1:"),
    (BASE[: BASE.index("noise:") + 12], "t.yaml:15: not valid YAML"),  # truncated
    (BASE[: BASE.index("    noise:")], "t.yaml:11: sensors[0]: missing required key 'noise'"),
]


@pytest.mark.parametrize(("text", "expect"), CASES, ids=[(c[1] or "valid")[:50] for c in CASES])
def test_mistakes_name_file_line_and_key(text, expect):
    if expect is None:
        scenario_from_text(text, "t.yaml")
        return
    with pytest.raises(ScenarioError) as exc:
        scenario_from_text(text, "t.yaml")
    assert expect in str(exc.value)


def test_billion_laughs_is_rejected_quickly():
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for i in range(1, 10):
        prev = f"*a{i - 1}"
        lines.append(f"a{i}: &a{i} [{', '.join([prev] * 9)}]")
    text = "\n".join(lines) + "\n"  # 9^10 ~ 3.5e9 values if expanded
    with pytest.raises(ScenarioError, match=f"more than {MAX_NODES} values"):
        scenario_from_text(text, "laughs.yaml")


def test_missing_binary_and_non_utf8_files(tmp_path):
    with pytest.raises(ScenarioError, match="no such file"):
        load_scenario(tmp_path / "nope.yaml")
    p = tmp_path / "b.yaml"
    p.write_bytes(b"seed: 1\x00\x01")
    with pytest.raises(ScenarioError, match="binary file"):
        load_scenario(p)
    p.write_bytes(b"name: \xff\xfe\n")
    with pytest.raises(ScenarioError, match="not UTF-8"):
        load_scenario(p)
    with pytest.raises(ScenarioError, match="is a directory"):
        load_scenario(tmp_path)


def tracker_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "tracker.cli", *args], capture_output=True, text=True, timeout=120
    )


@pytest.mark.parametrize("command", ["run", "simulate"])
def test_cli_prints_one_line_and_exits_2(tmp_path, command):
    p = tmp_path / "bad.yaml"
    p.write_text(mutate("count: 3", "cont: 3"))
    extra = ["--out", str(tmp_path / "out")] if command == "simulate" else []
    r = tracker_cli(command, str(p), *extra)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    (line,) = r.stderr.strip().splitlines()
    assert "bad.yaml:8: targets[1].group.cont: unknown key 'cont'; did you mean 'count'?" in line
