"""tracker.formats.kitti: KITTI tracking ground truth, tracking-format results, AB3DMOT's
detections; the devkit's results layout; every corrupt line an InputError at file:line naming
the column."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tracker.errors import InputError
from tracker.formats import (
    KittiBoxes,
    read_ab3dmot_detections,
    read_kitti_labels,
    read_kitti_tracking,
    write_kitti_tracking,
)
from tracker.formats.kitti import kitti_tracking_lines

LABELS = (
    "0 -1 DontCare -1 -1 -10.000000 219.310000 188.490000 245.500000 218.560000 "
    "-1000.000000 -1000.000000 -1000.000000 -10.000000 -1.000000 -1.000000 -1.000000\n"
    "0 0 Van 0 0 -1.793451 296.744956 161.752147 455.226042 292.372804 2.000000 1.823255 "
    "4.433886 -4.552284 1.858523 13.410495 -2.115488\n"
    "\n"
    "1 0 Van 1 2 -1.8 296.5 161.5 455.0 292.0 2.0 1.8 4.4 -4.6 1.9 13.5 -2.1\n"
    "1 3 Car 2 3 0.5 10 20 30 40 1.5 1.6 3.9 1.0 1.7 20.0 0.25\n"
)
TRACKING = (
    "0 7 Car 0 0 -1.5 100.0 150.0 200.0 250.0 1.5 1.6 3.9 -4.5 1.8 13.4 -2.1 8.2981\n"
    "0 8 Car 0 0 -1.5 -1 -1 -1 -1 1.5 1.6 3.9 4.5 1.8 23.4 2.1\n"
    "2 7 Car 0 0 -1.4 101.0 151.0 201.0 251.0 1.5 1.6 3.9 -4.4 1.8 13.2 -2.0 -0.4501\n"
)
DETECTIONS = (
    "0,2,298.3125,165.1800,458.2292,293.4391,8.2981,1.9605,1.8137,4.7549,-4.5720,1.8435,"
    "13.5308,-2.1125,-1.7867\n"
    "0, 1, 10, 20, 30, 40, -0.45, 1.7, 0.8, 0.9, 1.6, 1.7, 5.8, -1.7, -1.9\n"
    "3,3,1,2,3,4,1.5,1.7,0.6,1.8,2.0,1.6,9.0,0.1,0.2\n"
)


def write(tmp_path: Path, text: str | bytes, name: str = "0000.txt") -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return path


# -- reading ----------------------------------------------------------------------------------
def test_labels_exact_values(tmp_path):
    b = read_kitti_labels(write(tmp_path, LABELS))
    assert len(b) == 4
    np.testing.assert_array_equal(b.frame, [0, 0, 1, 1])
    np.testing.assert_array_equal(b.track_id, [-1, 0, 0, 3])
    assert b.type.tolist() == ["DontCare", "Van", "Van", "Car"]
    np.testing.assert_array_equal(b.truncated, [-1, 0, 1, 2])
    np.testing.assert_array_equal(b.occluded, [-1, 0, 2, 3])
    np.testing.assert_array_equal(b.alpha, [-10.0, -1.793451, -1.8, 0.5])
    np.testing.assert_array_equal(b.box2d[0], [219.31, 188.49, 245.5, 218.56])
    np.testing.assert_array_equal(b.box2d[3], [10.0, 20.0, 30.0, 40.0])
    np.testing.assert_array_equal(b.hwl[0], [-1000.0, -1000.0, -1000.0])
    np.testing.assert_array_equal(b.hwl[1], [2.0, 1.823255, 4.433886])
    np.testing.assert_array_equal(b.xyz[1], [-4.552284, 1.858523, 13.410495])
    np.testing.assert_array_equal(b.rot_y, [-1.0, -2.115488, -2.1, 0.25])
    assert np.isnan(b.score).all()
    assert b.frame.dtype == np.int64 and b.box2d.shape == (4, 4) and b.hwl.shape == (4, 3)
    assert {k: v.tolist() for k, v in b.frame_groups().items()} == {0: [0, 1], 1: [2, 3]}


def test_tracking_format_with_and_without_score(tmp_path):
    b = read_kitti_tracking(write(tmp_path, TRACKING))
    np.testing.assert_array_equal(b.frame, [0, 0, 2])
    np.testing.assert_array_equal(b.track_id, [7, 8, 7])
    assert b.score[0] == 8.2981 and np.isnan(b.score[1]) and b.score[2] == -0.4501
    np.testing.assert_array_equal(b.box2d[1], [-1.0, -1.0, -1.0, -1.0])  # no 2-D box
    np.testing.assert_array_equal(b.xyz[2], [-4.4, 1.8, 13.2])
    # the ground truth reads as tracking format too (17 columns)
    g = read_kitti_tracking(write(tmp_path, LABELS, "gt.txt"))
    assert len(g) == 4 and np.isnan(g.score).all()


def test_ab3dmot_detections_exact_values(tmp_path):
    d = read_ab3dmot_detections(write(tmp_path, DETECTIONS))
    np.testing.assert_array_equal(d.frame, [0, 0, 3])
    assert d.type.tolist() == ["Car", "Pedestrian", "Cyclist"]
    np.testing.assert_array_equal(d.track_id, [-1, -1, -1])
    np.testing.assert_array_equal(d.truncated, [-1, -1, -1])
    np.testing.assert_array_equal(d.box2d[0], [298.3125, 165.18, 458.2292, 293.4391])
    np.testing.assert_array_equal(d.score, [8.2981, -0.45, 1.5])
    np.testing.assert_array_equal(d.hwl[0], [1.9605, 1.8137, 4.7549])
    np.testing.assert_array_equal(d.xyz[0], [-4.572, 1.8435, 13.5308])
    np.testing.assert_array_equal(d.rot_y, [-2.1125, -1.7, 0.1])
    np.testing.assert_array_equal(d.alpha, [-1.7867, -1.9, 0.2])


@pytest.mark.parametrize("text", ["", "\n\n  \n", "\r\n"])
@pytest.mark.parametrize(
    "reader", [read_kitti_labels, read_kitti_tracking, read_ab3dmot_detections]
)
def test_empty_files_have_no_boxes(tmp_path, text, reader):
    b = reader(write(tmp_path, text))
    assert len(b) == 0
    assert b.box2d.shape == (0, 4) and b.hwl.shape == (0, 3) and b.xyz.shape == (0, 3)
    assert b.frame_groups() == {}


def test_windows_line_ends_and_no_final_newline(tmp_path):
    text = LABELS.replace("\n", "\r\n").rstrip()
    b = read_kitti_labels(write(tmp_path, text))
    assert len(b) == 4 and b.rot_y[-1] == 0.25


def test_integral_floats_are_integers(tmp_path):
    line = "3.000000 2.0 Car 0 0 0 1 2 3 4 1 1 1 0 0 5 0\n"
    b = read_kitti_labels(write(tmp_path, line))
    assert b.frame.tolist() == [3] and b.track_id.tolist() == [2]


def test_the_shared_kitti_files_read(tmp_path):
    root = Path(__file__).resolve().parents[2] / "shared" / "realdata" / "kitti"
    if not (root / "label_02" / "0000.txt").exists():
        pytest.skip("no shared KITTI data beside the repository")
    gt = read_kitti_labels(root / "label_02" / "0000.txt")
    det = read_ab3dmot_detections(root / "det_pointrcnn_Car" / "0000.txt")
    assert len(gt) == 1089 and gt.frame[-1] == 153
    assert len(det) == 1054 and set(det.type.tolist()) == {"Car"}
    assert (gt.track_id[gt.type == "DontCare"] == -1).all()


# -- corrupt files ----------------------------------------------------------------------------
GOOD = "0 1 Car 0 0 0.1 10 20 30 40 1.5 1.6 3.9 1.0 1.7 20.0 0.25\n"


def bad_line(**changes: str) -> str:
    """GOOD with some columns replaced (by name)."""
    names = "frame track_id type truncated occluded alpha x1 y1 x2 y2 h w l x y z rot_y".split()
    parts = GOOD.split()
    for k, v in changes.items():
        parts[names.index(k)] = v
    return " ".join(parts) + "\n"


CORRUPT_LABELS = [
    # (text, line, words that must be in the message)
    (GOOD + GOOD.rsplit(" ", 9)[0], 2, ["cut short", "column 9 'x2'"]),
    (GOOD + "0 1 Car 0 0 0.1 10 20\n" + GOOD, 2, ["too few columns", "column 9 'x2'"]),
    (GOOD + GOOD.strip() + " 0.9\n", 2, ["too many columns", "column 18"]),
    (GOOD + bad_line(h="abc"), 2, ["column 11 'h'", "'abc' is not a number"]),
    (bad_line(x="1,5"), 1, ["column 14 'x'", "not a number"]),
    (bad_line(x="1_5"), 1, ["column 14 'x'", "not a number"]),
    (GOOD + GOOD + bad_line(z="nan"), 3, ["column 16 'z'", "not finite"]),
    (bad_line(rot_y="inf"), 1, ["column 17 'rot_y'", "not finite"]),
    (bad_line(alpha="1e400"), 1, ["column 6 'alpha'", "not finite"]),
    (bad_line(frame="1.5"), 1, ["column 1 'frame'", "not an integer"]),
    (bad_line(frame="-1"), 1, ["column 1 'frame'", "-1 is not in 0.."]),
    (bad_line(track_id="x"), 1, ["column 2 'track_id'", "not an integer"]),
    (bad_line(track_id="-2"), 1, ["column 2 'track_id'", "-2 is not in -1.."]),
    (bad_line(truncated="3"), 1, ["column 4 'truncated'", "3 is not in -1..2"]),
    (bad_line(occluded="4"), 1, ["column 5 'occluded'", "4 is not in -1..3"]),
    (bad_line(frame="5") + bad_line(frame="4"), 2, ["column 1 'frame'", "frame 4 after frame 5"]),
    (GOOD + bad_line(x2="5"), 2, ["column 9 'x2'", "negative size"]),
    (bad_line(y2="19.5"), 1, ["column 10 'y2'", "negative size"]),
    (bad_line(h="-1.5"), 1, ["column 11 'h'", "negative"]),
    (bad_line(l="-0.1"), 1, ["column 13 'l'", "negative"]),
    (bad_line(w="-1000"), 1, ["column 12 'w'", "negative"]),  # -1000 only as all three
]


@pytest.mark.parametrize(("text", "line", "words"), CORRUPT_LABELS)
def test_corrupt_label_lines(tmp_path, text, line, words):
    path = write(tmp_path, text)
    with pytest.raises(InputError) as info:
        read_kitti_labels(path)
    message = str(info.value)
    assert message.startswith(f"{path}:{line}: "), message
    for w in words:
        assert w in message, message
    assert info.value.where == f"{path}:{line}"


def test_the_first_error_of_the_file_is_reported(tmp_path):
    # a bad value on line 2 (column 16) and a bad column count on line 3
    path = write(tmp_path, GOOD + bad_line(z="?") + "0 1 Car\n")
    with pytest.raises(InputError, match=r"0000\.txt:2: column 16 'z'"):
        read_kitti_labels(path)
    # two bad values on one line: the first column
    path = write(tmp_path, bad_line(h="?", frame="?"))
    with pytest.raises(InputError, match=r":1: column 1 'frame'"):
        read_kitti_labels(path)


def test_corrupt_tracking_lines(tmp_path):
    path = write(tmp_path, GOOD.strip() + " high\n")
    with pytest.raises(InputError, match=r"0000\.txt:1: column 18 'score': 'high' is not a num"):
        read_kitti_tracking(path)
    path = write(tmp_path, GOOD.strip() + " 0.5 0.5\n")
    with pytest.raises(InputError, match=r":1: too many columns: 19.*has 17 to 18.*column 19"):
        read_kitti_tracking(path)
    path = write(tmp_path, GOOD.strip() + " nan\n")
    with pytest.raises(InputError, match=r":1: column 18 'score'.*not finite"):
        read_kitti_tracking(path)


CORRUPT_DETECTIONS = [
    (DETECTIONS + "4,2,1,2,3\n", 4, ["too few columns", "column 6 'y2'"]),
    (DETECTIONS.rstrip("\n")[:-8], 3, ["cut short", "column 14 'rot_y'"]),
    ("0,2,1,2,3,4,0.5,1,1,1,0,0,5,0,0,9\n", 1, ["too many columns", "column 16"]),
    ("0,7,1,2,3,4,0.5,1,1,1,0,0,5,0,0\n", 1, ["column 2 'type'", "7 is not one of"]),
    ("0,Car,1,2,3,4,0.5,1,1,1,0,0,5,0,0\n", 1, ["column 2 'type'", "not an integer"]),
    ("0,2,1,2,3,4,,1,1,1,0,0,5,0,0\n", 1, ["column 7 'score'", "'' is not a number"]),
    ("0,2,1,2,3,4,0.5,1,1,1,0,0,5,0,NaN\n", 1, ["column 15 'alpha'", "not finite"]),
    ("0,2,1,2,3,4,0.5,-1,1,1,0,0,5,0,0\n", 1, ["column 8 'h'", "negative"]),
    ("0,2,5,2,3,4,0.5,1,1,1,0,0,5,0,0\n", 1, ["column 5 'x2'", "negative size"]),
    (DETECTIONS + "1,2,1,2,3,4,0.5,1,1,1,0,0,5,0,0\n", 4, ["'frame'", "frame 1 after frame 3"]),
]


@pytest.mark.parametrize(("text", "line", "words"), CORRUPT_DETECTIONS)
def test_corrupt_detection_lines(tmp_path, text, line, words):
    path = write(tmp_path, text)
    with pytest.raises(InputError) as info:
        read_ab3dmot_detections(path)
    message = str(info.value)
    assert message.startswith(f"{path}:{line}: "), message
    for w in words:
        assert w in message, message


def test_unreadable_files(tmp_path):
    missing = tmp_path / "none.txt"
    with pytest.raises(InputError, match=r"none\.txt: cannot read the file"):
        read_kitti_labels(missing)
    with pytest.raises(InputError, match="cannot read the file"):
        read_kitti_tracking(tmp_path)  # a directory
    path = write(tmp_path, GOOD.encode() + b"0 1 Car \xff\xfe\n")
    with pytest.raises(InputError, match=r"0000\.txt:2: not UTF-8"):
        read_ab3dmot_detections(path)


# -- writing ----------------------------------------------------------------------------------
def some_boxes() -> KittiBoxes:
    return KittiBoxes(
        frame=[2, 0, 0],
        track_id=[5, 5, 9],
        type=["Car", "Car", "Van"],
        box2d=[[1.0, 2.0, 3.0, 4.0], [0.1, 0.2, 0.3, 0.4], [-1.0, -1.0, -1.0, -1.0]],
        hwl=[[1.5, 1.6, 3.9], [1.25, 1.5, 4.0], [2.0, 1.8, 4.4]],
        xyz=[[1.0 / 3.0, 1.7, 20.0], [-4.5, 1.8, 13.4], [1e-7, -2.5, 55.5]],
        rot_y=[0.25, -2.1, 3.14159],
        alpha=[0.1, -1.5, -10.0],
        score=[8.2981, np.nan, -0.4501],
    )


def test_round_trip(tmp_path):
    boxes = some_boxes()
    paths = write_kitti_tracking(tmp_path / "out", {"0000": boxes, 3: KittiBoxes.empty()})
    assert paths == [tmp_path / "out" / "data" / "0000.txt", tmp_path / "out/data/0003.txt"]
    assert paths[1].read_text() == ""
    back = read_kitti_tracking(paths[0])
    order = np.argsort(boxes.frame, kind="stable")  # written in frame order
    expected = boxes.take(order)
    for name in ("frame", "track_id", "type", "truncated", "occluded"):
        np.testing.assert_array_equal(getattr(back, name), getattr(expected, name))
    for name in ("alpha", "box2d", "hwl", "xyz", "rot_y", "score"):
        np.testing.assert_array_equal(getattr(back, name), getattr(expected, name))  # exact
    lines = paths[0].read_text().splitlines()
    assert lines[0] == "0 5 Car 0 0 -1.5 0.1 0.2 0.3 0.4 1.25 1.5 4.0 -4.5 1.8 13.4 -2.1"
    assert lines[1].split()[:3] == ["0", "9", "Van"] and lines[1].split()[-1] == "-0.4501"
    assert len(lines[2].split()) == 18 and len(read_kitti_tracking(paths[1])) == 0


def test_lines_of_the_devkit_format():
    (line,) = kitti_tracking_lines(some_boxes().take([0]))
    assert (
        line
        == "2 5 Car 0 0 0.1 1.0 2.0 3.0 4.0 1.5 1.6 3.9 0.3333333333333333 1.7 20.0 0.25 8.2981\n"
    )


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"type": ["Car", "Big car", "Van"]}, ["sequence 0000, row 1", "column 3 'type'"]),
        ({"xyz": [[np.nan, 0, 1], [0, 0, 1], [0, 0, 1]]}, ["row 0", "column 14 'x'", "finite"]),
        ({"score": [1.0, np.inf, 1.0]}, ["row 1", "column 18 'score'", "finite"]),
        ({"hwl": [[1, 1, 1], [1, -1, 1], [1, 1, 1]]}, ["row 1", "column 12 'w'", "negative"]),
        ({"truncated": [0, 0, 5]}, ["row 2", "column 4 'truncated'"]),
        ({"frame": [0, -1, 0]}, ["row 1", "column 1 'frame'"]),
    ],
)
def test_bad_results_are_refused_and_nothing_is_written(tmp_path, change, words):
    out = tmp_path / "out"
    write_kitti_tracking(out, {"0000": some_boxes(), "0001": some_boxes()})
    before = (out / "data" / "0000.txt").read_text()
    fields = {f: getattr(some_boxes(), f) for f in KittiBoxes.__dataclass_fields__}
    bad = KittiBoxes(**{**fields, **change})
    with pytest.raises(InputError) as info:
        write_kitti_tracking(out, {"0001": KittiBoxes.empty(), "0000": bad})
    for w in words:
        assert w in str(info.value), str(info.value)
    assert (out / "data" / "0000.txt").read_text() == before  # untouched
    assert (out / "data" / "0001.txt").read_text() == before  # the good one not written either
    assert sorted(p.name for p in (out / "data").iterdir()) == ["0000.txt", "0001.txt"]


def test_an_error_while_writing_leaves_the_old_files(tmp_path, monkeypatch):
    out = tmp_path / "out"
    write_kitti_tracking(out, {"0000": some_boxes()})
    before = (out / "data" / "0000.txt").read_text()

    def broken(boxes):
        yield "0 1 Car"
        raise OSError("disk full")

    monkeypatch.setattr("tracker.formats.kitti.kitti_tracking_lines", broken)
    with pytest.raises(OSError, match="disk full"):
        write_kitti_tracking(out, {"0000": KittiBoxes.empty(), "0002": some_boxes()})
    assert (out / "data" / "0000.txt").read_text() == before
    assert sorted(p.name for p in (out / "data").iterdir()) == ["0000.txt"]  # no temporary left


def test_sequence_names(tmp_path):
    with pytest.raises(InputError, match="share a file name"):
        write_kitti_tracking(tmp_path, {"0003": KittiBoxes.empty(), 3: KittiBoxes.empty()})
    with pytest.raises(InputError, match="not a plain file name"):
        write_kitti_tracking(tmp_path, {"../x": KittiBoxes.empty()})


def test_boxes_check_their_shapes():
    with pytest.raises(ValueError, match=r"KittiBoxes.hwl has shape \(1, 2\)"):
        KittiBoxes([0], [1], ["Car"], [[0, 0, 1, 1]], [[1, 1]], [[0, 0, 1]], [0])
    b = some_boxes()
    assert len(b.take(b.frame == 0)) == 2 and b.take([2]).type.tolist() == ["Van"]
