"""Our strategies and Stone Soup's GNN and JPDA trackers on the same detections, scored identically.

    BENCH_VENV/bin/python benchmarks/vs_stonesoup.py [--sizes 10,50,200] [--seeds 3]
        [--frames 100] [--frames-200 30] [--clutter | --no-clutter]
        [--strategies gnn-maha,gnn-assoll,mht,jpda] [--stonesoup gnn,gnn-assoll,jpda]
        [--json FILE]
    BENCH_VENV/bin/python benchmarks/vs_stonesoup.py --load maneuvering [--seeds 5]
        [--first-seed 0] [--frames 100] [--scenario FILE] [--strategies ...] [--motions imm,cv]
        [--stonesoup gnn,jpda] [--stonesoup-models ct-ekf,ct-ukf,cv] [--ct-q 5]
        [--ct-q-omega 0.01] [--cv-q 5] [--json FILE]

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
from stonesoup.types.detection import Detection as SsDetection
from stonesoup.types.state import GaussianState, StateVector
from stonesoup.updater.kalman import (
    ExtendedKalmanUpdater,
    KalmanUpdater,
    UnscentedKalmanUpdater,
)

from tracker.metrics.gospa import gospa
from tracker.runner.build import build_tracker
from tracker.runner.loop import track_frames
from tracker.runner.variants import Variant, parse_variants
from tracker.simulation.scenario import Scenario, load_scenario
from tracker.simulation.simulate import simulate

HERE = Path(__file__).resolve().parent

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


def stone_soup_frames(load: Load, measurement_model) -> list:
    out = []
    for t, dets in load:
        stamp = EPOCH + datetime.timedelta(seconds=t)
        out.append(
            (
                stamp,
                {
                    SsDetection(
                        StateVector(np.asarray(d.z, float)),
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


def run_stone_soup(tracker, n_frames: int) -> Run:
    """The confirmed tracks of a Stone Soup tracker after each of its ``n_frames`` frames, and
    the time of its ``next()`` calls."""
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
                [np.asarray(trk.state_vector, float).ravel()[[0, 2]] for trk in tracks]
            ).reshape(-1, 2)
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


@dataclass(frozen=True)
class Maneuvering:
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

    @property
    def missed_distance(self) -> float:
        """The Mahalanobis distance of the gate: sqrt(chi2.ppf(gate, 2))."""
        return math.sqrt(float(chi2.ppf(self.gate, 2)))

    def describe(self) -> dict:
        out = {k: v for k, v in vars(self).items() if k != "R"}
        out["R"] = self.R.tolist()
        out["missed_distance"] = self.missed_distance
        return out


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
        init = initiator(predictor, updater, measurement, prior, m.missed_distance)
        common = dict(
            initiator=init,
            deleter=UpdateTimeStepsDeleter(m.delete_misses),
            detector=FrameReader(frames=frames),
            updater=updater,
        )
        if kind == "gnn":
            tracker = MultiTargetTracker(
                data_associator=GNNWith2DAssignment(
                    distance_hypothesiser(predictor, updater, m.missed_distance)
                ),
                **common,
            )
        else:
            hypothesiser = PDAHypothesiser(
                predictor=predictor,
                updater=updater,
                clutter_spatial_density=m.clutter_density,
                prob_detect=m.p_d,
                prob_gate=m.gate,
            )
            tracker = MultiTargetMixtureTracker(data_associator=JPDAwithEHM(hypothesiser), **common)
        return run_stone_soup(tracker, len(frames))

    return run


def ours_maneuvering(scenario: Scenario, label: str) -> FrameRunner:
    """Our tracker of variant ``label`` built from the scenario, stepped as ``tracker run``
    steps it (``tracker.runner.loop.track_frames``)."""

    def run(sim_frames: list) -> Run:
        tracker = build_tracker(scenario, label)
        positions, ids, seconds = [], [], 0.0
        it = track_frames(tracker, scenario, sim_frames)
        for _ in range(len(sim_frames)):
            t0 = time.perf_counter()
            tf = next(it)
            seconds += time.perf_counter() - t0
            conf = [trk for trk in tf.tracks if trk.confirmed]
            positions.append(np.array([trk.position for trk in conf]).reshape(-1, 2))
            ids.append(np.array([trk.id for trk in conf], dtype=np.int64))
        return Run(positions, ids, seconds)

    return run


def score_frames(sim_frames: list, run: Run, c: float, p: float) -> dict:
    """GOSPA (c, p, alpha = 2) and its parts over every frame of one run."""
    cost = c**p / 2.0
    g, loc, missed, false = [], [], [], []
    for k, f in enumerate(sim_frames):
        x = f.truth_states[:, list(f.truth_state.position)]
        r = gospa(x, run.positions[k], c, p, 2.0)
        g.append(r.total)
        loc.append(r.localisation)
        missed.append(r.missed / cost)
        false.append(r.false / cost)
    all_ids = np.concatenate(run.ids) if run.ids else np.zeros(0, np.int64)
    return {
        "gospa": float(np.mean(g)),
        "localisation": float(np.mean(loc)),
        "missed": float(np.mean(missed)),
        "false": float(np.mean(false)),
        "distinct_ids": len(np.unique(all_ids)),
        "ms_per_frame": 1e3 * run.seconds / len(sim_frames),
    }


def measure_maneuvering(
    trackers: list[tuple[dict, FrameRunner]],
    scenario: Scenario,
    seeds: list[int],
    n_frames: int,
    first: list | None = None,
) -> list[dict]:
    """One row per tracker: the scenario simulated once per seed, every tracker on the same
    frames, the per-seed figures and their means (GOSPA's standard error over the seeds)."""
    per: list[list[dict]] = [[] for _ in trackers]
    c, p = scenario.gospa_c, scenario.gospa_p
    for seed in seeds:
        sim_frames = first if first is not None and seed == seeds[0] else None
        if sim_frames is None:
            sim_frames = simulate(scenario, seed)[:n_frames]
        for i, (info, runner) in enumerate(trackers):
            res = score_frames(sim_frames, runner(sim_frames), c, p)
            per[i].append(res)
            print(
                f"  {info['tracker']} {info['motion']} seed={seed}: GOSPA {res['gospa']:.2f}, "
                f"{res['ms_per_frame']:.1f} ms/frame",
                flush=True,
            )
    rows = []
    for (info, _), runs in zip(trackers, per, strict=True):
        g = [r["gospa"] for r in runs]
        row = {**info, "seeds": list(seeds), "frames": n_frames, "per_seed": runs}
        for key in ("gospa", "localisation", "missed", "false", "distinct_ids"):
            row[key] = statistics.fmean(r[key] for r in runs)
        row["gospa_se"] = statistics.stdev(g) / math.sqrt(len(g)) if len(g) > 1 else math.nan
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
    return Variant(variant.name, variant.options, motion, variant.filter).label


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
    models = [s.strip() for s in args.stonesoup_models.split(",") if s.strip()]
    bad = [s for s in models if s not in STONE_SOUP_MODELS]
    if bad:
        raise SystemExit(
            f"unknown --stonesoup-models {', '.join(bad)}; choose from "
            f"{', '.join(STONE_SOUP_MODELS)}"
        )
    scenario = load_scenario(args.scenario)
    motions = [s.strip() for s in args.motions.split(",") if s.strip()]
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
        f"{Path(args.scenario).name}: {n_frames} frames, all scored; GOSPA c = "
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
                "scenario": str(args.scenario),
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
        choices=("standard", "maneuvering"),
        default="standard",
        help="standard: bench_quality's load (default); maneuvering: a scenario's detections "
        "(--scenario) over --seeds seeds, scored over --frames frames of it",
    )
    ap.add_argument(
        "--scenario",
        default=str(HERE.parent / "scenarios" / "maneuvering_imm.yaml"),
        help="the scenario of --load maneuvering (default scenarios/maneuvering_imm.yaml)",
    )
    ap.add_argument(
        "--motions",
        default="imm,cv",
        help="--load maneuvering: our motion models, names of the scenario's tracker.motions",
    )
    ap.add_argument(
        "--stonesoup-models",
        default=",".join(STONE_SOUP_MODELS),
        help="--load maneuvering: Stone Soup's filters, of ct-ekf, ct-ukf, cv (default all)",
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
        help="--load maneuvering: ConstantVelocity's q (default: scenario's cv)",
    )
    args = ap.parse_args()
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
