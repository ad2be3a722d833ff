"""A new target's state prior as a per-detection new-target density (tracker.lifecycle.birth):
the log factor against scipy's densities and a numerical integral, its place in gnn-assoll's
new-track column, jpda's and the mht's unassigned density and the score logic's initial score,
the checks, and the tracker without a birth model."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy import stats

from tracker import AssociationParams, Detection, Tracker
from tracker.errors import InputError
from tracker.filters.measurement import H1, XY_VXVY
from tracker.lifecycle.birth import VelocityMixtureBirth, new_log_factor, velocity_rows
from tracker.lifecycle.confidence import LogisticScore


def _mixture_by_scipy(model: VelocityMixtureBirth, zv, Rv) -> float:
    """ln(w_0 + sum_k w_k V_v N(z_v; m_k, s_k^2 I + R_v)) with scipy's normal density."""
    total = model.uniform_weight
    for k, (w, s) in enumerate(zip(model.weights, model.stds, strict=True)):
        mean = np.zeros(2) if model.means is None else np.asarray(model.means[k])
        cov = s * s * np.eye(2) + Rv
        total += w * model.velocity_volume * stats.multivariate_normal(mean, cov).pdf(zv)
    return math.log(total)


def test_the_log_factor_is_the_mixtures_density_by_scipy():
    """A hand-worked mixture (0.2 uniform over 900 (m/s)^2, 0.5 at rest with std 0.1 m/s,
    0.3 at (4, -3) m/s with std 2 m/s) at three measured velocities, correlated R_v."""
    model = VelocityMixtureBirth(900.0, (0.5, 0.3), (0.1, 2.0), means=((0.0, 0.0), (4.0, -3.0)))
    assert model.uniform_weight == pytest.approx(0.2, abs=1e-15)
    zv = np.array([[0.02, -0.05], [3.5, -2.0], [12.0, 11.0]])
    Rv = np.array(
        [
            [[0.01, 0.002], [0.002, 0.02]],
            [[0.3, -0.1], [-0.1, 0.5]],
            [[1.0, 0.0], [0.0, 1.0]],
        ]
    )
    got = model.velocity_log_factor(zv, Rv)
    want = [_mixture_by_scipy(model, zv[j], Rv[j]) for j in range(3)]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    # the report at rest is far likelier new than beta_NT says, the fast one nearly w_0 as likely
    assert got[0] > 5.0 and got[2] == pytest.approx(math.log(0.2), abs=1e-6)


def test_a_gaussian_component_is_the_integral_of_the_prior_times_the_measurement():
    """V_v integral N(v; 0, s^2 I) N(z_v; v, R_v) dv by a midpoint sum over a grid of v
    equals the closed form V_v N(z_v; 0, s^2 I + R_v) (weight 1 on the Gaussian)."""
    model = VelocityMixtureBirth(900.0, (1.0,), (0.3,))
    zv, Rv = np.array([0.25, -0.1]), np.array([[0.04, 0.01], [0.01, 0.09]])
    h = 0.004
    g = np.arange(-2.0, 2.0, h) + h / 2
    vx, vy = np.meshgrid(g, g, indexing="ij")
    v = np.stack([vx, vy], axis=-1)
    prior = stats.multivariate_normal(np.zeros(2), 0.09 * np.eye(2)).pdf(v)
    meas = stats.multivariate_normal(np.zeros(2), Rv).pdf(zv - v)
    integral = 900.0 * float((prior * meas).sum()) * h * h
    got = float(model.velocity_log_factor(zv[None], Rv[None])[0])
    assert got == pytest.approx(math.log(integral), abs=1e-6)


def _scan(dets):
    from tracker.core.steps import prepare_scan
    from tracker.filters.motion import ConstantVelocity
    from tracker.filters.registry import make_filter
    from tracker.trackset import TrackSet

    scan, _ = prepare_scan(
        TrackSet.empty(4, 0),
        None,
        0.0,
        dets,
        ConstantVelocity(q=1.0),
        make_filter("ekf", "batched"),
    )
    return scan


def test_a_scans_factor_reads_the_velocity_block_and_leaves_positions_alone():
    """xy-vxvy: the factor of the velocity entries of z and the velocity block of R (its
    correlation with the position integrates out); H1 (a position only): 0."""
    model = VelocityMixtureBirth(900.0, (0.6,), (0.2,))
    R4 = np.array(
        [
            [9.0, 0.5, 0.1, 0.0],
            [0.5, 9.0, 0.0, 0.2],
            [0.1, 0.0, 0.01, 0.001],
            [0.0, 0.2, 0.001, 0.02],
        ]
    )
    dets = [
        Detection(np.array([10.0, 20.0]), 4.0 * np.eye(2), H1, 0.0),
        Detection(np.array([5.0, -3.0, 0.05, 0.1]), R4, XY_VXVY, 0.0),
        Detection(np.array([7.0, 1.0, 6.0, 2.0]), R4, XY_VXVY, 0.0),
    ]
    scan = _scan(dets)
    got = new_log_factor(model, scan)
    assert got is not None and got[0] == 0.0
    for j in (1, 2):
        want = _mixture_by_scipy(model, dets[j].z[2:], R4[2:, 2:])
        assert got[j] == pytest.approx(want, abs=1e-12)
    assert new_log_factor(None, scan) is None
    from tracker.filters.state import CV_2D

    assert velocity_rows(XY_VXVY, CV_2D) == (2, 3) and velocity_rows(H1, CV_2D) is None


P = AssociationParams(p_d=0.9, beta_fd=1e-6, beta_nt=1e-7, gate_probability=0.9999)
BIRTH = VelocityMixtureBirth(900.0, (0.5,), (0.1,))
R4 = np.diag([4.0, 4.0, 0.01, 0.01])


def _tracker(strategy="gnn-assoll", birth=BIRTH, **kw):
    t = Tracker(strategy=strategy, params=P, birth_model=birth, **kw)
    t.start_confirmed(0.0, np.array([[0.0, 0.0, 1.0, 0.0]]), np.diag([4.0, 4.0, 0.5, 0.5])[None])
    return t


def _factor(z):
    return _mixture_by_scipy(BIRTH, np.asarray(z[2:]), R4[2:, 2:])


def test_gnn_assoll_new_track_cost_is_minus_two_ln_beta_nt_j_by_brute_force():
    """A confirmed track and three detections (one near it, two far: at rest and at speed).
    Every labelling of the truncated matrix (a gated track, false or new per detection; each
    track at most once) by hand, with -2 ln beta_NT,j = -2 ln beta_NT - 2 ln factor_j: the
    best is gnn-assoll's labels and cost. beta_NT < beta_FD, so the fast far report is false
    and the one at rest new (its factor beats beta_FD / beta_NT = 10)."""
    from tracker.association.assoll import GnnAssoLL, pair_costs
    from tracker.association.strategy import FALSE_TRACK, NEW_TRACK

    zs = [
        np.array([1.5, 0.4, 1.0, 0.05]),
        np.array([300.0, 40.0, 0.01, -0.02]),
        np.array([-200.0, 90.0, 5.0, 3.0]),
    ]
    t = _tracker()
    t.step(1.0, [Detection(z, R4, XY_VXVY, 1.0) for z in zs])
    pairs = t.last_pairs.gated(P.gate_probability)
    assert pairs.log_new is not None
    np.testing.assert_allclose(pairs.log_new, [_factor(z) for z in zs], atol=1e-12)
    new = [-2 * math.log(P.beta_nt) - 2 * _factor(z) for z in zs]
    np.testing.assert_allclose(pairs.new_costs(P.beta_nt), new, atol=1e-12)
    false = -2 * math.log(P.beta_fd)
    miss = -2 * math.log(1 - P.p_d)
    keys = zip(pairs.track.tolist(), pairs.det.tolist(), strict=True)
    hit = dict(zip(keys, pair_costs(pairs, P.p_d).tolist(), strict=True))
    best = (math.inf, None)
    for labels in itertools.product([0, FALSE_TRACK, NEW_TRACK], repeat=3):
        if labels.count(0) > 1 or any(lb == 0 and (0, j) not in hit for j, lb in enumerate(labels)):
            continue
        cost = sum(
            hit[0, j] if lb == 0 else (false if lb == FALSE_TRACK else new[j])
            for j, lb in enumerate(labels)
        ) + (0.0 if 0 in labels else miss)
        best = min(best, (cost, labels), key=lambda c: c[0])
    (got,) = GnnAssoLL().assign(pairs, P)
    assert tuple(got.det_track.tolist()) == best[1] == (0, NEW_TRACK, FALSE_TRACK)
    assert got.cost == pytest.approx(best[0], abs=1e-9)
    # without the birth model the one at rest is false too
    (plain,) = GnnAssoLL().assign(_tracker_pairs(zs, None), P)
    assert plain.det_track.tolist() == [0, FALSE_TRACK, FALSE_TRACK]


def _tracker_pairs(zs, birth):
    t = _tracker(birth=birth)
    t.step(1.0, [Detection(z, R4, XY_VXVY, 1.0) for z in zs])
    return t.last_pairs.gated(P.gate_probability)


@pytest.mark.parametrize("score", [None, -1.5])
def test_jpda_and_mht_take_each_detections_unassigned_density(score):
    """One track, one detection: the jpda marginal of the pair is P_D N / (P_D N + (1 - P_D)
    lambda_j), lambda_j = beta_FD,j + beta_NT,j (beta_FD,j = beta_FD e^{-l(s)} with a score);
    the mht's pair cost is shifted by 2 ln(lambda_j / (beta_FD + beta_NT))."""
    from tracker.association.assoll import pair_costs
    from tracker.association.jpda import jpda_marginals_from_pairs

    z = np.array([1.5, 0.4, 0.9, 0.05])
    sm = None if score is None else LogisticScore(slope=1.0, intercept=0.0)
    t = _tracker(score_model=sm)
    t.step(1.0, [Detection(z, R4, XY_VXVY, 1.0, score=np.nan if score is None else score)])
    pairs = t.last_pairs
    assert pairs.size == 1
    ln_n = -0.5 * float(pairs.neg_log_likelihood2()[0])
    fd = P.beta_fd * (1.0 if score is None else math.exp(-score))
    lam = fd + P.beta_nt * math.exp(_factor(z))
    w_hit, w_miss = P.p_d * math.exp(ln_n), (1 - P.p_d) * lam
    m = jpda_marginals_from_pairs(pairs, P)
    assert m.pair[0] == pytest.approx(w_hit / (w_hit + w_miss), rel=1e-12)
    shift = pairs.unassigned_shift(P.beta_fd, P.beta_nt)
    assert shift[0] == pytest.approx(2 * math.log(lam / (P.beta_fd + P.beta_nt)), abs=1e-12)
    mht = Tracker(strategy="mht", params=P, birth_model=BIRTH, score_model=sm)
    si = mht.hypotheses._scan_input(pairs, P, np.array([0], np.int64))
    assert si.hit[0] == pytest.approx(pair_costs(pairs, P.p_d)[0] + shift[0], abs=1e-12)


@pytest.mark.parametrize("strategy", ["gnn-assoll", "mht", "jpda"])
@pytest.mark.parametrize("score", [None, 2.0])
def test_the_score_logic_starts_a_track_at_ln_beta_nt_j_over_beta_fd_j(strategy, score):
    """A track born from a report at rest starts at ln(beta_NT,j / beta_FD,j) =
    ln(beta_NT / beta_FD) + ln factor_j + l(s); one born from a position only at
    ln(beta_NT / beta_FD) + l(s)."""
    from tracker.lifecycle.score import ScoreLogic

    logic = ScoreLogic.from_params(P, confirm_threshold=50.0, delete_drop=50.0)
    sm = None if score is None else LogisticScore(slope=0.5, intercept=-1.0)
    t = Tracker(strategy=strategy, params=P, lifecycle=logic, birth_model=BIRTH, score_model=sm)
    z = np.array([5.0, 5.0, 0.03, -0.02])
    tracks = t.step(
        0.0,
        [
            Detection(z, R4, XY_VXVY, 0.0, score=np.nan if score is None else score),
            Detection(
                np.array([900.0, 0.0]),
                4.0 * np.eye(2),
                H1,
                0.0,
                score=np.nan if score is None else score,
            ),
        ],
    )
    by_x = sorted(tracks, key=lambda tr: tr.position[0])
    ell = 0.0 if score is None else -1.0 + 0.5 * score
    base = math.log(P.beta_nt / P.beta_fd) + ell
    assert by_x[0].score == pytest.approx(base + _factor(z), abs=1e-12)
    assert by_x[1].score == pytest.approx(base, abs=1e-12)


def test_bad_configurations_name_their_key():
    for kw, key in (
        ({"velocity_volume": 0.0, "weights": (0.5,), "stds": (0.1,)}, "velocity_volume"),
        ({"velocity_volume": math.inf, "weights": (0.5,), "stds": (0.1,)}, "velocity_volume"),
        ({"velocity_volume": 900.0, "weights": (0.7, 0.6), "stds": (0.1, 1.0)}, "weights"),
        ({"velocity_volume": 900.0, "weights": (-0.1,), "stds": (0.1,)}, "weights"),
        ({"velocity_volume": 900.0, "weights": (0.5,), "stds": (0.0,)}, "stds"),
        ({"velocity_volume": 900.0, "weights": (0.5,), "stds": (0.1, 0.2)}, "weights"),
        ({"velocity_volume": 900.0, "weights": 0.5, "stds": (0.1,)}, "weights"),
        (
            {
                "velocity_volume": 900.0,
                "weights": (0.5,),
                "stds": (0.1,),
                "means": ((1.0,), (2.0,)),
            },
            "means",
        ),
    ):
        with pytest.raises(InputError) as e:
            VelocityMixtureBirth(**kw)
        assert e.value.where == key, kw
    with pytest.raises(InputError) as e:
        Tracker(birth_model=object())
    assert e.value.where == "birth_model"
    with pytest.raises(InputError) as e:  # 3-entry means for a 2-D velocity
        m = VelocityMixtureBirth(900.0, (0.5,), (0.1,), means=((0.0, 0.0, 0.0),))
        Tracker(birth_model=m).step(0.0, [Detection(np.zeros(4), R4, XY_VXVY, 0.0)])
    assert e.value.where == "means"

    class Wrong:
        def log_factor(self, scan):
            return np.zeros(scan.size + 1)

    t = Tracker(birth_model=Wrong())
    with pytest.raises(InputError) as e:
        t.step(0.0, [Detection(np.zeros(4), R4, XY_VXVY, 0.0)])
    assert e.value.where == "birth_model"
    from tracker.association.assoll import GnnAssoLL

    pairs = _tracker_pairs([np.array([1.5, 0.4, 1.0, 0.05])], BIRTH)
    with pytest.raises(InputError) as e:
        GnnAssoLL().assign(pairs, P, k=2)
    assert e.value.where == "birth_model"


@pytest.mark.parametrize("strategy", ["gnn-maha", "gnn-assoll", "mht", "jpda"])
def test_without_a_birth_model_and_with_a_factor_of_one_the_tracks_are_the_old_ones(strategy):
    """No birth model: no per-detection density (``log_new`` None, get_params round trip);
    a model whose factor is 1 everywhere (all weight on beta_NT's uniform density) takes the
    per-detection path and gives the same tracks, states and scores."""
    truth = np.array([[0.0, 0.0, 1.0, 0.5], [40.0, 10.0, 0.0, 0.0], [-30.0, 60.0, -1.0, 0.0]])
    runs = []
    for birth in (None, VelocityMixtureBirth(900.0, (0.0,), (1.0,))):
        rng = np.random.default_rng(7)
        t = Tracker(strategy=strategy, params=P, birth_model=birth)
        assert t.get_params()["birth_model"] is birth
        assert Tracker(**t.get_params()).birth_model is birth
        ids = []
        for k in range(12):
            x = truth + k * np.c_[truth[:, 2:], np.zeros((3, 2))]
            dets = [
                Detection(x[i] + rng.normal(0, [1.0, 1.0, 0.05, 0.05]), R4, XY_VXVY, float(k))
                for i in range(3)
                if (k + i) % 4
            ]
            dets.append(Detection(rng.uniform(-300, 300, 2), 4.0 * np.eye(2), H1, float(k)))
            tracks = t.step(float(k), dets)
            ids.append(t.last_decision.det_track_id.tolist())
            if birth is None:
                assert t.last_pairs.log_new is None
        runs.append((ids, tracks))
    (ids0, tr0), (ids1, tr1) = runs
    assert ids0 == ids1
    np.testing.assert_allclose(tr0.states, tr1.states, rtol=0, atol=1e-12)
    np.testing.assert_allclose([a.score for a in tr0], [b.score for b in tr1], rtol=0, atol=1e-12)


@pytest.mark.parametrize("strategy", ["gnn-assoll", "mht", "jpda"])
def test_without_a_birth_gate_a_report_the_hypotheses_call_new_starts_a_track(strategy):
    """A report at rest 30 m from a confirmed track under way: inside the track's birth gate,
    so it starts nothing with one (and the track, whose likelihood is below beta_NT,j, does
    not take it either); with birth_gate=None it starts a track."""
    from tracker.core.decision import STARTED, UNUSED

    z = np.array([30.0, 1.0, 0.0, 0.0])
    kinds = []
    for gate in (0.9999, None):
        t = Tracker(strategy=strategy, params=P, birth_model=BIRTH, birth_gate=gate)
        t.start_confirmed(
            0.0, np.array([[0.0, 0.0, 1.0, 0.0]]), np.diag([400.0, 400.0, 0.5, 0.5])[None]
        )
        t.step(1.0, [Detection(z, R4, XY_VXVY, 1.0)])
        kinds.append(int(t.last_decision.det_kind[0]))
    assert kinds == [UNUSED, STARTED]
    with pytest.raises(InputError) as e:
        Tracker(birth_gate=0.0)
    assert e.value.where == "birth_gate"


SCENARIO = """\
name: births
seed: 3
timing: {frames: 5, dt: 1.0}
region: {x: [-1000, 1000], y: [-1000, 1000]}
targets:
  - {state: [0, 0, 1, 0], motion: {q: 0.01}}
sensors:
  - name: radar
    model: H1
    p_d: 0.9
    noise: {R: [[25, 0], [0, 25]]}
tracker:
  strategy: gnn-assoll
BIRTH
"""


def test_a_scenario_tracker_takes_a_birth_model_and_no_birth_gate():
    """``tracker.birth_model`` and ``tracker.birth_gate: null`` reach the Tracker; a mistake is
    a ScenarioError naming the key."""
    from tracker.errors import ScenarioError
    from tracker.runner.build import build_tracker
    from tracker.simulation.scenario import scenario_from_text

    def built(text):
        return build_tracker(scenario_from_text(SCENARIO.replace("BIRTH\n", text)))

    t = built(
        "  birth_model: {velocity_mixture: {velocity_volume: 900, weights: [0.2, 0.3],"
        " stds: [0.1, 2.0], means: [[0, 0], [4, -3]]}}\n  birth_gate: null\n"
    )
    assert t.birth_model == VelocityMixtureBirth(
        900.0, (0.2, 0.3), (0.1, 2.0), means=((0.0, 0.0), (4.0, -3.0))
    )
    assert t.birth_gate is None
    plain = built("")
    assert plain.birth_model is None and plain.birth_gate == 0.9999
    for text, key in (
        (
            "  birth_model: {velocity_mixture: {velocity_volume: 900, weights: [0.7, 0.6],"
            " stds: [0.1, 1.0]}}\n",
            "weights",
        ),
        (
            "  birth_model: {velocity_mixture: {velocity_volume: 0, weights: [0.5],"
            " stds: [0.1]}}\n",
            "velocity_volume",
        ),
        (
            "  birth_model: {velocity_mixture: {velocity_volume: 900, weights: [0.5],"
            " stds: [0.1, 0.2]}}\n",
            "stds",
        ),
        ("  birth_model: {gaussian: {}}\n", "gaussian"),
    ):
        with pytest.raises(ScenarioError, match=key):
            built(text)


def test_a_runs_summary_records_its_birth_model_and_birth_gate():
    """summary.json's settings name the birth model (its repr, null without one), the birth
    gate (null for none), the filter and the score model, so that a run says what made it."""
    from tracker.runner.run import run_scenario
    from tracker.simulation.scenario import scenario_from_text

    def settings(text):
        scenario = scenario_from_text(SCENARIO.replace("BIRTH\n", text))
        return run_scenario(scenario).summary()["settings"]

    s = settings(
        "  birth_model: {velocity_mixture: {velocity_volume: 900, weights: [0.25],"
        " stds: [0.1]}}\n  birth_gate: null\n"
    )
    assert s["birth_model"] == repr(VelocityMixtureBirth(900.0, (0.25,), (0.1,)))
    assert s["birth_gate"] is None
    assert s["filter"] == "ekf" and s["score_model"] is None
    plain = settings("")
    assert plain["birth_model"] is None and plain["birth_gate"] == 0.9999
