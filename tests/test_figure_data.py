"""Every figure the package draws, checked by its data: the x and y of each plotted line,
scatter and band against numbers this module computes itself (from the files a study wrote,
from the run's own frames and tracks, or from closed forms with numpy and scipy), not against
the drawing code's own helpers.

* ``tracker compare`` plots (:func:`tracker.experiments.compare.plot.write_plots`): per plot
  and strategy the mean over runs of the per-frame values of ``metrics.csv`` in the plot's view
  (per frame, centred moving average, cumulative sum), the bands, titles and legends;
* ``tracker run --plot`` (:func:`tracker.runner.picture.plot_run`): the confirmed tracks, the
  truth, the detections and the tentative tracks, and the altitude panel of a 3-D run;
* the paper's figures (:mod:`tracker.experiments.paper.plots`): the distances against
  Gaussian log-densities of scipy.stats, the error ellipses against their covariances, the
  assignment drawn against scipy's linear_sum_assignment.

The figures are kept as they are saved (the modules' ``_save`` or ``Figure.savefig`` wrapped).
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from matplotlib.collections import PathCollection, PolyCollection  # noqa: E402
from matplotlib.colors import to_rgba  # noqa: E402
from scipy.linalg import solve_discrete_are  # noqa: E402
from scipy.optimize import linear_sum_assignment  # noqa: E402
from scipy.spatial.distance import mahalanobis  # noqa: E402
from scipy.stats import multivariate_normal, norm  # noqa: E402

from tracker.cli import main  # noqa: E402
from tracker.experiments.compare.plot import PLOTS  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CROSSING = ROOT / "scenarios" / "crossing.yaml"
AIR_3D = ROOT / "scenarios" / "air_3d.yaml"
STRATEGIES = ["gnn-maha", "gnn-assoll"]  # not in sorted order: the legend keeps this one
RUNS = 3
#: Tolerance of a plotted value against the value computed here (other summation orders).
RTOL, ATOL = 1e-12, 1e-12


# -- tracker compare ---------------------------------------------------------------------------
@dataclass
class Study:
    out: Path
    figures: dict[str, Any]  # file name -> the Figure as it was saved
    call: tuple[tuple, dict]  # the arguments study.compare gave write_plots
    table: list[dict[str, str]]  # metrics.csv


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> Study:
    """A study of crossing.yaml, two strategies, three runs, through the CLI; the figures are
    kept as write_plots saves them and the arguments compare gives it."""
    import tracker.experiments.compare.plot as plot
    import tracker.experiments.compare.study as study_module

    out = tmp_path_factory.mktemp("study")
    figures: dict[str, Any] = {}
    calls: list[tuple[tuple, dict]] = []
    real_save, real_write = plot._save, study_module.write_plots

    def keep(fig, path):
        figures[Path(path).name] = fig
        real_save(fig, path)

    def spy(*args, **kwargs):
        calls.append((args, kwargs))
        return real_write(*args, **kwargs)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(plot, "_save", keep)
        mp.setattr(study_module, "write_plots", spy)
        args = ["--strategies", ",".join(STRATEGIES), "--runs", str(RUNS), "--quiet"]
        assert main(["compare", str(CROSSING), *args, "--out", str(out)]) == 0
    with (out / "metrics.csv").open() as f:
        table = list(csv.DictReader(f))
    assert len(calls) == 1
    return Study(out, figures, calls[0], table)


def per_run(table: list[dict[str, str]], strategy: str, column: str) -> list[list[float]]:
    """The values of ``column`` of ``strategy``, one list per run (run order), in frame order."""
    runs: dict[int, list[tuple[int, float]]] = {}
    for r in table:
        if r["strategy"] == strategy:
            runs.setdefault(int(r["run"]), []).append((int(r["frame"]), float(r[column])))
    return [[v for _, v in sorted(runs[k])] for k in sorted(runs)]


def window_width(frames: int) -> int:
    """The smoothing width as documented: odd, near a tenth of the run (rounded up to odd),
    at least 3 (the cap at the run's length does not bite for the 60 frames used here)."""
    w = max(3, frames // 10)
    return w if w % 2 else w + 1


def centred_average(row: list[float], w: int) -> list[float]:
    """Per frame the mean of the defined values within w // 2 frames either side (fewer at the
    ends), NaN where none is defined; a plain loop."""
    out = []
    for k in range(len(row)):
        vals = [
            row[j]
            for j in range(max(0, k - w // 2), min(len(row), k + w // 2 + 1))
            if math.isfinite(row[j])
        ]
        out.append(sum(vals) / len(vals) if vals else math.nan)
    return out


def running_sum(row: list[float]) -> list[float]:
    out, total = [], 0.0
    for v in row:
        total += v
        out.append(total)
    return out


def mean_over_runs(rows: list[list[float]]) -> list[float]:
    """Per frame the mean over the runs where the value is defined (NaN where none is)."""
    out = []
    for k in range(len(rows[0])):
        vals = [r[k] for r in rows if math.isfinite(r[k])]
        out.append(sum(vals) / len(vals) if vals else math.nan)
    return out


def in_view(rows: list[list[float]], view: str) -> list[list[float]]:
    """Each run's values in the plot's view."""
    if view == "cumulative":
        return [running_sum(r) for r in rows]
    if view == "smoothed":
        return [centred_average(r, window_width(len(r))) for r in rows]
    assert view == "frame"
    return rows


def view_words(view: str, frames: int) -> str:
    return {
        "frame": "per frame",
        "smoothed": f"moving average over {window_width(frames)} frames",
        "cumulative": "count so far",
    }[view]


def frame_times(table: list[dict[str, str]], strategy: str) -> list[float]:
    times = per_run(table, strategy, "time")
    assert all(t == times[0] for t in times)  # every run has the same timeline
    return times[0]


def the_line(ax, label: str):
    found = [ln for ln in ax.get_lines() if ln.get_label() == label]
    assert len(found) == 1, (label, [ln.get_label() for ln in ax.get_lines()])
    return found[0]


def assert_band_inside_runs(band, t: list[float], rows: list[list[float]], colour) -> None:
    """The band spans exactly the frames with at least two defined run values (an interval
    of one value is undefined); its vertices there lie between the smallest and the largest
    run value of the frame (every bootstrap mean does); it has the line's colour."""
    index = {x: k for k, x in enumerate(t)}
    verts = np.concatenate([p.vertices for p in band.get_paths()])
    defined = [[r[k] for r in rows if math.isfinite(r[k])] for k in range(len(t))]
    assert {float(x) for x in verts[:, 0]} == {t[k] for k, v in enumerate(defined) if len(v) > 1}
    for x, y in verts:
        vals = defined[index[float(x)]]
        assert min(vals) - 1e-9 <= y <= max(vals) + 1e-9, (x, y, vals)
    assert to_rgba(band.get_facecolor()[0])[:3] == pytest.approx(to_rgba(colour)[:3])


@pytest.mark.slow
def test_compare_calls_write_plots_with_the_strategies_in_the_order_given(study):
    """compare hands write_plots the merged runs, the strategies in the order given (not
    metrics.csv's sorted order), the scenario's name and the study's seed, and one PNG of each
    PLOTS metric is saved."""
    (out, results, strategies, title), kwargs = study.call[0], study.call[1]
    assert Path(out) == study.out / "plots"
    assert list(strategies) == STRATEGIES
    assert title == "crossing"
    assert kwargs["seed"] == 7  # crossing.yaml's seed, no --seed given
    assert [r["run"] for r in results] == list(range(RUNS))
    assert set(study.figures) == {f"{c}.png" for c in PLOTS}
    assert {p.name for p in (study.out / "plots").glob("*.png")} == set(study.figures)


@pytest.mark.slow
def test_compare_lines_are_the_run_means_of_metrics_csv_in_each_plots_view(study):
    """For every plot and strategy, the line's x is the frame times and its y, frame by frame,
    the mean over the runs (defined runs only) of metrics.csv's values in the plot's view:
    per frame, a centred moving average (a loop over the window, NaN frames left out) or the
    cumulative sum."""
    assert any(
        math.isnan(float(r["correct_association_rate"])) for r in study.table
    )  # the NaN handling is exercised
    for column, (_, view) in PLOTS.items():
        ax = study.figures[f"{column}.png"].axes[0]
        for s in STRATEGIES:
            t = frame_times(study.table, s)
            want = mean_over_runs(in_view(per_run(study.table, s, column), view))
            line = the_line(ax, s)
            np.testing.assert_array_equal(line.get_xdata(), t, err_msg=f"{column} {s}")
            np.testing.assert_allclose(
                line.get_ydata(),
                want,
                rtol=RTOL,
                atol=ATOL,
                equal_nan=True,
                err_msg=f"{column} {s}",
            )


@pytest.mark.slow
def test_compare_bands_titles_and_legends(study):
    """With three runs every strategy has one band (a PolyCollection) in its line's colour,
    inside the runs' range at every frame; the title names the runs and the view (the smoothing
    width of a 60-frame run); the legend names the strategies in the order given (and the
    truth objects on the confirmed-tracks plot)."""
    frames = len(frame_times(study.table, STRATEGIES[0]))
    assert frames == 60
    for column, (_, view) in PLOTS.items():
        ax = study.figures[f"{column}.png"].axes[0]
        bands = [c for c in ax.collections if isinstance(c, PolyCollection)]
        assert len(bands) == len(STRATEGIES), column
        for s, band in zip(STRATEGIES, bands, strict=True):
            rows = in_view(per_run(study.table, s, column), view)
            line = the_line(ax, s)
            assert_band_inside_runs(band, frame_times(study.table, s), rows, line.get_color())
        title = ax.get_title()
        assert title.startswith(f"crossing: {RUNS} runs, mean and 95 % interval"), title
        assert title.endswith(view_words(view, frames)), title
        legend = [t.get_text() for t in ax.get_legend().get_texts()]
        extra = ["truth objects"] if column == "confirmed_tracks" else []
        assert legend == STRATEGIES + extra, column


@pytest.mark.slow
def test_compare_truth_objects_line_is_the_truth_count(study):
    """The dashed "truth objects" line of the confirmed-tracks plot is the number of truth
    objects of every frame (the same in every run and for every strategy of crossing.yaml)."""
    counts = [per_run(study.table, s, "truth_objects") for s in STRATEGIES]
    first = counts[0][0]
    assert all(run == first for c in counts for run in c)
    assert set(first) == {4.0}  # crossing.yaml: four targets all along
    ax = study.figures["confirmed_tracks.png"].axes[0]
    line = the_line(ax, "truth objects")
    np.testing.assert_array_equal(line.get_xdata(), frame_times(study.table, STRATEGIES[0]))
    np.testing.assert_array_equal(line.get_ydata(), first)
    assert line.get_linestyle() == "--"


@pytest.mark.slow
def test_compare_one_run_draws_its_values_without_a_band(study, tmp_path, monkeypatch):
    """write_plots of the first run alone: every line is that run's values (in the view) of
    metrics.csv, no band is drawn and the title says there is no interval."""
    import tracker.experiments.compare.plot as plot

    figures: dict[str, Any] = {}
    real_save = plot._save

    def keep(fig, path):
        figures[Path(path).name] = fig
        real_save(fig, path)

    monkeypatch.setattr(plot, "_save", keep)
    (_, results, _, _), kwargs = study.call[0], study.call[1]
    one = [r for r in results if r["run"] == 0]
    plot.write_plots(tmp_path, one, ["gnn-assoll"], "crossing", seed=kwargs["seed"])
    assert set(figures) == {f"{c}.png" for c in PLOTS}
    for column, (_, view) in PLOTS.items():
        ax = figures[f"{column}.png"].axes[0]
        assert not [c for c in ax.collections if isinstance(c, PolyCollection)], column
        assert ax.get_title() == f"crossing: 1 run, no interval; {view_words(view, 60)}"
        want = in_view(per_run(study.table, "gnn-assoll", column)[:1], view)[0]
        line = the_line(ax, "gnn-assoll")
        np.testing.assert_allclose(
            line.get_ydata(), want, rtol=RTOL, atol=ATOL, equal_nan=True, err_msg=column
        )


# -- tracker run --plot ------------------------------------------------------------------------
@pytest.fixture
def saved_figures(monkeypatch) -> list[Any]:
    """The figures saved with Figure.savefig while the test runs, in order."""
    from matplotlib.figure import Figure

    kept: list[Any] = []
    real = Figure.savefig

    def keep(self, *args, **kwargs):
        kept.append(self)
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", keep)
    return kept


def _at(state: np.ndarray, names: tuple[str, ...], axes: tuple[str, ...]) -> list[float]:
    return [float(state[names.index(a)]) for a in axes]


def expected_picture(result) -> dict[str, Any]:
    """What the picture must show, from the result's own frames and tracks: per truth id its
    (x, y) and (time, z) in frame order, per confirmed track id its (x, y) and (time, z) at the
    frames where it is confirmed, the tentative tracks' (x, y) and (time, z), and every
    detection's (x, y) and frame time."""
    from tracker.filters.measurement.polar import RangeAzimuthElevation

    truth: dict[int, list] = {}
    truth_z: dict[int, list] = {}
    for f in result.frames:
        names = f.truth_state.names
        for tid, row in zip(f.truth_ids.tolist(), np.asarray(f.truth_states), strict=True):
            truth.setdefault(tid, []).append(_at(row, names, ("x", "y")))
            if "z" in names:
                truth_z.setdefault(tid, []).append([float(f.time), *_at(row, names, ("z",))])
    confirmed: dict[int, list] = {}
    confirmed_z: dict[int, list] = {}
    tentative, tentative_z = [], []
    for f, tracks in zip(result.frames, result.tracks, strict=True):
        for tr in tracks:
            names = tr.layout.names
            xy = _at(tr.state, names, ("x", "y"))
            tz = [float(f.time), *_at(tr.state, names, ("z",))] if "z" in names else None
            if tr.confirmed:
                confirmed.setdefault(tr.id, []).append(xy)
                if tz:
                    confirmed_z.setdefault(tr.id, []).append(tz)
            else:
                tentative.append(xy)
                if tz:
                    tentative_z.append(tz)
    dets, times = [], []
    for f in result.frames:
        for scan in f.scans:
            m, z = scan.model, np.asarray(scan.z)
            if isinstance(m, RangeAzimuthElevation):  # r, azimuth, elevation from the sensor
                r, az, el = z[:, 0], z[:, 1], z[:, 2]
                xy = np.stack(
                    [
                        m.position[0] + r * np.cos(el) * np.cos(az),
                        m.position[1] + r * np.cos(el) * np.sin(az),
                    ],
                    axis=1,
                )
            else:
                assert m.name == "H1"  # measures x and y themselves
                xy = z[:, :2]
            dets.extend(xy.tolist())
            times.extend([float(f.time)] * len(z))
    return {
        "truth": {k: np.array(v) for k, v in sorted(truth.items())},
        "truth_z": {k: np.array(v) for k, v in sorted(truth_z.items())},
        "confirmed": {k: np.array(v) for k, v in sorted(confirmed.items())},
        "confirmed_z": {k: np.array(v) for k, v in sorted(confirmed_z.items())},
        "tentative": np.array(tentative).reshape(-1, 2),
        "tentative_z": np.array(tentative_z).reshape(-1, 2),
        "detections": np.array(dets).reshape(-1, 2),
        "times": np.array(times),
    }


def assert_panel(ax, truth: dict, tracks: dict, tentative: np.ndarray) -> dict[int, Any]:
    """The panel's lines: first the truth (dashed black) of every truth id, then one solid line
    per confirmed track id in id order (labelled "track ID" for the first 12); the grey crosses
    the tentative tracks. Returns the line colour of every track id."""
    lines = ax.get_lines()
    assert len(lines) == len(truth) + len(tracks)
    for line, (tid, path) in zip(lines[: len(truth)], truth.items(), strict=True):
        assert line.get_linestyle() == "--" and to_rgba(line.get_color()) == to_rgba("black")
        np.testing.assert_array_equal(line.get_xydata(), path, err_msg=f"truth {tid}")
    colours = {}
    for k, (line, (tid, path)) in enumerate(zip(lines[len(truth) :], tracks.items(), strict=True)):
        assert line.get_linestyle() == "-"
        if k < 12:
            assert line.get_label() == f"track {tid}"
        np.testing.assert_array_equal(line.get_xydata(), path, err_msg=f"track {tid}")
        colours[tid] = to_rgba(line.get_color())
    crosses = [c for c in ax.collections if isinstance(c, PathCollection) and c.get_array() is None]
    if len(tentative):
        assert len(crosses) == 1
        np.testing.assert_array_equal(crosses[0].get_offsets(), tentative)
    else:
        assert not crosses
    return colours


def assert_detections(ax, want: dict[str, Any]) -> None:
    """The time-coloured scatter is every detection at its position, coloured by its time."""
    dots = [
        c for c in ax.collections if isinstance(c, PathCollection) and c.get_array() is not None
    ]
    assert len(dots) == 1
    np.testing.assert_allclose(dots[0].get_offsets(), want["detections"], rtol=1e-12, atol=1e-6)
    np.testing.assert_array_equal(dots[0].get_array(), want["times"])


def test_run_picture_draws_the_runs_tracks_truth_and_detections(tmp_path, saved_figures):
    """plot_run of crossing.yaml: each confirmed track's line is its (x, y) at every frame it
    is confirmed, in frame order; the truth lines the truth positions; the scatter the H1
    detections' (x, y) coloured by frame time; the grey crosses the tentative tracks; the
    title counts the confirmed tracks, the view holds every truth and track point, and a 2-D
    run has no altitude panel."""
    from tracker.runner import run_scenario
    from tracker.runner.picture import plot_run
    from tracker.simulation.scenario import load_scenario

    result = run_scenario(load_scenario(CROSSING))
    plot_run(result, tmp_path / "run.png")
    assert len(saved_figures) == 1
    fig = saved_figures[0]
    want = expected_picture(result)
    assert len(want["truth"]) == 4 and want["confirmed"] and len(want["detections"]) > 100
    panels = [a for a in fig.axes if a.get_xlabel() == "x [m]"]
    assert len(panels) == 1
    assert not [a for a in fig.axes if a.get_xlabel() == "time [s]"]
    ax = panels[0]
    assert_panel(ax, want["truth"], want["confirmed"], want["tentative"])
    assert_detections(ax, want)
    assert f"{len(want['confirmed'])} confirmed tracks" in ax.get_title()
    pts = np.concatenate([*want["truth"].values(), *want["confirmed"].values()])
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    assert x0 < pts[:, 0].min() and pts[:, 0].max() < x1
    assert y0 < pts[:, 1].min() and pts[:, 1].max() < y1


def test_3d_run_picture_has_the_altitude_panel_of_the_run(tmp_path, saved_figures):
    """plot_run of air_3d.yaml: the x-y panel as in 2-D (the range-azimuth-elevation
    detections at sensor + r (cos el cos az, cos el sin az)); the altitude panel's lines are
    the truth's (time, z) and each confirmed track's (time, z) at the frames it is confirmed,
    in the same colour as its x-y line; its crosses the tentative tracks' (time, z)."""
    from tracker.runner import run_scenario
    from tracker.runner.picture import plot_run
    from tracker.simulation.scenario import load_scenario

    result = run_scenario(load_scenario(AIR_3D))
    plot_run(result, tmp_path / "air.png")
    assert len(saved_figures) == 1
    fig = saved_figures[0]
    want = expected_picture(result)
    assert len(want["truth_z"]) == 8 and want["confirmed_z"]
    (ax,) = [a for a in fig.axes if a.get_xlabel() == "x [m]"]
    (az,) = [a for a in fig.axes if a.get_xlabel() == "time [s]"]
    xy_colours = assert_panel(ax, want["truth"], want["confirmed"], want["tentative"])
    assert_detections(ax, want)
    z_colours = assert_panel(az, want["truth_z"], want["confirmed_z"], want["tentative_z"])
    assert z_colours == {k: xy_colours[k] for k in z_colours}
    assert az.get_ylabel() == "altitude z [m]"
    z = np.concatenate(
        [a[:, 1] for a in (*want["truth_z"].values(), *want["confirmed_z"].values())]
    )
    lo, hi = az.get_ylim()
    assert lo < z.min() and z.max() < hi


# -- the paper's figures -----------------------------------------------------------------------
@pytest.fixture
def paper_figures(monkeypatch) -> list[Any]:
    """The figures the paper's plots save while the test runs, in order."""
    import tracker.experiments.paper.plots as plots

    kept: list[Any] = []
    real = plots._save

    def keep(fig, canvas_cls, path):
        kept.append(fig)
        return real(fig, canvas_cls, path)

    monkeypatch.setattr(plots, "_save", keep)
    return kept


def assert_ellipse(patch, mean: np.ndarray, cov: np.ndarray, sigma: float = 1.0) -> None:
    """The ellipse is centred at ``mean`` and its outline is at Mahalanobis distance ``sigma``
    under ``cov`` all round (its unit circle carried by the patch's transform)."""
    np.testing.assert_allclose(patch.get_center(), mean, rtol=1e-12, atol=1e-12)
    a = np.linspace(0.0, 2 * np.pi, 37)
    outline = patch.get_patch_transform().transform(np.stack([np.cos(a), np.sin(a)], axis=1))
    inv = np.linalg.inv(cov)
    d = np.array([mahalanobis(p, mean, inv) for p in outline])
    np.testing.assert_allclose(d, sigma, rtol=1e-9)


def minus_two_log_density(z: np.ndarray, mean: np.ndarray, cov: np.ndarray) -> float:
    """d2_Asso-LL with P_D = 1: -2 ln N(z; mean, cov) (includes n ln 2 pi and ln |cov|)."""
    return float(-2.0 * multivariate_normal(mean, cov).logpdf(z))


def rotation(deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, -s], [s, c]])


def check_stealing(fig) -> None:
    """fig_Stealing_Measurements: the track at 0 with P = I, measurement 1 at (1.6, 0.6) with
    R1 = 0.3 I, measurement 2 at (5, 3) with R2 = Rot(30 deg) diag(40, 12) Rot^T (the figure's
    stated inputs); their 1-sigma ellipses, markers and dashed pair lines; the annotated
    distances equal dz^T S^-1 dz and -2 ln N(z; track, S), S = P + R, to their two decimals;
    and the title's claim holds (2 nearer in d2_Maha, 1 in d2_Asso-LL)."""
    ax = fig.axes[0]
    track, P = np.zeros(2), np.eye(2)
    meas = [
        (np.array([1.6, 0.6]), 0.3 * np.eye(2)),
        (np.array([5.0, 3.0]), rotation(30.0) @ np.diag([40.0, 12.0]) @ rotation(30.0).T),
    ]
    patches = ax.patches
    assert len(patches) == 3
    assert_ellipse(patches[0], track, P)
    for patch, (z, R) in zip(patches[1:], meas, strict=True):
        assert_ellipse(patch, z, R)
    lines = ax.get_lines()
    assert len(lines) == 5
    np.testing.assert_array_equal(lines[0].get_xydata(), [track])
    assert lines[0].get_marker() == "o"
    for k, (z, _) in enumerate(meas):
        point, pair = lines[1 + 2 * k], lines[2 + 2 * k]
        assert point.get_marker() == "s"
        np.testing.assert_array_equal(point.get_xydata(), [z])
        assert pair.get_linestyle() == "--"
        np.testing.assert_array_equal(pair.get_xydata(), [track, z])
    maha = [mahalanobis(z, track, np.linalg.inv(P + R)) ** 2 for z, R in meas]
    asso = [minus_two_log_density(z, track, P + R) for z, R in meas]
    notes = ax.texts
    assert len(notes) == 2
    for note, (z, _), m, a in zip(notes, meas, maha, asso, strict=True):
        got = [float(v) for v in re.findall(r"= (-?\d+\.\d+)", note.get_text())]
        assert got == pytest.approx([m, a], abs=0.005 + 1e-9), note.get_text()
        np.testing.assert_allclose(note.xy, 0.5 * (track + z), rtol=1e-12)
    assert maha[1] < maha[0] and asso[0] < asso[1]  # the stealing the title describes
    # the view shows every point drawn
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    for p in (track, *(z for z, _ in meas)):
        assert x0 < p[0] < x1 and y0 < p[1] < y1


def check_association_sample(fig, n: int = 30, seed: int = 7) -> dict[str, np.ndarray]:
    """fig_Association_simulation of the default settings: from the scenario's random numbers
    (draw_scenarios of the documented stream, seed 7), with P^- the steady state solved here by
    scipy's solve_discrete_are (F, G of the CV model, dt), the predicted track positions
    H (truth + chol(P^-) e) and measurements H truth + chol(R) e are the dots and crosses; each
    ellipse the 1-sigma outline of H P^- H^T or R; each grey line the true pair; the red dotted
    lines exactly the wrong pairs of the optimal assignment under -2 ln N(z_j; Hx_i, HP^-H^T +
    R_j) (scipy.stats, scipy.optimize); the title's counts of correct pairs those of both
    distances; the dashed square the truth's region. Returns both assignments (column of each
    track)."""
    from tracker.experiments.paper.draws import draw_scenarios
    from tracker.experiments.paper.settings import PaperSettings

    settings = replace(PaperSettings(), seed=seed)
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(0, 0)))
    draw = draw_scenarios(rng, settings, 1, n)
    dt = settings.dt
    I2 = np.eye(2)
    F = np.block([[I2, dt * I2], [0 * I2, I2]])
    G = np.vstack([0.5 * dt * dt * I2, dt * I2])
    H = np.hstack([I2, 0 * I2])
    truth, R = draw.truth[0], draw.R[0]
    zp, A, z = np.zeros((n, 2)), np.zeros((n, 2, 2)), np.zeros((n, 2))
    for i in range(n):
        Pi = solve_discrete_are(F.T, H.T, G @ draw.V[0, i] @ G.T, R[i])
        zp[i] = H @ (truth[i] + np.linalg.cholesky(Pi) @ draw.e_state[0, i])
        A[i] = H @ Pi @ H.T
        z[i] = H @ truth[i] + np.linalg.cholesky(R[i]) @ draw.e_meas[0, i]
    maha = np.array(
        [
            [mahalanobis(z[j], zp[i], np.linalg.inv(A[i] + R[j])) ** 2 for j in range(n)]
            for i in range(n)
        ]
    )
    asso = np.array(
        [[minus_two_log_density(z[j], zp[i], A[i] + R[j]) for j in range(n)] for i in range(n)]
    )
    cols = {name: linear_sum_assignment(m)[1] for name, m in (("Maha", maha), ("Asso", asso))}
    correct = {k: int(np.sum(c == np.arange(n))) for k, c in cols.items()}

    ax = fig.axes[0]
    lines = ax.get_lines()
    (dots,) = [ln for ln in lines if ln.get_marker() == "."]
    (crosses,) = [ln for ln in lines if ln.get_marker() == "x"]
    np.testing.assert_allclose(dots.get_xydata(), zp, rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(crosses.get_xydata(), z, rtol=1e-12, atol=1e-12)
    pairs = [ln for ln in lines if ln.get_linestyle() == "-" and len(ln.get_xdata()) == 2]
    assert len(pairs) == n
    for i, ln in enumerate(pairs):
        np.testing.assert_allclose(ln.get_xydata(), [zp[i], z[i]], rtol=1e-8, atol=1e-8)
    wrong = [ln for ln in lines if ln.get_linestyle() == ":" and len(ln.get_xdata()) == 2]
    want = [(i, int(j)) for i, j in enumerate(cols["Asso"]) if j != i]
    assert len(wrong) == len(want)
    for ln, (i, j) in zip(wrong, want, strict=True):
        np.testing.assert_allclose(ln.get_xydata(), [zp[i], z[j]], rtol=1e-8, atol=1e-8)
    ellipses = [p for p in ax.patches if type(p).__name__ == "Ellipse"]
    assert len(ellipses) == 2 * n
    for i in range(n):
        assert_ellipse(ellipses[2 * i], zp[i], A[i])
        assert_ellipse(ellipses[2 * i + 1], z[i], R[i])
    title = ax.get_title()
    assert f"$d^2_{{Maha}}$ {correct['Maha']}/{n}" in title, title
    assert f"$d^2_{{Asso-LL}}$ {correct['Asso']}/{n}" in title, title
    (square,) = [p for p in ax.patches if type(p).__name__ == "Rectangle"]
    w = settings.pos_half_width
    np.testing.assert_allclose(square.get_bbox().get_points(), [[-w, -w], [w, w]])
    assert np.all(np.abs(truth[:, :2]) <= w)
    return cols


def check_maha_and_innovation(fig, dz: float) -> None:
    """fig_Maha_and_innovation at ``dz``: over the plotted variances (a grid in (0, 4]) the
    lines are dz^2 / s, -2 ln N(dz; 0, s) (scipy.stats.norm) and that minus ln 2 pi; the
    marked minimum is at s = dz^2 with the value -2 ln N(dz; 0, dz^2), and the plotted curve's
    lowest point is the grid point nearest it."""
    ax = fig.axes[0]
    curves = [ln for ln in ax.get_lines() if len(ln.get_xdata()) > 2]
    assert len(curves) == 3
    s = np.asarray(curves[0].get_xdata(), float)
    assert len(s) >= 100 and np.all(np.diff(s) > 0) and 0 < s[0] and s[-1] == 4.0
    for c in curves[1:]:
        np.testing.assert_array_equal(c.get_xdata(), s)
    asso = -2.0 * norm.logpdf(dz, loc=0.0, scale=np.sqrt(s))
    np.testing.assert_allclose(curves[0].get_ydata(), dz * dz / s, rtol=1e-12)
    np.testing.assert_allclose(curves[1].get_ydata(), asso, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(
        curves[2].get_ydata(), asso - math.log(2 * math.pi), rtol=1e-12, atol=1e-12
    )
    (vline,) = [ln for ln in ax.get_lines() if len(ln.get_xdata()) == 2]
    np.testing.assert_allclose(vline.get_xdata(), [dz * dz] * 2, rtol=1e-12)
    (note,) = ax.texts
    best = -2.0 * norm.logpdf(dz, loc=0.0, scale=dz)
    np.testing.assert_allclose(note.xy, [dz * dz, best], rtol=1e-12)
    k = int(np.argmin(curves[1].get_ydata()))
    assert k == int(np.argmin(np.abs(s - dz * dz)))
    assert f"dz = {dz} m" in ax.get_title()


def test_stealing_figure(tmp_path, paper_figures):
    """plot_stealing draws its inputs and the distances of scipy's closed forms (check_stealing)."""
    from tracker.experiments.paper.plots import plot_stealing

    plot_stealing(str(tmp_path / "s.png"))
    (fig,) = paper_figures
    check_stealing(fig)


@pytest.mark.parametrize("seed", [7, 1])
def test_association_sample_figure(tmp_path, paper_figures, seed):
    """plot_association_sample draws the sample scenario and the Asso-LL assignment computed
    here (check_association_sample): seed 7 (the paper's figure) and seed 1, whose Maha and
    Asso-LL assignments differ (in seed 7 they coincide, so only seed 1 tells which distance
    the red lines follow)."""
    from tracker.experiments.paper.plots import plot_association_sample

    plot_association_sample(str(tmp_path / "a.png"), seed=seed)
    (fig,) = paper_figures
    cols = check_association_sample(fig, seed=seed)
    if seed == 1:
        assert not np.array_equal(cols["Maha"], cols["Asso"])


@pytest.mark.parametrize("dz", [0.7, 1.3])
def test_maha_and_innovation_figure(tmp_path, paper_figures, dz):
    """plot_maha_and_innovation draws the 1-D distances of scipy's normal density at the dz
    given (check_maha_and_innovation)."""
    from tracker.experiments.paper.plots import plot_maha_and_innovation

    plot_maha_and_innovation(str(tmp_path / "m.png"), dz=dz)
    (fig,) = paper_figures
    check_maha_and_innovation(fig, dz)


def test_draw_all_writes_the_three_figures_with_their_data(tmp_path, paper_figures):
    """draw_all writes the three PNGs under their names, and their figures hold the same data
    as checked above (default settings, dz = 0.7 m)."""
    from tracker.experiments.paper.plots import draw_all

    paths = draw_all(str(tmp_path / "figs"))
    assert [Path(p).name for p in paths] == [
        "fig_Stealing_Measurements.png",
        "fig_Association_simulation.png",
        "fig_Maha_and_innovation.png",
    ]
    for p in paths:
        assert Path(p).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(paper_figures) == 3
    check_stealing(paper_figures[0])
    check_association_sample(paper_figures[1])
    check_maha_and_innovation(paper_figures[2], 0.7)
