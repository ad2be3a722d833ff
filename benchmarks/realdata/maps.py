"""Maps of one strategy's confirmed tracks over the reports of the surveillance data sets.

    python benchmarks/realdata/maps.py [--only opensky,ais,adsb_traffic] [--strategy gnn-assoll]
        [--out docs/figures]

Writes ``map_opensky.png``, ``map_ais.png`` and ``map_adsb_traffic.png``: the reports (small
grey points) and the confirmed tracks (one line per track, coloured by track) in the east-north
plane of a :class:`tracker.geodetic.LocalFrame` at the reports' median, in km, equal aspect.
Every data set is tracked from its reports themselves, with the identities hidden:

* OpenSky (``OpenSky_Plane_States.csv``, 6,052 state vectors of 84 aircraft every 10 s): the
  configuration of ``adsb_traffic.py`` (3-D constant velocity, 2-of-3 confirmation, 10 missed
  scans to delete), one scan per report time;
* Solent AIS: the configuration of ``ais_reports.py`` (IMM of a moored, an under-way and a
  turning constant-velocity model, each report's position with its speed and course over
  ground), report by report; reports over 100 km from the origin (the corrupt longitude of
  line 8209) are left off the map;
* the quickstart ADS-B set: ``adsb_traffic.py``'s configuration, 1 s scans, all three hours.

The arrays drawn come from :func:`map_data` (the reports and each confirmed track's path,
in km) and :func:`draw` draws exactly those; :func:`tracked_map` tracks and maps arrays of
reports, and ``opensky_map``, ``ais_map`` and ``adsb_map`` read a file and call it.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))

import adsb_traffic  # noqa: E402
import ais_reports  # noqa: E402

from tracker.formats.surveillance import (  # noqa: E402
    Reports,
    read_ais_csv,
    read_opensky_csv,
    read_traffic_json,
)
from tracker.geodetic import LocalFrame  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
SHARED = REPO.parent / "shared" / "realdata"
OPENSKY = SHARED / "stonesoup_demos" / "OpenSky_Plane_States.csv"
AIS = SHARED / "stonesoup_demos" / "SolentAIS_20160112_130211.csv"
ADSB = SHARED / "adsb_traffic" / "quickstart.json.gz"
OUT = REPO / "docs" / "figures"


def project(lat, lon, alt=None, frame: LocalFrame | None = None):
    """Positions (N, 3) east, north, up [m] in ``frame`` (default: the frame at the reports'
    median, at height 0); up is NaN where ``alt`` is NaN, 0 without ``alt``."""
    lat, lon = np.asarray(lat, float), np.asarray(lon, float)
    alt = np.zeros_like(lat) if alt is None else np.asarray(alt, float)
    frame = LocalFrame.centred(lat, lon) if frame is None else frame
    has = np.isfinite(alt)
    z = frame.to_enu(lat, lon, np.where(has, alt, 0.0))
    z[~has, 2] = np.nan
    return frame, z


def map_data(
    reports: np.ndarray, paths: dict[int, np.ndarray], max_range: float | None = None
) -> dict[str, object]:
    """What a map draws, in km: ``reports`` (N, 2) east, north of the reports (those farther
    than ``max_range`` [m] from the origin left off), ``track_ids`` (T,) and ``tracks``, a
    list of T (k, 2) east-north paths (each confirmed track's positions after the scans in
    which it was confirmed and took a report, in time order; ``paths`` {id: (k, 1 + d) time,
    position}), and
    ``dropped``, the number of reports left off."""
    xy = np.asarray(reports, float)[:, :2]
    keep = np.ones(len(xy), bool)
    if max_range is not None:
        keep = np.hypot(xy[:, 0], xy[:, 1]) <= max_range
    ids = np.array(sorted(paths), dtype=np.int64)
    return {
        "reports": xy[keep] / 1e3,
        "track_ids": ids,
        "tracks": [np.asarray(paths[int(i)], float)[:, 1:3] / 1e3 for i in ids],
        "dropped": int((~keep).sum()),
    }


def draw(data: dict[str, object], title: str):
    """The map of ``data`` (:func:`map_data`): a new figure and its axes."""
    fig, ax = plt.subplots(figsize=(7.0, 6.0), dpi=100)
    rep = data["reports"]
    ax.scatter(rep[:, 0], rep[:, 1], s=2.0, c="0.6", marker=".", linewidths=0, rasterized=True)
    cmap = plt.get_cmap("tab20")
    for k, path in enumerate(data["tracks"]):
        ax.plot(path[:, 0], path[:, 1], "-", lw=0.9, color=cmap(k % cmap.N))
    ax.set_xlabel("east [km]")
    ax.set_ylabel("north [km]")
    ax.set_title(title, fontsize=10)
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, lw=0.3, alpha=0.5)
    fig.tight_layout()
    return fig, ax


def track_3d(t, z, strategy: str, cfg: adsb_traffic.Config | None = None, window: float = 1.0):
    """ADS-B reports (3-D, 2-D where ``z[:, 2]`` is NaN) tracked with ``adsb_traffic.py``'s
    configuration; the confirmed tracks' paths {id: (k, 4) time, east, north, up}."""
    cfg = adsb_traffic.Config() if cfg is None else cfg
    scans = adsb_traffic.scans_window(t, window)
    _, _, paths, _ = adsb_traffic.run(
        strategy, cfg, t, z, scans, adsb_traffic.extent(z), keep_paths=True
    )
    return paths


def track_2d_ais(t, z, strategy: str, reports: Reports, frame: LocalFrame):
    """AIS ``reports`` (positions ``z`` in ``frame``) tracked report by report with
    ``ais_reports.py``'s configuration (positions only where the reports have no speed); the
    confirmed tracks' updated positions {id: (k, 3) time, east, north}."""
    cfg = ais_reports.Config()
    if not np.isfinite(reports.speed).any():
        cfg = replace(cfg, velocity=False)
    scans = ais_reports.scans_reports(t)
    near = np.hypot(z[:, 0], z[:, 1]) < 100e3
    lo, hi = z[near, :2].min(axis=0), z[near, :2].max(axis=0)
    area = float(np.prod(np.maximum(hi - lo, 1.0)))
    duration = max(float(t[-1] - t[0]), 1.0)
    mot = ais_reports.make_tracker(strategy, cfg, len(scans), duration, area)
    meas = ais_reports.measurements(reports, frame, cfg)
    rows = []
    for idx in scans:
        time = float(t[idx[-1]])
        tracks = mot.step(time, meas.detections(idx, t))
        c = tracks.confirmed_mask & (tracks.detections >= 0)
        rows.append(
            np.column_stack([tracks.ids[c], np.full(int(c.sum()), time), tracks.positions[c]])
        )
    return adsb_traffic.paths_of(rows)


def tracked_map(
    t, lat, lon, alt, kind: str, strategy: str, max_range=None, speed=None, course=None
):
    """Reports as arrays (time-sorted) projected, tracked (``kind`` "3d": ``track_3d``, "ais":
    ``track_2d_ais``, with ``speed`` and ``course`` where given) and mapped
    (:func:`map_data`); also the frame."""
    t = np.asarray(t, float)
    frame, z = project(lat, lon, alt)
    if kind == "3d":
        paths = track_3d(t, z, strategy)
    else:
        reports = Reports(
            time=t, identity=np.full(t.size, ""), lat=lat, lon=lon, speed=speed, course=course
        )
        paths = track_2d_ais(t, z, strategy, reports, frame)
    data = map_data(z, paths, max_range)
    data["frame"] = frame
    return data


def opensky_map(path=OPENSKY, strategy="gnn-assoll"):
    r = read_opensky_csv(path)
    return tracked_map(r.time, r.lat, r.lon, r.alt, "3d", strategy)


def ais_map(path=AIS, strategy="gnn-assoll"):
    r = read_ais_csv(path)
    return tracked_map(
        r.time, r.lat, r.lon, None, "ais", strategy, 100e3, speed=r.speed, course=r.course
    )


def adsb_map(path=ADSB, strategy="gnn-assoll"):
    r = read_traffic_json(path)
    return tracked_map(r.time, r.lat, r.lon, r.alt, "3d", strategy)


MAPS = {
    "opensky": (opensky_map, "OpenSky state vectors, southern England (20 min)"),
    "ais": (ais_map, "Solent AIS reports (84 min)"),
    "adsb_traffic": (adsb_map, "ADS-B quickstart set, Paris (3 h)"),
}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--only", default=",".join(MAPS))
    ap.add_argument("--strategy", default="gnn-assoll")
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for name in args.only.split(","):
        fn, what = MAPS[name]
        data = fn(strategy=args.strategy)
        title = (
            f"{what}\n{args.strategy}: {len(data['tracks'])} confirmed tracks"
            f" over {len(data['reports'])} reports"
        )
        fig, _ = draw(data, title)
        target = args.out / f"map_{name}.png"
        fig.savefig(target)
        plt.close(fig)
        print(f"{target}: {target.stat().st_size / 1e3:.0f} kB; {title}", flush=True)


if __name__ == "__main__":
    sys.exit(main())
