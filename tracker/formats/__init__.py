"""Readers and writers of other projects' tracking files (a low-level part: numpy, the standard
library, :mod:`tracker.errors` and :mod:`tracker.io` only).

- :mod:`tracker.formats.kitti`: KITTI tracking ground truth (``label_02``), tracking-format
  results and detections, AB3DMOT's comma-separated detections; results in the KITTI devkit's
  layout (``DIR/data/NNNN.txt``).
- :mod:`tracker.formats.motchallenge`: MOTChallenge ground truth, detections and results.

Each reader returns a frozen dataclass of numpy arrays, one row per box, in file order, and
raises :class:`~tracker.errors.InputError` naming ``file:line`` and the column for a bad line.
"""

from tracker.formats.kitti import (
    AB3DMOT_TYPES,
    NO_2D_BOX,
    NO_3D_SIZE,
    KittiBoxes,
    read_ab3dmot_detections,
    read_kitti_labels,
    read_kitti_tracking,
    write_kitti_tracking,
)
from tracker.formats.motchallenge import (
    MotBoxes,
    read_motchallenge,
    write_motchallenge,
    write_motchallenge_results,
)

__all__ = [
    "AB3DMOT_TYPES",
    "NO_2D_BOX",
    "NO_3D_SIZE",
    "KittiBoxes",
    "MotBoxes",
    "read_ab3dmot_detections",
    "read_kitti_labels",
    "read_kitti_tracking",
    "read_motchallenge",
    "write_kitti_tracking",
    "write_motchallenge",
    "write_motchallenge_results",
]
