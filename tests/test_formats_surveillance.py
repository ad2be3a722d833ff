"""tracker.formats.surveillance: OpenSky state vectors, the traffic package's JSON records and AIS
reports; every corrupt line an InputError at file:line naming the column."""

from __future__ import annotations

import gzip
import json
import math
import time
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import pytest

from tracker.errors import InputError
from tracker.formats.surveillance import (
    FEET_PER_MINUTE,
    FOOT,
    KNOT,
    Reports,
    read_ais_csv,
    read_opensky_csv,
    read_traffic_json,
)

OPENSKY_HEADER = (
    "time,icao24,lat,lon,velocity,heading,vertrate,callsign,onground,alert,spi,squawk,"
    "baroaltitude,geoaltitude,lastposupdate,lastcontact,x_speed,y_speed\n"
)
OPENSKY = OPENSKY_HEADER + (
    "1626098400,3c4591,51.46894551939883,-0.44075,254.65,99.65,0.0,BOX413  ,False,False,False,"
    "1174.0,10668.0,10843.26,1626098398.996,1626098400.0,251.0,-42.7\n"
    "1626098410,407a19,53.45765,-4.05322,142.82,83.79,-3.2512,GMDSI   ,False,False,False,"
    "5226.0,,6195.06,1626098409.76,1626098409.994,141.9,15.4\n"
    "1626098410,3c4591,51.46,-0.39,254.0,99.0,0.5,BOX413  ,False,False,False,,10670.0,10845.0,"
    "1626098409.9,1626098410.0,251.0,-42.0\n"
)
AIS = (
    "Time,MMSI,Latitude_degrees,Longitude_degrees,COG_degrees,SOG_knots\n"
    "2016-01-12 13:02:11.218,235070762,50.7730133333333,-1.092935,157.8,5.9\n"
    "2016-01-12 13:02:11.327,235013375,50.7766666666667,-1.10866666666667,14.7,19.8\n"
    "2016-01-12 13:02:12,235070762,50.7729,-1.0929,360,102.3\n"
)
TRAFFIC = [
    # flight by flight, as the traffic package writes them
    {"altitude": 13650.0, "callsign": "MSR799", "groundspeed": 325.0, "icao24": "0101de",
     "latitude": 48.48, "longitude": 3.83, "timestamp": 1633608773000, "track": 311.1,
     "vertical_rate": -896.0},
    {"altitude": None, "callsign": "MSR799", "groundspeed": None, "icao24": "0101de",
     "latitude": 48.49, "longitude": 3.82, "timestamp": 1633608775000, "track": None,
     "vertical_rate": None},
    {"altitude": 3000.0, "callsign": "AFR1", "groundspeed": 200.0, "icao24": "3944ef",
     "latitude": 49.0, "longitude": 2.5, "timestamp": 1633608774000, "track": 90.0,
     "vertical_rate": 0.0},
]  # fmt: skip


def write(tmp_path: Path, text: str, name: str = "data.csv") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def write_json(tmp_path: Path, records, name: str = "data.json.gz") -> Path:
    path = tmp_path / name
    with gzip.open(path, "wt") as fh:
        json.dump(records, fh)
    return path


def unix(text: str) -> float:
    return datetime.fromisoformat(text).replace(tzinfo=UTC).timestamp()


# -- OpenSky CSV -------------------------------------------------------------------------------
def test_opensky_values(tmp_path):
    r = read_opensky_csv(write(tmp_path, OPENSKY))
    assert isinstance(r, Reports) and len(r) == 3
    np.testing.assert_array_equal(r.time, [1626098400, 1626098410, 1626098410])
    np.testing.assert_array_equal(r.identity, ["3c4591", "407a19", "3c4591"])
    np.testing.assert_array_equal(r.lat, [51.46894551939883, 53.45765, 51.46])
    np.testing.assert_array_equal(r.alt, [10843.26, 6195.06, 10845.0])  # geometric altitude
    np.testing.assert_array_equal(r.speed, [254.65, 142.82, 254.0])
    np.testing.assert_array_equal(r.course, [99.65, 83.79, 99.0])
    np.testing.assert_array_equal(r.vertical_rate, [0.0, -3.2512, 0.5])
    np.testing.assert_array_equal(r.line, [2, 3, 4])
    assert r.dropped.size == 0 and r.source.endswith("data.csv")
    baro = read_opensky_csv(write(tmp_path, OPENSKY), altitude="baroaltitude")
    np.testing.assert_array_equal(baro.alt, [10668.0, np.nan, 10670.0])  # empty: NaN
    ids, counts = r.identities()
    np.testing.assert_array_equal(ids, ["3c4591", "407a19"])
    np.testing.assert_array_equal(counts, [2, 1])


def test_opensky_projection(tmp_path):
    pytest.importorskip("pymap3d")
    import pymap3d

    r = read_opensky_csv(write(tmp_path, OPENSKY))
    enu, frame = r.enu()
    ref = pymap3d.geodetic2enu(r.lat, r.lon, r.alt, frame.lat0, frame.lon0, 0.0)
    np.testing.assert_allclose(enu, np.stack(ref, -1), atol=1e-9)
    assert frame.lat0 == np.median(r.lat)


def _replace(text: str, line: int, old: str, new: str) -> str:
    lines = text.split("\n")
    assert old in lines[line - 1]
    lines[line - 1] = lines[line - 1].replace(old, new, 1)
    return "\n".join(lines)


@pytest.mark.parametrize(
    ("line", "old", "new", "message"),
    [
        (3, "53.45765", "north", r":3: column 3 'lat': 'north' is not a number"),
        (4, "-0.39", "nan", r":4: column 4 'lon': 'nan' is not finite"),
        (2, "51.46894551939883", "91.5", r":2: column 3 'lat': 91.5 is not in \[-90, 90\]"),
        (3, "-4.05322", "-180.5", r":3: column 4 'lon': -180.5 is not in \[-180, 180\]"),
        (3, "407a19", "", r":3: column 2 'icao24': is empty"),
        (4, "10845.0", "x", r":4: column 14 'geoaltitude': 'x' is not a number"),
        (2, "1626098400", "", r":2: column 1 'time': '' is not a number"),
        (3, ",False,False,False,", ",False,False,", r":3: a line of 17 fields, the header has 18"),
    ],
)
def test_opensky_bad_lines(tmp_path, line, old, new, message):
    path = write(tmp_path, _replace(OPENSKY, line, old, new))
    with pytest.raises(InputError, match=message):
        read_opensky_csv(path)


def test_opensky_first_error_in_the_file(tmp_path):
    text = _replace(_replace(OPENSKY, 4, "51.46", "x"), 3, "-4.05322", "200")
    with pytest.raises(InputError, match=r":3: column 4 'lon'"):
        read_opensky_csv(write(tmp_path, text))


def test_opensky_missing_column(tmp_path):
    text = OPENSKY.replace("time,icao24,lat,lon", "time,icao24,latitude,lon", 1)
    with pytest.raises(InputError, match=r"data.csv:1: no column 'lat'.*the header has 'time'"):
        read_opensky_csv(write(tmp_path, text))
    # an optional column may be absent: NaN
    text = OPENSKY.replace("vertrate", "vr", 1)
    assert np.isnan(read_opensky_csv(write(tmp_path, text)).vertical_rate).all()
    with pytest.raises(InputError, match="altitude"):
        read_opensky_csv(write(tmp_path, OPENSKY), altitude="height")
    with pytest.raises(InputError, match="empty file"):
        read_opensky_csv(write(tmp_path, ""))


def test_opensky_order_refused_or_sorted(tmp_path):
    lines = OPENSKY.split("\n")
    text = "\n".join([lines[0], lines[2], lines[1], lines[3]])  # 1626098410 then 1626098400
    path = write(tmp_path, text)
    with pytest.raises(InputError, match=r":3: column 1 'time': time 1626098400.0 s after .*:2"):
        read_opensky_csv(path)
    r = read_opensky_csv(path, sort=True)
    np.testing.assert_array_equal(r.time, [1626098400, 1626098410, 1626098410])
    np.testing.assert_array_equal(r.line, [3, 2, 4])  # stable: lines 2 and 4 keep their order


def test_duplicates(tmp_path):
    lines = OPENSKY.rstrip("\n").split("\n")
    repeat = "\n".join(lines + [lines[3]]) + "\n"  # line 5 repeats line 4
    r = read_opensky_csv(write(tmp_path, repeat))
    assert len(r) == 3 and r.dropped.tolist() == [5]
    assert len(read_opensky_csv(write(tmp_path, repeat), duplicates="keep")) == 4
    with pytest.raises(InputError, match=r":5: .*'3c4591'.*a repeat of .*:4"):
        read_opensky_csv(write(tmp_path, repeat), duplicates="error")
    other = "\n".join(lines + [lines[3].replace("51.46", "51.47")]) + "\n"
    with pytest.raises(InputError, match=r":5: .*another report than .*:4.*duplicates='first'"):
        read_opensky_csv(write(tmp_path, other))
    first = read_opensky_csv(write(tmp_path, other), duplicates="first")
    assert first.dropped.tolist() == [5] and first.lat[2] == 51.46
    with pytest.raises(InputError, match="did you mean 'first'"):
        read_opensky_csv(write(tmp_path, other), duplicates="frist")


# -- AIS CSV -----------------------------------------------------------------------------------
def test_ais_values(tmp_path):
    r = read_ais_csv(write(tmp_path, AIS))
    expected = [unix("2016-01-12 13:02:11.218"), unix("2016-01-12 13:02:11.327")]
    np.testing.assert_allclose(r.time, expected + [unix("2016-01-12 13:02:12")], rtol=0, atol=1e-6)
    np.testing.assert_array_equal(r.identity, ["235070762", "235013375", "235070762"])
    np.testing.assert_array_equal(r.lon, [-1.092935, -1.10866666666667, -1.0929])
    np.testing.assert_allclose(r.speed, [5.9 * 1852 / 3600, 19.8 * 1852 / 3600, np.nan])
    np.testing.assert_array_equal(r.course, [157.8, 14.7, np.nan])  # 360: not available
    assert np.isnan(r.alt).all() and np.isnan(r.vertical_rate).all()
    enu, frame = r.enu()
    assert np.abs(enu[:, 2]).max() < 1.0  # at sea level, 1 km from the centre


@pytest.mark.parametrize(
    ("line", "old", "new", "message"),
    [
        (2, "2016-01-12 13:02:11.218", "12/01/2016", r":2: column 1 'Time': '12/01/2016' is not a"),
        (3, "50.7766666666667", "", r":3: column 3 'Latitude_degrees': '' is not a number"),
        (2, "157.8", "", None),  # an empty course is NaN
        (4, "360", "inf", r":4: column 5 'COG_degrees': 'inf' is not finite"),
        (3, "2016-01-12 13:02:11.327", "2016-01-12 13:02:10", r":3: column 1 'Time': time"),
    ],
)
def test_ais_bad_lines(tmp_path, line, old, new, message):
    path = write(tmp_path, _replace(AIS, line, old, new))
    if message is None:
        assert np.isnan(read_ais_csv(path).course[0])
        return
    with pytest.raises(InputError, match=message):
        read_ais_csv(path)


def test_ais_missing_column(tmp_path):
    with pytest.raises(InputError, match=r":1: no column 'MMSI'; .*'Time', 'MSI'"):
        read_ais_csv(write(tmp_path, AIS.replace("MMSI", "MSI", 1)))


# -- the traffic package's JSON ----------------------------------------------------------------
def test_traffic_values_sorted(tmp_path):
    r = read_traffic_json(write_json(tmp_path, TRAFFIC))
    np.testing.assert_array_equal(r.time, [1633608773.0, 1633608774.0, 1633608775.0])
    np.testing.assert_array_equal(r.identity, ["0101de", "3944ef", "0101de"])
    np.testing.assert_array_equal(r.line, [1, 3, 2])  # record numbers
    np.testing.assert_allclose(r.alt, [13650 * 0.3048, 3000 * 0.3048, np.nan])
    np.testing.assert_allclose(r.speed, [325 * 1852 / 3600, 200 * 1852 / 3600, np.nan])
    np.testing.assert_allclose(r.vertical_rate, [-896 * 0.3048 / 60, 0.0, np.nan])
    np.testing.assert_array_equal(r.course, [311.1, 90.0, np.nan])
    assert (FOOT, KNOT, FEET_PER_MINUTE) == pytest.approx((0.3048, 1852 / 3600, 0.00508))
    with pytest.raises(InputError, match=r"record 3: key 'timestamp': time 1633608774.0 s after"):
        read_traffic_json(write_json(tmp_path, TRAFFIC), sort=False)


def test_traffic_json_lines_and_plain(tmp_path):
    path = tmp_path / "data.jsonl"
    path.write_text("\n".join(json.dumps(r) for r in TRAFFIC) + "\n")
    r = read_traffic_json(path)
    np.testing.assert_array_equal(r.line, [1, 3, 2])
    path.write_text(json.dumps(TRAFFIC[0]) + "\n" + json.dumps(TRAFFIC[1])[:-1] + "\n")
    with pytest.raises(InputError, match=r"data.jsonl:2: not JSON"):
        read_traffic_json(path)
    plain = tmp_path / "data.json"
    plain.write_text(json.dumps(TRAFFIC))
    assert len(read_traffic_json(plain)) == 3


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("latitude", "48.5", r"record 2: key 'latitude': '48.5' is not a finite number"),
        ("latitude", None, r"record 2: key 'latitude': None is not a finite number"),
        ("longitude", 200.0, r"record 2: key 'longitude': 200.0 is not in \[-180, 180\]"),
        ("altitude", True, r"record 2: key 'altitude': True is not a finite number"),
        (
            "altitude",
            10**400,
            r"record 2: key 'altitude': '1000.*\(401 characters\) is not a finite number",
        ),
        ("vertical_rate", math.inf, r"record 2: key 'vertical_rate': inf is not a finite number"),
        ("icao24", "", r"record 2: key 'icao24': '' is not a non-empty string"),
        ("timestamp", ..., r"record 2: no key 'timestamp'; the record has 'altitude'"),
    ],
)
def test_traffic_bad_records(tmp_path, key, value, message):
    records = [dict(r) for r in TRAFFIC]
    if value is ...:
        del records[1][key]
    else:
        records[1][key] = value
    with pytest.raises(InputError, match=message):
        read_traffic_json(write_json(tmp_path, records))


def test_traffic_none_and_nan_of_an_optional_key(tmp_path):
    """An optional key's None is NaN, its NaN (a JSON NaN literal) an error naming the record,
    also when another record has None for the key (the column is counted, not looped over)."""
    records = [dict(r) for r in TRAFFIC]
    r = read_traffic_json(write_json(tmp_path, records))
    assert np.isnan(r.vertical_rate).sum() == 1  # record 2's None
    records[2]["vertical_rate"] = math.nan
    with pytest.raises(InputError, match=r"record 3: key 'vertical_rate': nan is not a finite"):
        read_traffic_json(write_json(tmp_path, records))


def test_traffic_bad_files(tmp_path):
    with pytest.raises(InputError, match="cannot read the file"):
        read_traffic_json(tmp_path / "absent.json.gz")
    with pytest.raises(InputError, match="a record must be an object"):
        read_traffic_json(write_json(tmp_path, [1, 2]))
    with pytest.raises(InputError, match=r"x.json:1: no key 'timestamp'; the record has 'a'"):
        read_traffic_json(write(tmp_path, '{"a": 1}', "x.json"))  # JSON Lines, one record
    with pytest.raises(InputError, match=r"x.json:2: not JSON"):
        read_traffic_json(write(tmp_path, '[{"a": 1},\n{"b": ]', "x.json"))


# -- the real files ------------------------------------------------------------------------------
REALDATA = Path(__file__).resolve().parents[2] / "shared" / "realdata"


@pytest.mark.slow
@pytest.mark.parametrize(
    ("reader", "name", "rows", "identities"),
    [  # counts from realdata/README.md
        (read_opensky_csv, "stonesoup_demos/OpenSky_Plane_States.csv", 6052, 84),
        (read_ais_csv, "stonesoup_demos/SolentAIS_20160112_130211.csv", 18623, 91),
        (read_traffic_json, "adsb_traffic/quickstart.json.gz", 284505, 213),
    ],
)
def test_real_files(reader, name, rows, identities):
    path = REALDATA / name
    if not path.exists():
        pytest.skip(f"no {name} beside the repository")
    start = time.perf_counter()
    r = reader(path)
    seconds = time.perf_counter() - start
    assert len(r) + r.dropped.size == rows
    assert r.identities()[0].size == identities
    assert (np.diff(r.time) >= 0).all()
    assert seconds < 30
    enu, frame = r.enu()
    back = frame.to_geodetic(enu)
    np.testing.assert_allclose(back[0], r.lat, rtol=0, atol=1e-8)
    if "Solent" in name:
        # three exact repeats (lines 426, 2798, 11907); one corrupt longitude (line 8209)
        assert r.dropped.tolist() == [426, 2798, 11907]
        assert r.lon[r.line == 8209] == pytest.approx(54.83172)
        assert np.median(r.lon) == pytest.approx(frame.lon0)
