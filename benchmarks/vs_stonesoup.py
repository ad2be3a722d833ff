"""Our strategies and Stone Soup's GNN and JPDA trackers on the same detections, scored identically.

    BENCH_VENV/bin/python benchmarks/vs_stonesoup.py [--sizes 10,50,200] [--seeds 3]
        [--frames 100] [--frames-200 30] [--clutter | --no-clutter]
        [--strategies gnn-maha,gnn-assoll,mht,jpda] [--stonesoup gnn,gnn-assoll,jpda]
        [--json FILE]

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
"""

from __future__ import annotations

import argparse
import datetime
import math
import time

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
from stonesoup.predictor.kalman import KalmanPredictor
from stonesoup.reader.base import DetectionReader
from stonesoup.tracker.simple import MultiTargetMixtureTracker, MultiTargetTracker
from stonesoup.types.detection import Detection as SsDetection
from stonesoup.types.state import GaussianState, StateVector
from stonesoup.updater.kalman import KalmanUpdater

from tracker.runner.variants import parse_variants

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
    predictor: KalmanPredictor, updater: KalmanUpdater
) -> DistanceHypothesiser:
    return DistanceHypothesiser(
        predictor, updater, measure=Mahalanobis(), missed_distance=MISSED_DISTANCE
    )


def initiator(
    predictor: KalmanPredictor, updater: KalmanUpdater, measurement: LinearGaussian
) -> MultiMeasurementInitiator:
    """The initiator of both Stone Soup trackers (module docstring)."""
    prior = GaussianState(
        StateVector([0.0, 0.0, 0.0, 0.0]),
        np.diag([0.0, VELOCITY_STD**2, 0.0, VELOCITY_STD**2]),
        timestamp=EPOCH,
    )
    return MultiMeasurementInitiator(
        prior_state=prior,
        measurement_model=measurement,
        deleter=UpdateTimeStepsDeleter(2),
        data_associator=GNNWith2DAssignment(distance_hypothesiser(predictor, updater)),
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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--strategies", default="gnn-maha,gnn-assoll,mht,jpda", help="our strategies")
    ap.add_argument(
        "--stonesoup",
        type=stone_soup_names,
        default=list(STONE_SOUP),
        help="Stone Soup's trackers: gnn, gnn-assoll, jpda (default all three)",
    )
    add_common_arguments(ap, "10,50,200")
    ap.add_argument("--frames-200", type=int, default=30, help="frames for N = 200 (default 30)")
    args = ap.parse_args()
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
