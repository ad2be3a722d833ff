"""Reliability, errors with their place (docs/reliability.md, "Errors"): a recording's every
check names file:line, the detection, its frame and sensor (magnitudes and 64-bit ids too, no
OverflowError); ``tracker paper`` maps a numerical failure to the option that causes it; array
scans take model names and refuse complex or non-numeric z / R with the detection index; a
covariance that is not positive definite is called indefinite (with its smallest eigenvalue) or
singular."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tracker.cli import main
from tracker.errors import DetectionError, InputError
from tracker.experiments.paper.settings import PaperSettings
from tracker.filters.measurement import H1, H11
from tracker.scan import make_array_scan, make_scan
from tracker.simulation.recorded import read_recording
from tracker.simulation.scenario import load_scenario
from tracker.types import Detection

ROOT = Path(__file__).resolve().parents[1]
CROSSING = ROOT / "scenarios" / "crossing.yaml"


@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("rec")
    assert main(["simulate", str(CROSSING), "--out", str(d)]) == 0
    return d


def place(lines: list[str], k: int) -> tuple[int, int, str]:
    """(index within its scan, frame, sensor) of detection line k (1-based), counted from the
    lines themselves."""
    recs = [json.loads(s) for s in lines[:k]]
    last = recs[-1]
    j = sum(1 for r in recs[:-1] if (r["frame"], r["sensor"]) == (last["frame"], last["sensor"]))
    return j, last["frame"], last["sensor"]


def damaged(src: Path, dst: Path, k: int, edit) -> list[str]:
    lines = src.read_text().splitlines(keepends=True)
    rec = json.loads(lines[k - 1])
    edit(rec)
    lines[k - 1] = json.dumps(rec) + "\n"
    dst.write_text("".join(lines))
    return lines


@pytest.mark.parametrize(
    ("what", "edit", "message"),
    [
        ("z", lambda r: r["z"].__setitem__(0, 1e200), "z[0] = 1e+200 is beyond +-1e+100"),
        ("z", lambda r: r["z"].__setitem__(1, -3e150), "z[1] = -3e+150 is beyond +-1e+100"),
        ("R", lambda r: r["R"][1].__setitem__(1, 1e101), "R[1][1] = 1e+101 is beyond +-1e+100"),
        ("origin", lambda r: r.__setitem__("origin", 2**64 - 1), "origin must be <= 2^63 - 1"),
        ("origin", lambda r: r.__setitem__("origin", 2**63), "origin must be <= 2^63 - 1"),
        ("R", lambda r: r.__setitem__("R", [[1.0, 2.0], [2.0, 1.0]]), "indefinite"),
    ],
)
def test_recording_checks_name_file_line_detection_frame_sensor(
    recording, tmp_path, what, edit, message
):
    p = tmp_path / "detections.jsonl"
    lines = damaged(recording / "detections.jsonl", p, 7, edit)
    j, frame, sensor = place(lines, 7)
    with pytest.raises(DetectionError) as exc:
        read_recording(load_scenario(CROSSING), p, recording / "truth.jsonl")
    text = str(exc.value)
    assert text.startswith(f"{p}:7: detection {j} (frame {frame}, sensor {sensor!r}): "), text
    assert message in text


def test_a_large_origin_within_64_bits_is_kept(recording, tmp_path):
    p = tmp_path / "detections.jsonl"
    damaged(recording / "detections.jsonl", p, 7, lambda r: r.__setitem__("origin", 2**63 - 1))
    frames = read_recording(load_scenario(CROSSING), p, recording / "truth.jsonl")
    assert any((s.origin == 2**63 - 1).any() for f in frames for s in f.scans)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda r: r.__setitem__("id", 2**64 - 1), "id must be <= 2^63 - 1"),
        (lambda r: r["state"].__setitem__(2, 1e200), "state[2] = 1e+200 is beyond +-1e+100"),
    ],
)
def test_truth_checks_name_file_line(recording, tmp_path, edit, message):
    p = tmp_path / "truth.jsonl"
    damaged(recording / "truth.jsonl", p, 5, edit)
    with pytest.raises(DetectionError) as exc:
        read_recording(load_scenario(CROSSING), recording / "detections.jsonl", p)
    assert str(exc.value).startswith(f"{p}:5: ") and message in str(exc.value)


def test_cli_reports_a_huge_origin_in_one_line(recording, tmp_path, capsys):
    d = tmp_path / "rec"
    d.mkdir()
    (d / "truth.jsonl").write_bytes((recording / "truth.jsonl").read_bytes())
    damaged(recording / "detections.jsonl", d / "detections.jsonl", 3,
            lambda r: r.__setitem__("origin", 2**64 - 1))  # fmt: skip
    status = main(["run", str(CROSSING), "--detections", str(d / "detections.jsonl")])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1
    assert f"{d / 'detections.jsonl'}:3: detection" in err and "OverflowError" not in err


# -- tracker paper: numerical failures named by their option -----------------------------------
@pytest.mark.parametrize("dt", ["1e9", "1e103", "1e-200"])
def test_paper_names_dt_for_a_steady_state_that_fails(dt, capsys):
    status = main(["paper", "--dt", dt, "--batches", "1", "--scenarios-per-batch", "10",
                   "--workers", "1", "--quiet"])  # fmt: skip
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1, err
    assert err.startswith("tracker: error: --dt: ") and "maneuvering index" in err
    assert "costs" not in err


@pytest.mark.parametrize("dt", [1e9, 1e103])
def test_paper_settings_name_dt_in_the_library(dt):
    with pytest.raises(InputError) as exc:
        PaperSettings(dt=dt).validate()
    assert exc.value.where == "dt"


def test_paper_settings_keep_moderate_dt():
    for dt in (1e-3, 1.0, 100.0):
        PaperSettings(dt=dt).validate()


# -- array scans ---------------------------------------------------------------------------------
@dataclass
class Arrays:
    model: Any
    z: Any
    R: Any


def test_array_scan_takes_a_model_name_as_detection_make_does():
    rng = np.random.default_rng(1)
    z = rng.normal(size=(3, 2))
    R = np.tile(np.diag([4.0, 9.0]), (3, 1, 1))
    named = make_array_scan(0.0, Arrays("H1", z, R))
    direct = make_array_scan(0.0, Arrays(H1, z, R))
    listed = make_scan(0.0, [Detection.make(z[j], R[j], "H1") for j in range(3)])
    for s in (named, listed):
        assert s.groups[0].model == direct.groups[0].model
        assert np.array_equal(s.groups[0].z, direct.groups[0].z)
    one = make_array_scan(0.0, Arrays("H11", z[:, :1], R[:, :1, :1]))
    assert one.groups[0].model.dim == H11.dim == 1


def test_array_scan_refuses_an_unknown_model_name():
    with pytest.raises(DetectionError, match=r"^scan\.model: unknown measurement model 'H9'"):
        make_array_scan(0.0, Arrays("H9", np.zeros((1, 2)), np.eye(2)[None]))


@pytest.mark.parametrize("where", ["z", "R"])
def test_array_scan_refuses_complex_entries_with_the_detection_index(where):
    z = np.zeros((4, 2), complex if where == "z" else float)
    R = np.tile(np.eye(2), (4, 1, 1)).astype(complex if where == "R" else float)
    (z if where == "z" else R)[2, 1] += 1e-3j  # detection 2 has an imaginary part
    with pytest.raises(DetectionError) as exc:
        make_array_scan(0.0, Arrays(H1, z, R))
    assert str(exc.value).startswith(f"detection 2: {where} is complex")


@pytest.mark.parametrize(
    ("z", "index"),
    [
        (np.array([["1", "2"], ["3", "x"]]), 0),  # a string array
        (np.array([[1.0, 2.0], [None, 3.0]], dtype=object), 1),
        (np.array([[1.0, 2.0], [3.0, 4.0], [5.0, True]], dtype=object), 2),
    ],
)
def test_array_scan_refuses_non_numeric_entries_with_the_detection_index(z, index):
    R = np.tile(np.eye(2), (len(z), 1, 1))
    with pytest.raises(DetectionError) as exc:
        make_array_scan(0.0, Arrays(H1, z, R))
    assert str(exc.value).startswith(f"detection {index}: z has an entry that is not a number")


# -- indefinite and singular ---------------------------------------------------------------------
@pytest.mark.parametrize(
    "R",
    [
        [[1.0, 2.0], [2.0, 1.0]],  # negative determinant
        [[-4.0, 0.0], [0.0, 1.0]],
        [[0.0, 1.0], [1.0, 0.0]],
        [[1e-6, 3e-6], [3e-6, 1e-6]],  # indefinite at any scale
    ],
)
def test_an_indefinite_R_is_called_indefinite_with_its_smallest_eigenvalue(R):
    R = np.array(R)
    with pytest.raises(DetectionError) as exc:
        make_scan(0.0, [Detection.make([0.0, 0.0], np.eye(2)), Detection.make([1.0, 1.0], R)])
    text = str(exc.value)
    assert text.startswith("detection 1: R is not positive definite: indefinite")
    smallest = float(np.linalg.eigvalsh(R)[0])
    assert f"smallest eigenvalue {smallest:.6g}" in text


@pytest.mark.parametrize("scale", [1e-12, 1.0, 1e12])
@pytest.mark.parametrize("rho", [1.0, -1.0])
def test_a_singular_R_is_called_singular(scale, rho):
    R = scale * np.array([[4.0, 2.0 * 3.0 * rho], [2.0 * 3.0 * rho, 9.0]])
    with pytest.raises(DetectionError) as exc:
        make_scan(0.0, [Detection.make([0.0, 0.0], R)])
    text = str(exc.value)
    assert text.startswith("detection 0: R is not positive definite: singular to within 1e-12")
    assert "indefinite" not in text


@pytest.mark.parametrize("field", ["z", "R"])
def test_a_detection_refuses_complex_values(field):
    """Detection.make, like an array scan, refuses a complex z or R instead of dropping the
    imaginary part."""
    from tracker import Detection

    z, R = np.array([1.0, 2.0]), np.eye(2)
    given = {"z": z, "R": R}
    given[field] = given[field] + 1j
    with pytest.raises(InputError) as err:
        Detection.make(given["z"], given["R"])
    assert err.value.where == f"detection.{field}" and "complex" in str(err.value)
