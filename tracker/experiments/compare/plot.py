"""PNG plots of a comparison: each main metric against time, one line per strategy with its
95 % band over runs, per frame the interval of the summaries (expanded BCa bootstrap over the
runs, inside the metric's range; :mod:`~tracker.experiments.compare.stats`) with
:data:`~tracker.experiments.compare.stats.BAND_RESAMPLES` resamples (matplotlib, optional extra
``[plot]``, Agg backend).

What a line shows is the metric's :data:`PLOTS` view, named in the plot's title: the value per
frame (GOSPA and its parts, OSPA, confirmed tracks), a moving average over
:func:`smoothing_window` frames where the per-frame value jumps between a few levels (the
correct association rate, false, missed and duplicate tracks: a per-frame line is noise), or the
count so far (ID switches, fragmentations). A band needs at least two runs: a study of one run
draws its lines alone."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np

from tracker.errors import InputError
from tracker.experiments.compare.metrics import METRIC_RANGES
from tracker.experiments.compare.stats import interval_bands
from tracker.io import atomic_write_bytes

#: Plotted frame columns: name -> (y label, view): "frame" the value per frame, "smoothed" its
#: moving average (:func:`smoothing_window`), "cumulative" the sum so far over the run.
PLOTS: dict[str, tuple[str, str]] = {
    "gospa": ("GOSPA [m]", "frame"),
    "gospa_localisation": ("GOSPA localisation part [m^p]", "frame"),
    "gospa_missed": ("GOSPA missed part [m^p]", "frame"),
    "gospa_false": ("GOSPA false part [m^p]", "frame"),
    "ospa": ("OSPA [m]", "frame"),
    "correct_association_rate": ("correct association rate", "smoothed"),
    "confirmed_tracks": ("confirmed tracks (dashed: truth objects)", "frame"),
    "false_tracks": ("false confirmed tracks", "smoothed"),
    "missed_targets": ("missed targets", "smoothed"),
    "duplicate_tracks": ("duplicate confirmed tracks", "smoothed"),
    "id_switches": ("ID switches, cumulative", "cumulative"),
    "fragmentations": ("fragmentations, cumulative", "cumulative"),
}


def smoothing_window(frames: int) -> int:
    """The moving average's width: an odd number of frames near a tenth of the run (3 at
    least, the run at most)."""
    w = max(3, frames // 10)
    w += 1 - w % 2
    return max(1, min(w, frames - 1 + frames % 2))


def moving_average(v: np.ndarray, window: int) -> np.ndarray:
    """The centred moving average of every row of ``v (runs, frames)`` over ``window`` frames
    (fewer at the ends: the mean of the frames there are); NaN frames (undefined, e.g. a rate
    without targets) are left out of the mean, and a window of NaN alone stays NaN."""
    ok = np.isfinite(v)
    vals = np.where(ok, v, 0.0)
    kernel = np.ones(window)
    half = window // 2
    total = np.array([np.convolve(r, kernel)[half : half + v.shape[1]] for r in vals])
    count = np.array([np.convolve(r, kernel)[half : half + v.shape[1]] for r in ok.astype(float)])
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / np.where(count > 0, count, 1.0), np.nan)


def have_matplotlib() -> bool:
    """Whether matplotlib (the ``[plot]`` extra) can be imported."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return False
    return True


#: Dash patterns and markers of the strategies' curves, in the order the strategies are given.
LINE_STYLES = ("-", "--", "-.", ":", (0, (5, 1, 1, 1)), (0, (3, 1, 1, 1, 1, 1)))
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")


def _pyplot():
    try:
        import matplotlib
    except ImportError:
        raise InputError(
            "plots need matplotlib: pip install 'tracker[plot]' (or give --no-plots)", "--plots"
        ) from None
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, path: Path) -> None:
    """The figure as a PNG at ``path``, atomically and with the user's umask (tracker.io)."""
    buf = io.BytesIO()
    fig.savefig(buf, dpi=100, format="png", metadata={"Software": None})
    atomic_write_bytes(path, buf.getvalue())


def curves(results: list[dict[str, Any]], strategy: str, column: str, view: str = "frame"):
    """(times (frames,), values (runs, frames)) of one frame column of one strategy, in the
    ``view`` of :data:`PLOTS`."""
    cols = [r["strategies"][strategy]["frames"] for r in results]
    v = np.array([c[column] for c in cols], float)
    if view == "cumulative":
        v = np.cumsum(v, axis=1)
    elif view == "smoothed":
        v = moving_average(v, smoothing_window(v.shape[1]))
    return np.asarray(cols[0]["time"], float), v


def _title(title: str, runs: int, view: str, frames: int) -> str:
    what = {
        "frame": "per frame",
        "smoothed": f"moving average over {smoothing_window(frames)} frames",
        "cumulative": "count so far",
    }[view]
    if runs > 1:
        return f"{title}: {runs} runs, mean and 95 % interval; {what}"
    return f"{title}: 1 run, no interval; {what}"


def write_plots(
    out: Path, results: list[dict[str, Any]], strategies: list[str], title: str, seed: int = 0
) -> list[Path]:
    """One PNG per metric of :data:`PLOTS` in ``out`` (created); returns the paths.

    ``seed`` seeds the bands' bootstrap (the study's seed)."""
    plt = _pyplot()
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for column, (label, view) in PLOTS.items():
        fig, ax = plt.subplots(figsize=(7, 4))
        frames = 0
        for i, s in enumerate(strategies):  # in the order given, which the legend keeps
            t, v = curves(results, s, column, view)
            frames = len(t)
            # the band inside the metric's range (a cumulative count is a count, >= 0)
            mean, lo, hi = interval_bands(v, METRIC_RANGES[column], seed=seed)
            color = f"C{i % 10}"
            # equal curves must stay visible: each strategy its own dash pattern and markers
            # at staggered frames, drawn thinner the later it comes
            style = LINE_STYLES[i % len(LINE_STYLES)]
            every = max(len(t) // 12, 1)
            ax.plot(
                t,
                mean,
                color=color,
                label=s,
                lw=max(2.4 - 0.35 * i, 0.9),
                ls=style,
                marker=MARKERS[i % len(MARKERS)],
                markersize=4,
                markevery=(i * every // max(len(strategies), 1), every),
            )
            if len(results) > 1:  # a band from one run would be that run's own steps
                ax.fill_between(t, lo, hi, color=color, alpha=0.15, lw=0)
        if column == "confirmed_tracks":
            t, v = curves(results, strategies[0], "truth_objects")  # the same for every strategy
            ax.plot(t, v.mean(axis=0), "k--", lw=1, label="truth objects")  # mean over runs
        ax.set_xlabel("time [s]")
        ax.set_ylabel(label)
        ax.set_title(_title(title, len(results), view, frames), fontsize="medium")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
        fig.tight_layout()
        path = out / f"{column}.png"
        _save(fig, path)
        plt.close(fig)
        paths.append(path)
    return paths
