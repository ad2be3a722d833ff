"""A sensor whose detections report only some rows of its measurement (``partial``): 1-D and
2-D detections of one scan in one assignment (docs/scenarios.md, "Partial detections")."""

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tracker.errors import ScenarioError
from tracker.filters.measurement import H1, H11
from tracker.runner.run import run_recorded, run_scenario
from tracker.simulation.frames import MixedScan
from tracker.simulation.recorded import write_recording
from tracker.simulation.scenario import load_scenario, scenario_from_text
from tracker.simulation.simulate import simulate

ROOT = Path(__file__).resolve().parents[1]

BASE = """\
seed: 9
timing: {frames: 4, dt: 1.0}
region: {x: [-1000, 1000], y: [-1000, 1000]}
targets:
  - group:
      count: COUNT
      box: {x: [-1000, 1000], y: [-1000, 1000], vx: [-5, 5], vy: [-5, 5]}
      motion: {q: 0.01}
sensors:
  - name: radar
    model: MODEL
    p_d: 1.0
    clutter: {rate: CLUTTER}
    noise: {R: {random: {variances: [1, 25]}}}
PARTIAL"""


def text(partial: str, count: int = 10, clutter: float = 0, model: str = "H1") -> str:
    return (
        BASE.replace("COUNT", str(count))
        .replace("CLUTTER", str(clutter))
        .replace("MODEL", model)
        .replace("PARTIAL", partial)
    )


BAD = [
    ("{rows: [0, 0], probability: 0.5}", "partial.rows: needs between 1 and 1"),
    ("{rows: [], probability: 0.5}", "partial.rows: needs between 1 and 1"),
    ("{rows: [2], probability: 0.5}", "partial.rows[0]: must be <= 1"),
    ("{rows: [0], probability: 1.5}", "partial.probability: must be <= 1"),
    ("{rows: [0], p: 0.5}", "unknown key 'p'"),
    ("{probability: 0.5}", "missing required key 'rows'"),
]


@pytest.mark.parametrize(("partial", "expect"), BAD)
def test_bad_partial_names_file_line_and_key(partial, expect):
    with pytest.raises(ScenarioError) as err:
        scenario_from_text(text(f"    partial: {partial}\n"), "s.yaml")
    msg = str(err.value)
    assert re.match(r"s\.yaml:\d+: sensors\[0\]\.partial", msg) and expect in msg, msg


def test_partial_needs_a_linear_model_and_increasing_rows():
    rb = text("    partial: {rows: [0], probability: 0.5}\n", model="{range_bearing: {}}")
    with pytest.raises(ScenarioError, match=r"s.yaml:\d+: sensors\[0\].partial: .*linear"):
        scenario_from_text(
            rb.replace("seed: 9", "seed: 9\ntracker: {beta_fd: 1, beta_nt: 1}"), "s.yaml"
        )
    three = text(
        "    partial: {rows: [1, 0], probability: 0.5}\n",
        model="{matrix: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]}",
    )
    three = three.replace("{random: {variances: [1, 25]}}", "[1, 1, 1]")
    with pytest.raises(ScenarioError, match="rows must increase"):
        scenario_from_text(three.replace("seed: 9", "seed: 9\ntracker: {beta_fd: 1, beta_nt: 1}"))


def test_cli_exit_2_for_a_bad_partial(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(text("    partial: {rows: [0], probability: -0.1}\n"))
    r = subprocess.run(
        [sys.executable, "-m", "tracker.cli", "run", str(path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2 and "Traceback" not in r.stderr
    line = BASE.splitlines().index("PARTIAL") + 1
    assert f"bad.yaml:{line}: sensors[0].partial.probability: must be >= 0" in r.stderr


def test_reduced_share_is_binomial_and_reduced_detections_are_rows_of_the_full_ones():
    n, p = 2000, 0.3
    two_frames = ("{frames: 4, dt: 1.0}", "{frames: 2, dt: 1.0}")
    partial = f"    partial: {{rows: [0], probability: {p}}}\n"
    mixed = scenario_from_text(text(partial, n, 40).replace(*two_frames))
    plain = scenario_from_text(text("", n, 40).replace(*two_frames))
    for a, b in zip(simulate(mixed), simulate(plain), strict=True):
        (scan,), (full,) = a.scans, b.scans
        assert isinstance(scan, MixedScan) and scan.size == full.size
        np.testing.assert_array_equal(scan.origin, full.origin)
        (whole, red), (i_whole, i_red) = scan.parts, scan.index
        assert whole.model is H1 and red.model is H11
        np.testing.assert_array_equal(whole.z, full.z[i_whole])
        np.testing.assert_array_equal(whole.R, full.R[i_whole])
        np.testing.assert_array_equal(red.z, full.z[i_red][:, :1])
        np.testing.assert_array_equal(red.R, full.R[i_red][:, :1, :1])
        # the reduced count of the targets' detections: Binomial(n, p), within 4 SD
        k = int(np.count_nonzero(red.origin >= 0))
        assert abs(k - n * p) < 4 * np.sqrt(n * p * (1 - p)), k
        assert np.any(red.origin < 0)  # clutter is reduced alike
        dets = scan.detections
        assert [d.model.dim for d in dets].count(1) == red.size
        assert [d.origin if d.origin is not None else -1 for d in dets] == scan.origin.tolist()


def test_probability_0_and_1_keep_or_reduce_everything():
    none = simulate(scenario_from_text(text("    partial: {rows: [0], probability: 0}\n", 50)))
    every = simulate(scenario_from_text(text("    partial: {rows: [1], probability: 1}\n", 50)))
    assert all(f.scans[0].parts[1].size == 0 for f in none)
    assert all(f.scans[0].parts[0].size == 0 for f in every)
    assert every[0].scans[0].parts[1].model.H.tolist() == [[0.0, 1.0, 0.0, 0.0]]


def test_mixed_scenario_tracks_and_replays_bit_for_bit(tmp_path):
    s = load_scenario(ROOT / "scenarios" / "closely_spaced_partial.yaml")
    frames = simulate(s, 4)
    assert any(isinstance(sc, MixedScan) and sc.parts[1].size for f in frames for sc in f.scans)
    write_recording(frames, tmp_path)
    direct = run_scenario(s, seed=4)
    assert direct.tracks_csv() == run_recorded(s, tmp_path / "detections.jsonl").tracks_csv()
    assert max(len([t for t in f if t.confirmed]) for f in direct.tracks) >= 1
