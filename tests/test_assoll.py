"""gnn-assoll and the association-LL matrices against brute-force enumeration.

The reference enumerates every joint hypothesis of a scan (each detection: a gated track, false,
or new; no track twice) and scores it directly from eq_joint_association_probability with
scipy's Gaussian density: ln N(z; h(x^-), S) + ln P_D per hit, ln beta_FD, ln beta_NT, and
ln(1 - P_D) per missed track (V_z = 1). It never looks at the matrices.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy import stats
from scipy.optimize import linear_sum_assignment
from scipy.special import comb

from tracker.association.assoll import (
    GnnAssoLL,
    assoll_entries,
    full_assoll_matrix,
    ranked_hypotheses,
    truncated_assoll_matrix,
)
from tracker.association.gnn import GnnMahalanobis
from tracker.association.murty import k_best_assignments
from tracker.association.pairs import ScanPairs, scan_pairs
from tracker.association.strategy import FALSE_TRACK, NEW_TRACK, AssociationParams
from tracker.errors import InputError
from tracker.scan import make_scan
from tracker.strategies import make_strategy
from tracker.types import Detection


def _log(p: float) -> float:
    return -math.inf if p == 0.0 else math.log(p)


class Problem:
    """Random innovations dz_ji and covariances S_ji, a gate mask, mixed dimensions 1 and 2."""

    def __init__(self, rng, n_t, n_d, p_gate=0.7, dims=(1, 2)):
        self.n_t, self.n_d = n_t, n_d
        self.dim = rng.choice(dims, size=n_d)
        self.dz, self.S = {}, {}
        self.gated = np.zeros((n_d, n_t), bool)
        for j in range(n_d):
            for i in range(n_t):
                n = int(self.dim[j])
                A = rng.normal(size=(n, n))
                self.S[j, i] = A @ A.T + rng.uniform(0.2, 3.0) * np.eye(n)
                self.dz[j, i] = rng.normal(size=n) * rng.uniform(0.3, 2.0)
                self.gated[j, i] = rng.random() < p_gate

    def pairs(self) -> ScanPairs:
        dj, ti = np.nonzero(self.gated)
        d2 = [
            float(self.dz[j, i] @ np.linalg.solve(self.S[j, i], self.dz[j, i]))
            for j, i in zip(dj, ti, strict=True)
        ]
        logdet = [float(np.linalg.slogdet(self.S[j, i])[1]) for j, i in zip(dj, ti, strict=True)]
        return ScanPairs(
            n_tracks=self.n_t,
            n_dets=self.n_d,
            track=ti.astype(np.intp),
            det=dj.astype(np.intp),
            d2_maha=np.array(d2, float),
            log_det_s=np.array(logdet, float),
            dim=self.dim[dj].astype(np.intp),
            det_dim=self.dim.astype(np.intp),
        )

    def hypotheses(self, params: AssociationParams) -> list[tuple[float, tuple[int, ...]]]:
        """Every joint hypothesis with positive probability: (ln P, labels), best first."""
        out = []
        options = [
            [FALSE_TRACK, NEW_TRACK] + [i for i in range(self.n_t) if self.gated[j, i]]
            for j in range(self.n_d)
        ]
        for labels in itertools.product(*options):
            hits = [t for t in labels if t >= 0]
            if len(hits) != len(set(hits)):
                continue
            lp = 0.0
            for j, t in enumerate(labels):
                if t >= 0:
                    lp += stats.multivariate_normal.logpdf(
                        self.dz[j, t], mean=np.zeros(self.dim[j]), cov=self.S[j, t]
                    ) + _log(params.p_d)
                elif t == FALSE_TRACK:
                    lp += _log(params.beta_fd)
                else:
                    lp += _log(params.beta_nt)
            n_miss = self.n_t - len(hits)
            if n_miss:
                lp += n_miss * _log(1.0 - params.p_d)
            if lp > -math.inf:
                out.append((lp, tuple(labels)))
        out.sort(key=lambda h: -h[0])
        return out


def n_hypotheses(n_t: int, n_d: int) -> int:
    """eq_number_of_hypotheses."""
    return sum(
        comb(n_d, ndt, exact=True)
        * comb(n_d - ndt, nfd, exact=True)
        * math.factorial(n_t)
        // math.factorial(n_t - ndt)
        for ndt in range(min(n_d, n_t) + 1)
        for nfd in range(n_d - ndt + 1)
    )


def random_params(rng, p_d=None, beta_fd=None, beta_nt=None) -> AssociationParams:
    return AssociationParams(
        p_d=rng.uniform(0.5, 0.99) if p_d is None else p_d,
        beta_fd=math.exp(rng.uniform(-6, -1)) if beta_fd is None else beta_fd,
        beta_nt=math.exp(rng.uniform(-6, -1)) if beta_nt is None else beta_nt,
    )


def assert_same_ranking(ranked, ref):
    """``ranked`` [(cost, labels)] holds exactly the hypotheses of ``ref`` [(ln P, labels)] with
    cost = -2 ln P, in non-decreasing cost (hypotheses of equal probability in any order)."""
    got = {tuple(np.asarray(h).tolist()): c for c, h in ranked}
    assert len(got) == len(ranked) == len(ref)
    assert set(got) == {h for _, h in ref}
    for lp, h in ref:
        assert got[h] == pytest.approx(-2 * lp, rel=1e-9, abs=1e-9)
    costs = [c for c, _ in ranked]
    assert all(a <= b + 1e-9 * (1 + abs(b)) for a, b in zip(costs, costs[1:], strict=False))


def labels_of(cols, n_t, n_d):
    return tuple(int(c) if c < n_t else FALSE_TRACK if c < n_t + n_d else NEW_TRACK for c in cols)


@pytest.mark.parametrize("seed", range(40))
def test_full_and_truncated_give_the_brute_force_best(seed):
    rng = np.random.default_rng(seed)
    prob = Problem(rng, int(rng.integers(0, 4)), int(rng.integers(0, 4)))
    params = random_params(rng)
    pairs = prob.pairs()
    best_lp, best_labels = prob.hypotheses(params)[0]
    n_t, n_d = prob.n_t, prob.n_d

    full = full_assoll_matrix(pairs, params)
    assert full.shape == (n_t + 2 * n_d,) * 2
    if full.size:
        r, c = linear_sum_assignment(full)
        assert labels_of(c[:n_d], n_t, n_d) == best_labels
        assert full[r, c].sum() == pytest.approx(-2.0 * best_lp, rel=1e-9, abs=1e-9)

    trunc = truncated_assoll_matrix(pairs, params)
    assert trunc.shape == (n_d, n_t + 2 * n_d)
    if trunc.size:
        r, c = linear_sum_assignment(trunc)
        assert labels_of(c, n_t, n_d) == best_labels
        # the truncated score is the joint log-probability minus N_T ln(1 - P_D)
        trunc_lp = -0.5 * trunc[r, c].sum()
        assert trunc_lp == pytest.approx(
            best_lp - n_t * math.log(1 - params.p_d), rel=1e-9, abs=1e-9
        )

    for form in ("truncated", "full"):
        (a,) = GnnAssoLL(form).assign(pairs, params)
        assert tuple(a.det_track.tolist()) == best_labels
        assert a.cost == pytest.approx(-2.0 * best_lp, rel=1e-9, abs=1e-9)


def test_one_track_two_detections_has_eight_hypotheses():
    rng = np.random.default_rng(1)
    prob = Problem(rng, 1, 2, p_gate=1.0)
    params = random_params(rng)
    ref = prob.hypotheses(params)
    assert len(ref) == n_hypotheses(1, 2) == 8
    ranked = k_best_assignments(truncated_assoll_matrix(prob.pairs(), params), 1000)
    assert len(ranked) == 8
    labels = [labels_of(c, 1, 2) for _, c in ranked]
    assert len(set(labels)) == 8
    assert set(labels) == {h for _, h in ref}


@pytest.mark.parametrize("seed", range(15))
def test_murty_on_truncated_matrix_enumerates_every_hypothesis_once(seed):
    rng = np.random.default_rng(100 + seed)
    n_t, n_d = int(rng.integers(0, 4)), int(rng.integers(1, 4))
    all_gated = seed % 2 == 0
    prob = Problem(rng, n_t, n_d, p_gate=1.0 if all_gated else 0.6)
    params = random_params(rng)
    ref = prob.hypotheses(params)
    if all_gated:
        assert len(ref) == n_hypotheses(n_t, n_d)
    trunc = truncated_assoll_matrix(prob.pairs(), params)
    ranked = k_best_assignments(trunc, 10_000)
    assert len(ranked) == len(ref)
    got = {labels_of(c, n_t, n_d): cost for cost, c in ranked}
    assert len(got) == len(ref)
    offset = n_t * math.log(1 - params.p_d)
    for lp, labels in ref:
        assert -0.5 * got[labels] == pytest.approx(lp - offset, rel=1e-9, abs=1e-9)
    # and the strategy's k-best: full -2 ln P, best first
    hyps = GnnAssoLL().assign(prob.pairs(), params, k=len(ref) + 5)
    assert_same_ranking([(h.cost, h.det_track) for h in hyps], ref)


@pytest.mark.parametrize("seed", range(25))
def test_p_d_one_makes_a_missed_track_impossible(seed):
    rng = np.random.default_rng(200 + seed)
    n_t, n_d = int(rng.integers(1, 4)), int(rng.integers(0, 5))
    prob = Problem(rng, n_t, n_d, p_gate=0.8)
    params = random_params(rng, p_d=1.0)
    ref = prob.hypotheses(params)  # only hypotheses in which every track is hit
    assert all(sum(t >= 0 for t in h) == n_t for _, h in ref)
    full = full_assoll_matrix(prob.pairs(), params)
    assert np.isposinf(full[n_d:, :n_t]).all()  # ln(1 - P_D) = -inf: forbidden, not a number
    ranked = ranked_hypotheses(assoll_entries(prob.pairs(), params), k=10_000)
    assert_same_ranking(ranked, ref)
    for form in ("truncated", "full"):
        if ref:
            (a,) = GnnAssoLL(form).assign(prob.pairs(), params)
            assert tuple(a.det_track.tolist()) == ref[0][1]
            assert a.cost == pytest.approx(-2 * ref[0][0], rel=1e-9)
        else:
            with pytest.raises(InputError, match="p_d"):
                GnnAssoLL(form).assign(prob.pairs(), params)


@pytest.mark.parametrize("seed", range(15))
@pytest.mark.parametrize("zero", ["beta_fd", "beta_nt", "both"])
def test_zero_beta_forbids_its_columns(seed, zero):
    rng = np.random.default_rng(300 + seed)
    n_t, n_d = int(rng.integers(0, 4)), int(rng.integers(1, 4))
    prob = Problem(rng, n_t, n_d, p_gate=0.8)
    kw = {"beta_fd": 0.0, "beta_nt": 0.0} if zero == "both" else {zero: 0.0}
    params = random_params(rng, **kw)
    ref = prob.hypotheses(params)
    banned = {"beta_fd": {FALSE_TRACK}, "beta_nt": {NEW_TRACK}, "both": {FALSE_TRACK, NEW_TRACK}}
    assert not any(set(h) & banned[zero] for _, h in ref)
    trunc = truncated_assoll_matrix(prob.pairs(), params)
    if zero in ("beta_fd", "both"):
        assert np.isposinf(trunc[:, n_t : n_t + n_d]).all()
    ranked = GnnAssoLL().assign(prob.pairs(), params, k=10_000) if ref else []
    assert_same_ranking([(h.cost, h.det_track) for h in ranked], ref)
    if ref:
        (a,) = GnnAssoLL("full").assign(prob.pairs(), params)
        assert tuple(a.det_track.tolist()) == ref[0][1]
    else:
        with pytest.raises(InputError, match="beta"):
            GnnAssoLL().assign(prob.pairs(), params)


def test_stealing_case_maha_takes_the_uncertain_far_measurement():
    """fig_Stealing_Measurements: one track; measurement 1 close with a small covariance,
    measurement 2 farther with a large covariance."""
    x = np.array([[0.0, 0.0, 0.0, 0.0]])
    P = np.diag([1.0, 1.0, 1.0, 1.0])[None]
    z1, R1 = np.array([1.5, 0.0]), 0.25 * np.eye(2)
    z2, R2 = np.array([4.0, 0.0]), 16.0 * np.eye(2)
    scan = make_scan(0.0, [Detection.make(z1, R1), Detection.make(z2, R2)])
    pairs = scan_pairs(x, P, scan, 0.999)
    assert pairs.size == 2
    # independent reference: Mahalanobis distances and Gaussian densities by scipy
    S1, S2 = np.eye(2) + R1, np.eye(2) + R2
    d1, d2 = z1 @ np.linalg.solve(S1, z1), z2 @ np.linalg.solve(S2, z2)
    assert d2 < d1  # the far, uncertain measurement is Mahalanobis-closer
    ll1 = stats.multivariate_normal.logpdf(z1, cov=S1)
    ll2 = stats.multivariate_normal.logpdf(z2, cov=S2)
    assert ll1 > ll2
    params = AssociationParams(p_d=0.9, beta_fd=1e-4, beta_nt=1e-5)
    (maha,) = GnnMahalanobis().assign(pairs, params)
    (assoll,) = GnnAssoLL().assign(pairs, params)
    assert maha.track_detection(1).tolist() == [1]
    assert assoll.track_detection(1).tolist() == [0]
    assert assoll.det_track[1] == FALSE_TRACK  # beta_fd > beta_nt: the other one is clutter


def test_strategy_is_registered_and_validates_its_options():
    s = make_strategy("gnn-assoll", form="full")
    assert s.name == "gnn-assoll" and s.form == "full"
    with pytest.raises(InputError, match="form"):
        make_strategy("gnn-assoll", form="square")
    with pytest.raises(InputError, match="did you mean"):
        make_strategy("gnn-asoll")
