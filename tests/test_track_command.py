"""``tracker track``: a directory of detection sequences tracked with a configuration file,
results in KITTI's tracking format; bad configurations and files are one-line errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tracker.cli import main
from tracker.config.sequences import load_sequence_config
from tracker.formats.kitti import read_kitti_tracking
from tracker.formats.motchallenge import read_motchallenge
from tracker.runner.sequences import build_sequence_tracker, frame_scans, read_sequence

CONFIG = """\
name: two_cars
detections:
  format: ab3dmot
  type: Car
  dt: 0.1
  min_score: 0.0
  noise: {R: [[0.04, 0], [0, 0.09]]}
tracker:
  strategy: gnn-assoll
  p_d: 0.9
  beta_fd: 1.0e-3
  beta_nt: 1.0e-3
  motion: {q: 1.0}
  lifecycle: {confirm: [2, 3], delete_misses: 3}
  initiation: {position_std: 1.0, velocity_std: 5.0}
"""


def _line(frame: int, x: float, z: float, score: float, kind: int = 2) -> str:
    """An AB3DMOT detection line: frame,type,x1,y1,x2,y2,score,h,w,l,x,y,z,rot_y,alpha."""
    return f"{frame},{kind},100,150,200,250,{score},1.5,1.6,4.0,{x},1.7,{z},0.3,-1.2\n"


@pytest.fixture
def data(tmp_path: Path) -> tuple[Path, Path]:
    det = tmp_path / "det"
    det.mkdir()
    lines = []
    for k in range(12):
        lines.append(_line(k, -3.0, 10.0 + 0.5 * k, 5.0))  # a car ahead, 5 m/s
        if k != 6:  # a gap: the track coasts through it
            lines.append(_line(k, 4.0, 30.0 - 0.2 * k, 3.0))
        lines.append(_line(k, 20.0, 5.0, -1.0))  # below min_score: dropped
        lines.append(_line(k, -20.0, 8.0, 6.0, kind=1))  # a pedestrian: not the type
    (det / "0003.txt").write_text("".join(lines))
    cfg = tmp_path / "car.yaml"
    cfg.write_text(CONFIG)
    return det, cfg


def test_boxes_become_scans_of_the_type_and_score(data):
    det, cfg = data
    config = load_sequence_config(cfg)
    boxes = read_sequence(config, det / "0003.txt")
    scans = list(frame_scans(boxes, config))
    assert [f for f, _ in scans] == list(range(12))
    frame6 = scans[6][1]
    np.testing.assert_array_equal(frame6.z, [[-3.0, 13.0]])
    assert frame6.attributes[0]["hwl"] == [1.5, 1.6, 4.0] and frame6.attributes[0]["y"] == 1.7
    assert all(len(s.score) == (1 if f == 6 else 2) for f, s in scans)


def test_frame_scans_of_boxes_in_any_order_are_each_frames_rows(data):
    """Boxes whose frames are not in order (a set built by hand): every frame's scan holds that
    frame's boxes in their order in the set, as the rows of each frame selected one by one."""
    det, cfg = data
    config = load_sequence_config(cfg)
    boxes = read_sequence(config, det / "0003.txt")
    mixed = boxes.take(np.random.default_rng(3).permutation(len(boxes)))
    scans = dict(frame_scans(mixed, config))
    assert sorted(scans) == list(range(12))
    for frame, scan in scans.items():
        rows = np.flatnonzero(mixed.frame == frame)
        np.testing.assert_array_equal(scan.z, mixed.xyz[rows][:, [0, 2]])
        np.testing.assert_array_equal(scan.score, mixed.score[rows])
        assert [a["y"] for a in scan.attributes] == mixed.xyz[rows, 1].tolist()
        assert [a["rot_y"] for a in scan.attributes] == mixed.rot_y[rows].tolist()
        assert scan.R.shape == (rows.size, 2, 2)
        np.testing.assert_array_equal(scan.R, np.broadcast_to(config.R, (rows.size, 2, 2)))


def test_track_writes_kitti_results_with_each_tracks_box(data, tmp_path, capsys):
    det, cfg = data
    out = tmp_path / "out"
    assert main(["track", str(det), "--config", str(cfg), "--out", str(out)]) == 0
    assert "1 sequences, 12 frames" in capsys.readouterr().out
    res = read_kitti_tracking(out / "data" / "0003.txt")
    ids = sorted(set(res.track_id.tolist()))
    assert len(ids) == 2  # two cars, one id each, the gap bridged
    # the confirmed and updated tracks of each frame: both cars from frame 1 (2 of 3), one at 6
    per_frame = np.bincount(res.frame, minlength=12)
    np.testing.assert_array_equal(per_frame, [0, 2, 2, 2, 2, 2, 1, 2, 2, 2, 2, 2])
    near = res.take(np.flatnonzero(res.track_id == res.track_id[res.xyz[:, 0] < 0][0]))
    np.testing.assert_allclose(near.xyz[:, 2], 10.0 + 0.5 * near.frame, atol=0.4)
    np.testing.assert_allclose(near.xyz[:, 1], 1.7)  # camera y from the detection's box
    np.testing.assert_allclose(near.hwl, [[1.5, 1.6, 4.0]] * len(near))
    np.testing.assert_allclose(near.score, 5.0)


def test_configuration_errors_name_file_line_and_key(data, tmp_path, capsys):
    det, cfg = data
    bad = tmp_path / "bad.yaml"
    bad.write_text(CONFIG.replace("  format: ab3dmot", "  format: ab3dmt"))
    assert main(["track", str(det), "--config", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:3: detections.format" in err and "did you mean 'ab3dmot'" in err
    bad.write_text(CONFIG.replace("  beta_fd: 1.0e-3\n", ""))
    assert main(["track", str(det), "--config", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "give tracker.beta_fd" in capsys.readouterr().err
    (det / "0004.txt").write_text("0,2,1,2,3\n")
    assert main(["track", str(det), "--config", str(cfg), "--out", str(tmp_path / "o")]) == 2
    assert f"{det / '0004.txt'}:1" in capsys.readouterr().err
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").rglob("*.txt"))


def test_the_tracker_is_the_configurations(data):
    _, cfg = data
    t = build_sequence_tracker(load_sequence_config(cfg))
    assert t.strategy.name == "gnn-assoll"
    assert (t.params.p_d, t.params.beta_fd) == (0.9, 1e-3)


def test_the_shipped_kitti_configuration_loads():
    path = (
        Path(__file__).resolve().parents[1] / "scenarios" / "realdata" / "kitti_pointrcnn_car.yaml"
    )
    config = load_sequence_config(path)
    t = build_sequence_tracker(config)
    assert config.score_model is not None and t.score_model is config.score_model
    assert config.format == "ab3dmot" and config.type == "Car"


def test_from_birth_reports_a_confirmed_track_from_its_first_detection(data, tmp_path):
    """confirm [2, 3]: both cars are confirmed at frame 1; ``from_birth`` also writes frame 0,
    and never a track that was not confirmed (a lone box at frame 11)."""
    det, cfg = data
    with (det / "0003.txt").open("a") as f:
        f.write(_line(11, 30.0, 40.0, 1.0))
    birth = tmp_path / "birth.yaml"
    birth.write_text(CONFIG.replace("tracker:\n", "output: {from_birth: true}\ntracker:\n"))
    counts = {}
    for name, path in (("plain", cfg), ("birth", birth)):
        out = tmp_path / name
        assert main(["track", str(det), "--config", str(path), "--out", str(out)]) == 0
        res = read_kitti_tracking(out / "data" / "0003.txt")
        assert not np.any(res.xyz[:, 0] > 25.0)  # the lone box's track
        counts[name] = np.bincount(res.frame, minlength=12)
    np.testing.assert_array_equal(counts["plain"], [0, 2, 2, 2, 2, 2, 1, 2, 2, 2, 2, 2])
    np.testing.assert_array_equal(counts["birth"], [2, 2, 2, 2, 2, 2, 1, 2, 2, 2, 2, 2])


def test_output_and_evidence_keys_are_checked(data, tmp_path, capsys):
    det, cfg = data
    bad = tmp_path / "bad.yaml"
    bad.write_text(CONFIG.replace("tracker:\n", "output: {from_birth: 1}\ntracker:\n"))
    assert main(["track", str(det), "--config", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert f"{bad}:8: output.from_birth: expected true or false" in capsys.readouterr().err
    bad.write_text(
        CONFIG.replace(
            "  lifecycle: {confirm: [2, 3], delete_misses: 3}",
            "  lifecycle: {logic: score, confirm_evidence: 1.0}",
        )
    )
    assert main(["track", str(det), "--config", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:" in err and "confirm_evidence needs detections.score_model" in err


def test_fill_gaps_writes_predictions_between_detections_only(data, tmp_path):
    """The far car misses frame 6: fill_gaps writes its prediction there (about where it
    was going, 4.0, 30 - 0.2 * 6); a third car seen in frames 0-7 only gets no row after 7."""
    det, cfg = data
    lines = (det / "0003.txt").read_text().splitlines(keepends=True)
    third = [_line(k, -10.0, 20.0, 5.0) for k in range(8)]
    by_frame = sorted(lines + third, key=lambda line: int(line.split(",")[0]))
    (det / "0003.txt").write_text("".join(by_frame))
    filled = tmp_path / "fill.yaml"
    filled.write_text(CONFIG.replace("tracker:\n", "output: {fill_gaps: true}\ntracker:\n"))
    counts = {}
    for name, path in (("plain", cfg), ("fill", filled)):
        out = tmp_path / name
        assert main(["track", str(det), "--config", str(path), "--out", str(out)]) == 0
        res = read_kitti_tracking(out / "data" / "0003.txt")
        counts[name] = np.bincount(res.frame, minlength=12)
        if name == "fill":
            far = res.take(np.flatnonzero((res.frame == 6) & (res.xyz[:, 0] > 0)))
            np.testing.assert_allclose(far.xyz[0, [0, 2]], [4.0, 30.0 - 1.2], atol=0.3)
    np.testing.assert_array_equal(counts["plain"], [0, 3, 3, 3, 3, 3, 2, 3, 2, 2, 2, 2])
    np.testing.assert_array_equal(counts["fill"], [0, 3, 3, 3, 3, 3, 3, 3, 2, 2, 2, 2])


def test_fill_gaps_needs_the_updated_report(data, tmp_path, capsys):
    det, _ = data
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        CONFIG.replace("tracker:\n", "output: {report: confirmed, fill_gaps: true}\ntracker:\n")
    )
    assert main(["track", str(det), "--config", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert f"{bad}:8: output: fill_gaps needs report: updated" in capsys.readouterr().err


MOT_CONFIG = (
    CONFIG.replace("  format: ab3dmot", "  format: motchallenge")
    .replace("  noise: {R: [[0.04, 0], [0, 0.09]]}", "  noise: {R: [[4.0, 0], [0, 4.0]]}")
    .replace("  motion: {q: 1.0}", "  motion: {q: 100.0}")
    .replace("velocity_std: 5.0}", "velocity_std: 50.0}")
)


def test_motchallenge_sequences_are_tracked_by_their_box_centres(tmp_path, capsys):
    """MOTChallenge's layout SEQ/det/det.txt, frames from 1: two walkers become two tracks;
    each result box has its track's centre and its detection's size, written to
    OUT/data/SEQ.txt; a bad line names file:line."""
    seq = tmp_path / "det" / "MOT-01" / "det"
    seq.mkdir(parents=True)
    lines = []
    for f in range(1, 11):
        lines.append(f"{f},-1,{100 + 4 * f},200,40,100,0.9,-1,-1,-1\n")  # centre 120 + 4f, 250
        lines.append(f"{f},-1,600,{300 - 3 * f},30,80,0.8,-1,-1,-1\n")  # centre 615, 340 - 3f
    (seq / "det.txt").write_text("".join(lines))
    cfg = tmp_path / "mot.yaml"
    cfg.write_text(MOT_CONFIG)
    out = tmp_path / "out"
    assert main(["track", str(tmp_path / "det"), "--config", str(cfg), "--out", str(out)]) == 0
    res = read_motchallenge(out / "data" / "MOT-01.txt")
    assert len(set(res.track_id.tolist())) == 2
    np.testing.assert_array_equal(np.bincount(res.frame, minlength=11), [0, 0] + [2] * 9)
    left = res.box[:, 0] < 400
    centre = res.box[:, :2] + 0.5 * res.box[:, 2:]
    np.testing.assert_allclose(res.box[left, 2:], [[40.0, 100.0]] * left.sum())
    np.testing.assert_allclose(res.box[~left, 2:], [[30.0, 80.0]] * (~left).sum())
    np.testing.assert_allclose(centre[left, 0], 120 + 4 * res.frame[left], atol=2.0)
    np.testing.assert_allclose(centre[~left, 1], 340 - 3 * res.frame[~left], atol=2.0)
    np.testing.assert_allclose(res.conf[left], 0.9)
    (seq / "det.txt").write_text("".join(lines[:3]) + "4,-1,100,200,40\n")
    assert main(["track", str(tmp_path / "det"), "--config", str(cfg), "--out", str(out)]) == 2
    assert f"{seq / 'det.txt'}:4" in capsys.readouterr().err
    assert read_motchallenge(out / "data" / "MOT-01.txt").frame.size == res.frame.size


def test_box_attributes_have_the_box_fields_in_order():
    """Every box's attributes: the fields of BOX_FIELDS, in that order, with its values."""
    from tracker.formats.kitti import KittiBoxes
    from tracker.runner.sequences import BOX_FIELDS, _attributes

    n = 3
    boxes = KittiBoxes(
        frame=np.arange(n),
        track_id=np.full(n, -1),
        type=np.array(["Car", "Van", "Car"]),
        box2d=np.arange(4.0 * n).reshape(n, 4),
        hwl=np.arange(3.0 * n).reshape(n, 3),
        xyz=np.arange(3.0 * n).reshape(n, 3) + 0.5,
        rot_y=np.array([0.1, 0.2, 0.3]),
        alpha=np.array([-1.0, 0.0, 1.0]),
        truncated=np.array([0, 1, 2]),
        occluded=np.array([2, 1, 0]),
    )
    rows = np.array([2, 0], np.intp)
    got = _attributes(boxes, rows)
    assert [tuple(a) for a in got] == [BOX_FIELDS] * 2
    for a, i in zip(got, rows.tolist(), strict=True):
        assert a["type"] == boxes.type[i] and a["box2d"] == boxes.box2d[i].tolist()
        assert a["hwl"] == boxes.hwl[i].tolist() and a["y"] == boxes.xyz[i, 1]
        assert (a["rot_y"], a["alpha"]) == (boxes.rot_y[i], boxes.alpha[i])
        assert (a["truncated"], a["occluded"]) == (boxes.truncated[i], boxes.occluded[i])


def test_written_rows_keep_the_confirmed_tracks_up_to_their_last_detection():
    """The delayed decisions on the joined rows of every frame: a track never confirmed is not
    written (from_birth), a confirmed one is from its first frame, and without a detection only
    before its last detection (fill_gaps); the order of the frames and within them is kept."""
    from tracker.runner.sequences import _joined, _Reported, _written

    def part(frame, ids, updated):
        n = len(ids)
        return _Reported(
            frame,
            np.array(ids, np.int64),
            np.full((n, 2), float(frame)),
            np.array([{"f": frame, "id": i} for i in ids] + [None], object)[:n],
            np.full(n, 0.5),
            np.array(updated, bool),
        )

    parts = [
        part(0, [1, 2], [True, True]),
        part(1, [1, 2, 3], [False, True, True]),
        part(2, [1, 2, 3], [True, False, True]),
        part(3, [1, 2], [False, False]),
    ]
    rows = _written(_joined(parts), np.array([1, 2]), fill_gaps=True)
    assert rows.frame.tolist() == [0, 0, 1, 1, 2] and rows.ids.tolist() == [1, 2, 1, 2, 1]
    assert [a["f"] for a in rows.attributes.tolist()] == [0, 0, 1, 1, 2]
    assert rows.updated.tolist() == [True, True, False, True, True]
    every = _written(_joined(parts), None, fill_gaps=False)
    assert every.ids.tolist() == [1, 2, 1, 2, 3, 1, 2, 3, 1, 2]
