"""The ablation options of gnn-assoll (``log_det``, ``dim_term``) against direct computation.

The reference computes every pair from the tracks and detections themselves (S = H P H^T + R by
hand, d2_Maha with numpy's solve, ln|S| with slogdet, the full -2 ln N(z; h(x^-), S) with
scipy's Gaussian density) and never reads the pair arrays' distance fields; the best hypothesis
is found by enumerating every joint hypothesis.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from conftest import random_spd
from scipy import stats

from tracker import Detection
from tracker.association.assoll import GnnAssoLL, assoll_entries, pair_costs
from tracker.association.pairs import scan_pairs
from tracker.association.strategy import FALSE_TRACK, NEW_TRACK, AssociationParams
from tracker.errors import InputError, ScenarioError
from tracker.filters.measurement import H1, H11
from tracker.runner import build_tracker
from tracker.scan import make_scan
from tracker.simulation.scenario import scenario_from_text

LN_2PI = math.log(2 * math.pi)
TERMS = [(True, True), (True, False), (False, True), (False, False)]


def _mixed_scan(rng, n_t=6, n_d=10):
    """Tracks and a scan mixing 2-D (H1) and 1-D (H11) detections with random R."""
    x = np.concatenate([rng.uniform(-20, 20, (n_t, 2)), rng.normal(size=(n_t, 2))], axis=1)
    P = random_spd(rng, 4, (n_t,)) * 4
    dets = []
    for j in range(n_d):
        m = H1 if j % 2 == 0 else H11
        z = m.h(np.array([*rng.uniform(-20, 20, 2), 0, 0]))
        dets.append(Detection.make(z, random_spd(rng, m.dim) * rng.uniform(1, 50), m))
    return x, P, dets


def _reference(x, P, dets, gate, p_d, log_det, dim_term):
    """(N_D, N_T) track entries from first principles (+inf outside the gate)."""
    out = np.full((len(dets), len(x)), np.inf)
    for j, d in enumerate(dets):
        n = d.model.dim
        for i in range(len(x)):
            H = d.model.jacobian(x[i])
            S = H @ P[i] @ H.T + d.R
            dz = d.z - d.model.h(x[i])
            d2 = float(dz @ np.linalg.solve(S, dz))
            if d2 > stats.chi2.ppf(gate, n):
                continue
            full = -2 * stats.multivariate_normal(mean=np.zeros(n), cov=S).logpdf(dz)
            v = full - 2 * math.log(p_d)
            if not log_det:
                v -= np.linalg.slogdet(S)[1]
            if not dim_term:
                v -= n * LN_2PI
            out[j, i] = v
            if not log_det and not dim_term:  # the remainder is d2_Maha - 2 ln P_D
                assert v == pytest.approx(d2 - 2 * math.log(p_d), rel=1e-9, abs=1e-9)
    return out


@pytest.mark.parametrize(("log_det", "dim_term"), TERMS)
def test_track_entries_per_term_choice(rng, log_det, dim_term):
    x, P, dets = _mixed_scan(rng)
    params = AssociationParams(p_d=0.8, beta_fd=1e-3, beta_nt=2e-4, gate_probability=0.999)
    pairs = scan_pairs(x, P, make_scan(0.0, dets), params.gate_probability)
    e = assoll_entries(pairs, params, log_det=log_det, dim_term=dim_term)
    ref = _reference(x, P, dets, params.gate_probability, params.p_d, log_det, dim_term)
    assert np.isfinite(ref).sum() >= 10  # the gate keeps enough pairs to test
    assert np.array_equal(np.isfinite(e.hit), np.isfinite(ref))
    ok = np.isfinite(ref)
    np.testing.assert_allclose(e.hit[ok], ref[ok], rtol=1e-9, atol=1e-9)
    # the other entries do not depend on the terms
    assert e.false == pytest.approx(-2 * math.log(1e-3))
    assert e.new == pytest.approx(-2 * math.log(2e-4))
    assert e.miss == pytest.approx(-2 * math.log(0.2))


def _brute_force_best(hit, false, new, miss):
    """The cheapest joint hypothesis by enumeration: each detection a gated track (no track
    twice), false or new; one miss cost per uncovered track."""
    n_d, n_t = hit.shape
    best = (math.inf, None)
    for labels in itertools.product(range(-2, n_t), repeat=n_d):
        tracks = [lab for lab in labels if lab >= 0]
        if len(set(tracks)) < len(tracks):
            continue
        cost = sum(
            hit[j, lab] if lab >= 0 else (false if lab == FALSE_TRACK else new)
            for j, lab in enumerate(labels)
        ) + miss * (n_t - len(tracks))
        if cost < best[0]:
            best = (cost, labels)
    return best


@pytest.mark.parametrize(("log_det", "dim_term"), TERMS)
@pytest.mark.parametrize("form", ["truncated", "full"])
def test_best_hypothesis_of_each_ablation_is_the_enumerated_best(rng, log_det, dim_term, form):
    params = AssociationParams(p_d=0.85, beta_fd=2e-3, beta_nt=5e-3, gate_probability=0.9999)
    strategy = GnnAssoLL(form=form, log_det=log_det, dim_term=dim_term)
    for _ in range(5):
        x, P, dets = _mixed_scan(rng, n_t=3, n_d=4)
        pairs = scan_pairs(x, P, make_scan(0.0, dets), params.gate_probability)
        ref = _reference(x, P, dets, params.gate_probability, params.p_d, log_det, dim_term)
        cost, labels = _brute_force_best(
            ref, -2 * math.log(2e-3), -2 * math.log(5e-3), -2 * math.log(0.15)
        )
        [got] = strategy.assign(pairs, params)
        assert got.cost == pytest.approx(cost, rel=1e-9)
        assert tuple(got.det_track.tolist()) == labels


def _one_track(pos_var=1.0):
    return np.zeros((1, 4)), np.diag([pos_var, pos_var, 1.0, 1.0])[None]


def test_pair_costs_at_p_d_one_are_the_pairs_likelihood_term_bit_for_bit(rng):
    """gnn-assoll's track entries at P_D = 1 and the likelihood of the track logic and of JPDA
    (ScanPairs.neg_log_likelihood2) are one computation: equal bit for bit; at P_D < 1 the
    entries exceed it by -2 ln P_D."""
    x, P, dets = _mixed_scan(rng)
    pairs = scan_pairs(x, P, make_scan(0.0, dets), 0.999)
    nll2 = pairs.neg_log_likelihood2()
    assert pairs.size > 10
    assert pair_costs(pairs, 1.0).tobytes() == nll2.tobytes()
    np.testing.assert_allclose(pair_costs(pairs, 0.8) - nll2, -2 * math.log(0.8), rtol=1e-12)


def test_log_det_stops_an_uncertain_detection_stealing():
    """Paper, "stealing": detection b (R = 100 I) is nearer in d2_Maha than detection a
    (R = I), but its ln|S| is larger. Hand values: a: S = 2 I, d2 = 9/2, ln|S| = 2 ln 2;
    b: S = 101 I, d2 = 100/101, ln|S| = 2 ln 101."""
    x, P = _one_track()
    dets = [
        Detection.make(np.array([3.0, 0.0]), np.eye(2), H1),
        Detection.make(np.array([10.0, 0.0]), 100 * np.eye(2), H1),
    ]
    params = AssociationParams(p_d=0.9, beta_fd=1e-4, beta_nt=1e-5, gate_probability=0.999)
    pairs = scan_pairs(x, P, make_scan(0.0, dets), params.gate_probability)
    full = GnnAssoLL().assign(pairs, params)[0].det_track.tolist()
    no_logdet = GnnAssoLL(log_det=False).assign(pairs, params)[0].det_track.tolist()
    assert 4.5 + 2 * math.log(2) < 100 / 101 + 2 * math.log(101)  # a is nearer in d2_AssoLL
    assert full == [0, FALSE_TRACK]
    assert no_logdet == [FALSE_TRACK, 0]


def test_dim_term_decides_between_a_1d_and_a_2d_detection():
    """A 1-D (H11) detection a and a 2-D (H1) detection b of one track (P = I): without
    n ln 2pi, b costs 2 ln 2 and a costs ln 2 + z_a^2 / 2 = 2 ln 2 + 1 (b wins); with it, a
    gains ln 2pi = 1.84 > 1 over b (a wins)."""
    x, P = _one_track()
    za = math.sqrt(2 * (math.log(2) + 1))
    dets = [
        Detection.make(np.array([za]), np.eye(1), H11),
        Detection.make(np.array([0.0, 0.0]), np.eye(2), H1),
    ]
    params = AssociationParams(p_d=0.9, beta_fd=1e-4, beta_nt=1e-5, gate_probability=0.999)
    pairs = scan_pairs(x, P, make_scan(0.0, dets), params.gate_probability)
    e = assoll_entries(pairs, params, dim_term=False)
    assert e.hit[0, 0] - e.hit[1, 0] == pytest.approx(1.0)
    full = GnnAssoLL().assign(pairs, params)[0].det_track.tolist()
    no_dim = GnnAssoLL(dim_term=False).assign(pairs, params)[0].det_track.tolist()
    assert full == [0, FALSE_TRACK]
    assert no_dim == [FALSE_TRACK, 0]
    # dropping ln|S| alone keeps the 1-D detection: a costs (ln 2 + 1) + ln 2pi = 3.53,
    # b costs 0 + 2 ln 2pi = 3.68
    no_logdet = GnnAssoLL(log_det=False).assign(pairs, params)[0].det_track.tolist()
    assert no_logdet == [0, FALSE_TRACK]


SCENARIO = """
name: terms
seed: 1
timing: {frames: 3, dt: 1.0}
region: {x: [-100, 100], y: [-100, 100]}
targets:
  - {state: [0, 0, 1, 0]}
sensors:
  - {name: s, model: H1, p_d: 0.9, noise: {R: [[4, 0], [0, 4]]}}
tracker:
  strategy: gnn-assoll
  options: OPTIONS
"""


def test_options_from_a_scenario_file():
    sc = scenario_from_text(SCENARIO.replace("OPTIONS", "{log_det: false, dim_term: false}"))
    tr = build_tracker(sc)
    assert (tr.strategy.log_det, tr.strategy.dim_term) == (False, False)
    tr = build_tracker(scenario_from_text(SCENARIO.replace("OPTIONS", "{}")))
    assert (tr.strategy.log_det, tr.strategy.dim_term) == (True, True)
    with pytest.raises(ScenarioError, match="log_det must be true or false"):
        scenario_from_text(SCENARIO.replace("OPTIONS", "{log_det: 3}"))
    with pytest.raises(InputError, match="dim_term must be true or false"):
        GnnAssoLL(dim_term="no")  # type: ignore[arg-type]


def test_new_track_label_unaffected_by_terms():
    """A detection outside every gate is false or new whatever the terms (beta_NT > beta_FD:
    new)."""
    x, P = _one_track()
    dets = [Detection.make(np.array([500.0, 0.0]), np.eye(2), H1)]
    params = AssociationParams(p_d=0.9, beta_fd=1e-6, beta_nt=1e-5, gate_probability=0.999)
    pairs = scan_pairs(x, P, make_scan(0.0, dets), params.gate_probability)
    for log_det, dim_term in TERMS:
        [a] = GnnAssoLL(log_det=log_det, dim_term=dim_term).assign(pairs, params)
        assert a.det_track.tolist() == [NEW_TRACK]


@pytest.mark.parametrize(("log_det", "dim_term"), TERMS)
def test_mht_uses_the_same_term_choice(rng, log_det, dim_term):
    """The MHT's hypotheses of the confirmed tracks (ClusterHypotheses, whose every child's
    track entries are pair_costs with its terms) and its ranking of the tentative tracks
    (gnn-assoll) take the chosen terms too."""
    from tracker import Tracker

    x, P, dets = _mixed_scan(rng)
    params = AssociationParams(p_d=0.8, beta_fd=1e-3, beta_nt=2e-4, gate_probability=0.999)
    pairs = scan_pairs(x, P, make_scan(0.0, dets), params.gate_probability)
    tr = Tracker(strategy="mht", strategy_options={"log_det": log_det, "dim_term": dim_term})
    h = tr.strategy.make_hypotheses()
    hit = pair_costs(pairs, params.p_d, h.log_det, h.dim_term)
    ref = _reference(x, P, dets, params.gate_probability, params.p_d, log_det, dim_term)
    assert pairs.size == np.isfinite(ref).sum()
    np.testing.assert_allclose(hit, ref[pairs.det, pairs.track], rtol=1e-9, atol=1e-9)
    [got] = tr.strategy.assign(pairs, params)
    [want] = GnnAssoLL(log_det=log_det, dim_term=dim_term).assign(pairs, params)
    assert got.det_track.tolist() == want.det_track.tolist() and got.cost == want.cost
    with pytest.raises(InputError, match="log_det must be true or false"):
        Tracker(strategy="mht", strategy_options={"log_det": "no"})
