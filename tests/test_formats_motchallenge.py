"""tracker.formats.motchallenge: MOTChallenge ground truth, detections and results; every
corrupt line an InputError at file:line naming the column."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tracker.errors import InputError
from tracker.formats import (
    MotBoxes,
    read_motchallenge,
    write_motchallenge,
    write_motchallenge_results,
)

RESULTS = (
    "1,1,794.27,247.59,71.245,174.88,-1,-1,-1,-1\n"
    "1,2,1648.1,119.61,66.504,163.24,0.75,-1,-1,-1\n"
    "\n"
    "3,1,795.0,248.0,71.0,175.0,1,12.5,-3.25,0\n"
)


def write(tmp_path: Path, text: str, name: str = "gt.txt") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_exact_values(tmp_path):
    b = read_motchallenge(write(tmp_path, RESULTS))
    np.testing.assert_array_equal(b.frame, [1, 1, 3])
    np.testing.assert_array_equal(b.track_id, [1, 2, 1])
    np.testing.assert_array_equal(b.box[1], [1648.1, 119.61, 66.504, 163.24])
    np.testing.assert_array_equal(b.conf, [-1.0, 0.75, 1.0])
    np.testing.assert_array_equal(b.xyz[2], [12.5, -3.25, 0.0])
    assert b.box.shape == (3, 4) and b.xyz.shape == (3, 3) and b.frame.dtype == np.int64


def test_detections_spaces_and_integral_floats(tmp_path):
    b = read_motchallenge(write(tmp_path, "2.0, -1, 1, 2, 3, 4, 0.9, -1, -1, -1\n"))
    assert b.frame.tolist() == [2] and b.track_id.tolist() == [-1]
    np.testing.assert_array_equal(b.box[0], [1.0, 2.0, 3.0, 4.0])


def test_empty_file(tmp_path):
    b = read_motchallenge(write(tmp_path, ""))
    assert len(b) == 0 and b.box.shape == (0, 4) and b.xyz.shape == (0, 3)


def test_sort_reads_a_file_ordered_by_track(tmp_path):
    text = "1,1,0,0,1,1,1,-1,-1,-1\n2,1,0,0,1,1,1,-1,-1,-1\n1,2,5,5,1,1,1,-1,-1,-1\n"
    path = write(tmp_path, text)
    with pytest.raises(InputError, match=r"gt\.txt:3: column 1 'frame': frame 1 after frame 2"):
        read_motchallenge(path)
    b = read_motchallenge(path, sort=True)
    np.testing.assert_array_equal(b.frame, [1, 1, 2])
    np.testing.assert_array_equal(b.track_id, [1, 2, 1])


GOOD = "1,1,10,20,30,40,1,-1,-1,-1\n"
CORRUPT = [
    (GOOD + "2,1,10,20", 2, ["cut short", "column 5 'bb_width'"]),
    (GOOD + "2,1,10,20\n" + GOOD, 2, ["too few columns", "column 5 'bb_width'"]),
    ("1,1,10,20,30,40,1,-1,-1,-1,7\n", 1, ["too many columns", "column 11"]),
    (GOOD + "1,1,10,abc,30,40,1,-1,-1,-1\n", 2, ["column 4 'bb_top'", "'abc' is not a number"]),
    ("1,1,10,20,30,40,nan,-1,-1,-1\n", 1, ["column 7 'conf'", "not finite"]),
    ("1,1,10,20,30,40,1,inf,-1,-1\n", 1, ["column 8 'x'", "not finite"]),
    ("1,1.5,10,20,30,40,1,-1,-1,-1\n", 1, ["column 2 'id'", "not an integer"]),
    ("-1,1,10,20,30,40,1,-1,-1,-1\n", 1, ["column 1 'frame'", "-1 is not in 0.."]),
    ("1,-3,10,20,30,40,1,-1,-1,-1\n", 1, ["column 2 'id'", "-3 is not in -1.."]),
    ("3,1,10,20,30,40,1,-1,-1,-1\n" + GOOD, 2, ["column 1 'frame'", "frame 1 after frame 3"]),
    (GOOD + "1,1,10,20,-30,40,1,-1,-1,-1\n", 2, ["column 5 'bb_width'", "negative"]),
    ("1,1,10,20,30,-0.5,1,-1,-1,-1\n", 1, ["column 6 'bb_height'", "negative"]),
    ("1,1,,20,30,40,1,-1,-1,-1\n", 1, ["column 3 'bb_left'", "'' is not a number"]),
]


@pytest.mark.parametrize(("text", "line", "words"), CORRUPT)
def test_corrupt_lines(tmp_path, text, line, words):
    path = write(tmp_path, text)
    with pytest.raises(InputError) as info:
        read_motchallenge(path)
    message = str(info.value)
    assert message.startswith(f"{path}:{line}: "), message
    for w in words:
        assert w in message, message


def test_unreadable_file(tmp_path):
    with pytest.raises(InputError, match=r"nothing\.txt: cannot read the file"):
        read_motchallenge(tmp_path / "nothing.txt")


def some_boxes() -> MotBoxes:
    return MotBoxes(
        frame=[3, 1, 1],
        track_id=[4, 4, 7],
        box=[[1.0 / 3.0, 2.0, 3.0, 4.0], [10.5, 20.25, 30.0, 40.0], [0.0, 0.0, 1e-9, 2.0]],
        conf=[0.9, 1.0, 0.125],
        xyz=[[1.5, -2.0, 0.0], [-1.0, -1.0, -1.0], [3.0, 4.0, 5.0]],
    )


def test_round_trip(tmp_path):
    boxes = some_boxes()
    path = write_motchallenge(tmp_path / "res.txt", boxes)
    assert path.read_text().splitlines()[0] == "1,4,10.5,20.25,30.0,40.0,1.0,-1.0,-1.0,-1.0"
    back = read_motchallenge(path)
    expected = boxes.take(np.argsort(boxes.frame, kind="stable"))
    for name in ("frame", "track_id", "box", "conf", "xyz"):
        np.testing.assert_array_equal(getattr(back, name), getattr(expected, name))


def test_results_layout(tmp_path):
    paths = write_motchallenge_results(
        tmp_path / "r", {"MOT17-02": some_boxes(), 5: MotBoxes.empty()}
    )
    assert [p.name for p in paths] == ["MOT17-02.txt", "0005.txt"]
    assert len(read_motchallenge(paths[0])) == 3 and paths[1].read_text() == ""


def test_defaults():
    b = MotBoxes([1], [2], [[0, 0, 1, 1]])
    assert b.conf.tolist() == [1.0] and b.xyz.tolist() == [[-1.0, -1.0, -1.0]]


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"box": [[0, 0, 1, 1], [0, 0, -1, 1], [0, 0, 1, 1]]}, ["row 1", "column 5 'bb_width'"]),
        ({"conf": [1.0, np.nan, 1.0]}, ["row 1", "column 7 'conf'", "finite"]),
        ({"frame": [1, 1, -2]}, ["row 2", "column 1 'frame'"]),
        ({"track_id": [1, -5, 1]}, ["row 1", "column 2 'id'"]),
    ],
)
def test_bad_boxes_are_refused_and_the_old_file_kept(tmp_path, change, words):
    path = write_motchallenge(tmp_path / "res.txt", some_boxes())
    before = path.read_text()
    b = some_boxes()
    bad = MotBoxes(**{**{f: getattr(b, f) for f in MotBoxes.__dataclass_fields__}, **change})
    with pytest.raises(InputError) as info:
        write_motchallenge(path, bad)
    for w in words:
        assert w in str(info.value), str(info.value)
    assert path.read_text() == before
    with pytest.raises(InputError, match="sequence 0002, row"):
        write_motchallenge_results(tmp_path / "r", {2: bad})
    assert not (tmp_path / "r" / "0002.txt").exists()
