"""tracker.geodetic: WGS84 latitude / longitude / height to a local east-north-up frame and
back, against pymap3d and closed-form points."""

from __future__ import annotations

import numpy as np
import pytest

from tracker.errors import InputError
from tracker.geodetic import (
    WGS84_A,
    WGS84_B,
    LocalFrame,
    centre_of,
    ecef_to_geodetic,
    geodetic_to_ecef,
)

#: The data sets' extents: (origin latitude, longitude, half-width [m]) of the Solent AIS set
#: and the OpenSky set (southern England, 100 km and more) and the traffic set (Paris, 200 km).
EXTENTS = [(50.75, -1.1, 100e3), (52.25, -1.7, 250e3), (48.86, 2.42, 200e3)]


def _cloud(lat0: float, lon0: float, half: float, n: int, seed: int):
    """Uniform positions within ``half`` metres (roughly) of the origin, heights 0-12 km."""
    rng = np.random.default_rng(seed)
    lat = lat0 + rng.uniform(-1, 1, n) * half / 111_000.0
    lon = lon0 + rng.uniform(-1, 1, n) * half / (111_000.0 * np.cos(np.radians(lat0)))
    alt = rng.uniform(0.0, 12_000.0, n)
    return lat, lon, alt


def test_closed_form_points():
    np.testing.assert_allclose(geodetic_to_ecef(0.0, 0.0, 0.0), [WGS84_A, 0, 0], atol=1e-9)
    np.testing.assert_allclose(geodetic_to_ecef(0.0, 90.0, 10.0), [0, WGS84_A + 10, 0], atol=1e-8)
    np.testing.assert_allclose(geodetic_to_ecef(90.0, 0.0, 0.0), [0, 0, WGS84_B], atol=1e-8)
    lat, lon, alt = ecef_to_geodetic([[WGS84_A + 5.0, 0, 0], [0, 0, -WGS84_B - 7.0]])
    np.testing.assert_allclose(lat, [0.0, -90.0], atol=1e-12)
    np.testing.assert_allclose(alt, [5.0, 7.0], atol=1e-8)
    # the origin is (0, 0, 0) of its frame; a point straight above it is (0, 0, h)
    f = LocalFrame(50.0, -1.0, 30.0)
    np.testing.assert_allclose(f.to_enu(50.0, -1.0, 30.0), [0, 0, 0], atol=1e-9)
    np.testing.assert_allclose(f.to_enu(50.0, -1.0, 1030.0), [0, 0, 1000.0], atol=1e-8)
    # one arc second of longitude at latitude phi is N cos(phi) * pi / 648000 east
    phi = np.radians(50.0)
    n = WGS84_A**2 / np.sqrt((WGS84_A * np.cos(phi)) ** 2 + (WGS84_B * np.sin(phi)) ** 2)
    east = f.to_enu(50.0, -1.0 + 1 / 3600, 30.0)[0]
    assert east == pytest.approx((n + 30.0) * np.cos(phi) * np.pi / 648_000, rel=1e-9)


@pytest.mark.parametrize(("lat0", "lon0", "half"), EXTENTS)
def test_round_trip_within_a_millimetre(lat0, lon0, half):
    lat, lon, alt = _cloud(lat0, lon0, half, 20_000, seed=int(half))
    frame = LocalFrame(lat0, lon0, 0.0)
    enu = frame.to_enu(lat, lon, alt)
    assert enu.shape == (20_000, 3)
    back_lat, back_lon, back_alt = frame.to_geodetic(enu)
    back = LocalFrame(lat0, lon0).to_enu(back_lat, back_lon, back_alt)
    assert np.abs(back - enu).max() < 1e-3
    assert np.abs(back_alt - alt).max() < 1e-3
    # 1 mm is 9e-9 deg of latitude
    assert np.abs(back_lat - lat).max() < 1e-3 / 111_000
    assert np.abs(back_lon - lon).max() < 1e-3 / 70_000


@pytest.mark.parametrize(("lat0", "lon0", "half"), EXTENTS)
def test_equals_pymap3d(lat0, lon0, half):
    pm = pytest.importorskip("pymap3d")
    lat, lon, alt = _cloud(lat0, lon0, half, 5_000, seed=7)
    h0 = 45.0
    frame = LocalFrame(lat0, lon0, h0)
    enu = frame.to_enu(lat, lon, alt)
    ref = np.stack(pm.geodetic2enu(lat, lon, alt, lat0, lon0, h0), axis=-1)
    np.testing.assert_allclose(enu, ref, rtol=0, atol=1e-9)
    la, lo, h = frame.to_geodetic(enu)
    ref_la, ref_lo, ref_h = pm.enu2geodetic(enu[:, 0], enu[:, 1], enu[:, 2], lat0, lon0, h0)
    np.testing.assert_allclose(la, ref_la, rtol=0, atol=1e-11)  # degrees: 1 micrometre
    np.testing.assert_allclose(lo, ref_lo, rtol=0, atol=1e-11)
    np.testing.assert_allclose(h, ref_h, rtol=0, atol=1e-6)
    xyz = geodetic_to_ecef(lat, lon, alt)
    np.testing.assert_allclose(xyz, np.stack(pm.geodetic2ecef(lat, lon, alt), -1), atol=1e-9)


def test_inverse_over_the_globe():
    """Heikkinen's closed form over every latitude, -100 km to 1000 km: ECEF -> geodetic ->
    ECEF reproduces the position to well below a millimetre."""
    rng = np.random.default_rng(11)
    lat = rng.uniform(-90, 90, 10_000)
    lon = rng.uniform(-180, 180, 10_000)
    alt = rng.uniform(-100e3, 1000e3, 10_000)
    xyz = geodetic_to_ecef(lat, lon, alt)
    la, lo, h = ecef_to_geodetic(xyz)
    np.testing.assert_allclose(geodetic_to_ecef(la, lo, h), xyz, rtol=0, atol=1e-6)
    np.testing.assert_allclose(h, alt, rtol=0, atol=1e-6)


def test_shapes_and_two_dimensional_positions():
    f = LocalFrame(48.0, 2.0)
    one = f.to_enu(48.1, 2.1)
    assert one.shape == (3,)
    grid = f.to_enu(np.full((4, 5), 48.1), np.full((4, 5), 2.1), np.zeros((4, 5)))
    assert grid.shape == (4, 5, 3)
    np.testing.assert_allclose(grid[2, 3], one)
    lat, lon, alt = f.to_geodetic(np.array([[1000.0, 2000.0]]))  # east, north at up = 0
    np.testing.assert_allclose(f.to_enu(lat, lon, alt), [[1000.0, 2000.0, 0.0]], atol=1e-6)


def test_centre_of_the_data():
    assert centre_of([50.0, 51.0, 53.0], [-1.0, 0.0, 3.0], "extent") == (51.5, 1.0)
    assert centre_of([50.0, 51.0, 53.0], [-1.0, 0.0, 3.0]) == (51.0, 0.0)
    # across the antimeridian the centre is on it, not at Greenwich
    lat0, lon0 = centre_of([10.0, 11.0], [179.0, -179.0], "extent")
    assert lat0 == 10.5 and abs(lon0) == 180.0
    assert centre_of([0.0, 0, 0], [178.0, 179.0, -177.0])[1] == pytest.approx(179.0)
    # one stray report does not move the median centre
    lat0, lon0 = centre_of([50.8] * 9 + [50.8], [-1.1] * 9 + [54.8])
    assert (lat0, lon0) == pytest.approx((50.8, -1.1))
    f = LocalFrame.centred([50.0, 52.0], [-2.0, 0.0], alt0=10.0, centre="extent")
    assert (f.lat0, f.lon0, f.alt0) == (51.0, -1.0, 10.0)


def test_errors_name_the_value():
    with pytest.raises(InputError, match=r"latitude 91.0 at index 1 is not in \[-90, 90\]"):
        LocalFrame(0.0, 0.0).to_enu([10.0, 91.0], [0.0, 0.0])
    with pytest.raises(InputError, match=r"longitude 181.0 is not in \[-180, 180\]"):
        LocalFrame(0.0, 181.0)
    with pytest.raises(InputError, match="altitude nan at index 0 is not finite"):
        geodetic_to_ecef([0.0], [0.0], [np.nan])
    with pytest.raises(InputError, match="shape"):
        LocalFrame(0.0, 0.0).to_geodetic(np.zeros((2, 4)))
    with pytest.raises(InputError, match="median, extent"):
        centre_of([0.0], [0.0], "mean")
    with pytest.raises(InputError, match="no positions"):
        centre_of([], [])
