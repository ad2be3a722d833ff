"""Targets from a trajectory file (``targets: {from: ...}``, tracker.simulation.trajectories):
hand-made files of a few reports of two identities, the interpolated truth against positions
and velocities worked by hand, the local frame against tracker.geodetic, the gap and time-window
rules, identities as truth ids, the bad inputs at file:line and key; and the bundled scenarios
on the real data (skipped without ../shared/realdata)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from tracker.errors import InputError, ScenarioError
from tracker.geodetic import LocalFrame
from tracker.simulation.scenario import load_scenario
from tracker.simulation.simulate import simulate

REPO = Path(__file__).resolve().parents[1]
REALDATA = REPO.parent / "shared" / "realdata" / "stonesoup_demos"

OPENSKY_HEADER = "time,icao24,lat,lon,velocity,heading,vertrate,geoaltitude,baroaltitude"


def _scenario(
    tmp_path: Path,
    source: str,
    *,
    times: str = "{times: [0, 5, 10, 15, 20, 25, 30]}",
    region: str = "{x: [-1.0e5, 1.0e5], y: [-1.0e5, 1.0e5]}",
    model: str = "H1",
    noise: str = "[1, 1]",
    name: str = "s.yaml",
) -> Path:
    text = (
        f"timing: {times}\n"
        f"region: {region}\n"
        "targets:\n"
        f"  from: {source}\n"
        "sensors:\n"
        f"  - {{name: radar, model: {model}, noise: {{R: {noise}}}}}\n"
    )
    path = tmp_path / name
    path.write_text(text)
    return path


def _truth(scenario):  # noqa: ANN001, ANN202
    return [(f.time, f.truth_ids.tolist(), f.truth_states) for f in simulate(scenario)]


@pytest.fixture
def opensky(tmp_path: Path) -> Path:
    """Two aircraft: abc123 east along the origin's parallel at 100 m/s (reports at 100, 110,
    120 s), def456 north at 50 m/s climbing 1 m/s (reports at 100 and 120 s)."""
    path = tmp_path / "states.csv"
    path.write_text(
        OPENSKY_HEADER
        + "\n"
        + "100,abc123,51.0,0.0,100,90,0,1000,990\n"
        + "100,def456,51.1,0.1,50,0,1,2000,1990\n"
        + "110,abc123,51.0,0.015,100,90,0,1000,990\n"
        + "120,abc123,51.0,0.03,120,90,0,1000,990\n"
        + "120,def456,51.105,0.1,50,0,1,2010,2000\n"
    )
    return path


def test_interpolated_truth_by_hand(tmp_path: Path, opensky: Path) -> None:
    src = "{file: states.csv, format: opensky-csv, origin: {lat: 51.0, lon: 0.0}}"
    scenario = load_scenario(_scenario(tmp_path, src))
    frame = LocalFrame(51.0, 0.0)
    enu = frame.to_enu([51.0, 51.0, 51.0], [0.0, 0.015, 0.03], 1000.0)
    d_enu = frame.to_enu([51.1, 51.105], [0.1, 0.1], [2000.0, 2010.0])
    truth = _truth(scenario)
    abc, dfe = int("abc123", 16), int("def456", 16)
    assert scenario.recorded is not None
    assert scenario.recorded.labels == {abc: "abc123", dfe: "def456"}
    # time 0 = the first report (100 s); the last reports at 20 s
    assert [t[1] for t in truth] == [[abc, dfe]] * 5 + [[], []]
    # t = 5: halfway between abc123's first two reports
    x5 = truth[1][2]
    np.testing.assert_allclose(x5[0, :2], 0.5 * (enu[0, :2] + enu[1, :2]), atol=1e-9)
    # def456 a quarter of the way from its first report to its second
    np.testing.assert_allclose(x5[1, :2], d_enu[0, :2] + 0.25 * (d_enu[1, :2] - d_enu[0, :2]))
    # t = 15: abc123 halfway between 110 s and 120 s; speed 100 -> 120 m/s: 110 m/s, east
    x15 = truth[3][2]
    np.testing.assert_allclose(x15[0, :2], 0.5 * (enu[1, :2] + enu[2, :2]), atol=1e-9)
    assert x15[0, 2] == pytest.approx(110.0, abs=0.05)
    assert x15[0, 3] == pytest.approx(0.0, abs=0.05)
    # at its last report (t = 20) a target is at the report
    np.testing.assert_allclose(truth[4][2][0, :2], enu[2, :2], atol=1e-9)
    np.testing.assert_allclose(truth[4][2][1, :2], d_enu[1, :2], atol=1e-9)
    assert truth[4][2][1, 3] == pytest.approx(50.0, abs=0.05)


def test_velocity_from_reports_turned_into_the_origin_axes(tmp_path: Path, opensky: Path) -> None:
    """A report's north at 0.1 deg east of the origin is turned by the meridians' convergence
    (0.1 deg x sin 51 deg) in the origin's axes; its up tilts by the angle between the two
    normals: worked from the two frames' rotations."""
    src = "{file: states.csv, format: opensky-csv, origin: {lat: 51.0, lon: 0.0}}"
    path = _scenario(
        tmp_path,
        src,
        region="{x: [-1.0e5, 1.0e5], y: [-1.0e5, 1.0e5], z: [-1.0e4, 1.0e4]}",
        model="xyz",
        noise="[1, 1, 1]",
    )
    truth = _truth(load_scenario(path))
    v = truth[0][2][1, 3:]  # def456 at its first report
    origin, there = LocalFrame(51.0, 0.0), LocalFrame(51.1, 0.1)
    expected = origin.rotation @ there.rotation.T @ np.array([0.0, 50.0, 1.0])
    np.testing.assert_allclose(v, expected, atol=1e-12)
    assert math.degrees(math.atan2(-v[0], v[1])) == pytest.approx(
        0.1 * math.sin(math.radians(51.05)), abs=2e-3
    )


def test_velocity_differences(tmp_path: Path, opensky: Path) -> None:
    src = (
        "{file: states.csv, format: opensky-csv, origin: {lat: 51.0, lon: 0.0}, "
        "velocity: differences}"
    )
    truth = _truth(load_scenario(_scenario(tmp_path, src)))
    frame = LocalFrame(51.0, 0.0)
    enu = frame.to_enu([51.0, 51.0, 51.0], [0.0, 0.015, 0.03], 1000.0)
    np.testing.assert_allclose(truth[1][2][0, 2:], (enu[1, :2] - enu[0, :2]) / 10.0)
    np.testing.assert_allclose(truth[3][2][0, 2:], (enu[2, :2] - enu[1, :2]) / 10.0)
    # at the last report: the chord of the last interval
    np.testing.assert_allclose(truth[4][2][0, 2:], (enu[2, :2] - enu[1, :2]) / 10.0)


def test_enu_projection_matches_geodetic_3d(tmp_path: Path, opensky: Path) -> None:
    src = (
        "{file: states.csv, format: opensky-csv, origin: {lat: 51.02, lon: 0.01, alt: 30}, "
        "altitude: baroaltitude}"
    )
    region = "{x: [-1.0e5, 1.0e5], y: [-1.0e5, 1.0e5], z: [-1.0e4, 1.0e4]}"
    scenario = load_scenario(
        _scenario(tmp_path, src, region=region, model="xyz", noise="[1, 1, 1]")
    )
    assert scenario.truth_state.names == ("x", "y", "z", "vx", "vy", "vz")
    truth = _truth(scenario)
    frame = LocalFrame(51.02, 0.01, 30.0)
    np.testing.assert_allclose(
        truth[0][2][:, :3], frame.to_enu([51.0, 51.1], [0.0, 0.1], [990.0, 1990.0]), atol=1e-9
    )
    np.testing.assert_allclose(truth[2][2][0, :3], frame.to_enu(51.0, 0.015, 990.0), atol=1e-9)


def test_gap_and_time_window(tmp_path: Path) -> None:
    """abc123 is silent 40 s between 10 s and 50 s: over max_gap 30 it does not exist in
    between; the window [start, start + duration] bounds every target."""
    path = tmp_path / "states.csv"
    path.write_text(
        OPENSKY_HEADER
        + "\n"
        + "0,abc123,51.0,0.0,100,90,0,1000,990\n"
        + "10,abc123,51.0,0.01,100,90,0,1000,990\n"
        + "50,abc123,51.0,0.05,100,90,0,1000,990\n"
        + "60,abc123,51.0,0.06,100,90,0,1000,990\n"
    )
    times = "{frames: 13, dt: 5}"
    src = "{file: states.csv, format: opensky-csv, origin: {lat: 51, lon: 0}, max_gap: 30}"
    ids = [t[1] for t in _truth(load_scenario(_scenario(tmp_path, src, times=times)))]
    present = [k for k, i in enumerate(ids) if i]
    assert present == [0, 1, 2, 10, 11, 12]  # 0-10 s, 50-60 s: not at 15-45 s
    wide = src.replace("max_gap: 30", "max_gap: 40")
    ids = [t[1] for t in _truth(load_scenario(_scenario(tmp_path, wide, times=times)))]
    assert all(ids)  # a 40 s gap is within max_gap 40
    # scenario time 0 = the first report + 5 s; targets only up to 30 s after it
    window = src.replace("max_gap: 30", "max_gap: 40, start: 5, duration: 30")
    truth = _truth(load_scenario(_scenario(tmp_path, window, times=times)))
    assert [k for k, t in enumerate(truth) if t[1]] == list(range(7))
    frame = LocalFrame(51.0, 0.0)
    p = frame.to_enu([51.0, 51.0], [0.01, 0.05], 1000.0)
    # scenario 10 s = file 15 s: an eighth of the way from 10 s to 50 s
    np.testing.assert_allclose(truth[2][2][0, :2], p[0, :2] + (5 / 40) * (p[1, :2] - p[0, :2]))
    # a date as the start: 1970-01-01 00:00:05 is file time 5
    dated = window.replace("start: 5", "start: '1970-01-01 00:00:05'")
    truth2 = _truth(load_scenario(_scenario(tmp_path, dated, times=times)))
    np.testing.assert_array_equal(truth2[2][2], truth[2][2])
    unquoted = window.replace("start: 5", "start: 1970-01-01 00:00:05")  # a YAML date-time
    truth3 = _truth(load_scenario(_scenario(tmp_path, unquoted, times=times)))
    np.testing.assert_array_equal(truth3[2][2], truth[2][2])


def test_identities_kept_and_min_reports(tmp_path: Path, opensky: Path) -> None:
    base = "{file: states.csv, format: opensky-csv, origin: {lat: 51, lon: 0}"
    one = load_scenario(_scenario(tmp_path, base + ", identities: [def456]}"))
    assert {i for t in _truth(one) for i in t[1]} == {int("def456", 16)}
    three = load_scenario(_scenario(tmp_path, base + ", min_reports: 3}"))
    assert {i for t in _truth(three) for i in t[1]} == {int("abc123", 16)}
    # the ids are truth labels: the detections' origins, nothing the tracker reads
    frames = simulate(three)
    origins = {int(o) for f in frames for s in f.scans for o in s.origin.tolist()}
    assert origins <= {int("abc123", 16), -1}


def test_ais_mmsi_ids_and_fov_clip(tmp_path: Path) -> None:
    path = tmp_path / "ais.csv"
    path.write_text(
        "Time,MMSI,Latitude_degrees,Longitude_degrees,COG_degrees,SOG_knots\n"
        "2016-01-12 13:00:00,235070762,50.70,-1.10,90.0,10.0\n"
        "2016-01-12 13:00:00,235013375,50.80,-1.10,360,102.3\n"
        "2016-01-12 13:00:10,235070762,50.70,-1.099,90.0,10.0\n"
        "2016-01-12 13:00:10,235013375,50.80,-1.10,360,102.3\n"
    )
    src = "{file: ais.csv, format: ais-csv, origin: {lat: 50.75, lon: -1.10}, clip: fov}"
    text = _scenario(tmp_path, src, times="{frames: 3, dt: 5}").read_text()
    text = text.replace(
        "model: H1, noise: {R: [1, 1]}",
        "model: {range_bearing: {position: [0, 0]}}, "
        "fov: {max_range: 20000, bearing_deg: [-180, 0]}, noise: {R: [1, 1.0e-6]}",
    )
    (tmp_path / "s.yaml").write_text(text)
    scenario = load_scenario(tmp_path / "s.yaml")
    truth = _truth(scenario)
    # the ship to the north is outside the sector (bearings -180 to 0: the south)
    assert [t[1] for t in truth] == [[235070762]] * 3
    knot = 1852 / 3600
    assert truth[1][2][0, 2] == pytest.approx(10 * knot, rel=1e-3)
    # without the clip: both, the second with its velocity from the differences (at rest)
    scenario = load_scenario(
        _scenario(tmp_path, src.replace(", clip: fov", ""), times="{frames: 3, dt: 5}")
    )
    truth = _truth(scenario)
    assert truth[0][1] == [235013375, 235070762]
    np.testing.assert_allclose(truth[0][2][0, 2:], 0.0, atol=1e-9)


def test_truth_jsonl_round_trip(tmp_path: Path) -> None:
    """A recording's truth.jsonl as the trajectories of another scenario: at the recorded
    times the states are the recorded ones."""
    lines = [json.dumps({"state_layout": ["x", "y", "vx", "vy"]})]
    for k, t in enumerate([0.0, 2.0, 4.0]):
        lines.append(
            json.dumps({"frame": k, "time": t, "id": 7, "state": [10 * t, 0.0, 10.0, 0.0]})
        )
        lines.append(json.dumps({"frame": k, "time": t, "id": 9, "state": [0.0, -t, 0.0, -1.0]}))
    (tmp_path / "truth.jsonl").write_text("\n".join(lines) + "\n")
    scenario = load_scenario(
        _scenario(
            tmp_path, "{file: truth.jsonl, format: truth-jsonl}", times="{times: [0, 1, 3, 4]}"
        )
    )
    truth = _truth(scenario)
    assert [t[1] for t in truth] == [[7, 9]] * 4
    np.testing.assert_allclose(truth[1][2], [[10.0, 0.0, 10.0, 0.0], [0.0, -1.0, 0.0, -1.0]])
    np.testing.assert_allclose(truth[3][2], [[40.0, 0.0, 10.0, 0.0], [0.0, -4.0, 0.0, -1.0]])
    assert scenario.recorded is not None and scenario.recorded.labels == {7: "7", 9: "9"}


# -- bad inputs ---------------------------------------------------------------------------------
def _error(tmp_path: Path, source: str, **kw: str) -> str:
    with pytest.raises(InputError) as info:
        load_scenario(_scenario(tmp_path, source, **kw))
    return str(info.value)


def test_unknown_format_did_you_mean(tmp_path: Path, opensky: Path) -> None:
    msg = _error(tmp_path, "{file: states.csv, format: opensky_csv}")
    assert msg.startswith(
        f"{tmp_path / 's.yaml'}:4: targets.from.format: unknown value 'opensky_csv'"
    )
    assert "did you mean 'opensky-csv'?" in msg


def test_unknown_key_did_you_mean(tmp_path: Path, opensky: Path) -> None:
    msg = _error(tmp_path, "{file: states.csv, format: opensky-csv, max_gaps: 3}")
    assert "s.yaml:4: targets.from.max_gaps: unknown key 'max_gaps'; did you mean 'max_gap'?" in msg


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError) as info:
        load_scenario(_scenario(tmp_path, "{file: nowhere.csv, format: ais-csv}"))
    msg = str(info.value)
    assert msg.startswith(f"{tmp_path / 's.yaml'}:4: targets.from.file: no such file")
    assert str(tmp_path / "nowhere.csv") in msg


def test_origin_out_of_range(tmp_path: Path, opensky: Path) -> None:
    (tmp_path / "s.yaml").write_text(
        "timing: {frames: 3, dt: 5}\n"
        "region: {x: [-1.0e5, 1.0e5], y: [-1.0e5, 1.0e5]}\n"
        "targets:\n"
        "  from:\n"
        "    file: states.csv\n"
        "    format: opensky-csv\n"
        "    origin:\n"
        "      lat: 95\n"
        "      lon: 0\n"
        "sensors:\n"
        "  - {model: H1, noise: {R: [1, 1]}}\n"
    )
    with pytest.raises(ScenarioError) as info:
        load_scenario(tmp_path / "s.yaml")
    assert (
        str(info.value)
        == f"{tmp_path / 's.yaml'}:8: targets.from.origin.lat: must be <= 90, got 95"
    )


def test_other_bad_sections(tmp_path: Path, opensky: Path) -> None:
    base = "{file: states.csv, format: opensky-csv"
    msg = _error(tmp_path, base + ", identities: [abc124]}")
    assert "targets.from.identities[0]: identity 'abc124' is not in" in msg
    assert "did you mean 'abc123'?" in msg
    msg = _error(tmp_path, base + ", origin: middle}")
    assert "targets.from.origin: unknown value 'middle'" in msg
    msg = _error(tmp_path, "{file: states.csv, format: ais-csv, altitude: geoaltitude}")
    assert "targets.from.altitude: 'altitude' applies to opensky-csv" in msg
    msg = _error(tmp_path, base + ", start: 'yesterday'}")
    assert "targets.from.start: 'yesterday' is not a date and time" in msg
    msg = _error(tmp_path, base + ", identities: [4008e5]}")
    assert "quote it" in msg
    msg = _error(tmp_path, base + ", min_reports: 10}")
    assert (
        "targets.from.min_reports: no identity has 10 reports in the window (the most is 3)" in msg
    )


def test_a_window_after_the_reports_has_no_targets(tmp_path: Path, opensky: Path) -> None:
    src = "{file: states.csv, format: opensky-csv, start: 1000}"
    assert all(not t[1] for t in _truth(load_scenario(_scenario(tmp_path, src))))


def test_errors_of_the_file_are_the_readers(tmp_path: Path) -> None:
    (tmp_path / "states.csv").write_text(OPENSKY_HEADER + "\n100,abc123,91.0,0.0,1,1,0,1,1\n")
    msg = _error(tmp_path, "{file: states.csv, format: opensky-csv}")
    assert msg.startswith(f"{tmp_path / 'states.csv'}:2: column 3 'lat': 91.0 is not in [-90, 90]")
    (tmp_path / "truth.jsonl").write_text('{"frame": 0, "time": 0.0, "id": 1, "state": [1, 2]}\n')
    msg = _error(tmp_path, "{file: truth.jsonl, format: truth-jsonl}")
    assert msg.startswith(f"{tmp_path / 'truth.jsonl'}:1: state must be a list of 4 numbers")


# -- the real data --------------------------------------------------------------------------
@pytest.mark.skipif(not REALDATA.is_dir(), reason="../shared/realdata is not beside the repository")
@pytest.mark.parametrize(
    ("name", "dim", "least"),
    [("opensky_radar_3d", 6, 10), ("ais_coastal_radar", 4, 30)],
)
def test_bundled_scenarios_on_real_data(name: str, dim: int, least: int) -> None:
    scenario = load_scenario(REPO / "scenarios" / "realdata" / f"{name}.yaml")
    rec = scenario.recorded
    assert rec is not None and rec.states.shape[1] == dim
    counts = np.diff(rec.offsets)
    assert counts.size == scenario.frames and counts.min() >= least
    # every truth state is inside the region and the radar's view (clip: fov)
    sensor = scenario.sensors[0]
    assert sensor.fov is not None and sensor.fov.contains(rec.states[:, : dim // 2]).all()
    assert 0.5 < scenario.p_d() < 1.0 and sensor.clutter_rate > 0
    frames = simulate(scenario)[:20]
    assert all(f.n_detections > 0 for f in frames)


def test_truth_jsonl_of_a_recording_replays_its_truth(tmp_path: Path) -> None:
    """tracker simulate's truth.jsonl as the trajectories of a scenario with the same frames:
    the same truth, id for id and bit for bit (at a report's time the target is at it)."""
    from tracker.simulation.recorded import write_recording

    original = load_scenario(REPO / "scenarios" / "crossing.yaml")
    frames = simulate(original)
    write_recording(frames, tmp_path)
    source = "{file: truth.jsonl, format: truth-jsonl, clip: none}"
    times = f"{{times: {original.times.tolist()}}}"
    scenario = load_scenario(_scenario(tmp_path, source, times=times))
    replayed = _truth(scenario)
    assert len(replayed) == len(frames)
    for f, (time, ids, states) in zip(frames, replayed, strict=True):
        assert f.time == time and f.truth_ids.tolist() == ids
        np.testing.assert_array_equal(f.truth_states, states)
