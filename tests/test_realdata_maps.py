"""benchmarks/realdata/maps.py: the figure draws exactly the arrays of ``map_data``, the
projection of known points, and a tracked map of a few hand-made reports (the real data sets
are optional: their test skips without ../shared/realdata beside the repository)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
REALDATA = ROOT.parent / "shared" / "realdata" / "stonesoup_demos"


@pytest.fixture(scope="module")
def maps():
    here = str(ROOT / "benchmarks" / "realdata")
    sys.path.insert(0, here)
    try:
        import maps
    finally:
        sys.path.remove(here)
    return maps


def drawn(ax):
    """The reports' offsets and the lines' (x, y) as the axes hold them."""
    (points,) = ax.collections
    return np.asarray(points.get_offsets()), [np.asarray(line.get_xydata()) for line in ax.lines]


def check_figure(maps, data, title="t"):
    fig, ax = maps.draw(data, title)
    try:
        offsets, lines = drawn(ax)
        np.testing.assert_array_equal(offsets, data["reports"])
        assert len(lines) == len(data["tracks"])
        for line, path in zip(lines, data["tracks"], strict=True):
            np.testing.assert_array_equal(line, path)
        colours = {ln.get_color() for ln in ax.get_lines()}
        assert len(colours) == min(len(lines), 20)
        assert ax.get_xlabel() == "east [km]" and ax.get_ylabel() == "north [km]"
        assert ax.get_title() == title
        assert ax.get_aspect() == 1.0
    finally:
        import matplotlib.pyplot as plt

        plt.close(fig)


def test_figure_draws_map_data(maps):
    reports = np.array([[0.0, 0.0, 10.0], [1500.0, -200.0, 20.0], [3000.0, 500.0, np.nan]])
    paths = {
        7: np.array([[0.0, 0.0, 0.0, 10.0], [1.0, 1500.0, -200.0, 20.0]]),
        2: np.array([[0.0, 3000.0, 500.0, 0.0], [1.0, 3100.0, 600.0, 0.0]]),
    }
    data = maps.map_data(reports, paths)
    np.testing.assert_array_equal(data["reports"], [[0, 0], [1.5, -0.2], [3.0, 0.5]])
    np.testing.assert_array_equal(data["track_ids"], [2, 7])
    np.testing.assert_array_equal(data["tracks"][0], [[3.0, 0.5], [3.1, 0.6]])
    np.testing.assert_array_equal(data["tracks"][1], [[0.0, 0.0], [1.5, -0.2]])
    assert data["dropped"] == 0
    check_figure(maps, data, "hand-made: gnn-assoll")


def test_map_data_leaves_off_far_reports(maps):
    reports = np.array([[0.0, 0.0], [3.6e6, 0.0], [-5e3, 5e3]])
    data = maps.map_data(reports, {}, max_range=100e3)
    np.testing.assert_array_equal(data["reports"], [[0.0, 0.0], [-5.0, 5.0]])
    assert data["dropped"] == 1 and data["tracks"] == []
    check_figure(maps, data)


def test_projection_of_known_points(maps):
    pymap3d = pytest.importorskip("pymap3d")
    lat = np.array([48.8566, 49.0, 48.0])
    lon = np.array([2.3522, 2.5, 2.0])
    alt = np.array([0.0, 1000.0, np.nan])
    frame, z = maps.project(lat, lon, alt)
    # the median of three points is the first one's latitude and the second's longitude
    np.testing.assert_allclose([frame.lat0, frame.lon0, frame.alt0], [48.8566, 2.3522, 0.0])
    e, n, u = pymap3d.geodetic2enu(49.0, 2.5, 1000.0, frame.lat0, frame.lon0, 0.0)
    np.testing.assert_allclose(z[1], [e, n, u], atol=1e-6)
    np.testing.assert_allclose(z[0], 0.0, atol=1e-6)
    # by hand: 0.1478 deg of longitude at 49 N is about 10.8 km east, 0.1434 deg of latitude
    # about 15.9 km north
    assert abs(z[1, 0] - 10.8e3) < 0.1e3 and abs(z[1, 1] - 15.9e3) < 0.1e3
    # no altitude: the east and north of height 0, up NaN
    e, n, _ = pymap3d.geodetic2enu(48.0, 2.0, 0.0, frame.lat0, frame.lon0, 0.0)
    np.testing.assert_allclose(z[2, :2], [e, n], atol=1e-6)
    assert np.isnan(z[2, 2])


def aircraft(seconds: int = 12):
    """Two hand-made aircraft 20 km apart, one report a second each, flying east at 200 m/s
    and north at 150 m/s (the second without altitude: a 2-D report)."""
    t = np.repeat(np.arange(seconds, dtype=float), 2)
    k = t
    lat = np.where(np.arange(t.size) % 2 == 0, 48.9, 48.7 + 150.0 * k / 111_200.0)
    lon = np.where(np.arange(t.size) % 2 == 0, 2.3 + 200.0 * k / 73_200.0, 2.4)
    alt = np.where(np.arange(t.size) % 2 == 0, 3000.0, np.nan)
    return t, lat, lon, alt


def test_tracked_map_of_hand_made_reports(maps):
    t, lat, lon, alt = aircraft()
    data = maps.tracked_map(t, lat, lon, alt, "3d", "gnn-assoll")
    _, z = maps.project(lat, lon, alt, data["frame"])
    np.testing.assert_array_equal(data["reports"], z[:, :2] / 1e3)
    assert len(data["tracks"]) == 2
    for path in data["tracks"]:
        assert len(path) >= 9  # confirmed from the second report on
    # each track stays near its aircraft's reports (within 300 m)
    for path in data["tracks"]:
        d = np.min(np.hypot(*(path[:, None, :] - data["reports"][None]).transpose(2, 0, 1)), 1)
        assert d.max() < 0.3
    check_figure(maps, data, "hand-made aircraft")


def test_tracked_map_of_hand_made_ships(maps):
    t, lat, lon, _ = aircraft(8)
    data = maps.tracked_map(t * 10.0, lat, lon, None, "ais", "gnn-maha", max_range=100e3)
    assert data["reports"].shape == (16, 2) and data["dropped"] == 0
    check_figure(maps, data, "hand-made ships")


@pytest.mark.skipif(
    not (REALDATA / "OpenSky_Plane_States.csv").is_file(),
    reason="no ../shared/realdata beside the repository",
)
def test_opensky_map(maps):
    data = maps.opensky_map()
    assert data["reports"].shape == (6052, 2)
    assert 84 <= len(data["tracks"]) < 200
    check_figure(maps, data, "OpenSky")
