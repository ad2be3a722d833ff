"""A picture of a run: the tracks over the truth and the detections (``tracker run --plot``).

Needs matplotlib (the ``plot`` extra: ``pip install ".[plot]"``). Axes are in metres with equal
scales; the view is the truth and the confirmed tracks with a margin. Detections are dots
coloured by time (a colour bar says which); the truth of each target is a dashed black line;
each confirmed track is a line of its own colour with its id at its last position, and tentative
tracks are small grey crosses. Detections of a linear model that measures x and y (H1, xyz) are
drawn at those; range-bearing detections at the position their range and bearing give,
range-azimuth-elevation ones at their position (the model's ``position_guess``, h's inverse);
detections of other models (1-D x, sheared H2) have no position in the plane and are left out
(the title says how many).

A scenario in 3-D (a truth or a tracker state with a z) gets a second panel beside the x-y
one: the altitude z over time of the truth (dashed black) and of the tracks (the confirmed
ones in their colours of the x-y panel, the tentative ones as grey crosses). A 2-D scenario has
the x-y panel alone.
"""

from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from tracker.errors import InputError
from tracker.filters.measurement import RangeBearing
from tracker.filters.state import CV_2D, StateLayout
from tracker.io import atomic_write_bytes
from tracker.runner.result import RunResult
from tracker.simulation.frames import MixedScan, SensorScan
from tracker.simulation.recorded import truth_layout, truth_positions
from tracker.types import Track

PLANE = ("x", "y")


def _plane_positions(scan: SensorScan) -> np.ndarray | None:
    """The detections of a scan as (x, y), or None for a model without a position in the plane."""
    m = scan.model
    if isinstance(m, RangeBearing):
        r, b = scan.z[:, 0], scan.z[:, 1]
        return np.stack([m.position[0] + r * np.cos(b), m.position[1] + r * np.sin(b)], axis=1)
    H = getattr(m, "H", None)
    state = getattr(m, "state", None)
    if H is not None:
        return _measured_plane(np.asarray(H), state, scan.z)
    guess = getattr(m, "position_guess", None)
    if callable(guess) and isinstance(state, StateLayout) and state.has("x") and state.has("y"):
        try:  # a nonlinear model with an inverse (range-azimuth-elevation)
            p = np.asarray(guess(scan.z), float).reshape(len(scan.z), -1)
        except (ValueError, TypeError, IndexError):
            return None
        axes = state.axes
        if p.shape[1] != len(axes):
            return None
        return p[:, [axes.index("x"), axes.index("y")]]
    return None


def _measured_plane(H: np.ndarray, state: StateLayout | None, z: np.ndarray) -> np.ndarray | None:
    """The entries of z that measure x and y themselves (rows of H that are the unit vector of
    x and of y; the first two columns for a model on no stated state), or None."""
    if isinstance(state, StateLayout):
        if not (state.has("x") and state.has("y")):
            return None
        cols = (state.index("x"), state.index("y"))
    else:
        cols = (0, 1)
    if H.ndim != 2 or H.shape[1] <= max(cols):
        return None
    picks = []
    for c in cols:
        rows = [r for r in range(H.shape[0]) if H[r, c] == 1.0 and np.count_nonzero(H[r]) == 1]
        if not rows:
            return None
        picks.append(rows[0])
    return z[:, picks]


def _state_of(track: Track) -> StateLayout:
    return getattr(track, "layout", CV_2D)


def _along(track: Track, axes: tuple[str, ...]) -> np.ndarray:
    layout = _state_of(track)
    return track.state[[layout.index(a) for a in axes]]


@dataclass(frozen=True)
class Picture:
    """What :func:`plot_run` draws, in metres: ``detections (k, 2)`` with their ``times (k,)``,
    ``skipped`` detections without a position in the plane, the ``truth`` path (m, 2) and the
    ``confirmed`` path of every id, and the ``tentative`` track positions (t, 2), all in the
    x-y plane.

    ``altitude``: whether the run is in 3-D (the truth's or the tracker's state has a z); then
    ``truth_altitude`` and ``confirmed_altitude`` hold, per id, the (time [s], z [m]) rows
    (m, 2) and ``tentative_altitude`` those of the tentative tracks (t, 2).
    """

    detections: np.ndarray
    times: np.ndarray
    skipped: int
    truth: dict[int, np.ndarray]
    confirmed: dict[int, np.ndarray]
    tentative: np.ndarray
    altitude: bool = False
    truth_altitude: dict[int, np.ndarray] = field(default_factory=dict)
    confirmed_altitude: dict[int, np.ndarray] = field(default_factory=dict)
    tentative_altitude: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))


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
    truth_z: dict[int, list[tuple[float, float]]] = {}
    altitude = result.layout.has("z")
    for f in result.frames:
        layout = truth_layout(f)
        if not (layout.has("x") and layout.has("y")):
            continue
        ids = f.truth_ids.tolist()
        for tid, xy in zip(ids, truth_positions(f, PLANE), strict=True):
            truth.setdefault(tid, []).append(xy)
        if layout.has("z"):
            altitude = True
            for tid, (z,) in zip(ids, truth_positions(f, ("z",)).tolist(), strict=True):
                truth_z.setdefault(tid, []).append((float(f.time), z))
    confirmed: dict[int, list[np.ndarray]] = {}
    tentative: list[np.ndarray] = []
    confirmed_z: dict[int, list[tuple[float, float]]] = {}
    tentative_z: list[tuple[float, float]] = []
    for k, tracks in enumerate(result.tracks):
        time = float(result.frames[k].time) if k < len(result.frames) else float("nan")
        for tr in tracks:
            state = _state_of(tr)
            xy = _along(tr, PLANE) if state.has("x") and state.has("y") else None
            z = [(time, float(tr.state[state.index("z")]))] if state.has("z") else []
            if tr.confirmed:
                if xy is not None:
                    confirmed.setdefault(tr.id, []).append(xy)
                confirmed_z.setdefault(tr.id, []).extend(z)
            else:
                if xy is not None:
                    tentative.append(xy)
                tentative_z.extend(z)
    return Picture(
        detections=np.concatenate(pts) if pts else np.zeros((0, 2)),
        times=np.concatenate(times) if times else np.zeros(0),
        skipped=skipped,
        truth={k: np.array(v) for k, v in sorted(truth.items())},
        confirmed={k: np.array(v) for k, v in sorted(confirmed.items())},
        tentative=np.array(tentative).reshape(-1, 2),
        altitude=altitude,
        truth_altitude={k: np.array(v) for k, v in sorted(truth_z.items())},
        confirmed_altitude={k: np.array(v) for k, v in sorted(confirmed_z.items()) if v},
        tentative_altitude=np.array(tentative_z, float).reshape(-1, 2),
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
    pic = picture_data(result)
    if pic.altitude:
        fig, (ax, az) = plt.subplots(
            1, 2, figsize=(17, 8), dpi=110, gridspec_kw={"width_ratios": [1.15, 1.0]}
        )
    else:
        fig, ax = plt.subplots(figsize=(9, 8), dpi=110)
    if len(pic.detections):  # detections, coloured by time
        xy, t = pic.detections, pic.times
        dots = ax.scatter(xy[:, 0], xy[:, 1], c=t, s=9, cmap="viridis", alpha=0.8, linewidths=0)
        fig.colorbar(dots, ax=ax, shrink=0.8, label="detection time [s]")
    _draw_truth_and_tentative(ax, pic.truth, pic.tentative)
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
    if pic.altitude:
        _draw_altitude(az, pic, colours)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", bbox_inches="tight", metadata={"Software": None})
    plt.close(fig)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(out, buf.getvalue())
    return out


def _draw_truth_and_tentative(ax: Any, truth: dict, tentative: np.ndarray) -> None:
    """The truth's lines (dashed, black) and the tentative tracks' points (grey crosses) of a
    panel, each as two columns (x, y; or time, altitude)."""
    for k, a in enumerate(truth.values()):
        label = "truth" if k == 0 else None
        ax.plot(a[:, 0], a[:, 1], color="black", lw=0.9, ls="--", label=label, zorder=4)
    if len(tentative):
        a = tentative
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


def _draw_altitude(ax: Any, pic: Picture, colours: Any) -> None:
    """The altitude panel of a 3-D run: z over time of the truth and the tracks, each confirmed
    track in its colour of the x-y panel."""
    _draw_truth_and_tentative(ax, pic.truth_altitude, pic.tentative_altitude)
    order = {tid: k for k, tid in enumerate(sorted(pic.confirmed))}
    for tid, a in sorted(pic.confirmed_altitude.items()):
        k = order.setdefault(tid, len(order))
        ax.plot(
            a[:, 0],
            a[:, 1],
            color=colours(k % 10),
            lw=2.0,
            label=f"track {tid}" if k < 12 else None,
        )
    # the view: the altitudes of the truth and the confirmed tracks with a margin (tentative
    # tracks of clutter far away are cut off)
    focus = [a[:, 1] for a in (*pic.truth_altitude.values(), *pic.confirmed_altitude.values())]
    if focus:
        z = np.concatenate(focus)
        lo, hi = float(z.min()), float(z.max())
        pad = max(0.25 * (hi - lo), 100.0)
        ax.set_ylim(lo - pad, hi + pad)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("altitude z [m]")
    ax.grid(True, lw=0.3)
    ax.set_title("altitude over time", fontsize=10)
    if pic.truth_altitude or pic.confirmed_altitude or len(pic.tentative_altitude):
        ax.legend(loc="best", fontsize=8, framealpha=0.8)
