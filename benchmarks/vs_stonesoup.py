"""Our strategies and Stone Soup's GNN and JPDA trackers on the same detections, scored identically.

    BENCH_VENV/bin/python benchmarks/vs_stonesoup.py [--sizes 10,50,200] [--seeds 3]
        [--frames 100] [--frames-200 30] [--clutter | --no-clutter]
        [--strategies gnn-maha,gnn-assoll,mht,jpda] [--stonesoup gnn,gnn-assoll,jpda]
        [--json FILE]
    BENCH_VENV/bin/python benchmarks/vs_stonesoup.py --load maneuvering [--seeds 5]
        [--first-seed 0] [--frames 100] [--scenario FILE] [--strategies ...] [--motions imm,cv]
        [--stonesoup gnn,jpda] [--stonesoup-models ct-ekf,ct-ukf,cv] [--ct-q 5]
        [--ct-q-omega 0.01] [--cv-q 5] [--json FILE]
    BENCH_VENV/bin/python benchmarks/vs_stonesoup.py --load opensky [--seeds 5] [--first-seed 0]
        [--frames N] [--scenario FILE] [--strategies ...] [--motions scenario]
        [--stonesoup gnn,jpda] [--stonesoup-models cv-ekf,cv-ukf] [--cv-q 20] [--json FILE]

Needs Stone Soup (``pip install stonesoup``, 1.9.x) in the environment that runs it, next to the
tracker (``pip install -e .``). Stone Soup is a benchmark-only tool: it is not a dependency of
the package.

The loads, the tracker settings of our strategies and the scoring are those of
bench_quality.py (imported from it): the same seed gives the same detections to every tracker,
and every tracker's confirmed tracks after each frame are scored by the same function over the
second half of the frames. N = 200 runs ``--frames-200`` frames (default 30, scored over frames
15-29) because Stone Soup takes over a second per frame there (its JPDA about two).

``--stonesoup`` selects Stone Soup's trackers (rows ``stonesoup-gnn``, ``stonesoup-gnn-assoll``,
``stonesoup-jpda``). All are built from Stone Soup's own components, configured here:

* ``CombinedLinearGaussianTransitionModel`` of two ``ConstantVelocity(0.05)`` (Stone Soup's state
  order is [x, vx, y, vy]; positions are read from components 0 and 2);
* ``LinearGaussian`` measurement model, mapping (0, 2), R = diag(25, 25);
* ``KalmanPredictor`` / ``KalmanUpdater``;
* ``UpdateTimeStepsDeleter(5)``: a track without an update in its last 5 steps is deleted (5
  consecutive misses);
* ``MultiMeasurementInitiator(min_points=3)`` with its own ``GNNWith2DAssignment`` over a
  ``DistanceHypothesiser`` (``Mahalanobis``, ``missed_distance=3``) and
  ``UpdateTimeStepsDeleter(2)`` for the tracks it holds: a track is released (confirmed) at its
  third update, and a held track is dropped after two consecutive misses (the nearest to our
  3-of-4 confirmation: one miss allowed before confirmation). The prior state has zero velocity
  with std 10 / sqrt(3) m/s; the position and its covariance come from the detection
  (``SimpleMeasurementInitiator``). The held tracks see only the detections that the confirmed
  tracks left unassociated;
* the released tracks are the confirmed tracks.

``stonesoup-gnn``, ``MultiTargetTracker`` with

* ``DistanceHypothesiser`` with the ``Mahalanobis`` measure and ``missed_distance=3`` (a detection
  is a hypothesis when its Mahalanobis distance is below 3: the gate chi2.cdf(9, 2) of ours);
* data association ``GNNWith2DAssignment`` (Stone Soup's GNN solved as one 2-D assignment).
  Stone Soup's ``GlobalNearestNeighbour`` enumerates every joint hypothesis (the product of all
  tracks' hypotheses), which cannot finish at 50 or 200 targets; both compute the same global
  nearest neighbour (minimum total distance, missed distance 3).

``stonesoup-gnn-assoll``, Stone Soup's GNN tracker above with the paper's distance: the confirmed
tracks' ``DistanceHypothesiser`` replaced by ``tracker.interop.stonesoup.AssoLLHypothesiser``
(distance d2_AssoLL - (-2 ln max(beta_FD, beta_NT)), missed distance -2 ln(1 - P_D), the gate
of our strategies; docs/interop.md) with the P_D, beta_FD and beta_NT of our strategies on the
same load. Its initiator keeps the Mahalanobis GNN.

``stonesoup-jpda``, ``MultiTargetMixtureTracker`` with

* ``PDAHypothesiser`` with ``prob_gate`` = our gate chi2.cdf(9, 2) and the tracker settings of
  our strategies (bench_quality.py ``tracker_params``): on the clutter load
  ``clutter_spatial_density`` = clutter mean / area (20 / 4e6 m^-2) and ``prob_detect`` 0.9; on
  the no-clutter load 1e-9 m^-2 and 0.99 (the density cannot be 0: it divides the likelihoods);
* data association ``JPDAwithEHM`` (exact JPDA marginals by efficient hypothesis management,
  over the independent clusters of tracks);
* every track's state is the Gaussian-mixture reduction (``gm_reduce_single``) of its
  hypotheses (the missed detection and every gated detection) weighted by their marginals. The
  tracker records it as an update (which the deleter counts) when some detection's marginal
  exceeds the track's missed-detection marginal, and as a prediction otherwise; a detection
  whose marginal exceeds the missed-detection one for some track is associated and is not
  offered to the initiator.

ms per frame is the time of one ``next()`` of the tracker (association, update, deletion,
initiation); building Stone Soup's Detection objects is not included.

``--load maneuvering``: the detections of a scenario file (default
scenarios/maneuvering_imm.yaml: eight targets at about 120 m/s alternating straight legs with
3-5 g turns, R = 400 I m^2, P_D 0.9, 20 clutter per scan), simulated once per seed by
``tracker.simulation.simulate`` (what ``tracker run`` and ``tracker simulate`` simulate) and
handed to every tracker. Ours: each of ``--strategies`` with each model of ``--motions`` (names
of the scenario's ``tracker.motions``; default ``imm,cv``: the scenario's IMM of CV + CT and CV
alone), built by ``tracker.runner.build.build_tracker`` and stepped by
``tracker.runner.loop.track_frames`` as ``tracker run`` does (the scenario's gate, P_D, beta_FD,
beta_NT, lifecycle and initiation). Stone Soup (``--stonesoup gnn,jpda``, the two trackers
above), each with every filter of ``--stonesoup-models``:

* ``ct-ekf``: ``ConstantTurn(linear_noise_coeffs=(q, q), turn_noise_coeff=q_omega)`` (state
  [x, vx, y, vy, omega]) with ``ExtendedKalmanPredictor`` / ``ExtendedKalmanUpdater`` (Stone
  Soup's Jacobian of ConstantTurn is its finite difference);
* ``ct-ukf``: the same model with ``UnscentedKalmanPredictor`` / ``UnscentedKalmanUpdater``
  (Stone Soup's default alpha 0.5, beta 2, kappa 3 - n);
* ``cv``: two ``ConstantVelocity(q_cv)`` with ``KalmanPredictor`` / ``KalmanUpdater``.

q, q_omega and q_cv (``--ct-q``, ``--ct-q-omega``, ``--cv-q``) default to the scenario's own
single models (``tracker.motions`` ct: q = 5, q_omega = 0.01; cv: q = 5): ConstantTurn's Q is
the Q of our CoordinatedTurn with the same q and q_omega, ConstantVelocity's that of ours.
These are not Stone Soup's best values on that scenario: benchmarks/README.md gives the q and
q_omega chosen for it on other seeds (``--ct-q 100 --ct-q-omega 0.003``).
Everything else is the scenario's: R from the detections; ``missed_distance`` sqrt(chi2.ppf(gate,
2)) and ``prob_gate`` = the gate (0.999); the PDAHypothesiser's clutter density and P_D = the
sensor's beta_FD and P_D; ``UpdateTimeStepsDeleter(delete_misses)`` (4); the initiator as above
(released at its third update, a held track dropped after two consecutive misses) with the prior
velocity std and turn-rate std of the scenario's initiation (150 m/s, 0.1 rad/s).

Scored over every frame with the scenario's GOSPA (``metrics.gospa``: c = 100 m, p = 2;
alpha = 2), as ``tracker run`` scores it: per tracker the mean over frames and seeds (and the
standard error of the per-seed means), its localisation part and the missed targets and false
tracks per frame, distinct confirmed ids per run, and ms per frame (median over the seeds).

``--load opensky``: the detections of scenarios/realdata/opensky_radar_3d.yaml (the default
``--scenario`` of this load; its data, Stone Soup's demo file OpenSky_Plane_States.csv, must be
in ../shared/realdata beside the repository): the OpenSky aircraft within the coverage of a
simulated 3-D radar at (0, 0, 15) m in the local frame at London Heathrow, z = [range, azimuth,
elevation] with R = diag(2500 m^2, 6.85e-6 rad^2, 2.74e-5 rad^2), P_D 0.9, 20 false detections
per scan, 298 scans 4 s apart. The scenario is simulated once per seed by
``tracker.simulation.simulate`` and the same frames go to every tracker, as for ``--load
maneuvering``; 5 seeds (0-4) and every scan by default (``--frames`` keeps the first scans).
Ours: each of ``--strategies`` with the scenario's ``tracker`` block as it stands (its IMM of
3-D constant velocity and a coordinated turn in x-y with constant velocity in z, through the
EKF; gate 0.999, 3-of-4 confirmation, deletion after 4 misses, one-point initiation with
velocity std 300 m/s), built and stepped as ``tracker run`` does; ``--motions`` takes
``scenario`` (the scenario's ``tracker.motion``, the default) and names of its
``tracker.motions`` (``cv``). Stone Soup: the GNN and JPDA trackers of the maneuvering load
(``--stonesoup gnn,jpda``) on Stone Soup's own components:

* ``CombinedLinearGaussianTransitionModel`` of three ``ConstantVelocity(q)`` (state [x, vx, y,
  vy, z, vz]; positions read from components 0, 2, 4), q from ``--cv-q`` (default 20, below);
* ``CartesianToElevationBearingRange(ndim_state=6, mapping=(0, 2, 4))`` with
  ``translation_offset`` the radar's position and ``noise_covar`` the scenario's R reordered.
  Stone Soup's measurement is (elevation, bearing, range), ours (range, azimuth, elevation):
  a detection's z becomes [Elevation(el), Bearing(az), range]. Both take the azimuth / bearing
  as atan2(dy, dx), from +x towards +y, and the elevation from the x-y plane, positive up, so
  only the order differs. ``check_conventions`` converts 50 target detections both ways before
  every run (the truth position through our h and through Stone Soup's function; the detection
  through Stone Soup's inverse_function and our position_guess) and refuses to run when they
  differ (on seeds 0 and 100 they agree to 5e-16 relative and 5e-11 m);
* ``cv-ekf``: ``ExtendedKalmanPredictor`` / ``ExtendedKalmanUpdater``; ``cv-ukf``:
  ``UnscentedKalmanPredictor`` / ``UnscentedKalmanUpdater`` with alpha 0.5, beta 2, kappa 0 (our
  UKF's sigma points; Stone Soup's default kappa = 3 - n = -3 gave a centre weight of -7 and a
  covariance that was not positive definite within 60 scans, ending the run in a LinAlgError);
* ``missed_distance`` sqrt(chi2.ppf(0.999, 3)) = 4.033 and ``prob_gate`` 0.999 (the scenario's
  gate); the ``PDAHypothesiser``'s ``clutter_spatial_density`` the sensor's beta_FD in
  measurement space, 20 / (150 km x 2 pi x 61 degrees) = 1.993e-5 m^-1 rad^-2 (Stone Soup's
  likelihoods are in measurement space), ``prob_detect`` 0.9; ``UpdateTimeStepsDeleter(4)``;
  the ``MultiMeasurementInitiator`` above (released at its third update, a held track dropped
  after two consecutive misses; position and covariance from the detection through the radar
  model's inverse and Jacobian) with zero prior velocity of std 300 m/s per axis (the
  scenario's initiation).

Stone Soup's q was chosen on seeds 100-103 (not the scored seeds), its GNN through the EKF, the
first 75 scans: mean GOSPA per aircraft 67.97 / 65.36 / 63.98 / 66.27 m at q = 1 / 5 / 20 / 50
m^2/s^3 (``--first-seed 100 --seeds 4 --frames 75 --strategies '' --stonesoup gnn
--stonesoup-models cv-ekf --cv-q Q``), so q = 20 for all four Stone Soup trackers (the JPDA and
the UKF not tuned on their own).

Scored over every scan with the scenario's GOSPA on 3-D positions (c = 1 km, p = 2, alpha = 2):
GOSPA per aircraft is each scan's GOSPA divided by the number of aircraft in coverage at that
scan (14-23 at every scan), the mean over the scans, then over the seeds (with the standard
error of the per-seed means); also the plain mean GOSPA, missed aircraft and false tracks per
scan, distinct confirmed ids per run and ms per frame (median over the seeds). "never confirmed"
counts, over the seeds, the aircraft in coverage for at least 5 consecutive scans that no
confirmed track holds (GOSPA-assigned within c) at any scan, and lists their ICAO addresses.
"""

from __future__ import annotations

import argparse
import datetime
import math
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import bench_quality
import numpy as np
from bench_quality import (
    GATE,
    Load,
    Run,
    Runner,
    add_common_arguments,
    clutter_options,
    load_options,
    markdown,
    measure,
    ours,
    settings,
)
from common import write_json
from scipy.stats import chi2
from stonesoup.base import Property
from stonesoup.dataassociator.neighbour import GNNWith2DAssignment
from stonesoup.dataassociator.probability import JPDAwithEHM
from stonesoup.deleter.time import UpdateTimeStepsDeleter
from stonesoup.hypothesiser.distance import DistanceHypothesiser
from stonesoup.hypothesiser.probability import PDAHypothesiser
from stonesoup.initiator.simple import MultiMeasurementInitiator
from stonesoup.measures import Mahalanobis
from stonesoup.models.measurement.linear import LinearGaussian
from stonesoup.models.measurement.nonlinear import CartesianToElevationBearingRange
from stonesoup.models.transition.linear import (
    CombinedLinearGaussianTransitionModel,
    ConstantVelocity,
)
from stonesoup.models.transition.nonlinear import ConstantTurn
from stonesoup.predictor.kalman import (
    ExtendedKalmanPredictor,
    KalmanPredictor,
    UnscentedKalmanPredictor,
)
from stonesoup.reader.base import DetectionReader
from stonesoup.tracker.simple import MultiTargetMixtureTracker, MultiTargetTracker
from stonesoup.types.angle import Bearing, Elevation
from stonesoup.types.detection import Detection as SsDetection
from stonesoup.types.state import GaussianState, State, StateVector
from stonesoup.updater.kalman import (
    ExtendedKalmanUpdater,
    KalmanUpdater,
    UnscentedKalmanUpdater,
)

from tracker.metrics.association import holders
from tracker.metrics.gospa import GospaResult, gospa
from tracker.runner.build import build_tracker
from tracker.runner.loop import track_frames
from tracker.runner.variants import Variant, parse_variants
from tracker.simulation.scenario import Scenario, load_scenario
from tracker.simulation.simulate import simulate

HERE = Path(__file__).resolve().parent
MANEUVERING_SCENARIO = HERE.parent / "scenarios" / "maneuvering_imm.yaml"
OPENSKY_SCENARIO = HERE.parent / "scenarios" / "realdata" / "opensky_radar_3d.yaml"

EPOCH = datetime.datetime(2026, 1, 1)
Q = 0.05
R_VAR = 25.0
VELOCITY_STD = 10.0 / math.sqrt(3.0)
MISSED_DISTANCE = 3.0


class FrameReader(DetectionReader):
    """Yields prepared (timestamp, set of detections) frames."""

    frames: list = Property(doc="(timestamp, set of Detection) per frame")

    @DetectionReader.generator_method
    def detections_gen(self):
        yield from self.frames


def stone_soup_frames(load: Load, measurement_model, convert: Callable | None = None) -> list:
    """Stone Soup's (timestamp, set of Detection) frames of ``load``; ``convert`` maps one of
    our measurement vectors to Stone Soup's state vector (default: the same vector)."""
    if convert is None:

        def convert(z):
            return StateVector(np.asarray(z, float))

    out = []
    for t, dets in load:
        stamp = EPOCH + datetime.timedelta(seconds=t)
        out.append(
            (
                stamp,
                {
                    SsDetection(
                        convert(d.z),
                        timestamp=stamp,
                        measurement_model=measurement_model,
                    )
                    for d in dets
                },
            )
        )
    return out


def measurement_model() -> LinearGaussian:
    return LinearGaussian(ndim_state=4, mapping=(0, 2), noise_covar=np.diag([R_VAR] * 2))


def kalman(measurement: LinearGaussian) -> tuple[KalmanPredictor, KalmanUpdater]:
    transition = CombinedLinearGaussianTransitionModel([ConstantVelocity(Q), ConstantVelocity(Q)])
    return KalmanPredictor(transition), KalmanUpdater(measurement)


def distance_hypothesiser(
    predictor: KalmanPredictor, updater: KalmanUpdater, missed_distance: float = MISSED_DISTANCE
) -> DistanceHypothesiser:
    return DistanceHypothesiser(
        predictor, updater, measure=Mahalanobis(), missed_distance=missed_distance
    )


def initiator(
    predictor: KalmanPredictor,
    updater: KalmanUpdater,
    measurement: LinearGaussian,
    prior: GaussianState | None = None,
    missed_distance: float = MISSED_DISTANCE,
) -> MultiMeasurementInitiator:
    """The initiator of the Stone Soup trackers (module docstring); ``prior`` defaults to the
    standard load's (zero velocity, std 10 / sqrt(3) m/s)."""
    if prior is None:
        prior = GaussianState(
            StateVector([0.0, 0.0, 0.0, 0.0]),
            np.diag([0.0, VELOCITY_STD**2, 0.0, VELOCITY_STD**2]),
            timestamp=EPOCH,
        )
    return MultiMeasurementInitiator(
        prior_state=prior,
        measurement_model=measurement,
        deleter=UpdateTimeStepsDeleter(2),
        data_associator=GNNWith2DAssignment(
            distance_hypothesiser(predictor, updater, missed_distance)
        ),
        updater=updater,
        min_points=3,
    )


def stone_soup_tracker(
    frames: list, measurement: LinearGaussian, clutter: bool | None = None
) -> MultiTargetTracker:
    """Stone Soup's GNN tracker over prepared ``frames``; with ``clutter`` (True or False: the
    load's) its confirmed tracks' association uses the project's Asso-LL hypothesiser
    (tracker.interop.stonesoup) with our strategies' parameters on that load."""
    predictor, updater = kalman(measurement)
    if clutter is None:
        hypothesiser = distance_hypothesiser(predictor, updater)
    else:
        from tracker.interop.stonesoup import AssoLLHypothesiser

        hypothesiser = AssoLLHypothesiser(
            predictor, updater, params=bench_quality.tracker_params(clutter)
        )
    return MultiTargetTracker(
        initiator=initiator(predictor, updater, measurement),
        deleter=UpdateTimeStepsDeleter(5),
        detector=FrameReader(frames=frames),
        data_associator=GNNWith2DAssignment(hypothesiser),
        updater=updater,
    )


def jpda_settings(clutter: bool) -> tuple[float, float]:
    """(clutter_spatial_density, prob_detect) of Stone Soup's PDAHypothesiser: those of our
    strategies on the same load (bench_quality.tracker_params)."""
    params = bench_quality.tracker_params(clutter)
    return params.beta_fd, params.p_d


def stone_soup_jpda_tracker(
    frames: list, measurement: LinearGaussian, clutter: bool
) -> MultiTargetMixtureTracker:
    """Stone Soup's JPDA (EHM) tracker over prepared ``frames``."""
    predictor, updater = kalman(measurement)
    density, p_d = jpda_settings(clutter)
    hypothesiser = PDAHypothesiser(
        predictor=predictor,
        updater=updater,
        clutter_spatial_density=density,
        prob_detect=p_d,
        prob_gate=GATE,
    )
    return MultiTargetMixtureTracker(
        initiator=initiator(predictor, updater, measurement),
        deleter=UpdateTimeStepsDeleter(5),
        detector=FrameReader(frames=frames),
        data_associator=JPDAwithEHM(hypothesiser),
        updater=updater,
    )


def run_stone_soup(tracker, n_frames: int, position: tuple[int, ...] = (0, 2)) -> Run:
    """The confirmed tracks of a Stone Soup tracker after each of its ``n_frames`` frames (the
    state vector's ``position`` components), and the time of its ``next()`` calls."""
    ids: dict[str, int] = {}
    positions, id_lists, seconds = [], [], 0.0
    it = iter(tracker)
    for _ in range(n_frames):
        t0 = time.perf_counter()
        _, tracks = next(it)
        seconds += time.perf_counter() - t0
        tracks = list(tracks)
        positions.append(
            np.array(
                [np.asarray(trk.state_vector, float).ravel()[list(position)] for trk in tracks]
            ).reshape(-1, len(position))
        )
        id_lists.append(np.array([ids.setdefault(trk.id, len(ids)) for trk in tracks], np.int64))
    return Run(positions, id_lists, seconds)


def stone_soup(load: Load, clutter: bool) -> Run:
    """Stone Soup's GNN tracker over ``load`` (``clutter`` is not used: it has no P_D or
    clutter density)."""
    measurement = measurement_model()
    frames = stone_soup_frames(load, measurement)
    return run_stone_soup(stone_soup_tracker(frames, measurement), len(frames))


def stone_soup_assoll(load: Load, clutter: bool) -> Run:
    """Stone Soup's GNN tracker over ``load`` with the Asso-LL hypothesiser (module text)."""
    measurement = measurement_model()
    frames = stone_soup_frames(load, measurement)
    return run_stone_soup(stone_soup_tracker(frames, measurement, clutter), len(frames))


def stone_soup_jpda(load: Load, clutter: bool) -> Run:
    """Stone Soup's JPDA tracker over ``load``, with the clutter density and P_D of our
    strategies on the same load."""
    measurement = measurement_model()
    frames = stone_soup_frames(load, measurement)
    return run_stone_soup(stone_soup_jpda_tracker(frames, measurement, clutter), len(frames))


#: Stone Soup's trackers by their ``--stonesoup`` name
STONE_SOUP: dict[str, Runner] = {
    "gnn": stone_soup,
    "gnn-assoll": stone_soup_assoll,
    "jpda": stone_soup_jpda,
}


def stone_soup_names(text: str) -> list[str]:
    names = [s.strip() for s in text.split(",") if s.strip()]
    unknown = [s for s in names if s not in STONE_SOUP]
    if unknown:
        raise argparse.ArgumentTypeError(
            f"unknown Stone Soup tracker(s) {', '.join(unknown)}; choose from "
            f"{', '.join(STONE_SOUP)}"
        )
    return names


# The maneuvering load (``--load maneuvering``; module docstring).

#: Stone Soup's trackers of the maneuvering load
MANEUVERING_STONE_SOUP = ("gnn", "jpda")
#: Stone Soup's filters of the maneuvering load, by their ``--stonesoup-models`` name
STONE_SOUP_MODELS = {"ct-ekf": "ct, ekf", "ct-ukf": "ct, ukf", "cv": "cv, kf"}


class _Settings:
    """What the settings of Stone Soup's trackers on a scenario share: R, a gate probability
    over a measurement of ``dim`` entries, and their description for the JSON."""

    R: np.ndarray
    gate: float

    @property
    def missed_distance(self) -> float:
        """The Mahalanobis distance of the gate: sqrt(chi2.ppf(gate, n)), n = R's size."""
        return math.sqrt(float(chi2.ppf(self.gate, self.R.shape[0])))

    def describe(self) -> dict:
        out = {k: v for k, v in vars(self).items() if k != "R"}
        out["R"] = self.R.tolist()
        out["missed_distance"] = self.missed_distance
        return out


@dataclass(frozen=True)
class Maneuvering(_Settings):
    """The settings of Stone Soup's trackers on a scenario's detections (module docstring)."""

    R: np.ndarray  # (2, 2) measurement covariance [m^2]
    ct_q: float  # ConstantTurn's linear_noise_coeffs (q, q) [m^2/s^3]
    ct_q_omega: float  # ConstantTurn's turn_noise_coeff [rad^2/s^3]
    cv_q: float  # ConstantVelocity's noise_diff_coeff [m^2/s^3]
    gate: float  # gate probability
    p_d: float
    clutter_density: float  # [m^-2]
    delete_misses: int
    velocity_std: float  # prior velocity std of a new track [m/s]
    turn_rate_std: float  # prior turn-rate std of a new track [rad/s]


def maneuvering_settings(scenario: Scenario, frames: list, args: argparse.Namespace) -> Maneuvering:
    """Stone Soup's settings from the scenario (and the noise given on the command line)."""
    spec = scenario.tracker
    motions = getattr(spec, "motions", {})
    ct, cv = motions.get("ct"), motions.get("cv")
    ct_q = args.ct_q if args.ct_q is not None else (ct.q[0] if ct is not None else None)
    ct_q_omega = (
        args.ct_q_omega if args.ct_q_omega is not None else (ct.q_omega if ct is not None else None)
    )
    cv_q = args.cv_q if args.cv_q is not None else (cv.q if cv is not None else None)
    if ct is not None and ct.q[0] != ct.q[1] and args.ct_q is None:
        raise SystemExit("the scenario's ct model has q_x != q_y: give --ct-q")
    if None in (ct_q, ct_q_omega, cv_q):
        raise SystemExit(
            "the scenario's tracker.motions has no ct or cv model: give --ct-q, --ct-q-omega "
            "and --cv-q"
        )
    scans = [scan for f in frames for scan in f.scans if scan.size]
    if len({scan.sensor for f in frames for scan in f.scans}) != 1:
        raise SystemExit("--load maneuvering needs a scenario with one sensor")
    R = np.asarray(scans[0].R[0], float)
    if R.shape != (2, 2) or any(
        not np.array_equal(scan.R, np.broadcast_to(R, scan.R.shape)) for scan in scans
    ):
        raise SystemExit("--load maneuvering needs x-y detections with one R")
    params = scenario.association_params()
    lifecycle = spec.lifecycle
    if getattr(lifecycle, "deletion_window", lifecycle.delete_misses) != lifecycle.delete_misses:
        raise SystemExit("--load maneuvering needs a deletion after K consecutive misses")
    return Maneuvering(
        R=R,
        ct_q=float(ct_q),
        ct_q_omega=float(ct_q_omega),
        cv_q=float(cv_q),
        gate=params.gate_probability,
        p_d=params.p_d,
        clutter_density=params.beta_fd,
        delete_misses=lifecycle.delete_misses,
        velocity_std=spec.initiation.velocity_std,
        turn_rate_std=spec.initiation.turn_rate_std,
    )


def stone_soup_filter(name: str, m: Maneuvering) -> tuple:
    """(predictor, updater, measurement model, initiator's prior) of a ``--stonesoup-models``
    name (module docstring)."""
    v2, w2 = m.velocity_std**2, m.turn_rate_std**2
    if name == "cv":
        transition = CombinedLinearGaussianTransitionModel(
            [ConstantVelocity(m.cv_q), ConstantVelocity(m.cv_q)]
        )
        measurement = LinearGaussian(ndim_state=4, mapping=(0, 2), noise_covar=m.R)
        prior = GaussianState(StateVector([0.0] * 4), np.diag([0.0, v2, 0.0, v2]), timestamp=EPOCH)
        return KalmanPredictor(transition), KalmanUpdater(measurement), measurement, prior
    transition = ConstantTurn(
        linear_noise_coeffs=np.array([m.ct_q, m.ct_q]), turn_noise_coeff=m.ct_q_omega
    )
    measurement = LinearGaussian(ndim_state=5, mapping=(0, 2), noise_covar=m.R)
    prior = GaussianState(StateVector([0.0] * 5), np.diag([0.0, v2, 0.0, v2, w2]), timestamp=EPOCH)
    if name == "ct-ekf":
        return (
            ExtendedKalmanPredictor(transition),
            ExtendedKalmanUpdater(measurement),
            measurement,
            prior,
        )
    if name == "ct-ukf":
        return (
            UnscentedKalmanPredictor(transition),
            UnscentedKalmanUpdater(measurement),
            measurement,
            prior,
        )
    raise ValueError(f"unknown Stone Soup model {name!r}")


#: a tracker under test on the maneuvering load: the simulated frames -> its confirmed tracks
FrameRunner = Callable[[list], Run]


def stone_soup_maneuvering(kind: str, model: str, m: Maneuvering) -> FrameRunner:
    """Stone Soup's GNN (``kind`` "gnn") or JPDA ("jpda") tracker with filter ``model``."""

    def run(sim_frames: list) -> Run:
        predictor, updater, measurement, prior = stone_soup_filter(model, m)
        load = [(f.time, list(f.detections)) for f in sim_frames]
        frames = stone_soup_frames(load, measurement)
        tracker = scenario_tracker(kind, predictor, updater, measurement, prior, frames, m)
        return run_stone_soup(tracker, len(frames))

    return run


def scenario_tracker(kind: str, predictor, updater, measurement, prior, frames: list, m):
    """Stone Soup's GNN (``kind`` "gnn") or JPDA ("jpda") tracker over prepared ``frames`` with
    the settings ``m`` of a scenario (missed_distance, delete_misses, clutter_density, p_d,
    gate; module docstring)."""
    init = initiator(predictor, updater, measurement, prior, m.missed_distance)
    common = dict(
        initiator=init,
        deleter=UpdateTimeStepsDeleter(m.delete_misses),
        detector=FrameReader(frames=frames),
        updater=updater,
    )
    if kind == "gnn":
        return MultiTargetTracker(
            data_associator=GNNWith2DAssignment(
                distance_hypothesiser(predictor, updater, m.missed_distance)
            ),
            **common,
        )
    hypothesiser = PDAHypothesiser(
        predictor=predictor,
        updater=updater,
        clutter_spatial_density=m.clutter_density,
        prob_detect=m.p_d,
        prob_gate=m.gate,
    )
    return MultiTargetMixtureTracker(data_associator=JPDAwithEHM(hypothesiser), **common)


def ours_maneuvering(scenario: Scenario, label: str, dim: int = 2) -> FrameRunner:
    """Our tracker of variant ``label`` built from the scenario, stepped as ``tracker run``
    steps it (``tracker.runner.loop.track_frames``); its confirmed tracks' positions have
    ``dim`` coordinates."""

    def run(sim_frames: list) -> Run:
        tracker = build_tracker(scenario, label)
        positions, ids, seconds = [], [], 0.0
        it = track_frames(tracker, scenario, sim_frames)
        for _ in range(len(sim_frames)):
            t0 = time.perf_counter()
            tf = next(it)
            seconds += time.perf_counter() - t0
            conf = [trk for trk in tf.tracks if trk.confirmed]
            positions.append(np.array([trk.position for trk in conf]).reshape(-1, dim))
            ids.append(np.array([trk.id for trk in conf], dtype=np.int64))
        return Run(positions, ids, seconds)

    return run


def frame_gospa(
    sim_frames: list, run: Run, c: float, p: float
) -> list[tuple[np.ndarray, GospaResult]]:
    """Every frame's truth positions and the GOSPA (c, p, alpha = 2) of the run's confirmed
    positions against them."""
    out = []
    for k, f in enumerate(sim_frames):
        x = f.truth_states[:, list(f.truth_state.position)]
        out.append((x, gospa(x, run.positions[k], c, p, 2.0)))
    return out


def summarise_gospa(scores: list, run: Run, c: float, p: float) -> dict:
    """The means over the frames of :func:`frame_gospa`'s ``scores`` (GOSPA, its localisation,
    missed and false parts as counts), the run's distinct ids and its ms per frame."""
    cost = c**p / 2.0
    all_ids = np.concatenate(run.ids) if run.ids else np.zeros(0, np.int64)
    return {
        "gospa": float(np.mean([r.total for _, r in scores])),
        "localisation": float(np.mean([r.localisation for _, r in scores])),
        "missed": float(np.mean([r.missed / cost for _, r in scores])),
        "false": float(np.mean([r.false / cost for _, r in scores])),
        "distinct_ids": len(np.unique(all_ids)),
        "ms_per_frame": 1e3 * run.seconds / len(scores),
    }


def score_frames(sim_frames: list, run: Run, c: float, p: float) -> dict:
    """GOSPA (c, p, alpha = 2) and its parts over every frame of one run."""
    return summarise_gospa(frame_gospa(sim_frames, run, c, p), run, c, p)


def measure_maneuvering(
    trackers: list[tuple[dict, FrameRunner]],
    scenario: Scenario,
    seeds: list[int],
    n_frames: int,
    first: list | None = None,
    score: Callable = score_frames,
    keys: tuple[str, ...] = ("gospa", "localisation", "missed", "false", "distinct_ids"),
    se_key: str = "gospa",
) -> list[dict]:
    """One row per tracker: the scenario simulated once per seed, every tracker on the same
    frames, the per-seed figures (``score(frames, run, c, p)``) and the means of ``keys`` (the
    standard error over the seeds of ``se_key``'s)."""
    per: list[list[dict]] = [[] for _ in trackers]
    c, p = scenario.gospa_c, scenario.gospa_p
    for seed in seeds:
        sim_frames = first if first is not None and seed == seeds[0] else None
        if sim_frames is None:
            sim_frames = simulate(scenario, seed)[:n_frames]
        for i, (info, runner) in enumerate(trackers):
            res = score(sim_frames, runner(sim_frames), c, p)
            per[i].append(res)
            print(
                f"  {info['tracker']} {info['motion']} seed={seed}: {se_key} {res[se_key]:.2f}, "
                f"{res['ms_per_frame']:.1f} ms/frame",
                flush=True,
            )
    rows = []
    for (info, _), runs in zip(trackers, per, strict=True):
        g = [r[se_key] for r in runs]
        row = {**info, "seeds": list(seeds), "frames": n_frames, "per_seed": runs}
        for key in keys:
            row[key] = statistics.fmean(r[key] for r in runs)
        row[f"{se_key}_se"] = statistics.stdev(g) / math.sqrt(len(g)) if len(g) > 1 else math.nan
        row["ms_per_frame"] = statistics.median(r["ms_per_frame"] for r in runs)
        rows.append(row)
    return rows


def markdown_maneuvering(rows: list[dict]) -> str:
    head = (
        "| tracker | motion, filter | GOSPA | +- s.e. | localisation [m^2] | missed | false "
        "| distinct ids | ms / frame |\n"
        "|---|---|---|---|---|---|---|---|---|\n"
    )
    lines = [
        f"| {r['tracker']} | {r['motion']} | {r['gospa']:.2f} | {r['gospa_se']:.2f} "
        f"| {r['localisation']:.0f} | {r['missed']:.2f} | {r['false']:.2f} "
        f"| {r['distinct_ids']:.1f} | {r['ms_per_frame']:.1f} |"
        for r in rows
    ]
    return head + "\n".join(lines)


def with_motion(variant: Variant, motion: str) -> str:
    """The label of ``variant`` with the scenario's motion model ``motion``."""
    return Variant(variant.name, variant.options, motion, variant.filter, variant.reacquire).label


#: Short names of our motion models in the table
MOTION_NAMES = {"ConstantVelocity": "cv", "CoordinatedTurn": "ct", "ConstantAcceleration": "ca"}


def motion_text(scenario: Scenario, name: str, filter_name: str | None) -> str:
    """How the motion model ``name`` of the scenario's tracker.motions is written in the table:
    its name, an IMM's models, and the filter (kf for a linear model)."""
    model = scenario.tracker.motions[name]
    filt = filter_name or getattr(scenario.tracker, "filter", "ekf")
    if hasattr(model, "motions"):
        kinds = " + ".join(
            MOTION_NAMES.get(type(mm).__name__, type(mm).__name__) for mm in model.motions
        )
        return f"{name} ({kinds}), {filt}"
    return f"{name}, {filt}" if not getattr(model, "linear", True) else f"{name}, kf"


def main_maneuvering(args: argparse.Namespace) -> None:
    stonesoup = args.stonesoup if args.stonesoup is not None else list(MANEUVERING_STONE_SOUP)
    bad = [s for s in stonesoup if s not in MANEUVERING_STONE_SOUP]
    if bad:
        raise SystemExit(
            f"--load maneuvering runs Stone Soup's {', '.join(MANEUVERING_STONE_SOUP)}, "
            f"not {', '.join(bad)}"
        )
    text = args.stonesoup_models
    if text is None:
        text = ",".join(STONE_SOUP_MODELS)
    models = [s.strip() for s in text.split(",") if s.strip()]
    bad = [s for s in models if s not in STONE_SOUP_MODELS]
    if bad:
        raise SystemExit(
            f"unknown --stonesoup-models {', '.join(bad)}; choose from "
            f"{', '.join(STONE_SOUP_MODELS)}"
        )
    path = args.scenario or str(MANEUVERING_SCENARIO)
    scenario = load_scenario(path)
    motions = [s.strip() for s in (args.motions or "imm,cv").split(",") if s.strip()]
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    first = simulate(scenario, seeds[0])[: args.frames]
    n_frames = len(first)
    m = maneuvering_settings(scenario, first, args)
    trackers: list[tuple[dict, FrameRunner]] = []
    for v in parse_variants(args.strategies):
        for motion in motions:
            label = with_motion(v, motion)
            info = {"tracker": v.label, "motion": motion_text(scenario, motion, v.filter)}
            trackers.append(({**info, "label": label}, ours_maneuvering(scenario, label)))
    for kind in stonesoup:
        for model in models:
            info = {"tracker": f"stonesoup-{kind}", "motion": STONE_SOUP_MODELS[model]}
            trackers.append(
                (
                    {**info, "label": f"stonesoup-{kind}:{model}"},
                    stone_soup_maneuvering(kind, model, m),
                )
            )
    t0 = time.perf_counter()
    rows = measure_maneuvering(trackers, scenario, seeds, n_frames, first)
    print()
    print(
        f"{Path(path).name}: {n_frames} frames, all scored; GOSPA c = "
        f"{scenario.gospa_c:g} m, p = {scenario.gospa_p:g}, alpha = 2; mean over seeds {seeds} "
        f"(ms / frame: median); same detections for every tracker; "
        f"{time.perf_counter() - t0:.0f} s"
    )
    print(
        f"Stone Soup: ConstantTurn(({m.ct_q:g}, {m.ct_q:g}), {m.ct_q_omega:g}), "
        f"ConstantVelocity({m.cv_q:g}), missed_distance {m.missed_distance:.3f}, "
        f"prob_gate {m.gate:g}, P_D {m.p_d:g}, clutter density {m.clutter_density:.4g} m^-2, "
        f"UpdateTimeStepsDeleter({m.delete_misses}), prior std {m.velocity_std:g} m/s, "
        f"{m.turn_rate_std:g} rad/s"
    )
    print()
    print(markdown_maneuvering(rows))
    write_json(
        args.json,
        {
            "settings": {
                "load": "maneuvering",
                "scenario": str(path),
                "tracker_package": settings()["tracker_package"],
                "gospa": {"c": scenario.gospa_c, "p": scenario.gospa_p, "alpha": 2.0},
                "frames": n_frames,
                "seeds": seeds,
                "stonesoup": stonesoup,
                "stonesoup_models": models,
                "stonesoup_settings": m.describe(),
            },
            "rows": rows,
        },
    )


# The OpenSky load (``--load opensky``; module docstring).

#: Stone Soup's filters of the OpenSky load, by their ``--stonesoup-models`` name
OPENSKY_MODELS = {"cv-ekf": "cv, ekf", "cv-ukf": "cv, ukf"}
#: Stone Soup's ConstantVelocity q on the OpenSky load, chosen on seeds 100-103 (module docstring)
OPENSKY_CV_Q = 20.0
#: An aircraft in coverage for at least this many consecutive scans should get a confirmed track
OPENSKY_MIN_SCANS = 5
#: Stone Soup's state [x, vx, y, vy, z, vz]: the position components
SS_POSITION_3D = (0, 2, 4)
#: Our measurement [range, azimuth, elevation] in Stone Soup's order [elevation, bearing, range]
SS_ORDER = [2, 1, 0]
#: Stone Soup's unscented transform on the OpenSky load: our UKF's sigma points (alpha 0.5,
#: beta 2, kappa 0); Stone Soup's default kappa = 3 - n = -3 for the 6-entry state gives a centre
#: weight of -7, and its covariances lost positive definiteness within 60 scans
SS_UKF = {"alpha": 0.5, "beta": 2.0, "kappa": 0.0}


@dataclass(frozen=True)
class Opensky(_Settings):
    """The settings of Stone Soup's trackers on the OpenSky scenario's detections."""

    R: np.ndarray  # (3, 3) covariance of our [range, azimuth, elevation] [m^2, rad^2]
    sensor: tuple[float, float, float]  # the radar's position [m]
    cv_q: float  # ConstantVelocity's noise_diff_coeff per axis [m^2/s^3]
    gate: float  # gate probability
    p_d: float
    clutter_density: float  # in measurement space [m^-1 rad^-2]
    delete_misses: int
    velocity_std: float  # prior velocity std of a new track per axis [m/s]

    @property
    def ss_R(self) -> np.ndarray:
        """R in Stone Soup's order (elevation, bearing, range)."""
        return self.R[np.ix_(SS_ORDER, SS_ORDER)]


def opensky_settings(scenario: Scenario, frames: list, args: argparse.Namespace) -> Opensky:
    """Stone Soup's settings from the scenario (and ``--cv-q``)."""
    scans = [scan for f in frames for scan in f.scans if scan.size]
    if len({scan.sensor for f in frames for scan in f.scans}) != 1:
        raise SystemExit("--load opensky needs a scenario with one sensor")
    R = np.asarray(scans[0].R[0], float)
    model = scans[0].detections[0].model
    if R.shape != (3, 3) or any(
        not np.array_equal(scan.R, np.broadcast_to(R, scan.R.shape)) for scan in scans
    ):
        raise SystemExit("--load opensky needs range-azimuth-elevation detections with one R")
    if type(model).__name__ != "RangeAzimuthElevation":
        raise SystemExit(f"--load opensky needs a range-azimuth-elevation radar, not {model}")
    params = scenario.association_params()
    lifecycle = scenario.tracker.lifecycle
    if getattr(lifecycle, "delete_window", lifecycle.delete_misses) != lifecycle.delete_misses:
        raise SystemExit("--load opensky needs a deletion after K consecutive misses")
    return Opensky(
        R=R,
        sensor=tuple(float(v) for v in model.position),
        cv_q=float(args.cv_q if args.cv_q is not None else OPENSKY_CV_Q),
        gate=params.gate_probability,
        p_d=params.p_d,
        clutter_density=params.beta_fd,
        delete_misses=lifecycle.delete_misses,
        velocity_std=scenario.tracker.initiation.velocity_std,
    )


def ss_radar(m: Opensky) -> CartesianToElevationBearingRange:
    """Stone Soup's radar: (elevation, bearing, range) of the state's (x, y, z) seen from the
    sensor's position, with our R reordered."""
    return CartesianToElevationBearingRange(
        ndim_state=6,
        mapping=SS_POSITION_3D,
        noise_covar=m.ss_R,
        translation_offset=StateVector(list(m.sensor)),
    )


def ss_measurement(z) -> StateVector:
    """Our [range, azimuth, elevation] as Stone Soup's [elevation, bearing, range] (typed
    angles, so that its innovations wrap). Both measure the azimuth / bearing as atan2(dy, dx)
    (from +x towards +y) and the elevation from the x-y plane, up positive: only the order
    differs (``check_conventions`` converts detections both ways before every run)."""
    r, az, el = (float(v) for v in z)
    return StateVector([Elevation(el), Bearing(az), r])


def check_conventions(frames: list, m: Opensky) -> dict:
    """Converts target detections both ways and refuses to run when our radar model and Stone
    Soup's disagree: (1) the truth position that produced a detection, through our h and
    through Stone Soup's function, reordered, must agree to 1e-9 (relative); (2) the detection
    through Stone Soup's inverse_function and through our position_guess must give the same
    Cartesian position to 1 mm. Returns the largest differences found."""
    radar = ss_radar(m)
    worst_h, worst_pos, checked = 0.0, 0.0, 0
    for f in frames:
        pos_cols = list(f.truth_state.position)
        for d in f.detections:
            if d.origin < 0:
                continue
            k = int(np.flatnonzero(f.truth_ids == d.origin)[0])
            xyz = f.truth_states[k, pos_cols]
            ours_z = np.asarray(d.model.h(f.truth_states[k]), float)
            ss_state = State(StateVector([xyz[0], 0.0, xyz[1], 0.0, xyz[2], 0.0]))
            ss_z = np.asarray(radar.function(ss_state), float).ravel()
            scale = np.array([1.0, 1.0, max(1.0, abs(ours_z[0]))])
            worst_h = max(worst_h, float(np.max(np.abs(ss_z - ours_z[SS_ORDER]) / scale)))
            det = SsDetection(ss_measurement(d.z), measurement_model=radar)
            back = np.asarray(radar.inverse_function(det), float).ravel()[list(SS_POSITION_3D)]
            guess = np.asarray(d.model.position_guess(np.asarray(d.z, float)), float).ravel()
            worst_pos = max(worst_pos, float(np.max(np.abs(back - guess[:3]))))
            checked += 1
            if checked >= 50:
                break
        if checked >= 50:
            break
    if not checked or worst_h > 1e-9 or worst_pos > 1e-3:
        raise SystemExit(
            f"our radar model and Stone Soup's disagree (h: {worst_h:.3g} relative, inverse: "
            f"{worst_pos:.3g} m over {checked} detections)"
        )
    return {"detections": checked, "h_relative": worst_h, "inverse_m": worst_pos}


def opensky_filter(name: str, m: Opensky) -> tuple:
    """(predictor, updater, measurement model, initiator's prior) of an OpenSky
    ``--stonesoup-models`` name: 3-D constant velocity through Stone Soup's EKF or UKF."""
    transition = CombinedLinearGaussianTransitionModel([ConstantVelocity(m.cv_q)] * 3)
    measurement = ss_radar(m)
    v2 = m.velocity_std**2
    prior = GaussianState(
        StateVector([0.0] * 6), np.diag([0.0, v2, 0.0, v2, 0.0, v2]), timestamp=EPOCH
    )
    if name == "cv-ekf":
        return (
            ExtendedKalmanPredictor(transition),
            ExtendedKalmanUpdater(measurement),
            measurement,
            prior,
        )
    if name == "cv-ukf":
        return (
            UnscentedKalmanPredictor(transition, **SS_UKF),
            UnscentedKalmanUpdater(measurement, **SS_UKF),
            measurement,
            prior,
        )
    raise ValueError(f"unknown Stone Soup model {name!r}")


def stone_soup_opensky(kind: str, model: str, m: Opensky) -> FrameRunner:
    """Stone Soup's GNN or JPDA tracker with filter ``model`` on the radar's detections."""

    def run(sim_frames: list) -> Run:
        predictor, updater, measurement, prior = opensky_filter(model, m)
        load = [(f.time, list(f.detections)) for f in sim_frames]
        frames = stone_soup_frames(load, measurement, ss_measurement)
        tracker = scenario_tracker(kind, predictor, updater, measurement, prior, frames, m)
        return run_stone_soup(tracker, len(frames), SS_POSITION_3D)

    return run


def eligible_aircraft(sim_frames: list, min_scans: int = OPENSKY_MIN_SCANS) -> list[int]:
    """The truth ids alive (in coverage) at ``min_scans`` or more consecutive scans."""
    runs: dict[int, int] = {}
    best: dict[int, int] = {}
    for f in sim_frames:
        alive = {int(g) for g in f.truth_ids}
        for g in list(runs):
            if g not in alive:
                del runs[g]
        for g in alive:
            runs[g] = runs.get(g, 0) + 1
            best[g] = max(best.get(g, 0), runs[g])
    return sorted(g for g, n in best.items() if n >= min_scans)


def score_opensky(sim_frames: list, run: Run, c: float, p: float) -> dict:
    """GOSPA (c, p, alpha = 2) per scan, per aircraft (the scan's GOSPA divided by the number
    of aircraft in coverage at that scan), its parts, and the aircraft of at least
    OPENSKY_MIN_SCANS consecutive scans that no confirmed track ever holds (GOSPA-assigned
    within c at some scan)."""
    scores = frame_gospa(sim_frames, run, c, p)
    held: set[int] = set()
    for k, (f, (x, _)) in enumerate(zip(sim_frames, scores, strict=True)):
        h = holders(x, run.positions[k], c, p)
        held.update(int(t) for t in f.truth_ids[h >= 0])
    eligible = eligible_aircraft(sim_frames)
    return {
        "gospa_per_aircraft": float(np.mean([r.total / len(x) for x, r in scores if len(x)])),
        **summarise_gospa(scores, run, c, p),
        "eligible": len(eligible),
        "never_confirmed": [t for t in eligible if t not in held],
    }


def short_name(model) -> str:
    """cv, ct, ca; a Combined model by its first block (the x-y motion: ct for a coordinated
    turn in x-y with constant velocity in z)."""
    if hasattr(model, "blocks"):
        return short_name(model.blocks[0])
    return MOTION_NAMES.get(type(model).__name__, type(model).__name__)


def model_text(model, filt: str) -> str:
    """A motion model (an IMM's models) and its filter, as in the tables."""
    if hasattr(model, "motions"):
        return f"imm ({' + '.join(short_name(mm) for mm in model.motions)}), {filt}"
    name = short_name(model)
    return f"{name}, {filt}" if not getattr(model, "linear", True) else f"{name}, kf"


def markdown_opensky(rows: list[dict], labels: dict[int, str]) -> str:
    head = (
        "| tracker | motion, filter | GOSPA per aircraft [m] | +- s.e. | GOSPA [m] | missed "
        "| false | distinct ids | never confirmed | ms / frame |\n"
        "|---|---|---|---|---|---|---|---|---|---|\n"
    )
    lines = []
    for r in rows:
        never = sorted({labels.get(t, str(t)) for s in r["per_seed"] for t in s["never_confirmed"]})
        n = sum(len(s["never_confirmed"]) for s in r["per_seed"])
        total = sum(s["eligible"] for s in r["per_seed"])
        lines.append(
            f"| {r['tracker']} | {r['motion']} | {r['gospa_per_aircraft']:.2f} "
            f"| {r['gospa_per_aircraft_se']:.2f} | {r['gospa']:.1f} | {r['missed']:.2f} "
            f"| {r['false']:.2f} | {r['distinct_ids']:.1f} | {n} of {total}"
            f"{' (' + ', '.join(never) + ')' if never else ''} | {r['ms_per_frame']:.1f} |"
        )
    return head + "\n".join(lines)


def main_opensky(args: argparse.Namespace) -> None:
    stonesoup = args.stonesoup if args.stonesoup is not None else list(MANEUVERING_STONE_SOUP)
    bad = [s for s in stonesoup if s not in MANEUVERING_STONE_SOUP]
    if bad:
        raise SystemExit(
            f"--load opensky runs Stone Soup's {', '.join(MANEUVERING_STONE_SOUP)}, "
            f"not {', '.join(bad)}"
        )
    text = args.stonesoup_models if args.stonesoup_models is not None else ",".join(OPENSKY_MODELS)
    models = [s.strip() for s in text.split(",") if s.strip()]
    bad = [s for s in models if s not in OPENSKY_MODELS]
    if bad:
        raise SystemExit(
            f"unknown --stonesoup-models {', '.join(bad)}; choose from {', '.join(OPENSKY_MODELS)}"
        )
    path = args.scenario or str(OPENSKY_SCENARIO)
    scenario = load_scenario(path)
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    first = simulate(scenario, seeds[0])[: args.frames]
    n_frames = len(first)
    m = opensky_settings(scenario, first, args)
    check = check_conventions(first, m)
    dim = len(first[0].truth_state.position)
    filt = getattr(scenario.tracker, "filter", None) or "ekf"
    motions = [s.strip() for s in (args.motions or "scenario").split(",") if s.strip()]
    trackers: list[tuple[dict, FrameRunner]] = []
    variants = parse_variants(args.strategies) if args.strategies.strip() else ()
    for v in variants:
        for motion in motions:
            if motion == "scenario":
                label, model = v.label, scenario.tracker.motion
            else:
                label, model = with_motion(v, motion), scenario.tracker.motions[motion]
            info = {"tracker": v.label, "motion": model_text(model, v.filter or filt)}
            trackers.append(({**info, "label": label}, ours_maneuvering(scenario, label, dim)))
    for kind in stonesoup:
        for model in models:
            info = {"tracker": f"stonesoup-{kind}", "motion": OPENSKY_MODELS[model]}
            trackers.append(
                ({**info, "label": f"stonesoup-{kind}:{model}"}, stone_soup_opensky(kind, model, m))
            )
    t0 = time.perf_counter()
    keys = (
        "gospa_per_aircraft",
        "gospa",
        "localisation",
        "missed",
        "false",
        "distinct_ids",
    )
    rows = measure_maneuvering(
        trackers, scenario, seeds, n_frames, first, score_opensky, keys, "gospa_per_aircraft"
    )
    labels = {int(k): str(v) for k, v in scenario.recorded.labels.items()}
    print()
    print(
        f"{Path(path).name}: {n_frames} scans, all scored; GOSPA c = {scenario.gospa_c:g} m, "
        f"p = {scenario.gospa_p:g}, alpha = 2, per aircraft = each scan's GOSPA / the aircraft "
        f"in coverage at it, mean over the scans and seeds {seeds} (ms / frame: median); same "
        f"detections for every tracker; {time.perf_counter() - t0:.0f} s"
    )
    print(
        f"Stone Soup: 3 x ConstantVelocity({m.cv_q:g}), CartesianToElevationBearingRange at "
        f"{m.sensor}, missed_distance {m.missed_distance:.3f}, prob_gate {m.gate:g}, "
        f"P_D {m.p_d:g}, clutter density {m.clutter_density:.4g} m^-1 rad^-2, "
        f"UpdateTimeStepsDeleter({m.delete_misses}), prior velocity std {m.velocity_std:g} m/s; "
        f"conventions checked on {check['detections']} detections"
    )
    print(
        f"never confirmed: aircraft in coverage for >= {OPENSKY_MIN_SCANS} consecutive scans "
        "that no confirmed track holds at any scan (summed over the seeds; ICAO addresses)"
    )
    print()
    print(markdown_opensky(rows, labels))
    for r in rows:
        for key in ("never_confirmed",):
            for s in r["per_seed"]:
                s[key] = [labels.get(t, str(t)) for t in s[key]]
    write_json(
        args.json,
        {
            "settings": {
                "load": "opensky",
                "scenario": str(path),
                "tracker_package": settings()["tracker_package"],
                "gospa": {"c": scenario.gospa_c, "p": scenario.gospa_p, "alpha": 2.0},
                "per_aircraft": "mean over the scans of GOSPA / aircraft in coverage",
                "min_scans": OPENSKY_MIN_SCANS,
                "frames": n_frames,
                "seeds": seeds,
                "stonesoup": stonesoup,
                "stonesoup_models": models,
                "stonesoup_settings": m.describe(),
                "conventions_check": check,
            },
            "rows": rows,
        },
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--strategies", default="gnn-maha,gnn-assoll,mht,jpda", help="our strategies")
    ap.add_argument(
        "--stonesoup",
        type=stone_soup_names,
        default=None,
        help="Stone Soup's trackers: gnn, gnn-assoll, jpda (default all three; --load "
        "maneuvering: gnn, jpda)",
    )
    add_common_arguments(ap, "10,50,200")
    ap.add_argument("--frames-200", type=int, default=30, help="frames for N = 200 (default 30)")
    ap.add_argument(
        "--load",
        choices=("standard", "maneuvering", "opensky"),
        default="standard",
        help="standard: bench_quality's load (default); maneuvering, opensky: a scenario's "
        "detections (--scenario) over --seeds seeds, scored over --frames frames of it",
    )
    ap.add_argument(
        "--scenario",
        default=None,
        help="the scenario of --load maneuvering (default scenarios/maneuvering_imm.yaml) or "
        "--load opensky (default scenarios/realdata/opensky_radar_3d.yaml)",
    )
    ap.add_argument(
        "--motions",
        default=None,
        help="--load maneuvering: our motion models, names of the scenario's tracker.motions "
        "(default imm,cv); --load opensky: 'scenario' (the scenario's tracker.motion, default) "
        "and names of its tracker.motions",
    )
    ap.add_argument(
        "--stonesoup-models",
        default=None,
        help="--load maneuvering: Stone Soup's filters, of ct-ekf, ct-ukf, cv (default all); "
        "--load opensky: of cv-ekf, cv-ukf (default both)",
    )
    ap.add_argument(
        "--ct-q", type=float, help="--load maneuvering: ConstantTurn's q (default: scenario's ct)"
    )
    ap.add_argument(
        "--ct-q-omega",
        type=float,
        help="--load maneuvering: ConstantTurn's turn_noise_coeff (default: scenario's ct)",
    )
    ap.add_argument(
        "--cv-q",
        type=float,
        help="--load maneuvering: ConstantVelocity's q (default: scenario's cv); --load "
        f"opensky: Stone Soup's ConstantVelocity q per axis (default {OPENSKY_CV_Q:g})",
    )
    # --load opensky: 5 seeds and every scan of the scenario by default; the others 3 and 100
    ap.set_defaults(seeds=None, frames=None)
    args = ap.parse_args()
    if args.load == "opensky":
        args.seeds = 5 if args.seeds is None else args.seeds
        main_opensky(args)
        return
    args.seeds = 3 if args.seeds is None else args.seeds
    args.frames = 100 if args.frames is None else args.frames
    if args.load == "maneuvering":
        main_maneuvering(args)
        return
    if args.stonesoup is None:
        args.stonesoup = list(STONE_SOUP)
    trackers: list[tuple[str, Runner]] = [
        (v.label, ours(v)) for v in parse_variants(args.strategies)
    ]
    trackers += [(f"stonesoup-{name}", STONE_SOUP[name]) for name in args.stonesoup]
    seeds = load_options(args)

    def frames_of(n: int) -> int:
        return args.frames_200 if n == 200 else args.frames

    t0 = time.perf_counter()
    rows = measure(trackers, args.sizes, clutter_options(args.clutter), seeds, frames_of)
    print()
    for n in args.sizes:
        f = frames_of(n)
        print(f"N = {n}: {f} frames, scored over frames {f // 2}-{f - 1}")
    print(
        f"mean over seeds {seeds} (ms / frame: median); same detections for every tracker; "
        f"{time.perf_counter() - t0:.0f} s; tracker package {settings()['tracker_package']}"
    )
    print()
    print(markdown(rows))
    write_json(
        args.json,
        {
            "settings": {
                **settings(),
                "stonesoup": args.stonesoup,
                "stonesoup-gnn": "MultiTargetTracker, GNNWith2DAssignment, "
                "DistanceHypothesiser(Mahalanobis, missed_distance=3), UpdateTimeStepsDeleter(5), "
                "MultiMeasurementInitiator(min_points=3, deleter=UpdateTimeStepsDeleter(2))",
                "stonesoup-jpda": "MultiTargetMixtureTracker (gm_reduce_single), JPDAwithEHM, "
                f"PDAHypothesiser(clutter_spatial_density={jpda_settings(True)[0]} "
                f"(no clutter: {jpda_settings(False)[0]}), prob_detect={jpda_settings(True)[1]} "
                f"(no clutter: {jpda_settings(False)[1]}), prob_gate={GATE}), "
                "UpdateTimeStepsDeleter(5), MultiMeasurementInitiator(min_points=3, "
                "deleter=UpdateTimeStepsDeleter(2))",
                "frames_200": args.frames_200,
            },
            "rows": rows,
        },
    )


if __name__ == "__main__":
    main()
