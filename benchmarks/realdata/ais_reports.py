"""The Solent AIS reports tracked with their identities hidden, scored against the MMSIs.

    python benchmarks/realdata/ais_reports.py [--strategies gnn-maha,gnn-assoll,mht,jpda]
        [--windows 1,10] [--budget 300] [--check gnn-assoll] [--motion imm|cv] [--tune]
        [--tune-birth] [--tune-damping] [--birth-rest W] [--birth-rest-std S] [--md FILE]
        [--save FILE.npz]

What it measures: 18,620 AIS position reports of 91 ships over 84 minutes
(``../shared/realdata/stonesoup_demos/SolentAIS_20160112_130211.csv``, read with
:func:`tracker.formats.surveillance.read_ais_csv`, three identical repeats dropped by the
reader) are projected into the east-north plane of a :class:`tracker.geodetic.LocalFrame` at
the reports' median and fed to a :class:`tracker.Tracker` without their MMSI. The track each
report went into (``Tracker.last_decision.det_track_id``) is scored against the MMSI with
:func:`tracker.metrics.identity_scores` (purity, completeness, ID switches, fragmentations).

Two ways of feeding an asynchronous stream to a scan engine:

* ``reports``: report by report. One ``Tracker.step(t, [detection])`` per report time, so each
  prediction is over the report's own dt. Reports that carry the *same* time (2,466 of the
  15,958 report times hold 2-4 reports) go into one scan at that time: the tracker cannot look
  at the identity to split them, and a scan of several reports is what a step is (at most one
  detection per target: the reader refuses two different reports of one ship at one time and
  drops identical repeats, so this holds here without looking).
* ``window W``: every report in [t0 + kW, t0 + (k+1)W) in one scan, stepped at the time of the
  window's last report. ``Tracker.step`` predicts every track to the one scan time and does not
  read ``Detection.time`` (the field is carried along only), so a report taken earlier in the
  window is treated as if taken at the scan time: an error of up to speed x W (14 m/s x 1 s at
  the 99th percentile of the speeds). The engine's assumption, at most one detection per target
  per scan, holds only while W is below a ship's shortest reporting interval (about 2 s here);
  the script counts the windows that break it (using the identities, for the report only).

Tracker configuration (the defaults of ``Config``; ``--tune`` reruns the grid on the first
half of the recording's time that chose them: gnn-assoll, report by report; the tracker is
causal, but its densities and P_D are per scan of the run tracked (below), so the first-half
columns of the full runs are close to the first-half runs, not the same: with the birth model,
0.970 / 0.968 against 0.972 / 0.974):

* every report is a measurement of the position and the velocity (``xy-vxvy``,
  :data:`tracker.filters.measurement.XY_VXVY`): its speed and course over ground, turned
  into the frame's axes with their covariance by ``Reports.ground_velocity`` (speed std
  0.1 m/s, AIS's 0.1 kt steps; course std 3 deg; the reports' consecutive velocities differ by
  0.08-0.35 m/s robust std over 2-6 s). A report with a speed and no course (1,027, nearly all
  at rest) is a velocity of zero with the covariance of that speed in any direction.
  ``--positions-only`` leaves the velocity out;
* the position std is 3 m for a report at rest (speed < 0.3 m/s) and 8 m under way
  (isotropic). Measured on the data: a moored ship's reports scatter by about 1 m per axis;
  under way the position after a constant-velocity step of 2-12 s from the previous report
  misses by 3-4.5 m robust std along the course (a report's position is older or newer than
  its time stamp) and 1.4 m across, with heavy tails. On the first half 10 m everywhere (the
  value before the velocity measurement) costs purity (0.903), 3 m everywhere completeness
  (0.904);
* IMM tracks of three constant-velocity models (``--motion cv``: one, q = 0.01): moored or at
  anchor, q = 1e-4 m^2/s^3 (14 m of drift over a 3-minute reporting gap); under way, q = 0.1
  (a harbour ferry's turns); turning, q = 2 (a ship's sharp turn in harbour, 10 deg/s and more);
  mean sojourns 3600 s, 600 s and 30 s. The shorter sojourns of the positions-only
  configuration (300 s and 60 s) give a moored ship's 3-minute prediction a 45 % share of the
  under-way model, whose 440 m spread takes its neighbours' reports. The third model was added
  after the whole recording had been scored with the first two (chosen on the first half), for
  the sharp turns seen in the second half's losses (235061621 turns from course 171 to 11 deg
  in 13 s at 3 m/s). The whole recording scores better with it (docs/surveillance.md), but
  that ship's track still breaks in the turn (three times with two models); where the gain
  comes from was not traced. So the whole-recording figures of the three models are
  not those of a configuration chosen on the first half alone; on the first half the third
  model scores 0.952 / 0.967 against the two models' 0.958 / 0.969;
* the under-way and turning models' velocities mean-reverting (Ornstein-Uhlenbeck models,
  :class:`tracker.OrnsteinUhlenbeck`, k = 1/tau with the same q): correlation times 1000 s and
  30 s, so that a coasting track's velocity spread stays below sqrt(q tau / 2), 7 m/s under way
  and 5.5 m/s turning (constant velocity's grows as q dt: 45 m/s for the turning model after
  1000 s of silence, whose gate then covers kilometres and keeps other ships' reports from
  starting tracks). Chosen on the first half with ``--tune-damping`` (gnn-assoll, report by
  report, :data:`DAMPING_GRID`; the best mean of purity and completeness, 0.9735 / 0.9796
  against 0.9718 / 0.9735 for constant velocity; 500 s and 2000 s under way within 1e-4 of
  it), after the whole recording had been traced (docs/surveillance.md). ``--tune-damping``
  prints that grid;
* one-point initiation, position std 1000 m and velocity std 1 m/s: the report's own position
  and velocity fix the new track's;
* a cooperative sensor: there are no false reports (the one corrupt longitude aside) and a
  report of one ship says nothing about the others, so the per-scan P_D is low and a miss
  costs ln(1 - P_D) ~ 0. Densities with ``AssociationParams.from_rates``: the region of
  measurement space is the reports' extent (47 km x 40 km) times a velocity region of
  [-15, 15]^2 m/s (900 (m/s)^2; the measurement has four entries, so the densities are per
  m^2 per (m/s)^2), one false report per file and 91 first reports of new ships per file,
  divided by the number of scans; P_D per scan is chosen so that the score logic's default
  drop (6.9) takes ``silence`` = 1800 s of silence: P_D = 6.9 / (1800 s x scans per second),
  1.2e-3 report by report (the same P_D per second in every mode). ``from_rates`` takes
  births per scan and multiplies them by P_D (a new target is seen with P_D); the 91 are
  reports already seen, so births_per_scan is 91 / scans / P_D and beta_NT = 91 / scans / V
  (3.3e-15 per m^2 (m/s)^2 report by report). With 91 / scans as births (``first_reports=
  False``, the density before), beta_NT was 4.1e-18, below beta_FD (3.7e-17): a new ship's
  report was nine times likelier false than new, and a broad track's tail took it (the first
  report of 235012040 at 37 s: ln of the mixture density -28.8 against ln(beta_NT / P_D)
  -33.3, the track 320 m away). On the first half, three models: 0.955 / 0.973 with the first
  reports' density against 0.952 / 0.967;
* a birth model (:class:`tracker.lifecycle.birth.VelocityMixtureBirth`, ``Tracker(birth_model=
  ...)``): a new ship's velocity is "at rest", N(0, 0.1^2 I) m/s, with weight 0.25 and uniform
  over the 900 (m/s)^2 with weight 0.75, so each report has its own beta_NT,j = beta_NT (0.75 +
  0.25 x 900 N(v; 0, 0.1^2 I + R_v)): 1,800 times beta_NT for a report at rest (R_v = 0.1^2 I),
  0.75 times for one under way. Without it a moored ship's first report (v = 0 +- 0.1 m/s) was
  no likelier new than any and went into a neighbour's broad tentative track
  (docs/surveillance.md). Chosen on the first half with ``--tune-birth`` (gnn-assoll, report by
  report, the configuration above; weights 0.25, 0.5, 0.75, 0.9 times std 0.1, 0.3 m/s, and no
  model): the best mean of purity and completeness, 0.25 / 0.1 m/s at 0.972 / 0.974 (no model:
  0.955 / 0.973; ID switches 65 against 149), which also has the best smaller of the two. The
  larger weights raise purity (0.979 / 0.961 at 0.9 / 0.1) and cost completeness; std 0.3 m/s
  was worse than 0.1 at the weights 0.25 and 0.5. The first half's first reports (84 ships)
  are at rest for 58, but most of them are the ships present at the start, not new ones.
  ``--birth-rest 0`` leaves the model out. ``--free-births`` drops the birth gate with it
  (``Tracker(birth_gate=None)``; not for gnn-maha), a change made after the whole recording
  had been scored with the model: traced there under gnn-assoll, 453 reports (260 at rest,
  against 15 without the model) updated no track and started none: each lay inside the birth
  gate of a confirmed track without a report, whose likelihood the report's beta_NT,j beat, so
  the hypothesis labelled it new and the gate refused the track (123 inside its own ship's
  moored track, whose prediction had spread; 330 inside another ship's). Two changes were
  tried on the first half: no birth gate, 0.972 / 0.979 (ID switches 98, fragmentations 0,
  against 0.972 / 0.974, 65 and 17 with the gate), and such a report re-acquired by the
  missed track with new impossible inside its gate, 0.953 / 0.968 (185 ID switches). The
  first scored better on the first half but worse on the whole recording (docs/surveillance.md:
  a moored ship's report beats its own spread track and starts a duplicate that takes over),
  so it was not the default. With the mean-reverting velocities (below) it is: on the first
  half (``--tune-birth``, weight 0.25, std 0.1) no birth gate has the better mean of purity and
  completeness under gnn-assoll (0.9729 / 0.9842 against 0.9735 / 0.9796 with the gate) and
  under the mht (0.9731 / 0.9839 against 0.9731 / 0.9807); ``--no-free-births`` keeps the
  gate;
* ``ScoreLogic.from_params`` (Wald alpha 1e-6, beta 1e-3: confirmation after two reports)
  inside ``CovarianceLimit`` (1e7 m^2): a time-based deletion (the engine's logics count
  scans, not seconds); 1e5 was no better on the first half (0.959 / 0.957);
* the birth gate, where there is one (gnn-maha, ``--no-free-births``), equals the assignment
  gate (0.9999): with one report per step every other confirmed track is "missed", and a report
  between the two gates would be neither assigned nor allowed to start a track (gate 0.999 was
  worse on the first half).

Every value above was chosen on the first half of the recording's time (``--tune`` prints
that grid; the choice: the best mean of purity and completeness, 3 m / 8 m at 0.958 / 0.969,
where 2 m / 10 m had the best smaller of the two, 0.961 / 0.961), then the whole recording
scored; the third IMM model and the first reports' density (``first_reports``) were added
after that (above). The birth model's weight and std were then chosen on the first half alone
(``--tune-birth``), with everything else as it was, before the whole recording was scored
with it; ``--free-births`` came after that whole-recording run (above), and became the
default when the first half chose it with the mean-reverting velocities.

The script also prints, from the identities (never shown to the tracker), how many reports
have another ship nearer than 15 / 30 / 50 m at their time: 8 % / 14 % / 20 %, ships alongside
each other or passing.

The corrupt report (line 8209: ship 245188000 at longitude 54.83 E, 3,600 km east) is kept and
tracked as whatever the tracker makes of it (it starts a track of its own: that track has one
report, its ship one report in another track).
"""

from __future__ import annotations

import argparse
import sys
import time as clock
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from tracker import H1, AssociationParams, ConstantVelocity, Detection, OrnsteinUhlenbeck, Tracker
from tracker.filters.imm import ImmModels
from tracker.filters.measurement import XY_VXVY
from tracker.formats.surveillance import read_ais_csv
from tracker.geodetic import LocalFrame
from tracker.lifecycle.birth import VelocityMixtureBirth
from tracker.lifecycle.history import CovarianceLimit
from tracker.lifecycle.one_point import OnePointInitiation
from tracker.lifecycle.score import ScoreLogic
from tracker.metrics.identity_scores import identity_scores

REPO = Path(__file__).resolve().parents[2]
DATA = REPO.parent / "shared" / "realdata" / "stonesoup_demos" / "SolentAIS_20160112_130211.csv"
#: s: the velocity correlation times of the under-way and turning models (``--tune-damping``)
TAU_WAY, TAU_TURN = 1000.0, 30.0
#: the first-half grid of ``--tune-damping``: (tau_way, tau_turn), None for constant velocity
DAMPING_GRID = (
    (None, None),
    (None, 30.0),
    (2000.0, 30.0),
    (1000.0, 30.0),
    (500.0, 30.0),
    (200.0, 30.0),
    (1000.0, None),
    (1000.0, 100.0),
    (1000.0, 60.0),
    (1000.0, 10.0),
)


@dataclass(frozen=True)
class Config:
    q: float = 0.1  # m^2/s^3, under way (cv alone, first-half grid: 1e-3, 1e-2)
    velocity_std: float = 1.0  # m/s, one-point initiation's prior (the report measures it)
    silence: float = 1800.0  # s of silence the score logic's drop takes (through P_D)
    max_var: float = 1e7  # m^2, CovarianceLimit
    gate: float = 0.9999  # assignment gate = birth gate
    #: "cv", or "imm": constant-velocity models moored (q_slow), under way (q), turning (q_turn)
    motion: str = "imm"
    q_slow: float = 1e-4  # m^2/s^3, the IMM's moored model
    #: s, the IMM's mean time per model (moored, under way, turning)
    sojourn: tuple[float, ...] = (3600.0, 600.0, 30.0)
    #: m^2/s^3: the IMM's third model, for sharp turns (None: the first two models only)
    q_turn: float | None = 2.0
    #: s: the velocity's correlation time of the under-way and the turning model, each then an
    #: Ornstein-Uhlenbeck model (tracker.OrnsteinUhlenbeck, k = 1/tau, the same q) whose
    #: velocity spread stays bounded over a coast (None: constant velocity)
    tau_way: float | None = TAU_WAY
    tau_turn: float | None = TAU_TURN
    #: the report's speed and course over ground as a measurement of the velocity (xy-vxvy);
    #: False: positions only
    velocity: bool = True
    r_rest: float = 3.0  # m, position std of a report at rest (speed < rest_speed)
    r_way: float = 8.0  # m, position std of a report under way
    rest_speed: float = 0.3  # m/s
    speed_std: float = 0.1  # m/s, speed over ground (AIS: 0.1 kt steps)
    course_std: float = 3.0  # deg, course over ground
    #: (m/s)^2: the velocities of new ships and false reports, uniform over [-15, 15]^2 m/s
    #: (the densities are per m^2 per (m/s)^2 when the reports measure the velocity)
    velocity_volume: float = 900.0
    #: beta_NT as the density of new ships' first reports (91 per file): from_rates'
    #: births_per_scan divided by P_D, which from_rates multiplies back in (False: 91 births
    #: per file each detected with the per-scan P_D, the density before)
    first_reports: bool = True
    #: a new ship's velocity prior (tracker.lifecycle.birth.VelocityMixtureBirth): weight
    #: ``birth_rest`` on "at rest", N(0, birth_rest_std^2 I), the rest uniform over
    #: ``velocity_volume`` as beta_NT assumes (0: no birth model, beta_NT for every report)
    birth_rest: float = 0.25
    birth_rest_std: float = 0.1  # m/s
    #: with the birth model, True: no birth gate (Tracker(birth_gate=None)), a report the
    #: hypotheses leave unexplained starts a track wherever it is; gnn-maha, whose assignment
    #: reads no density, keeps the gate. False (``--no-free-births``): the gate ``gate``
    free_births: bool = True


@dataclass(frozen=True)
class Measurements:
    """Every report as a measurement: ``z`` (N, 4) east, north, v_east, v_north and ``R``
    (N, 4, 4) of the ``xy-vxvy`` model where ``velocity`` (N,) holds, else the position
    (``z[:, :2]``, ``R[:, :2, :2]``) of H1."""

    z: np.ndarray
    R: np.ndarray
    velocity: np.ndarray

    def detections(self, idx, t):
        out = []
        for j in idx:
            if self.velocity[j]:
                out.append(Detection(self.z[j], self.R[j], XY_VXVY, float(t[j])))
            else:
                out.append(Detection(self.z[j, :2], self.R[j, :2, :2], H1, float(t[j])))
        return out


def measurements(ships, frame, cfg: Config) -> Measurements:
    """The reports' positions ``frame.to_enu`` with a position std of ``r_rest`` at rest and
    ``r_way`` under way (isotropic), and, with ``cfg.velocity``, their velocity over ground
    and its covariance (``Reports.ground_velocity``) for the reports that have a speed."""
    n = len(ships)
    pos = frame.to_enu(ships.lat, ships.lon)[:, :2]
    moving = ~(np.nan_to_num(ships.speed, nan=np.inf) < cfg.rest_speed)
    r = np.where(moving, cfg.r_way, cfg.r_rest)
    v, Cv = ships.ground_velocity(frame, cfg.speed_std, cfg.course_std)
    has_v = np.isfinite(v).all(axis=1) & cfg.velocity
    z = np.zeros((n, 4))
    z[:, :2] = pos
    z[has_v, 2:] = v[has_v]
    R = np.zeros((n, 4, 4))
    R[:, 0, 0] = R[:, 1, 1] = r**2
    R[has_v, 2:, 2:] = Cv[has_v]  # the rest is not read: those reports are positions only
    return Measurements(z, R, has_v)


def _moving(q: float, tau: float | None):
    """Constant velocity of density ``q``, or the Ornstein-Uhlenbeck model of correlation time
    ``tau`` with it."""
    return ConstantVelocity(q=q) if tau is None else OrnsteinUhlenbeck(1.0 / tau, q)


def motion_of(cfg: Config):
    if cfg.motion == "cv":
        return ConstantVelocity(q=cfg.q)
    models = [ConstantVelocity(q=cfg.q_slow), _moving(cfg.q, cfg.tau_way)]
    if cfg.q_turn is not None:  # a third model for sharp turns
        models.append(_moving(cfg.q_turn, cfg.tau_turn))
    return ImmModels(models, sojourn=list(cfg.sojourn), initial=[1.0 / len(models)] * len(models))


def load(path: Path):
    ships = read_ais_csv(path)
    frame = LocalFrame.centred(ships.lat, ships.lon)
    z = frame.to_enu(ships.lat, ships.lon)[:, :2]
    return ships, frame, z


def scans_reports(t: np.ndarray) -> list[np.ndarray]:
    """Report by report: one scan per distinct report time (reports sorted by time)."""
    cut = np.flatnonzero(np.diff(t) > 0) + 1
    return np.split(np.arange(t.size), cut)


def scans_window(t: np.ndarray, w: float) -> list[np.ndarray]:
    """All reports in [t0 + k w, t0 + (k+1) w) in one scan; empty windows are not stepped."""
    k = np.floor((t - t[0]) / w).astype(np.int64)
    cut = np.flatnonzero(np.diff(k) > 0) + 1
    return np.split(np.arange(t.size), cut)


def make_tracker(strategy: str, cfg: Config, n_scans: int, duration: float, area: float):
    """The configuration of the module docstring for a run of ``n_scans`` scans."""
    rate = n_scans / duration  # scans per second
    p_d = min(0.5, 6.9 / (cfg.silence * rate))
    params = AssociationParams.from_rates(
        volume=area * (cfg.velocity_volume if cfg.velocity else 1.0),
        false_per_scan=1.0 / n_scans,
        births_per_scan=91.0 / n_scans / (p_d if cfg.first_reports else 1.0),
        p_d=p_d,
        gate_probability=cfg.gate,
    )
    logic = CovarianceLimit(ScoreLogic.from_params(params), cfg.max_var)
    birth = None
    if cfg.velocity and cfg.birth_rest > 0.0:
        birth = VelocityMixtureBirth(cfg.velocity_volume, (cfg.birth_rest,), (cfg.birth_rest_std,))
    # no birth gate where the hypotheses weigh beta_NT,j against the track (not gnn-maha's
    # Mahalanobis assignment, which reads no density)
    free = birth is not None and cfg.free_births and strategy != "gnn-maha"
    return Tracker(
        birth_model=birth,
        motion=motion_of(cfg),
        strategy=strategy,
        params=params,
        lifecycle=logic,
        initiation=OnePointInitiation(position_std=1000.0, velocity_std=cfg.velocity_std),
        birth_gate=None if free else cfg.gate,
    )


def run(strategy, cfg, t, meas, scans, area, budget=None):
    """Track the scans of the reports' measurements ``meas``; returns the track id of every
    report, the tracks made, the wall time (None for the ids if ``budget`` seconds ran out)."""
    duration = float(t[-1] - t[0])
    mot = make_tracker(strategy, cfg, len(scans), duration, area)
    ids = np.full(t.size, -1, np.int64)
    start = clock.perf_counter()
    for k, idx in enumerate(scans):
        mot.step(float(t[idx[-1]]), meas.detections(idx, t))
        ids[idx] = mot.last_decision.det_track_id
        if budget is not None and k % 500 == 0 and clock.perf_counter() - start > budget:
            return None, k, clock.perf_counter() - start
    return ids, len(np.unique(ids[ids >= 0])), clock.perf_counter() - start


def agreement(a: np.ndarray, b: np.ndarray) -> float:
    """Share of the reports on which two runs make the same partition: each track of ``a``
    matched to the track of ``b`` holding most of its reports (-1 to -1)."""
    key = (a + 1) * (int(b.max()) + 2) + (b + 1)
    pairs, n = np.unique(key, return_counts=True)
    ta = pairs // (int(b.max()) + 2)
    best = {}
    for c, x in zip(n, ta, strict=True):
        best[x] = max(best.get(x, 0), c)
    return sum(best.values()) / a.size


def nearest_other(t, z, ident):
    """For every report, the distance to the nearest other ship at its time (each other ship's
    track linearly interpolated between its reports, within its first and last report)."""
    dmin = np.full(t.size, np.inf)
    for b in np.unique(ident):
        mb = ident == b
        tb = t[mb]
        if tb.size < 2:
            continue
        ok = (t >= tb[0]) & (t <= tb[-1]) & ~mb
        xb = np.interp(t[ok], tb, z[mb, 0])
        yb = np.interp(t[ok], tb, z[mb, 1])
        dmin[ok] = np.minimum(dmin[ok], np.hypot(xb - z[ok, 0], yb - z[ok, 1]))
    return dmin


def why(ship, t, z, ids, ships):
    """A short reason for a ship below 0.95."""
    m = ships.identity == ship
    tt, zz, tr = t[m], z[m], ids[m]
    n = int(m.sum())
    gaps = np.diff(tt)
    parts = []
    far = np.hypot(zz[:, 0], zz[:, 1]) > 100e3
    if far.any():
        parts.append(f"{int(far.sum())} corrupt report(s) >100 km away")
    if n <= 2:
        parts.append(f"only {n} report(s)")
    if gaps.size and np.median(gaps) > 60:
        parts.append(f"reports {np.median(gaps) / 60:.0f} min apart (max {gaps.max() / 60:.0f})")
    elif gaps.size and gaps.max() > 300:
        parts.append(f"a {gaps.max() / 60:.0f}-min silence")
    # nearest other ship (median over its reports of the distance to any other ship's report
    # within 60 s)
    other = ~m
    near = []
    for j in np.linspace(0, n - 1, min(n, 20)).astype(int):
        w = other & (np.abs(t - tt[j]) < 60)
        if w.any():
            near.append(np.min(np.hypot(*(z[w] - zz[j]).T)))
    if near and np.median(near) < 150:
        parts.append(f"another ship {np.median(near):.0f} m away")
    spd = np.nanmedian(ships.speed[m]) if np.isfinite(ships.speed[m]).any() else np.nan
    if np.isfinite(spd):
        parts.append(f"{spd:.1f} m/s")
    # where its reports went
    un, cnt = np.unique(tr, return_counts=True)
    shared = [u for u in un if u >= 0 and (ships.identity[ids == u] != ship).any()]
    parts.append(f"{un[un >= 0].size} tracks ({len(shared)} shared with other ships)")
    if (tr < 0).any():
        parts.append(f"{int((tr < 0).sum())} unassigned")
    return "; ".join(parts)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", type=Path, default=DATA)
    ap.add_argument("--strategies", default="gnn-maha,gnn-assoll,mht,jpda")
    ap.add_argument("--windows", default="1,10", help="window lengths W [s], comma separated")
    ap.add_argument("--budget", type=float, default=300.0, help="s per run before giving up")
    ap.add_argument(
        "--check",
        default="gnn-assoll",
        help="strategies whose tiny-window run is compared with report by report",
    )
    ap.add_argument("--tune", action="store_true", help="the first-half grid (gnn-assoll)")
    ap.add_argument(
        "--tune-birth", action="store_true", help="the first-half grid of the birth model"
    )
    ap.add_argument(
        "--tune-damping",
        action="store_true",
        help="the first-half grid of the moving models' velocity correlation times",
    )
    ap.add_argument(
        "--tune-strategy", default="gnn-assoll", help="the strategy of --tune-birth, --tune-damping"
    )
    ap.add_argument("--birth-weights", default="0.25,0.5,0.75,0.9")
    ap.add_argument("--birth-stds", default="0.1,0.3")
    ap.add_argument("--birth-rest", type=float, help="the birth model's weight at rest (0: none)")
    ap.add_argument("--birth-rest-std", type=float, help="the birth model's std at rest [m/s]")
    ap.add_argument(
        "--free-births",
        action=argparse.BooleanOptionalAction,
        help="no birth gate with the birth model (the default; --no-free-births keeps it)",
    )
    ap.add_argument("--md", type=Path, help="also write the tables to this file")
    ap.add_argument("--save", type=Path, help="save every run's track ids (.npz)")
    ap.add_argument("--motion", choices=("imm", "cv"), default="imm")
    ap.add_argument("--positions-only", action="store_true", help="leave out the speed and course")
    args = ap.parse_args(argv)

    ships, frame, z = load(args.data)
    t = ships.time
    ident = ships.identity
    near = np.hypot(z[:, 0], z[:, 1]) < 100e3
    lo, hi = z[near].min(axis=0), z[near].max(axis=0)
    area = float(np.prod(hi - lo))
    half = t[0] + 0.5 * (t[-1] - t[0])
    out = []

    def say(line=""):
        print(line, flush=True)
        out.append(line)

    first = t < half
    tf, sf = t[first], ships.take(first)

    def first_half(strategy, c):
        """The first half's reports tracked by ``strategy`` under ``c``: the table cells of
        purity, completeness, ID switches, fragmentations and tracks, and the wall time [s]."""
        ids, made, wall = run(strategy, c, tf, measurements(sf, frame, c), scans_reports(tf), area)
        sc = identity_scores(ident[first], ids, tf)
        cells = (
            f"{sc.overall_purity:.4f} | {sc.overall_completeness:.4f} | {sc.total_id_switches}"
            f" | {sc.total_fragmentations} | {made}"
        )
        return cells, wall

    say(
        f"{len(ships)} reports of {np.unique(ident).size} ships over {(t[-1] - t[0]) / 60:.1f} min,"
        f" {ships.dropped.size} identical repeats dropped by the reader (lines"
        f" {', '.join(map(str, ships.dropped))}); {int((~near).sum())} report(s) over 100 km"
        f" from the frame's origin kept (line(s) {', '.join(map(str, ships.line[~near]))});"
        f" region {(hi - lo)[0] / 1e3:.1f} x {(hi - lo)[1] / 1e3:.1f} km"
    )
    dmin = nearest_other(t, z, ident)
    say(
        "reports with another ship nearer than 15 / 30 / 50 m at their time:"
        + " /".join(
            f" {int((dmin < r).sum())} ({(dmin < r).mean():.1%},"
            f" {np.unique(ident[dmin < r]).size} ships)"
            for r in (15, 30, 50)
        )
    )
    cfg = Config() if args.motion == "imm" else Config(motion="cv", q=1e-2)
    if args.positions_only:
        cfg = replace(cfg, velocity=False)
    if args.birth_rest is not None:
        cfg = replace(cfg, birth_rest=args.birth_rest)
    if args.birth_rest_std is not None:
        cfg = replace(cfg, birth_rest_std=args.birth_rest_std)
    if args.free_births is not None:
        cfg = replace(cfg, free_births=args.free_births)

    if args.tune_birth:
        # the first reports of the ships that appear in the first half, at rest or not (the
        # identities used to choose the prior's weight only, as the position errors above)
        _, first_idx = np.unique(ident[first], return_index=True)
        spd = np.nan_to_num(sf.speed[first_idx], nan=np.inf)
        say(
            f"\nfirst half: {first_idx.size} ships, {int((spd < cfg.rest_speed).sum())} of them"
            f" first at rest (< {cfg.rest_speed:g} m/s)"
        )
        say(f"\nfirst-half grid of the birth model, {args.tune_strategy}, report by report\n")
        say(
            "| at rest: weight | std [m/s] | birth gate | purity | completeness | IDSW | frag"
            " | tracks | wall [s] |"
        )
        say("|---|---|---|---|---|---|---|---|---|")
        # the weights and stds with the birth gate, then the chosen one without it (--free-births)
        grid = [replace(cfg, birth_rest=0.0)] + [
            replace(cfg, birth_rest=w, birth_rest_std=sd, free_births=False)
            for w in (float(x) for x in args.birth_weights.split(","))
            for sd in (float(x) for x in args.birth_stds.split(","))
        ]
        grid.append(replace(cfg, free_births=True))
        for c in grid:
            cells, wall = first_half(args.tune_strategy, c)
            say(
                f"| {c.birth_rest:g} | {c.birth_rest_std:g}"
                f" | {'no' if c.birth_rest > 0 and c.free_births else 'yes'}"
                f" | {cells} | {wall:.1f} |"
            )
        if args.md:
            args.md.write_text("\n".join(out) + "\n")
        return

    if args.tune_damping:
        say(f"\nfirst-half grid of the velocity correlation times, {args.tune_strategy}\n")
        say(
            "| tau under way [s] | tau turning [s] | purity | completeness | IDSW | frag | tracks |"
        )
        say("|---|---|---|---|---|---|---|")
        for tau_way, tau_turn in DAMPING_GRID:
            # with the birth gate, as they were chosen (no birth gate was chosen after them)
            c = replace(cfg, tau_way=tau_way, tau_turn=tau_turn, free_births=False)
            cells, _ = first_half(args.tune_strategy, c)
            say(f"| {tau_way or 'cv'} | {tau_turn or 'cv'} | {cells} |")
        if args.md:
            args.md.write_text("\n".join(out) + "\n")
        return

    if args.tune:
        say("\nfirst-half grid, gnn-assoll, report by report\n")
        say(
            "| motion | velocity | r rest / under way [m] | sojourn [s] | q (turn)"
            " | velocity volume | max var [m^2] | purity | completeness | IDSW | frag | tracks"
            " | wall [s] |"
        )
        say("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        # the two models and the density of new ships the first half chose from
        two = replace(
            cfg, q_turn=None, sojourn=(3600.0, 600.0), first_reports=False, birth_rest=0.0
        )
        old = replace(two, velocity=False, r_rest=10.0, r_way=10.0, sojourn=(300.0, 60.0))
        grid = [
            old,  # the positions-only configuration before the velocity measurement
            replace(two, velocity=False),
            replace(old, velocity=True, velocity_volume=1.0),
            replace(old, velocity=True, velocity_volume=1.0, r_rest=3.0, r_way=3.0),
            replace(two, velocity_volume=1.0, r_way=3.0),
            replace(two, velocity_volume=1.0, r_way=6.0),
            replace(two, r_way=6.0),
            two,
            replace(two, r_rest=2.0, r_way=10.0),
            replace(two, q=0.3),
            replace(two, max_var=1e5),
            replace(two, motion="cv", q=1e-2),
            # added after the whole recording was scored (the module docstring): the third
            # model, then the first reports' density, then the birth model (--tune-birth)
            replace(cfg, first_reports=False, birth_rest=0.0),
            replace(cfg, birth_rest=0.0),
            cfg,
        ]
        for c in grid:
            cells, wall = first_half("gnn-assoll", c)
            say(
                f"| {c.motion}{', first reports' if c.first_reports else ''}"
                f"{f', birth {c.birth_rest:g} / {c.birth_rest_std:g}' if c.birth_rest else ''}"
                f" | {'yes' if c.velocity else 'no'} | {c.r_rest:g} / {c.r_way:g}"
                f" | {' / '.join(f'{x:g}' for x in c.sojourn)} | {c.q:g}"
                f"{'' if c.q_turn is None else f' ({c.q_turn:g})'} |"
                f" {c.velocity_volume if c.velocity else '-'} | {c.max_var:g} |"
                f" {cells} | {wall:.1f} |"
            )
        return

    windows = [float(w) for w in args.windows.split(",") if w]
    modes = [("reports", scans_reports(t))]
    modes += [(f"window {w:g} s", scans_window(t, w)) for w in windows]
    # the equivalence check: a window shorter than the shortest gap between report times
    gap = float(np.min(np.diff(np.unique(t))))
    w0 = 0.5 * gap
    say(
        f"\nconfig: {cfg.motion}, q {cfg.q:g} (moored model {cfg.q_slow:g}) m^2/s^3,"
        f" turning model {cfg.q_turn}, velocity correlation times {cfg.tau_way} / {cfg.tau_turn}"
        " s (under way / turning; None: constant velocity),"
        f" sojourn {' / '.join(f'{x:g}' for x in cfg.sojourn)} s,"
        f" position std {cfg.r_rest:g} m at"
        f" rest (< {cfg.rest_speed:g} m/s), {cfg.r_way:g} m under way,"
        + (
            f" speed and course as a measurement (std {cfg.speed_std:g} m/s, {cfg.course_std:g}"
            f" deg), velocity volume {cfg.velocity_volume:g} (m/s)^2,"
            if cfg.velocity
            else " positions only,"
        )
        + f" initiation velocity std {cfg.velocity_std:g} m/s,"
        f" score logic (Wald 1e-6 / 1e-3) with P_D per scan from a {cfg.silence:g} s silence,"
        f" CovarianceLimit {cfg.max_var:g} m^2, gate = birth gate {cfg.gate}, "
        + (
            f"birth model: weight {cfg.birth_rest:g} at rest (std {cfg.birth_rest_std:g} m/s)"
            + (", no birth gate (but gnn-maha)" if cfg.free_births else "")
            if cfg.velocity and cfg.birth_rest > 0.0
            else "no birth model"
        )
    )
    for name, scans in modes:
        multi = 0
        for idx in scans:
            if idx.size > 1 and np.unique(ident[idx]).size < idx.size:
                multi += 1
        n = len(scans)
        p_d = min(0.5, 6.9 / (cfg.silence * n / (t[-1] - t[0])))
        say(f"{name}: {n} scans, P_D per scan {p_d:.2e}, {multi} scans with >1 report of one ship")

    meas = measurements(ships, frame, cfg)
    second = t >= half
    rows, results = [], {}
    for strategy in args.strategies.split(","):
        for name, scans in modes:
            ids, made, wall = run(strategy, cfg, t, meas, scans, area, budget=args.budget)
            if ids is None:
                rows.append(
                    f"| {strategy} | {name} | stopped after {made} of {len(scans)} scans"
                    f" ({wall:.0f} s) | | | | | | | | | |"
                )
                print(rows[-1], flush=True)
                continue
            results[strategy, name] = ids
            sa = identity_scores(ident, ids, t)
            s1 = identity_scores(ident[~second], ids[~second], t[~second])
            s2 = identity_scores(ident[second], ids[second], t[second])
            rows.append(
                f"| {strategy} | {name} | {sa.overall_purity:.4f} | {sa.overall_completeness:.4f}"
                f" | {s1.overall_purity:.4f} | {s1.overall_completeness:.4f}"
                f" | {s2.overall_purity:.4f} | {s2.overall_completeness:.4f}"
                f" | {sa.total_id_switches} | {sa.total_fragmentations} | {made} | {wall:.1f} |"
            )
            print(rows[-1], flush=True)
        # the equivalence check for this strategy
        if (strategy, "reports") in results and strategy in args.check.split(","):
            ids, _, _ = run(strategy, cfg, t, meas, scans_window(t, w0), area, budget=args.budget)
            if ids is not None:
                ref = results[strategy, "reports"]
                same = np.array_equal(ids, ref)
                say(
                    f"{strategy}: windows of {w0:.3f} s (half the shortest gap between report"
                    f" times) give {'the same' if same else 'DIFFERENT'} track ids as report by"
                    " report" + ("" if same else f" (agreement {agreement(ids, ref):.4f})")
                )
            else:
                say(f"{strategy}: the tiny-window check ran out of its {args.budget:g} s budget")
        if (strategy, "reports") in results:
            for name, _ in modes[1:]:
                if (strategy, name) in results:
                    say(
                        f"{strategy}: {name} against report by report: partition agreement"
                        f" {agreement(results[strategy, name], results[strategy, 'reports']):.4f}"
                    )

    say(
        "\n| strategy | mode | purity | completeness | purity, 1st half | completeness, 1st half"
        " | purity, 2nd half | completeness, 2nd half | ID switches | fragmentations | tracks"
        " | wall [s] |"
    )
    say("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        say(r)

    for (strategy, name), ids in results.items():
        if name != "reports":
            continue
        sa = identity_scores(ident, ids, t)
        low = np.flatnonzero(sa.completeness < 0.95)
        say(f"\n{strategy}, report by report: {low.size} ships with completeness < 0.95")
        for g in low:
            ship = sa.identities[g]
            say(
                f"- {ship}: completeness {sa.completeness[g]:.3f} of {sa.identity_reports[g]}"
                f" reports, {sa.id_switches[g]} ID switches: " + why(ship, t, z, ids, ships)
            )
        bad = np.flatnonzero((sa.purity < 0.95) & (sa.track_reports > 1))
        say(f"{strategy}, report by report: {bad.size} tracks (of >1 report) with purity < 0.95")
        for k in bad:
            tid = sa.track_ids[k]
            m = ids == tid
            who, cnt = np.unique(ident[m], return_counts=True)
            o = np.argsort(-cnt)
            say(
                f"- track {tid}: purity {sa.purity[k]:.3f} of {sa.track_reports[k]}: "
                + ", ".join(f"{who[i]} x{cnt[i]}" for i in o[:4])
            )
    if args.save:
        np.savez(args.save, **{f"{k[0]}|{k[1]}": v for k, v in results.items()})
    if args.md:
        args.md.write_text("\n".join(out) + "\n")


if __name__ == "__main__":
    sys.exit(main())
