"""PNG plots of a comparison: each main metric against time, one line per strategy with its
95 % band over runs, per frame the interval of the summaries (expanded BCa bootstrap over the
runs, inside the metric's range; :mod:`~tracker.experiments.compare.stats`) with
:data:`~tracker.experiments.compare.stats.BAND_RESAMPLES` resamples (matplotlib, optional extra
``[plot]``, Agg backend)."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np

from tracker.errors import InputError
from tracker.experiments.compare.metrics import METRIC_RANGES
from tracker.experiments.compare.stats import interval_bands
from tracker.io import atomic_write_bytes

#: Plotted frame columns: name -> (y label, cumulative over the run).
PLOTS: dict[str, tuple[str, bool]] = {
    "gospa": ("GOSPA [m]", False),
    "gospa_localisation": ("GOSPA localisation part [m^p]", False),
    "gospa_missed": ("GOSPA missed part [m^p]", False),
    "gospa_false": ("GOSPA false part [m^p]", False),
    "ospa": ("OSPA [m]", False),
    "correct_association_rate": ("correct association rate", False),
    "confirmed_tracks": ("confirmed tracks (dashed: truth objects)", False),
    "false_tracks": ("false confirmed tracks", False),
    "missed_targets": ("missed targets", False),
    "duplicate_tracks": ("duplicate confirmed tracks", False),
    "id_switches": ("ID switches, cumulative", True),
    "fragmentations": ("fragmentations, cumulative", True),
}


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


def curves(results: list[dict[str, Any]], strategy: str, column: str, cumulative: bool):
    """(times (frames,), values (runs, frames)) of one frame column of one strategy."""
    cols = [r["strategies"][strategy]["frames"] for r in results]
    v = np.array([c[column] for c in cols], float)
    if cumulative:
        v = np.cumsum(v, axis=1)
    return np.asarray(cols[0]["time"], float), v


def write_plots(
    out: Path, results: list[dict[str, Any]], strategies: list[str], title: str, seed: int = 0
) -> list[Path]:
    """One PNG per metric of :data:`PLOTS` in ``out`` (created); returns the paths.

    ``seed`` seeds the bands' bootstrap (the study's seed)."""
    plt = _pyplot()
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for column, (label, cumulative) in PLOTS.items():
        fig, ax = plt.subplots(figsize=(7, 4))
        for i, s in enumerate(strategies):  # in the order given, which the legend keeps
            t, v = curves(results, s, column, cumulative)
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
            ax.fill_between(t, lo, hi, color=color, alpha=0.15, lw=0)
        if column == "confirmed_tracks":
            t, v = curves(results, strategies[0], "truth_objects", False)
            ax.plot(t, v[0], "k--", lw=1, label="truth objects")
        ax.set_xlabel("time [s]")
        ax.set_ylabel(label)
        ax.set_title(f"{title}: {len(results)} runs, mean and 95 % interval")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
        fig.tight_layout()
        path = out / f"{column}.png"
        _save(fig, path)
        plt.close(fig)
        paths.append(path)
    return paths
