"""What the KITTI scripts of benchmarks/realdata share: the sequences, where the data and the
benchmark environment are, and the guard that keeps the held-out sequences out.

The data is ../shared/realdata/kitti beside the repository (``--data`` or ``KITTI_DATA``
elsewhere). AB3DMOT lives only in the benchmark environment, never in the project:
``/work/benchvenv-kitti`` (``AB3DMOT_VENV``), with the fetched sources in its ``src/``
(``AB3DMOT_SRC``, ``AB3DMOT_TOOLBOX``); see README.md beside this file for how it was made.
"""

from __future__ import annotations

import os
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]

#: The training half of KITTI tracking: the only sequences these scripts touch. The other
#: eleven (0001, 0006, 0008, 0010, 0012-0016, 0018, 0019) are held out for the final
#: measurement and must never be read here.
TRAIN_SEQUENCES = ("0000", "0002", "0003", "0004", "0005", "0007", "0009", "0011", "0017", "0020")
#: Frames of each sequence (KITTI tracking's image count; every label file's last frame + 1).
FRAMES = {
    "0000": 154,
    "0002": 233,
    "0003": 144,
    "0004": 314,
    "0005": 297,
    "0007": 800,
    "0009": 803,
    "0011": 373,
    "0017": 145,
    "0020": 837,
}
#: KITTI's image size (AB3DMOT's ``hw['image']``), for clipping projected boxes.
IMAGE_WIDTH, IMAGE_HEIGHT = 1242, 375


def data_root(given: str | None = None) -> Path:
    root = Path(given or os.environ.get("KITTI_DATA") or REPO.parent / "shared/realdata/kitti")
    if not (root / "label_02").is_dir():
        raise SystemExit(f"no KITTI data at {root} (label_02/ missing); give --data")
    return root


def bench_venv() -> Path:
    return Path(os.environ.get("AB3DMOT_VENV", "/work/benchvenv-kitti"))


def ab3dmot_src() -> Path:
    return Path(os.environ.get("AB3DMOT_SRC", str(bench_venv() / "src" / "AB3DMOT")))


def toolbox_src() -> Path:
    default = bench_venv() / "src" / "Xinshuo_PyToolbox"
    return Path(os.environ.get("AB3DMOT_TOOLBOX", str(default)))


def bench_python() -> Path:
    python = bench_venv() / "bin" / "python"
    if not python.exists():
        raise SystemExit(f"no benchmark environment at {bench_venv()} (see README.md)")
    return python


def sequences(given: list[str] | None) -> list[str]:
    """The sequences asked for (default: the whole training half); any other is refused."""
    seqs = [f"{int(s):04d}" for s in given] if given else list(TRAIN_SEQUENCES)
    held_out = [s for s in seqs if s not in TRAIN_SEQUENCES]
    if held_out:
        raise SystemExit(f"sequences {held_out} are not in the training half: they are held out")
    return seqs


def seqmap_text(seqs: list[str]) -> str:
    """A devkit sequence map, ``NNNN empty 000000 <frames>`` a line: the devkit (and AB3DMOT's
    evaluate.py) takes end - start + 1 frames from it, one more than the sequence has (the
    devkit's own maps are written so); only the false-alarm rate and MODP divide by it."""
    return "".join(f"{s} empty 000000 {FRAMES[s]:06d}\n" for s in seqs)
