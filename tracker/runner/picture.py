"""A picture of a run: the tracks over the truth and the detections (``tracker run --plot``).

Needs matplotlib (the ``plot`` extra: ``pip install ".[plot]"``). Axes are in metres with equal
scales; the view is the truth and the confirmed tracks with a margin. Detections are dots
coloured by time (a colour bar says which); the truth of each target is a dashed black line;
each confirmed track is a line of its own colour with its id at its last position, and tentative
tracks are small grey crosses. 2-D position detections are drawn where they are; range-bearing
detections at the position their range and bearing give; detections of other models (1-D x)
have no position in the plane and are left out (the title says how many).
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tracker.errors import InputError
from tracker.filters.measurement import RangeBearing
from tracker.io import atomic_write_bytes
from tracker.runner.result import RunResult
from tracker.simulation.frames import MixedScan, SensorScan


def _plane_positions(scan: SensorScan) -> np.ndarray | None:
    """The detections of a scan as (x, y), or None for a model without a position in the plane."""
    m = scan.model
    if isinstance(m, RangeBearing):
        r, b = scan.z[:, 0], scan.z[:, 1]
        return np.stack([m.position[0] + r * np.cos(b), m.position[1] + r * np.sin(b)], axis=1)
    H = getattr(m, "H", None)
    if H is not None and H.shape[0] == 2 and np.array_equal(H[:, :2], np.eye(2)):
        return scan.z
    return None


@dataclass(frozen=True)
class Picture:
    """What :func:`plot_run` draws, in metres: ``detections (k, 2)`` with their ``times (k,)``,
    ``skipped`` detections without a position in the plane, the ``truth`` path (m, 2) and the
    ``confirmed`` path of every id, and the ``tentative`` track positions (t, 2)."""

    detections: np.ndarray
    times: np.ndarray
    skipped: int
    truth: dict[int, np.ndarray]
    confirmed: dict[int, np.ndarray]
    tentative: np.ndarray


def picture_data(result: RunResult) -> Picture:
    """The data of the picture of ``result`` (no matplotlib needed)."""
    pts, times, skipped = [], [], 0
    for f in result.frames:
        parts = (p for s in f.scans for p in (s.parts if isinstance(s, MixedScan) else (s,)))
        for sc in parts:
            xy = _plane_positions(sc)
            if xy is None:
                skipped += len(sc.z)
            elif len(xy):
                pts.append(np.asarray(xy, float))
                times.append(np.full(len(xy), f.time))
    truth: dict[int, list[np.ndarray]] = {}
    for f in result.frames:
        for tid, state in zip(f.truth_ids.tolist(), f.truth_states, strict=True):
            truth.setdefault(tid, []).append(state[:2])
    confirmed: dict[int, list[np.ndarray]] = {}
    tentative: list[np.ndarray] = []
    for tracks in result.tracks:
        for tr in tracks:
            if tr.confirmed:
                confirmed.setdefault(tr.id, []).append(tr.position)
            else:
                tentative.append(tr.position)
    return Picture(
        detections=np.concatenate(pts) if pts else np.zeros((0, 2)),
        times=np.concatenate(times) if times else np.zeros(0),
        skipped=skipped,
        truth={k: np.array(v) for k, v in sorted(truth.items())},
        confirmed={k: np.array(v) for k, v in sorted(confirmed.items())},
        tentative=np.array(tentative).reshape(-1, 2),
    )


def plot_run(result: RunResult, path: str | Path, title: str | None = None) -> Path:
    """Draw ``result`` into the PNG ``path`` (written atomically) and return the path."""
    try:
        import matplotlib

        matplotlib.use("Agg", force=True)
        import matplotlib.pyplot as plt
    except ImportError:
        raise InputError(
            "drawing needs matplotlib: pip install matplotlib (or the [plot] extra)", "plot"
        ) from None
    fig, ax = plt.subplots(figsize=(9, 8), dpi=110)
    pic = picture_data(result)
    if len(pic.detections):  # detections, coloured by time
        xy, t = pic.detections, pic.times
        dots = ax.scatter(xy[:, 0], xy[:, 1], c=t, s=9, cmap="viridis", alpha=0.8, linewidths=0)
        fig.colorbar(dots, ax=ax, shrink=0.8, label="detection time [s]")
    for k, a in enumerate(pic.truth.values()):
        label = "truth" if k == 0 else None
        ax.plot(a[:, 0], a[:, 1], color="black", lw=0.9, ls="--", label=label, zorder=4)
    if len(pic.tentative):
        a = pic.tentative
        ax.scatter(
            a[:, 0],
            a[:, 1],
            marker="x",
            s=6,
            color="0.55",
            lw=0.5,
            alpha=0.6,
            label="tentative tracks",
        )
    truth, confirmed, skipped = pic.truth, pic.confirmed, pic.skipped
    colours = plt.get_cmap("tab10")
    for k, (tid, path_xy) in enumerate(sorted(confirmed.items())):
        a = np.array(path_xy)
        ax.plot(
            a[:, 0],
            a[:, 1],
            color=colours(k % 10),
            lw=2.0,
            label=f"track {tid}" if k < 12 else None,
        )
        ax.annotate(
            str(tid),
            a[-1],
            fontsize=8,
            color=colours(k % 10),
            xytext=(3, 3),
            textcoords="offset points",
        )
    # the view: the truth and the confirmed tracks with a margin (clutter far away is cut off)
    focus = [np.array(v) for v in (*truth.values(), *confirmed.values())]
    if focus:
        a = np.concatenate(focus)
        lo, hi = a.min(axis=0), a.max(axis=0)
        pad = np.maximum(0.25 * (hi - lo), 100.0)
        ax.set_xlim(lo[0] - pad[0], hi[0] + pad[0])
        ax.set_ylim(lo[1] - pad[1], hi[1] + pad[1])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="box")
    ax.grid(True, lw=0.3)
    note = f"; {skipped} detections without a position in the plane not drawn" if skipped else ""
    ax.set_title(
        title
        or f"{result.scenario.name}: {result.strategy}, {len(result.frames)} frames, "
        f"{len(confirmed)} confirmed tracks{note}",
        fontsize=10,
    )
    ax.legend(loc="best", fontsize=8, framealpha=0.8)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", bbox_inches="tight", metadata={"Software": None})
    plt.close(fig)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(out, buf.getvalue())
    return out
