"""tracker.interop.stonesoup (docs/interop.md): the Asso-LL hypothesisers inside Stone Soup's own
associators, EngineTracker in a Stone Soup pipeline, and the converters.

References: scipy.stats.multivariate_normal.logpdf for every d2_AssoLL, brute-force enumeration
of the joint hypotheses for JPDA's marginals, tracker.Tracker run directly on the same
detections for the pipeline's tracks, the package's own GOSPA for Stone Soup's metric, Stone
Soup's measurement functions for the converted models, and equality for the round trips.
"""

from __future__ import annotations

import datetime
import itertools
import math
import subprocess
import sys

import numpy as np
import pytest

stonesoup = pytest.importorskip("stonesoup")

from scipy.stats import multivariate_normal  # noqa: E402
from stonesoup.dataassociator.neighbour import GNNWith2DAssignment  # noqa: E402
from stonesoup.dataassociator.probability import JPDA  # noqa: E402
from stonesoup.dataassociator.tracktotrack import TrackToTruth  # noqa: E402
from stonesoup.deleter.error import CovarianceBasedDeleter  # noqa: E402
from stonesoup.hypothesiser.distance import DistanceHypothesiser  # noqa: E402
from stonesoup.initiator.simple import MultiMeasurementInitiator  # noqa: E402
from stonesoup.measures import Euclidean, Mahalanobis  # noqa: E402
from stonesoup.metricgenerator.manager import MultiManager  # noqa: E402
from stonesoup.metricgenerator.ospametric import GOSPAMetric, OSPAMetric  # noqa: E402
from stonesoup.metricgenerator.tracktotruthmetrics import SIAPMetrics  # noqa: E402
from stonesoup.models.measurement.linear import LinearGaussian  # noqa: E402
from stonesoup.models.measurement.nonlinear import CartesianToBearingRange  # noqa: E402
from stonesoup.models.transition.linear import (  # noqa: E402
    CombinedLinearGaussianTransitionModel,
    ConstantVelocity,
)
from stonesoup.predictor.kalman import KalmanPredictor  # noqa: E402
from stonesoup.simulator.simple import (  # noqa: E402
    MultiTargetGroundTruthSimulator,
    SimpleDetectionSimulator,
)
from stonesoup.tracker.simple import MultiTargetTracker  # noqa: E402
from stonesoup.types.array import CovarianceMatrix, StateVector  # noqa: E402
from stonesoup.types.detection import Clutter  # noqa: E402
from stonesoup.types.detection import Detection as SSDetection  # noqa: E402
from stonesoup.types.state import GaussianState, State  # noqa: E402
from stonesoup.types.track import Track as SSTrack  # noqa: E402
from stonesoup.updater.kalman import ExtendedKalmanUpdater, KalmanUpdater  # noqa: E402

import tracker  # noqa: E402
from tracker.interop.stonesoup import (  # noqa: E402
    AssoLLHypothesiser,
    AssoLLMeasure,
    AssoLLPDAHypothesiser,
    Conversion,
    EngineTracker,
    TrackerUpdate,
    scan_order,
    stonesoup_order,
)

START = datetime.datetime(2025, 3, 1, 12, 0, 0)
TWO_PI = 2.0 * math.pi


# -- the hand-made scan: Mahalanobis and Asso-LL choose different tracks ---------------------------
# Track A at (0, 0) with S_A = 4 I, track B at (30, 0) with S_B = 400 I (position variances 3 and
# 399, R = I), one detection at (6, 0): d2_Maha is 9 for A and 1.44 for B (Mahalanobis picks B),
# d2_AssoLL = d2_Maha + ln|S| + 2 ln 2pi - 2 ln P_D is 15.45 for A and 17.10 for B (Asso-LL picks
# A). A second detection at (-60, 60) is in no gate. The scan is at the tracks' own time (dt = 0:
# the prediction is the prior), so that S is exactly P + R.
PARAMS = tracker.AssociationParams(p_d=0.9, beta_fd=1e-5, beta_nt=1e-6, gate_probability=0.999)
X_A = np.array([0.0, 0.0, 1.0, 0.0])  # [x, y, vx, vy]
X_B = np.array([30.0, 0.0, -1.0, 0.0])
P_A = np.diag([3.0, 3.0, 1.0, 1.0])
P_B = np.diag([399.0, 399.0, 1.0, 1.0])
Z = [np.array([6.0, 0.0]), np.array([-60.0, 60.0])]
R = np.eye(2)


def _reference_asso_ll(z, x, P, p_d=PARAMS.p_d):
    """-2 ln(P_D N(z; Hx, H P H^T + R)) from scipy."""
    S = P[:2, :2] + R
    return -2.0 * multivariate_normal.logpdf(z, mean=x[:2], cov=S) - 2.0 * math.log(p_d)


def _stonesoup_hand_case():
    conv = Conversion(tracker.CV_2D, epoch=START)
    transition = CombinedLinearGaussianTransitionModel([ConstantVelocity(0.1)] * 2)
    model = LinearGaussian(4, (0, 2), CovarianceMatrix(R))
    tracks = [
        SSTrack(
            [
                GaussianState(
                    StateVector(conv.to_stonesoup_state(x)),
                    CovarianceMatrix(conv.to_stonesoup_state(P)),
                    timestamp=START,
                )
            ],
            id=name,
        )
        for name, x, P in (("A", X_A, P_A), ("B", X_B, P_B))
    ]
    dets = [SSDetection(StateVector(z), timestamp=START, measurement_model=model) for z in Z]
    return conv, KalmanPredictor(transition), KalmanUpdater(model), tracks, dets


def test_measure_is_the_asso_ll_distance_and_its_ablations():
    conv, predictor, updater, tracks, dets = _stonesoup_hand_case()
    for track, x, P in zip(tracks, (X_A, X_B), (P_A, P_B), strict=True):
        mp = updater.predict_measurement(predictor.predict(track, timestamp=START))
        S = P[:2, :2] + R
        d2 = float((Z[0] - x[:2]) @ np.linalg.solve(S, Z[0] - x[:2]))
        ref = _reference_asso_ll(Z[0], x, P)
        assert AssoLLMeasure(p_d=0.9)(mp, dets[0]) == pytest.approx(ref, rel=1e-12)
        assert AssoLLMeasure()(mp, dets[0]) == pytest.approx(ref + 2 * math.log(0.9), rel=1e-12)
        no_det = AssoLLMeasure(p_d=0.9, log_det=False)(mp, dets[0])
        assert no_det == pytest.approx(ref - math.log(np.linalg.det(S)), rel=1e-12)
        no_dim = AssoLLMeasure(p_d=0.9, dim_term=False)(mp, dets[0])
        assert no_dim == pytest.approx(ref - 2 * math.log(TWO_PI), rel=1e-12)
        neither = AssoLLMeasure(p_d=0.9, log_det=False, dim_term=False)(mp, dets[0])
        assert neither == pytest.approx(d2 - 2 * math.log(0.9), rel=1e-12)


def test_measure_wraps_the_bearing():
    """A bearing-range detection across the -pi/pi cut: the innovation is the short way round
    (scipy density of the wrapped innovation)."""
    radar = CartesianToBearingRange(4, (0, 2), CovarianceMatrix(np.diag([1e-4, 4.0])))
    x = StateVector([-100.0, 0.0, 1.0, 0.0])  # bearing just below pi
    P = CovarianceMatrix(np.diag([4.0, 1.0, 4.0, 1.0]))
    mp = ExtendedKalmanUpdater(radar).predict_measurement(GaussianState(x, P, START))
    z = StateVector([-math.pi + 0.005, 101.0])  # bearing just above -pi
    det = SSDetection(z, START, radar)
    z_hat = np.array([float(v) for v in mp.state_vector.ravel()])
    dz = np.array([(-math.pi + 0.005) - z_hat[0] + TWO_PI, 101.0 - z_hat[1]])
    ref = -2.0 * multivariate_normal.logpdf(dz, mean=np.zeros(2), cov=np.asarray(mp.covar))
    assert abs(dz[0]) < 0.02
    assert AssoLLMeasure()(mp, det) == pytest.approx(ref, rel=1e-10)


def test_hand_case_distances_against_scipy():
    """The hypotheses' distances are d2_AssoLL (scipy) + 2 ln max(beta_FD, beta_NT), the
    missed distance -2 ln(1 - P_D); the far detection is gated out."""
    conv, predictor, updater, tracks, dets = _stonesoup_hand_case()
    hyp = AssoLLHypothesiser(predictor, updater, params=PARAMS)
    offset = -2.0 * math.log(max(PARAMS.beta_fd, PARAMS.beta_nt))
    for track, x, P in zip(tracks, (X_A, X_B), (P_A, P_B), strict=True):
        multi = hyp.hypothesise(track, set(dets), START)
        by_det = {h.measurement is dets[0]: h for h in multi if h}
        assert set(by_det) == {True}  # only the near detection is in the gate
        assert by_det[True].distance == pytest.approx(
            _reference_asso_ll(Z[0], x, P) - offset, rel=1e-12
        )
        missed = [h for h in multi if not h]
        assert missed[0].distance == pytest.approx(-2.0 * math.log(1.0 - PARAMS.p_d), rel=1e-12)
    # the case is what it claims: the distances choose differently
    assert _reference_asso_ll(Z[0], X_A, P_A) < _reference_asso_ll(Z[0], X_B, P_B)
    d2 = [float(np.sum((Z[0] - x[:2]) ** 2) / s) for x, s in ((X_A, 4.0), (X_B, 400.0))]
    assert d2[1] < d2[0]


def _project_choice(strategy):
    """The track (0: A, 1: B) the project's strategy gives detection 0."""
    eng = tracker.Tracker(
        motion=tracker.ConstantVelocity(q=0.1), strategy=strategy, params=PARAMS, birth_gate=0.999
    )
    eng.start_confirmed(0.0, np.stack([X_A, X_B]), np.stack([P_A, P_B]))
    eng.step(0.0, [tracker.Detection.make(z, R, tracker.H1) for z in Z])
    return int(eng.last_decision.det_track_id[0])


def test_stonesoup_gnn_with_assoll_hypothesiser_matches_gnn_assoll():
    conv, predictor, updater, tracks, dets = _stonesoup_hand_case()
    assoll = GNNWith2DAssignment(AssoLLHypothesiser(predictor, updater, params=PARAMS))
    chosen = assoll.associate(set(tracks), set(dets), START)
    took = {t.id for t, h in chosen.items() if h and h.measurement is dets[0]}
    assert took == {"A"}
    assert not chosen[tracks[1]]  # B is missed
    assert _project_choice("gnn-assoll") == 0  # the project's gnn-assoll: track A
    # Stone Soup's own Mahalanobis GNN and the project's gnn-maha give the detection to B
    maha = GNNWith2DAssignment(
        DistanceHypothesiser(predictor, updater, Mahalanobis(), missed_distance=4.0)
    )
    chosen = maha.associate(set(tracks), set(dets), START)
    assert {t.id for t, h in chosen.items() if h and h.measurement is dets[0]} == {"B"}
    assert _project_choice("gnn-maha") == 1


def test_jpda_with_assoll_weights_against_enumeration():
    """Stone Soup's JPDA with AssoLLPDAHypothesiser: every marginal equals the brute-force sum
    over the joint hypotheses of prod P_D N / (beta_FD + beta_NT) x prod (1 - P_D) (scipy
    densities), on three detections inside both gates."""
    conv, predictor, updater, tracks, _ = _stonesoup_hand_case()
    model = LinearGaussian(4, (0, 2), CovarianceMatrix(R))
    zs = [np.array([4.0, 1.0]), np.array([9.0, -2.0]), np.array([1.0, 0.5])]
    P_wide = [np.diag([30.0, 30.0, 1.0, 1.0]), np.diag([60.0, 60.0, 1.0, 1.0])]
    xs = [X_A, np.array([8.0, 0.0, 0.0, 0.0])]
    tracks = [
        SSTrack(
            [
                GaussianState(
                    StateVector(conv.to_stonesoup_state(x)),
                    CovarianceMatrix(conv.to_stonesoup_state(P)),
                    timestamp=START,
                )
            ],
            id=str(i),
        )
        for i, (x, P) in enumerate(zip(xs, P_wide, strict=True))
    ]
    dets = [SSDetection(StateVector(z), timestamp=START, measurement_model=model) for z in zs]
    jpda = JPDA(AssoLLPDAHypothesiser(predictor, updater, params=PARAMS))
    out = jpda.associate(set(tracks), set(dets), START)
    # brute force: each track takes a detection or nothing, no detection twice
    lam = PARAMS.beta_fd + PARAMS.beta_nt
    like = [[PARAMS.p_d * multivariate_normal.pdf(z, x[:2], P[:2, :2] + R) / lam for z in zs]
            for x, P in zip(xs, P_wide, strict=True)]  # fmt: skip
    marg = np.zeros((2, len(zs) + 1))  # column 0: missed
    for a in itertools.product(range(-1, len(zs)), repeat=2):
        if a[0] >= 0 and a[0] == a[1]:
            continue
        w = math.prod(like[i][j] if j >= 0 else 1.0 - PARAMS.p_d for i, j in enumerate(a))
        for i, j in enumerate(a):
            marg[i, j + 1] += w
    marg /= marg.sum(axis=1, keepdims=True)
    for i, track in enumerate(tracks):
        assert len(out[track]) == len(zs) + 1  # every detection is in both gates
        for h in out[track]:
            j = 0 if not h else 1 + next(k for k, d in enumerate(dets) if d is h.measurement)
            assert float(h.probability) == pytest.approx(marg[i, j], rel=1e-9)


# -- a Stone Soup pipeline (its tutorials' simulators, detector and metric manager) --------------
def _pipeline(make_tracker, steps=20):
    """Stone Soup's tutorial pipeline: ground truth simulator, detection simulator with clutter,
    a tracker (``make_tracker(detector)``, the one line that changes), a metric manager with
    OSPA, GOSPA and SIAP. Returns tracks, truths, the scans and the metrics."""
    transition = CombinedLinearGaussianTransitionModel([ConstantVelocity(0.05)] * 2)
    truth = MultiTargetGroundTruthSimulator(
        transition_model=transition,
        initial_state=GaussianState(
            StateVector([0, 0, 0, 0]), CovarianceMatrix(np.diag([400, 1, 400, 1])), START
        ),
        timestep=datetime.timedelta(seconds=1),
        number_steps=steps,
        birth_rate=0.1,
        death_probability=0.01,
        initial_number_targets=3,
        seed=4,
    )
    detector = SimpleDetectionSimulator(
        groundtruth=truth,
        measurement_model=LinearGaussian(4, (0, 2), np.diag([1.0, 1.0])),
        meas_range=np.array([[-100, 100], [-100, 100]]),
        detection_probability=0.9,
        clutter_rate=2.0,
        seed=5,
    )
    scans = []

    def recorded():
        for time, dets in detector:
            scans.append((time, set(dets)))
            yield time, dets

    mot = make_tracker(recorded())  # the one line that differs between trackers
    tracks, truths = set(), set()
    for _, current in mot:
        tracks |= current
        truths |= truth.groundtruth_paths
    manager = MultiManager(
        [
            OSPAMetric(c=10, p=1, measure=Euclidean((0, 2)), generator_name="OSPA",
                       tracks_key="tracks", truths_key="truths"),
            GOSPAMetric(c=10, p=1, measure=Euclidean((0, 2)), generator_name="GOSPA",
                        tracks_key="tracks", truths_key="truths"),
            SIAPMetrics(position_measure=Euclidean((0, 2)), velocity_measure=Euclidean((1, 3)),
                        generator_name="SIAP", tracks_key="tracks", truths_key="truths"),
        ],
        TrackToTruth(association_threshold=30),
    )  # fmt: skip
    manager.add_data({"tracks": tracks, "truths": truths})
    return tracks, truths, scans, manager.generate_metrics()


def _engine():
    return tracker.Tracker(
        motion=tracker.ConstantVelocity(q=0.05),
        strategy="gnn-assoll",
        params=tracker.AssociationParams.from_rates(4e4, 2.0, 0.1),
        lifecycle=tracker.HistoryLogic(3, 4, 3),
    )


def _stonesoup_tracker(detector, assoll=False):
    """Stone Soup's own tracker of its tutorials (Kalman, GNN with the Mahalanobis distance, or
    with the Asso-LL hypothesiser)."""
    transition = CombinedLinearGaussianTransitionModel([ConstantVelocity(0.05)] * 2)
    model = LinearGaussian(4, (0, 2), np.diag([1.0, 1.0]))
    predictor, updater = KalmanPredictor(transition), KalmanUpdater(model)
    if assoll:
        params = tracker.AssociationParams.from_rates(4e4, 2.0, 0.1)
        hypothesiser = AssoLLHypothesiser(predictor, updater, params=params)
    else:
        hypothesiser = DistanceHypothesiser(predictor, updater, Mahalanobis(), missed_distance=3)
    associator = GNNWith2DAssignment(hypothesiser)
    deleter = CovarianceBasedDeleter(covar_trace_thresh=100)
    initiator = MultiMeasurementInitiator(
        GaussianState(StateVector([0, 0, 0, 0]), CovarianceMatrix(np.diag([0, 10, 0, 10]))),
        measurement_model=model,
        deleter=deleter,
        data_associator=associator,
        updater=updater,
        min_points=3,
    )
    return MultiTargetTracker(
        initiator=initiator,
        deleter=deleter,
        detector=detector,
        data_associator=associator,
        updater=updater,
    )


@pytest.fixture(scope="module")
def engine_run():
    return _pipeline(lambda detector: EngineTracker(detector=detector, engine=_engine()))


def test_stonesoup_pipeline_runs_with_either_tracker(engine_run):
    """The same pipeline with Stone Soup's tracker (its Mahalanobis GNN, then its GNN with the
    Asso-LL hypothesiser) and with ours (one line differs); each gives OSPA, GOSPA and SIAP from
    Stone Soup's metric manager."""
    runs = (
        _pipeline(_stonesoup_tracker),
        _pipeline(lambda detector: _stonesoup_tracker(detector, assoll=True)),
        engine_run,
    )
    for tracks, truths, scans, metrics in runs:
        assert tracks and truths and len(scans) == 20
        assert {"OSPA", "GOSPA", "SIAP"} <= set(metrics)
        gospa = metrics["GOSPA"]["GOSPA Metrics"].value
        assert len(gospa) == 20
        assert all(np.isfinite(m.value["distance"]) for m in gospa)
    assert any(isinstance(s, TrackerUpdate) for t in engine_run[0] for s in t.states)


def test_pipeline_tracks_equal_the_engine_run_directly(engine_run):
    """Every state of every yielded track equals tracker.Tracker's track of that id at that
    time, run directly on the same detections (converted, in scan_order), to 1e-12."""
    tracks, _, scans, _ = engine_run
    eng = _engine()
    conv = Conversion(eng.layout, epoch=scans[0][0])
    direct: dict[tuple[int, datetime.datetime], tracker.Track] = {}
    confirmed: set[int] = set()
    for time, dets in scans:
        ours = [conv.detection_from_stonesoup(d) for d in scan_order(dets)]
        for snap in eng.step(conv.seconds(time), ours):
            direct[snap.id, time] = snap
            if snap.confirmed:
                confirmed.add(snap.id)
    assert {int(t.id) for t in tracks} == confirmed
    n = 0
    for track in tracks:
        for state in track.states:
            snap = direct[int(track.id), state.timestamp]
            x = conv.from_stonesoup_state(state.state_vector)
            np.testing.assert_allclose(x, snap.state, rtol=0, atol=1e-12)
            np.testing.assert_allclose(
                conv.from_stonesoup_state(state.covar), snap.covariance, rtol=0, atol=1e-12
            )
            n += 1
    assert n > 50


def test_stonesoup_gospa_of_our_tracks_equals_the_package_gospa(engine_run):
    """Stone Soup's GOSPA over our tracks equals tracker.metrics.gospa of the same positions
    (c = 10, p = 1, alpha = 2) at every time: the metric sees the states in its own order."""
    tracks, truths, _, metrics = engine_run
    for m in metrics["GOSPA"]["GOSPA Metrics"].value:
        t = m.timestamp
        est = [s.state_vector[[0, 2], 0] for tr in tracks for s in tr.states if s.timestamp == t]
        tru = [s.state_vector[[0, 2], 0] for p in truths for s in p.states if s.timestamp == t]
        ours = tracker.gospa(
            np.reshape(np.array(tru, float), (-1, 2)),
            np.reshape(np.array(est, float), (-1, 2)),
            c=10,
            p=1,
        )
        assert m.value["distance"] == pytest.approx(ours.total, rel=1e-9, abs=1e-9)


def test_stonesoup_plotter_draws_our_tracks(engine_run):
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    from stonesoup.plotter import Plotter

    tracks = engine_run[0]
    plotter = Plotter()
    plotter.plot_tracks(tracks, [0, 2])
    lines = {tuple(np.round(ln.get_xdata()[:1], 9)) for ln in plotter.ax.get_lines()}
    first = {tuple(np.round([float(t.states[0].state_vector[0, 0])], 9)) for t in tracks}
    assert first <= lines


# -- converters ------------------------------------------------------------------------------
def test_stonesoup_order():
    assert stonesoup_order(tracker.CV_2D) == ("x", "vx", "y", "vy")
    assert stonesoup_order(tracker.CV_3D) == ("x", "vx", "y", "vy", "z", "vz")
    ct = tracker.CoordinatedTurn(q=1.0, q_omega=1e-4).state
    assert stonesoup_order(ct)[:4] == ("x", "vx", "y", "vy") and "omega" in stonesoup_order(ct)


def _ss_detections():
    conv = Conversion(tracker.CV_2D, epoch=START)
    linear = LinearGaussian(4, (0, 2), CovarianceMatrix([[2.0, 0.3], [0.3, 1.5]]))
    radar = CartesianToBearingRange(
        4,
        (0, 2),
        CovarianceMatrix([[1e-4, 2e-6], [2e-6, 4.0]]),
        translation_offset=StateVector([10.0, -5.0]),
    )
    truth = State(StateVector([120.0, 1.0, 80.0, -2.0]))
    t1 = START + datetime.timedelta(seconds=3, microseconds=250001)
    dets = [
        SSDetection(linear.function(truth, noise=True), t1, linear, metadata={"snr": 12.5}),
        Clutter(StateVector([3.0, -7.0]), t1, linear),
        SSDetection(radar.function(truth, noise=True), t1, radar),
    ]
    return conv, dets, truth


def test_detection_conversion_models_agree_with_stonesoup_functions():
    """The converted model's h at a state is Stone Soup's function of the same state, in this
    package's order of z (range before bearing)."""
    conv, dets, truth = _ss_detections()
    x = conv.from_stonesoup_state(truth.state_vector)
    for det in dets:
        ours = conv.detection_from_stonesoup(det)
        ss_h = np.array([float(v) for v in det.measurement_model.function(truth).ravel()])
        order = [1, 0] if isinstance(det.measurement_model, CartesianToBearingRange) else [0, 1]
        np.testing.assert_allclose(ours.model.h(x[None])[0], ss_h[order], rtol=1e-14)
        R = np.asarray(det.measurement_model.covar())[np.ix_(order, order)]
        np.testing.assert_array_equal(ours.R, R)
        assert ours.time == pytest.approx(3.250001, abs=1e-12)
    assert conv.detection_from_stonesoup(dets[1]).origin == tracker.CLUTTER
    assert conv.detection_from_stonesoup(dets[0]).attributes == {"snr": 12.5}


def test_detections_round_trip_exactly():
    conv, dets, _ = _ss_detections()
    for det in dets:
        back = conv.detection_to_stonesoup(conv.detection_from_stonesoup(det))
        assert type(back) is type(det)
        assert back.timestamp == det.timestamp
        assert [float(v) for v in back.state_vector.ravel()] == [
            float(v) for v in det.state_vector.ravel()
        ]
        m, mb = det.measurement_model, back.measurement_model
        assert type(mb) is type(m) and tuple(mb.mapping) == tuple(m.mapping)
        np.testing.assert_array_equal(mb.covar(), m.covar())
        if isinstance(m, CartesianToBearingRange):
            np.testing.assert_array_equal(mb.translation_offset, m.translation_offset)
        assert back.metadata == det.metadata
    ours = [
        tracker.Detection.make([1.5, -2.25], [[4.0, 1.0], [1.0, 9.0]], tracker.H1, time=2.5),
        tracker.Detection.make(
            [250.0, -0.7],
            np.diag([25.0, 1e-4]),
            tracker.RangeBearing(position=(10.0, -5.0)),
            time=7.125,
            origin=tracker.CLUTTER,
        ),
    ]
    for det in ours:
        back = conv.detection_from_stonesoup(conv.detection_to_stonesoup(det))
        np.testing.assert_array_equal(back.z, det.z)
        np.testing.assert_array_equal(back.R, det.R)
        assert back.time == det.time and back.origin == det.origin
        if isinstance(det.model, tracker.RangeBearing):
            assert back.model == det.model
        else:
            np.testing.assert_array_equal(back.model.H, det.model.H)


def test_a_linear_model_that_is_not_a_selection_has_no_linear_gaussian():
    conv = Conversion()
    det = tracker.Detection.make([1.0, 2.0], np.eye(2), tracker.H2)
    with pytest.raises(tracker.InputError, match="LinearGaussian"):
        conv.detection_to_stonesoup(det)


def test_truths_and_tracks_round_trip_exactly(engine_run):
    tracks, truths, scans, _ = engine_run
    conv = Conversion(tracker.CV_2D, epoch=scans[0][0])
    ours = conv.truths_from_stonesoup(truths)
    back = {p.id: p for p in conv.truths_to_stonesoup(ours)}
    assert set(back) == {p.id for p in truths}
    for path in truths:
        other = back[path.id]
        assert [s.timestamp for s in other.states] == [s.timestamp for s in path.states]
        for a, b in zip(path.states, other.states, strict=True):
            np.testing.assert_array_equal(np.asarray(a.state_vector), np.asarray(b.state_vector))
    fields = ("id", "status", "time", "state", "covariance", "hits", "misses",
              "consecutive_misses", "age", "score", "detection", "birth_time")  # fmt: skip
    for track in tracks:
        snaps = conv.track_from_stonesoup(track)
        again = conv.track_to_stonesoup(snaps)
        assert again.id == track.id
        for a, b in zip(track.states, again.states, strict=True):
            assert a.timestamp == b.timestamp and a.lifecycle == b.lifecycle
            np.testing.assert_array_equal(np.asarray(a.state_vector), np.asarray(b.state_vector))
            np.testing.assert_array_equal(np.asarray(a.covar), np.asarray(b.covar))
        for a, b in zip(snaps, conv.track_from_stonesoup(again), strict=True):
            for f in fields:
                assert np.array_equal(getattr(a, f), getattr(b, f), equal_nan=True), f


def test_engine_tracker_on_bearing_range_detections():
    """CartesianToBearingRange detections through EngineTracker (EKF): the tracks equal the
    engine's on the converted detections, and Stone Soup's EKF updater reads the detections."""
    radar = CartesianToBearingRange(4, (0, 2), CovarianceMatrix(np.diag([1e-4, 1.0])))
    rng = np.random.default_rng(3)
    scans = []
    for k in range(8):
        t = START + datetime.timedelta(seconds=k)
        truth = State(StateVector([100.0 + 5 * k, 5.0, 50.0 - 2 * k, -2.0]))
        z = radar.function(truth) + StateVector(rng.normal(size=2) * [1e-2, 1.0])
        scans.append((t, {SSDetection(z, t, radar)}))
    eng = tracker.Tracker(motion=tracker.ConstantVelocity(q=0.1), strategy="gnn-assoll")
    mot = EngineTracker(detector=scans, engine=eng, confirmed_only=False)
    out = [set(ts) for _, ts in mot]
    assert len(out[-1]) == 1
    (track,) = out[-1]
    eng2 = tracker.Tracker(motion=tracker.ConstantVelocity(q=0.1), strategy="gnn-assoll")
    conv = Conversion(epoch=START)
    for time, dets in scans:
        snaps = eng2.step(conv.seconds(time), [conv.detection_from_stonesoup(d) for d in dets])
    np.testing.assert_allclose(
        conv.from_stonesoup_state(track.state_vector), snaps[0].state, rtol=0, atol=1e-12
    )
    ExtendedKalmanUpdater(radar).predict_measurement(track.states[-1].hypothesis.prediction)


def test_import_tracker_does_not_import_stonesoup():
    code = "import sys, tracker, tracker.interop; print('stonesoup' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
