"""The quickstart ADS-B set tracked with the aircraft's identity hidden, scored against it.

    python benchmarks/realdata/adsb_traffic.py [--strategy gnn-assoll] [--window 1]
        [--hours 3] [--tune] [--md FILE] [--save FILE.npz]

What it measures: 284,505 ADS-B position reports of 213 aircraft over three hours around Paris
(``../shared/realdata/adsb_traffic/quickstart.json.gz``, the ``traffic`` package's records,
read with :func:`tracker.formats.surveillance.read_traffic_json`) are projected into a
:class:`tracker.geodetic.LocalFrame` at the reports' median and fed to a
:class:`tracker.Tracker` without their ICAO address. The track each report went into
(``Tracker.last_decision.det_track_id``) is scored against the address with
:func:`tracker.metrics.identity_scores` (purity, completeness, ID switches, fragmentations).

Scans: every report of [t0 + kW, t0 + (k+1)W) in one scan at the window's last report time
(as ``ais_reports.py``). The file's times are whole seconds and no aircraft has two reports in
one second, so W = 1 s (the default) is exactly report time by report time: 10,797 scans of
2-38 reports (26 median), and the engine's assumption of at most one detection per target per
scan holds. Any longer window merges reports of one aircraft (the script counts them from the
identities, for the report only: W = 2 s merges 142,098 reports into a scan that already holds
one of their aircraft).

Measurements: a report with a barometric altitude is a 3-D position (east, north, up; the
altitude taken as the height) with R = diag(100^2, 100^2, 10^2) m^2; 50,665 reports (18 %)
have no altitude, nearly all on the airports' runways and taxiways (median speed 53 m/s;
surface position messages carry none): they are 2-D positions (east, north) of the same 3-D
state, R = 100^2 I m^2, in the same scans (one scan may mix measurement models; a 2-D report
is scored with the same densities as a 3-D one). ADS-B's GNSS positions are good to 10-30 m
(NACp 9-10), but the file's positions are stamped with whole seconds: 18 % of the one-second
steps of an aircraft repeat its previous position and the next step is then twice as long, so
the effective error along the track is up to the speed x 1 s (second differences of the
positions: median 8 m, 90th percentile 90 m, 99th 255 m). 100 m was chosen on the first hour
(15 m gives tracks that lose every aircraft at the first repeat: completeness 0.41); the
altitude (25 ft steps) is not affected.

Tracker configuration (``Config``; every value chosen with ``--tune`` on the FIRST HOUR only,
gnn-assoll, then all three hours tracked and scored with the same values):

* 3-D nearly constant velocity, continuous white acceleration q = 10 m^2/s^3 on every axis
  (turns onto the approach; first hour: q 0.1 / 1 / 10 / 30 at R 50 m, completeness 0.50 /
  0.73 / 0.87 / 0.85; at R 100 m, q 1 / 10 / 30: 0.83 / 0.919 / 0.919);
* one-point initiation: position std 1000 m (the first report fixes the position), velocity
  std 100 m/s (aircraft at 0-280 m/s; 30 and 300 changed completeness by < 0.003);
* a cooperative sensor reporting every second: P_D 0.95, one false report per hour, the 213
  appearances per three hours as births, both uniform over the reports' extent (east x north x
  altitude, ``AssociationParams.from_rates``);
* 2-of-3 confirmation, deletion after 10 scans without a report (5: the same first-hour
  scores; 30: completeness 0.915, purity 0.965);
* assignment gate 0.9999, birth gate 0.9999.

Every report goes into a track (a report no track takes starts a tentative one), so there are
no fragmentations in the identity scores' sense: a lost aircraft shows as ID switches.

All three hours (the project's two-core machine, otherwise nearly idle, 2026-12-25; whole
process, `farm-bench -n 3 --warmup 0`, median of 3 runs; track: the script's own figure in a
further run; reading and projecting 2.3-4.1 s of the whole):

| strategy | purity | completeness | ID switches | tracks | track [s] | whole run [s] |
|---|---|---|---|---|---|---|
| gnn-maha | 0.982 | 0.840 | 560 | 487 | 26.7 | 29.9 |
| gnn-assoll | 0.977 | 0.838 | 586 | 494 | 23.0 | 25.2 |
| mht | 0.977 | 0.838 | 611 | 488 | 51.6 | 62.1 |
| jpda | 0.948 | 0.815 | 944 | 493 | 36.1 | 34.8 |

(jpda's track figure of the further run exceeds the medians' whole run: the machine's speed
varies between runs by up to 1.8x.)
"""

from __future__ import annotations

import argparse
import sys
import time as clock
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from tracker import AssociationParams, ConstantVelocity, Tracker
from tracker.filters.measurement.linear import H1, XYZ
from tracker.formats.surveillance import read_traffic_json
from tracker.geodetic import LocalFrame
from tracker.lifecycle.history import HistoryLogic
from tracker.lifecycle.one_point import OnePointInitiation
from tracker.metrics.identity_scores import identity_scores

REPO = Path(__file__).resolve().parents[2]
DATA = REPO.parent / "shared" / "realdata" / "adsb_traffic" / "quickstart.json.gz"
STRATEGIES = ("gnn-maha", "gnn-assoll", "mht", "jpda")


@dataclass(frozen=True)
class Config:
    q: float = 10.0  # m^2/s^3 on every axis
    velocity_std: float = 100.0  # m/s, one-point initiation
    delete_misses: int = 10  # scans (s) without a report before deletion
    p_d: float = 0.95
    gate: float = 0.9999  # assignment gate = birth gate
    r_xy: float = 100.0  # m, std of a report's east and north (its time error included)
    r_z: float = 10.0  # m, std of its altitude


def load(path: Path):
    """The reports, the frame at their median, and their positions (N, 3) [m]: east, north, up
    (up NaN where the report has no altitude)."""
    reports = read_traffic_json(path)
    frame = LocalFrame.centred(reports.lat, reports.lon)
    has_alt = np.isfinite(reports.alt)
    z = frame.to_enu(reports.lat, reports.lon, np.where(has_alt, reports.alt, 0.0))
    z[~has_alt, 2] = np.nan
    return reports, frame, z


def scans_window(t: np.ndarray, w: float) -> list[np.ndarray]:
    """All reports in [t0 + k w, t0 + (k+1) w) in one scan; empty windows are not stepped."""
    k = np.floor((t - t[0]) / w).astype(np.int64)
    cut = np.flatnonzero(np.diff(k) > 0) + 1
    return np.split(np.arange(t.size), cut)


def merged_reports(t: np.ndarray, ident: np.ndarray, w: float) -> int:
    """Reports that share a window with an earlier report of their aircraft (from the
    identities: for the report only, never for the tracker)."""
    _, code = np.unique(ident, return_inverse=True)
    k = np.floor((t - t[0]) / w).astype(np.int64)
    _, counts = np.unique(k * (int(code.max()) + 1) + code, return_counts=True)
    return int((counts - 1).sum())


def extent(z: np.ndarray) -> float:
    """Volume [m^3] of the reports' box (east x north x altitude)."""
    lo, hi = np.nanmin(z, axis=0), np.nanmax(z, axis=0)
    return float(np.prod(np.maximum(hi - lo, 1.0)))


def make_tracker(strategy: str, cfg: Config, n_scans: int, duration: float, volume: float):
    """The configuration of the module docstring for a run of ``n_scans`` scans."""
    params = AssociationParams.from_rates(
        volume=volume,
        false_per_scan=(duration / 3600.0) / n_scans,
        births_per_scan=213.0 * (duration / 10800.0) / n_scans,
        p_d=cfg.p_d,
        gate_probability=cfg.gate,
    )
    return Tracker(
        motion=ConstantVelocity(q=cfg.q, axes="xyz"),
        strategy=strategy,
        params=params,
        lifecycle=HistoryLogic(confirm_m=2, confirm_n=3, delete_misses=cfg.delete_misses),
        initiation=OnePointInitiation(position_std=1000.0, velocity_std=cfg.velocity_std),
        birth_gate=cfg.gate,
    )


@dataclass(frozen=True)
class Reports:
    """One model's reports of a scan as an array scan: ``z (m, n)``, ``R (m, n, n)``."""

    model: object
    z: np.ndarray
    R: np.ndarray


def detections(z, idx, R3, R2) -> tuple[list[Reports], np.ndarray]:
    """The scan's reports as two array scans, 3-D positions and then the 2-D ones (no
    altitude), and the report index of each of the scan's detections in that order."""
    flat = np.isnan(z[idx, 2])
    i3, i2 = idx[~flat], idx[flat]
    scans = [
        Reports(XYZ, z[i3], np.broadcast_to(R3, (i3.size, 3, 3))),
        Reports(H1, z[i2, :2], np.broadcast_to(R2, (i2.size, 2, 2))),
    ]
    return scans, np.concatenate([i3, i2])


def run(
    strategy: str,
    cfg: Config,
    t: np.ndarray,
    z: np.ndarray,
    scans,
    volume: float,
    keep_paths: bool = False,
):
    """Track the scans; returns the track id of every report (-1: none), the tracker after the
    last scan, the confirmed tracks' updated positions (after each scan in which a confirmed
    track took a report) per id if ``keep_paths`` ({id: (k, 4) rows of
    time, east, north, up}, else empty) and the wall time [s]."""
    duration = float(t[-1] - t[0])
    mot = make_tracker(strategy, cfg, len(scans), duration, volume)
    R3 = np.diag([cfg.r_xy**2, cfg.r_xy**2, cfg.r_z**2])
    R2 = np.eye(2) * cfg.r_xy**2
    ids = np.full(t.size, -1, np.int64)
    rows: list[np.ndarray] = []
    start = clock.perf_counter()
    for idx in scans:
        time = float(t[idx[-1]])
        scans, order = detections(z, idx, R3, R2)
        tracks = mot.step(time, scans)
        ids[order] = mot.last_decision.det_track_id
        if keep_paths:
            c = tracks.confirmed_mask & (tracks.detections >= 0)
            rows.append(
                np.column_stack(
                    [tracks.ids[c], np.full(int(c.sum()), time), tracks.states[c][:, :3]]
                )
            )
    wall = clock.perf_counter() - start
    return ids, mot, paths_of(rows), wall


def paths_of(rows: list[np.ndarray]) -> dict[int, np.ndarray]:
    """Rows of (id, time, position...) over the scans as {id: (k, 1 + dim) time, position}."""
    if not rows:
        return {}
    a = np.concatenate(rows)
    if not len(a):
        return {}
    a = a[np.lexsort((a[:, 1], a[:, 0]))]
    cut = np.flatnonzero(np.diff(a[:, 0]) != 0) + 1
    return {int(p[0, 0]): p[:, 1:] for p in np.split(a, cut)}


def score_row(label, ident, ids, t, made, wall):
    s = identity_scores(ident, ids, t)
    return (
        f"| {label} | {s.overall_purity:.4f} | {s.overall_completeness:.4f} |"
        f" {s.total_id_switches} | {s.total_fragmentations} | {made} | {wall:.1f} |"
    )


HEADER = (
    "| strategy | purity | completeness | ID switches | fragmentations | tracks | track [s] |\n"
    "|---|---|---|---|---|---|---|"
)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", type=Path, default=DATA)
    ap.add_argument("--strategy", default="gnn-assoll", help="one of " + ", ".join(STRATEGIES))
    ap.add_argument("--window", type=float, default=1.0, help="scan window W [s]")
    ap.add_argument("--hours", type=float, default=None, help="track only the first H hours")
    ap.add_argument("--tune", action="store_true", help="the first-hour grid (gnn-assoll)")
    ap.add_argument("--grid", help="only these rows of the grid (indices, comma separated)")
    ap.add_argument("--md", type=Path, help="also write the output to this file")
    ap.add_argument("--save", type=Path, help="save the track id of every report (.npz)")
    args = ap.parse_args(argv)
    out = []

    def say(line=""):
        print(line, flush=True)
        out.append(line)

    t_read = clock.perf_counter()
    reports, frame, z = load(args.data)
    t_read = clock.perf_counter() - t_read
    t, ident = reports.time, reports.identity
    if args.hours is not None:
        keep = t < t[0] + 3600.0 * args.hours
        t, ident, z = t[keep], ident[keep], z[keep]
    volume = extent(z)
    scans = scans_window(t, args.window)
    sizes = np.array([s.size for s in scans])
    say(
        f"{t.size} reports of {np.unique(ident).size} aircraft over"
        f" {(t[-1] - t[0]) / 3600:.2f} h; {int(np.isnan(z[:, 2]).sum())} without altitude"
        f" (2-D); read and projected in {t_read:.2f} s"
    )
    say(
        f"window {args.window:g} s: {len(scans)} scans of {sizes.min()}-{sizes.max()} reports"
        f" (median {np.median(sizes):.0f}); {merged_reports(t, ident, args.window)} reports"
        " share a scan with another report of their aircraft"
    )

    if args.tune:
        hour = t < t[0] + 3600.0
        th, zh, ih = t[hour], z[hour], ident[hour]
        sh = scans_window(th, args.window)
        vh = extent(zh)
        base = Config()
        grid = [
            replace(base, q=1.0),
            replace(base, r_xy=15.0, q=1.0),
            replace(base, r_xy=100.0, q=1.0),
            replace(base, q=0.1),
            base,
            replace(base, q=30.0),
            replace(base, r_xy=100.0),
            replace(base, r_xy=100.0, q=30.0),
            replace(base, velocity_std=30.0),
            replace(base, velocity_std=300.0),
            replace(base, delete_misses=5),
            replace(base, delete_misses=30),
        ]
        if args.grid is not None:
            grid = [grid[int(i)] for i in args.grid.split(",")]
        say("\nfirst-hour grid, gnn-assoll\n")
        say(
            "| R std east/north [m] | q | velocity std | delete misses | purity | completeness"
            " | ID switches | fragmentations | tracks | track [s] |"
        )
        say("|---|---|---|---|---|---|---|---|---|---|")
        for c in grid:
            ids, _, _, wall = run("gnn-assoll", c, th, zh, sh, vh)
            row = score_row("", ih, ids, th, np.unique(ids[ids >= 0]).size, wall)
            say(f"| {c.r_xy:g} | {c.q:g} | {c.velocity_std:g} | {c.delete_misses}" + row[1:])
    else:
        cfg = Config()
        ids, mot, paths, wall = run(args.strategy, cfg, t, z, scans, volume)
        made = np.unique(ids[ids >= 0]).size
        say(
            f"\nconfig: 3-D CV q {cfg.q:g} m^2/s^3,"
            f" R diag({cfg.r_xy:g}^2, {cfg.r_xy:g}^2, {cfg.r_z:g}^2) m^2,"
            f" velocity std {cfg.velocity_std:g} m/s, P_D {cfg.p_d}, 2-of-3 confirmation,"
            f" {cfg.delete_misses} misses to delete, gate = birth gate {cfg.gate}\n"
        )
        say(HEADER)
        say(score_row(args.strategy, ident, ids, t, made, wall))
        say(f"\nwall: read {t_read:.2f} s, track {wall:.2f} s")
        if args.save:
            np.savez(args.save, ids=ids)
    if args.md:
        args.md.write_text("\n".join(out) + "\n")


if __name__ == "__main__":
    sys.exit(main())
