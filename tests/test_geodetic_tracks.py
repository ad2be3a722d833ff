"""tracks_geodetic.csv (tracker.runner.geodetic_tracks): a run whose truth comes from a geodetic
trajectory file writes its tracks in latitude, longitude and height beside tracks.csv, each row
the same track and frame as tracks.csv's, its position moved from the scenario's local frame
as pymap3d moves it; summary.json names each truth id's identity. Other runs write neither."""

from __future__ import annotations

import csv
import json
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import pytest

from tracker.runner import run_scenario
from tracker.simulation.scenario import load_scenario

pm = pytest.importorskip("pymap3d")

ROOT = Path(__file__).resolve().parents[1]
AIS_HEADER = "Time,MMSI,Latitude_degrees,Longitude_degrees,COG_degrees,SOG_knots"
OPENSKY_HEADER = "time,icao24,lat,lon,velocity,heading,vertrate,geoaltitude,baroaltitude"


def rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def write_scenario(tmp_path: Path, source: str, region: str, model: str, noise: str) -> Path:
    path = tmp_path / "s.yaml"
    path.write_text(
        "seed: 3\n"
        "timing: {frames: 12, dt: 10.0}\n"
        f"region: {region}\n"
        f"targets:\n  from: {source}\n"
        "sensors:\n"
        f"  - {{name: s, model: {model}, p_d: 1.0, noise: {{R: {noise}}}}}\n"
    )
    return path


@pytest.fixture
def ships(tmp_path: Path) -> Path:
    """Two ships 2 km apart steaming east at 5 m/s, a report every 10 s for 2 minutes."""
    lines = [AIS_HEADER]
    for k in range(13):
        t = f"2016-01-12 13:{k * 10 // 60:02d}:{k * 10 % 60:02d}"
        for mmsi, lat in (("235000001", 50.80), ("235000002", 50.818)):
            lon = -1.10 + 5.0 * 10 * k / (111320.0 * np.cos(np.radians(lat)))
            lines.append(f"{t},{mmsi},{lat},{lon:.7f},90,9.72")
    (tmp_path / "ais.csv").write_text("\n".join(lines) + "\n")
    return tmp_path


def check_geodetic(out: Path, lat0: float, lon0: float, h0: float, epoch: float, axes: int):
    """Every row of tracks_geodetic.csv is tracks.csv's track at that frame, at pymap3d's
    latitude, longitude and height of its east, north (and up) position."""
    local, geo = rows(out / "tracks.csv"), rows(out / "tracks_geodetic.csv")
    assert len(geo) == len(local) > 20
    for a, b in zip(local, geo, strict=True):
        assert (a["frame"], a["time"], a["track_id"], a["status"]) == (
            b["frame"],
            b["time"],
            b["track_id"],
            b["status"],
        )
        up = float(a["z"]) if axes == 3 else 0.0
        lat, lon, h = pm.enu2geodetic(float(a["x"]), float(a["y"]), up, lat0, lon0, h0)
        assert float(b["lat"]) == pytest.approx(lat, abs=1e-9)
        assert float(b["lon"]) == pytest.approx(lon, abs=1e-9)
        assert float(b["height"]) == pytest.approx(h, abs=1e-4)
        when = datetime.fromisoformat(b["utc"]).timestamp()
        assert when == pytest.approx(epoch + float(a["time"]), abs=1e-3)


def test_ais_run_writes_its_tracks_in_latitude_and_longitude(ships: Path):
    src = "{file: ais.csv, format: ais-csv, origin: {lat: 50.81, lon: -1.09, alt: 0}}"
    scenario = load_scenario(
        write_scenario(ships, src, "{x: [-5000, 5000], y: [-5000, 5000]}", "H1", "[25, 25]")
    )
    result = run_scenario(scenario)
    out = ships / "out"
    result.write(out)
    assert result.file_names() == ["tracks.csv", "tracks_geodetic.csv", "summary.json"]
    epoch = datetime(2016, 1, 12, 13, 0, 0, tzinfo=UTC).timestamp()
    check_geodetic(out, 50.81, -1.09, 0.0, epoch, axes=2)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["truth_identities"] == {"235000001": "235000001", "235000002": "235000002"}


def test_opensky_run_in_3d(tmp_path: Path):
    """Two aircraft, one climbing, seen by a 3-D position sensor: height from the track's up."""
    lines = [OPENSKY_HEADER]
    for k in range(13):
        t = 1_600_000_000 + 10 * k
        lines.append(f"{t},abc123,51.0,{0.0014 * k:.5f},100,90,0,1000,990")
        lines.append(f"{t},def456,{51.05 + 0.0005 * k:.5f},0.05,55,0,5,{1500 + 50 * k},1490")
    (tmp_path / "states.csv").write_text("\n".join(lines) + "\n")
    src = "{file: states.csv, format: opensky-csv, origin: {lat: 51.0, lon: 0.0, alt: 20}}"
    region = "{x: [-20000, 20000], y: [-20000, 20000], z: [-500, 5000]}"
    scenario = load_scenario(write_scenario(tmp_path, src, region, "xyz", "[100, 100, 100]"))
    result = run_scenario(scenario)
    result.write(tmp_path / "out")
    check_geodetic(tmp_path / "out", 51.0, 0.0, 20.0, 1_600_000_000.0, axes=3)


def test_a_simulated_run_writes_no_geodetic_file(tmp_path: Path):
    result = run_scenario(load_scenario(ROOT / "scenarios" / "crossing.yaml"))
    result.write(tmp_path)
    assert result.file_names() == ["tracks.csv", "summary.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.json", "tracks.csv"]
    assert "truth_identities" not in json.loads((tmp_path / "summary.json").read_text())
