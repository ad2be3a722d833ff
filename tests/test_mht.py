"""The MHT against brute-force enumeration over scans, gnn-assoll and separate clusters."""

from __future__ import annotations

import dataclasses
import itertools
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from oracles import scan_costs
from scipy import stats

from tracker import AssociationParams, ConstantVelocity, Detection, Tracker, TrackStatus
from tracker.association.assoll import AssoLLEntries, ranked_hypotheses
from tracker.association.pairs import ScanPairs
from tracker.errors import InputError
from tracker.mht.children import ChildQueue, factor_children
from tracker.mht.clusters import ClusterHypotheses
from tracker.runner import run_scenario
from tracker.simulation.scenario import load_scenario, scenario_from_text
from tracker.strategies import make_strategy

ROOT = Path(__file__).resolve().parents[1]
CROSSING = ROOT / "scenarios" / "crossing.yaml"
R = 4.0 * np.eye(2)
Q_MOTION = 0.5


def mht(params, **options) -> Tracker:
    return Tracker(
        motion=ConstantVelocity(q=Q_MOTION),
        strategy="mht",
        params=params,
        strategy_options=options,
    )


def det(x, y):
    return Detection.make([x, y], R)


# -- brute force over two scans of confirmed tracks -------------------------------------------


def confirmed_pair(params, **options) -> Tracker:
    """Two targets 6 m apart, confirmed after two clean scans (2-of-3)."""
    tr = mht(params, **options)
    for k in range(2):
        tr.step(float(k), [det(k * 1.0, 0.0), det(k * 1.0, 6.0)])
    assert [t.status for t in tr.tracks] == [TrackStatus.CONFIRMED] * 2
    return tr


def brute_force_confirmed(tracks, t0, scans, params, history=False):
    """ln P of every joint hypothesis of the confirmed ``tracks`` [(x, P)] at ``t0`` over
    ``scans``, from eq_joint_association_probability with filterpy's Kalman filter and
    scipy.stats densities: a detection hits one track or is explained by none (density
    beta_FD + beta_NT: false, or a target not yet confirmed); a track without one is missed.
    Best first; with ``history``, (ln P, the track of each detection (None: none) per scan)."""
    from filterpy.kalman import KalmanFilter

    motion = ConstantVelocity(q=Q_MOTION)
    H = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0]])
    branches = [(0.0, [(np.asarray(x), np.asarray(P)) for x, P in tracks], ())]
    t_prev = t0
    for t, dets in scans:
        F, Q = motion.F(t - t_prev), motion.Q(t - t_prev)
        t_prev = t
        out = []
        for lp, trs, past in branches:
            pred = [(F @ x, F @ P @ F.T + Q) for x, P in trs]
            options = [[None, *range(len(pred))]] * len(dets)
            for theta in itertools.product(*options):
                hits = [a for a in theta if a is not None]
                if len(hits) != len(set(hits)):
                    continue
                step = (len(pred) - len(hits)) * math.log(1.0 - params.p_d)
                new = list(pred)
                for j, a in enumerate(theta):
                    if a is None:
                        step += math.log(params.beta_fd + params.beta_nt)
                        continue
                    x, P = pred[a]
                    S = H @ P @ H.T + dets[j].R
                    step += math.log(params.p_d)
                    step += stats.multivariate_normal.logpdf(dets[j].z, H @ x, S)
                    kf = KalmanFilter(dim_x=4, dim_z=2)
                    kf.x, kf.P, kf.H, kf.R = x.copy(), P.copy(), H, dets[j].R
                    kf.update(dets[j].z)
                    new[a] = (kf.x.copy(), kf.P.copy())
                out.append((lp + step, new, (*past, theta)))
        branches = out
    if history:
        return sorted(((lp, past) for lp, _, past in branches), key=lambda b: -b[0])
    return sorted((lp for lp, _, _ in branches), reverse=True)


SCANS_AB = [
    (2.0, [det(2.0, 0.5), det(2.5, 5.0)]),
    (3.0, [det(3.1, 3.0), det(2.8, 6.2)]),
]


def test_two_scan_mht_equals_brute_force():
    """Two confirmed tracks sharing both detections of two scans: one cluster holding all
    7 x 7 = 49 joint hypotheses, each with the brute-force ln P."""
    params = AssociationParams(p_d=0.8, beta_fd=2e-3, beta_nt=1e-3, gate_probability=1.0)
    tr = confirmed_pair(params, max_hypotheses=1000, ratio=0.0, n_scan=5)
    before = [(x.copy(), P.copy()) for x, P in zip(tr.pool.x, tr.pool.P, strict=True)]
    for t, dets in SCANS_AB:
        tr.step(t, dets)
    ref = brute_force_confirmed(before, 1.0, SCANS_AB, params)
    assert len(ref) == 49
    (cluster,) = tr.hypotheses.clusters
    got = [h.log_score for h in cluster.hypotheses]
    assert len(got) == 49
    np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-9)
    assert tr.hypotheses.log_score == pytest.approx(ref[0], rel=1e-10)


@pytest.mark.parametrize("n_scan", [1, 2])
def test_n_scan_pruning_keeps_the_brute_force_hypotheses_that_agree_n_scans_back(n_scan):
    """N-scan pruning alone (K and ratio keep every hypothesis): after N + 1 scans the cluster
    holds the brute-force hypotheses whose first scan's associations are those of the best
    hypothesis (7 per later scan: each detection hits one of the two tracks or neither), with
    their ln P; without N-scan pruning it would hold all 7^(N + 1)."""
    params = AssociationParams(p_d=0.8, beta_fd=2e-3, beta_nt=1e-3, gate_probability=1.0)
    scans = [*SCANS_AB, (4.0, [det(4.2, 1.5), det(3.9, 4.4)])][: n_scan + 1]
    tr = confirmed_pair(params, max_hypotheses=1000, ratio=0.0, n_scan=n_scan)
    before = [(x.copy(), P.copy()) for x, P in zip(tr.pool.x, tr.pool.P, strict=True)]
    for t, dets in scans:
        tr.step(t, dets)
    ref = brute_force_confirmed(before, 1.0, scans, params, history=True)
    assert len(ref) == 7 ** (n_scan + 1)
    first = ref[0][1][0]
    expected = [lp for lp, past in ref if past[0] == first]
    assert len(expected) == 7**n_scan
    (cluster,) = tr.hypotheses.clusters
    got = [h.log_score for h in cluster.hypotheses]
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-9)
    assert tr.hypotheses.log_score == pytest.approx(ref[0][0], rel=1e-10)


def test_two_clusters_sharing_one_detection_equal_brute_force():
    """Two confirmed targets in clusters of their own, one detection between them: the clusters
    merge, and the merged cluster holds the three brute-force hypotheses (the detection hits
    either track or neither), with their ln P."""
    params = AssociationParams(p_d=0.8, beta_fd=2e-3, beta_nt=1e-3, gate_probability=1.0)
    tr = confirmed_pair(params, max_hypotheses=10, ratio=0.0, n_scan=3)
    assert len(tr.hypotheses.clusters) == 2
    before = [(x.copy(), P.copy()) for x, P in zip(tr.pool.x, tr.pool.P, strict=True)]
    scans = [(2.0, [det(2.2, 2.5)])]
    tr.step(*scans[0])
    ref = brute_force_confirmed(before, 1.0, scans, params)
    assert len(ref) == 3
    (cluster,) = tr.hypotheses.clusters
    np.testing.assert_allclose([h.log_score for h in cluster.hypotheses], ref, rtol=1e-9)
    assert tr.hypotheses.log_score == pytest.approx(ref[0], rel=1e-10)


def test_brute_force_best_is_kept_with_pruning():
    """K = 3 and a ratio threshold: the best hypothesis and its score do not change."""
    params = AssociationParams(p_d=0.8, beta_fd=2e-3, beta_nt=1e-3, gate_probability=1.0)
    tr = confirmed_pair(params, max_hypotheses=3, ratio=1e-3, n_scan=2)
    before = [(x.copy(), P.copy()) for x, P in zip(tr.pool.x, tr.pool.P, strict=True)]
    for t, dets in SCANS_AB:
        tr.step(t, dets)
    ref = brute_force_confirmed(before, 1.0, SCANS_AB, params)
    assert tr.hypotheses.log_score == pytest.approx(ref[0], rel=1e-10)
    (cluster,) = tr.hypotheses.clusters
    assert 1 <= len(cluster.hypotheses) <= 3
    assert all(h.log_score >= ref[0] + math.log(1e-3) for h in cluster.hypotheses)


# -- one parent's children: clusters + merge == Murty on the whole matrix ----------------------


def random_pairs(rng, n_t, n_d, p_gate):
    gated = rng.random((n_d, n_t)) < p_gate
    dj, ti = np.nonzero(gated)
    return ScanPairs(
        n_tracks=n_t,
        n_dets=n_d,
        track=ti.astype(np.intp),
        det=dj.astype(np.intp),
        d2_maha=rng.exponential(3.0, len(ti)),
        log_det_s=rng.normal(2.0, 1.0, len(ti)),
        dim=np.full(len(ti), 2, np.intp),
        det_dim=np.full(n_d, 2, np.intp),
    )


@pytest.mark.parametrize("seed", range(12))
def test_cluster_children_equal_the_k_best_of_the_whole_matrix(seed):
    rng = np.random.default_rng(seed)
    n_pool, n_d = int(rng.integers(2, 9)), int(rng.integers(1, 7))
    pairs = random_pairs(rng, n_pool, n_d, p_gate=0.25)
    params = AssociationParams(
        p_d=rng.uniform(0.6, 0.95), beta_fd=math.exp(rng.uniform(-5, -2)), beta_nt=1e-3
    )
    rows = np.sort(rng.choice(n_pool, size=int(rng.integers(1, n_pool + 1)), replace=False))
    costs = scan_costs(pairs, params)
    k = 40
    f = factor_children(costs, rows, k, {})
    queue = ChildQueue([f], [0.0])
    got = []
    while len(got) < k and (ch := queue.pop()) is not None:
        got.append((-2.0 * ch.log_score, tuple(f.labels(ch.mods()).tolist())))
        queue.expand(ch)
    # reference: Murty on the hypothesis's whole truncated matrix (no clusters)
    e = AssoLLEntries(costs.hit[:, rows], costs.false, costs.new, costs.miss)
    ref = ranked_hypotheses(e, 10_000)
    ref_labels = {
        tuple(np.where(lab >= 0, rows[np.maximum(lab, 0)], lab).tolist()): c for c, lab in ref
    }
    assert len(got) == min(k, len(ref))
    assert len({lab for _, lab in got}) == len(got)
    for c, lab in got:
        assert ref_labels[lab] == pytest.approx(c, rel=1e-9, abs=1e-9)
    ref_costs = sorted(ref_labels.values())[: len(got)]
    np.testing.assert_allclose([c for c, _ in got], ref_costs, rtol=1e-9, atol=1e-9)


def group_scans(offset, rng, n_scans=3):
    """One target near ``offset`` moving at 1 m/s, one detection per scan, sometimes missed."""
    scans = []
    for k in range(n_scans):
        dets = []
        if k != 1 or offset[0] < 0:
            z = np.array(offset) + [k * 1.0, 0.0] + rng.normal(size=2)
            dets.append(Detection.make(z, R))
        if k == 2:
            dets.append(Detection.make(np.array(offset) + [5.0, 3.0], R))
        scans.append((float(k), dets))
    return scans


def test_far_apart_groups_equal_the_groups_solved_separately():
    params = AssociationParams(p_d=0.8, beta_fd=2e-3, beta_nt=1e-3, gate_probability=0.999)
    rng = np.random.default_rng(5)
    a = group_scans((-5000.0, 0.0), rng, n_scans=6)
    b = group_scans((5000.0, 0.0), rng, n_scans=6)
    opts = {"max_hypotheses": 10_000, "ratio": 0.0, "n_scan": 10}
    ta, tb, tab = mht(params, **opts), mht(params, **opts), mht(params, **opts)
    for (t, da), (_, db) in zip(a, b, strict=True):
        ta.step(t, da)
        tb.step(t, db)
        tab.step(t, da + db)

        def scores(tr):
            return sorted(tuple(h.log_score for h in c.hypotheses) for c in tr.hypotheses.clusters)

        got, want = scores(tab), sorted(scores(ta) + scores(tb))
        assert [len(x) for x in got] == [len(x) for x in want]
        np.testing.assert_allclose(sum(got, ()), sum(want, ()), rtol=1e-10)
        assert tab.hypotheses.log_score == pytest.approx(
            ta.hypotheses.log_score + tb.hypotheses.log_score
        )
        best = sorted(tuple(t.state.round(6)) for t in tab.tracks)
        sep = sorted(tuple(t.state.round(6)) for t in ta.tracks + tb.tracks)
        assert best == sep
    assert any(len(c.hypotheses) > 1 for c in tab.hypotheses.clusters)


# -- against gnn-assoll, ids, options -----------------------------------------------------------


def crossing(**tracker_overrides):
    s = load_scenario(CROSSING)
    return dataclasses.replace(s, tracker=dataclasses.replace(s.tracker, **tracker_overrides))


def test_k1_mht_equals_gnn_assoll_on_a_scenario():
    s = crossing(beta_nt=2.5e-5)  # beta_NT > beta_FD: unexplained detections start tracks
    g = run_scenario(s, strategy="gnn-assoll")
    s1 = dataclasses.replace(
        s,
        tracker=dataclasses.replace(
            s.tracker, strategy="mht", strategy_options={"max_hypotheses": 1}
        ),
    )
    m = run_scenario(s1)
    assert m.strategy == "mht"
    n_tracks = 0
    for tg, tm in zip(g.tracks, m.tracks, strict=True):
        assert [t.id for t in tg] == [t.id for t in tm]
        assert [t.status for t in tg] == [t.status for t in tm]
        assert [t.detection for t in tg] == [t.detection for t in tm]
        for a, b in zip(tg, tm, strict=True):
            np.testing.assert_allclose(a.state, b.state, rtol=1e-9, atol=1e-9)
        n_tracks += len(tg)
    assert n_tracks > 100


def test_ids_are_unique_per_hypothesis_and_stable():
    s = crossing()  # beta_NT << beta_FD: births are decided over several scans
    tr = Tracker(
        motion=s.tracker.motion,
        strategy="mht",
        strategy_options={"max_hypotheses": 20, "n_scan": 3},
        params=AssociationParams(p_d=s.p_d(), beta_fd=s.beta_fd(), beta_nt=s.beta_nt()),
    )
    from tracker.simulation.simulate import simulate

    birth_of: dict[int, float] = {}
    held: dict[int, dict[int, int]] = {}
    previous: dict[int, tuple[float, int]] = {}
    n_multi = 0
    for frame in simulate(s):
        tr.step(frame.time, frame.detections)
        clusters = tr.hypotheses.clusters
        n_multi += any(len(c.hypotheses) > 1 for c in clusters)
        for c in clusters:
            ids = None
            for h in c.hypotheses:
                ts = tr.pool.select(h.rows)
                assert len(set(ts.id.tolist())) == len(ts)
                ids = set(ts.id.tolist()) if ids is None else ids
                assert set(ts.id.tolist()) <= ids | set(ts.id.tolist())
                for tid, bt in zip(ts.id.tolist(), ts.birth_time.tolist(), strict=True):
                    assert birth_of.setdefault(tid, bt) == bt  # one birth per id everywhere
        # a track reported in consecutive scans under one id is one track: same birth, one scan
        # older
        for t in tr.tracks:
            if t.id in previous:
                assert previous[t.id] == (t.birth_time, t.age - 1)
        previous = {t.id: (t.birth_time, t.age) for t in tr.tracks}
        if frame.index < 10:
            continue
        for t in tr.confirmed_tracks:
            if t.detection >= 0 and (o := frame.detections[t.detection].origin) >= 0:
                held.setdefault(o, {}).setdefault(t.id, 0)
                held[o][t.id] += 1
    assert n_multi > 10
    # after start-up every target is held by one id (a swap at the crossing is an association
    # event, not an id change), and the four ids differ
    assert len(held) == 4
    main_id = {o: max(h, key=h.get) for o, h in held.items()}
    assert all(held[o][main_id[o]] >= 0.9 * sum(held[o].values()) for o in held)
    assert len(set(main_id.values())) == 4


def test_p_d_one_drops_hypotheses_that_miss_a_track():
    params = AssociationParams(p_d=0.8, beta_fd=2e-3, beta_nt=1e-3, gate_probability=0.999)
    tr = confirmed_pair(params, max_hypotheses=50, ratio=0.0)
    pd1 = dataclasses.replace(params, p_d=1.0)
    tr.step(2.0, [det(2.0, 0.0), det(2.0, 6.0)], pd1)
    # every hypothesis hits both tracks: the two assignments of two detections to two tracks
    # (both gated), never a miss
    (cluster,) = tr.hypotheses.clusters
    for h in cluster.hypotheses:
        assert (tr.pool.select(h.rows).history & 1).all()
    assert 1 <= len(cluster.hypotheses) <= 2
    before = tr.hypotheses.log_score
    with pytest.raises(InputError, match="p_d"):
        tr.step(3.0, [det(3.0, 0.0)], pd1)  # one detection for two tracks that cannot be missed
    assert tr.hypotheses.log_score == before and tr.time == 2.0


@pytest.mark.slow
def test_strategy_selectable_by_name_and_options_validated(tmp_path):
    s = make_strategy("mht", max_hypotheses=5, n_scan=2, ratio=1e-3, children=3)
    assert s.options.max_hypotheses == 5 and s.options.children_per_parent == 3
    bads = ({"max_hypotheses": 0}, {"n_scan": -1}, {"ratio": 1.5}, {"children": 0})
    for bad in (*bads, {"max_cluster": 0}, {"max_cluster": 2.5}):
        with pytest.raises(InputError, match=f"options.{next(iter(bad))}"):
            make_strategy("mht", **bad)
    text = CROSSING.read_text().replace(
        "strategy: gnn-maha", "strategy: mht\n  options: {max_hypotheses: 4, n_scan: 2}"
    )
    scen = scenario_from_text(text)
    assert scen.tracker.strategy == "mht"
    tr = Tracker(strategy="mht", strategy_options=scen.tracker.strategy_options)
    assert isinstance(tr.hypotheses, ClusterHypotheses)
    assert tr.hypotheses.options.max_hypotheses == 4
    path = tmp_path / "mht.yaml"
    path.write_text(text)
    r = subprocess.run(
        [sys.executable, "-m", "tracker.cli", "run", str(path), "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    assert "strategy mht" in r.stdout
    for name in ("gnn-maha", "gnn-assoll", "mht"):
        r = subprocess.run(
            [
                sys.executable,
                "-m",
                "tracker.cli",
                "run",
                str(CROSSING),
                "--strategy",
                name,
                "--out",
                str(tmp_path / name),
            ],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert r.returncode == 0, r.stderr


def test_mht_reports_confirmed_tracks_like_tracker():
    tr = mht(AssociationParams(p_d=0.9, beta_fd=1e-4, beta_nt=1e-3))
    for k in range(5):
        tracks = tr.step(float(k), [det(k * 2.0, 0.0)])
    assert len(tracks) == 1 and tracks[0].status == TrackStatus.CONFIRMED
    assert [t.id for t in tr.confirmed_tracks] == [tracks[0].id]
    assert tr.time == 4.0


@pytest.mark.parametrize("seed", range(20))
def test_enumerated_small_clusters_equal_murty(seed):
    """The enumeration that ranks small clusters gives Murty's k best (costs and labels)."""
    from tracker.mht.children import enumerated_hypotheses

    rng = np.random.default_rng(seed)
    n_t, n_d = int(rng.integers(0, 4)), int(rng.integers(1, 4))  # 0: a hypothesis without tracks
    hit = np.where(rng.random((n_d, n_t)) < 0.7, rng.exponential(5.0, (n_d, n_t)), np.inf)
    new = math.inf if seed % 2 else float(rng.uniform(5, 15))
    e = AssoLLEntries(hit, float(rng.uniform(5, 15)), new, float(rng.uniform(0.5, 5)))
    k = int(rng.integers(1, 40))
    got = enumerated_hypotheses(e, k)
    ref = ranked_hypotheses(e, k)
    assert got is not None and len(got) == len(ref)
    np.testing.assert_allclose([c for c, _ in got], [c for c, _ in ref], rtol=1e-12)
    assert {tuple(lab.tolist()) for _, lab in got} == {tuple(lab.tolist()) for _, lab in ref}


@pytest.mark.parametrize("seed", range(12))
def test_enumerated_clusters_up_to_the_array_bound_equal_murty(seed):
    """Clusters of 257 to ENUMERATE_ARRAYS_MAX label vectors (4-6 detections, 3-5 tracks), the
    sizes that are enumerated with arrays and not ranked by Murty's method: the same k best,
    costs and labels in order. As in the mht's clusters, a detection is a hit or false (no
    new-track alternative), so that with costs from a continuous distribution no two
    hypotheses tie."""
    from tracker.mht.children import ENUMERATE_ARRAYS_MAX, enumerated_hypotheses

    rng = np.random.default_rng(100 + seed)
    while True:
        n_d, n_t = int(rng.integers(4, 7)), int(rng.integers(3, 6))
        hit = np.where(rng.random((n_d, n_t)) < 0.8, rng.exponential(5.0, (n_d, n_t)), np.inf)
        size = math.prod(int(np.isfinite(row).sum()) + 1 for row in hit)
        if 256 < size <= ENUMERATE_ARRAYS_MAX:
            break
    e = AssoLLEntries(hit, float(rng.uniform(5, 15)), math.inf, 1.3)
    k = int(rng.integers(5, 60))
    got = enumerated_hypotheses(e, k)
    ref = ranked_hypotheses(e, k)
    assert got is not None and len(got) == len(ref) == k
    np.testing.assert_allclose([c for c, _ in got], [c for c, _ in ref], rtol=1e-12)
    assert [tuple(lab.tolist()) for _, lab in got] == [tuple(lab.tolist()) for _, lab in ref]


def _dense_run(n_targets: int, side: float, scans: int, seed: int):
    """Every scan's confirmed and tentative tracks and the clusters' hypotheses (rows, log
    scores) of mht on targets and clutter crowded on a square (clusters merge and split)."""
    rng = np.random.default_rng(seed)
    x = np.concatenate(
        [rng.uniform(0, side, (n_targets, 2)), rng.uniform(-5, 5, (n_targets, 2))], axis=1
    )
    tr = mht(AssociationParams(p_d=0.9, beta_fd=20 / side**2, beta_nt=1e-6), n_scan=2)
    out = []
    for k in range(scans):
        x[:, :2] += x[:, 2:]
        seen = x[rng.random(n_targets) < 0.9, :2]
        z = np.concatenate([seen + rng.normal(0, 2.0, seen.shape), rng.uniform(0, side, (20, 2))])
        tracks = tr.step(float(k), [Detection.make(p, R) for p in z])
        clusters = [
            [(h.rows.tolist(), h.log_score) for h in cl.hypotheses] for cl in tr.hypotheses.clusters
        ]
        out.append(([(t.id, t.state.tolist()) for t in tracks], clusters, tr.hypotheses.log_score))
    return out


@pytest.mark.parametrize("seed", range(3))
def test_one_target_settling_equals_the_general_one(seed, monkeypatch):
    """The one-array settling of one-target clusters gives what the general settling gives:
    the same tracks, hypotheses (rows) and log scores, to the bit, scan after scan."""
    import tracker.mht.split as split

    fast = _dense_run(60, 400.0, 10, seed)
    monkeypatch.setattr(split, "one_target_clusters", lambda n, *a: [False] * n)
    slow = _dense_run(60, 400.0, 10, seed)
    assert fast == slow
    # the load has what the settling must match: merged components and several hypotheses
    assert max(len(cl) for _, scan, _ in slow for cl in scan) > 1


def test_cluster_above_max_cluster_keeps_each_parents_best_child_and_warns():
    """A scan whose cluster has more detections than max_cluster: a ClusterSizeWarning naming
    the size, and each parent's one best child, whose ln P is the brute-force best."""
    from tracker.errors import ClusterSizeWarning

    params = AssociationParams(p_d=0.8, beta_fd=2e-3, beta_nt=1e-3, gate_probability=1.0)
    tr = confirmed_pair(params, max_hypotheses=1000, ratio=0.0, n_scan=5, max_cluster=1)
    before = [(x.copy(), P.copy()) for x, P in zip(tr.pool.x, tr.pool.P, strict=True)]
    with pytest.warns(ClusterSizeWarning, match="cluster of 2 detections .* max_cluster = 1"):
        tr.step(*SCANS_AB[0])
    ref = brute_force_confirmed(before, 1.0, SCANS_AB[:1], params)
    # one parent (the two tracks' product), one child: every row held by the one hypothesis
    assert [len(cl.hypotheses) for cl in tr.hypotheses.clusters] == [1, 1]
    assert tr.hypotheses.log_score == pytest.approx(ref[0], rel=1e-10)


@pytest.mark.parametrize("seed", range(30))
def test_sparse_best_assignment_equals_the_dense_one(seed):
    """sparse_best_assignment (sparse Jonker-Volgenant) reaches the optimum of the dense
    per-component solver on random problems (negative costs included)."""
    from tracker.association.sparse_assignment import assign_by_component, sparse_best_assignment

    rng = np.random.default_rng(seed)
    n_d, n_t = int(rng.integers(0, 12)), int(rng.integers(0, 12))
    gated = rng.random((n_d, n_t)) < rng.uniform(0.1, 0.8)
    det, track = (a.astype(np.intp) for a in np.nonzero(gated))
    cost = rng.normal(0.0, 10.0, det.size)
    unassigned = rng.normal(5.0, 5.0, n_d)
    got = sparse_best_assignment(n_d, n_t, det, track, cost, unassigned)
    ref, ref_total = assign_by_component(n_d, n_t, det, track, cost, unassigned)

    pair = dict(zip(zip(det.tolist(), track.tolist(), strict=True), cost.tolist(), strict=True))

    def total(labels):
        return sum(pair[(j, t)] if t >= 0 else unassigned[j] for j, t in enumerate(labels))

    hit = got[got >= 0]
    assert len(set(hit.tolist())) == hit.size  # a track takes at most one detection
    assert all(gated[j, t] for j, t in enumerate(got.tolist()) if t >= 0)
    assert total(got.tolist()) == pytest.approx(ref_total, abs=1e-9)
    assert total(ref.tolist()) == pytest.approx(ref_total, abs=1e-9)


# -- N-scan pruning, hand-worked -------------------------------------------------------------


def _two_histories(n_scan: int, n_dets: int, max_hypotheses: int = 10):
    """One target (id 7) held by two pool rows, one per hypothesis: H0 (row 0, log score 0,
    ancestors 1, 5, 2) and H1 (row 1, log score -0.5, ancestors 3, 5, 4). They differ 3 scans
    back and agree 2 scans back (node 5). Both rows gate every one of ``n_dets`` detections at
    the same cost, so each parent has the same children: every detection unexplained, or one
    of them hits its row. Returns the plan's cluster and, per row of the new pool, its old
    pool row."""
    from tracker.mht.clusters import Cluster, Hypothesis
    from tracker.mht.options import MhtOptions

    options = MhtOptions(max_hypotheses=max_hypotheses, n_scan=n_scan, ratio=0.0)
    ch = ClusterHypotheses(options, log_det=False, dim_term=False)
    ch.clusters = [
        Cluster(
            [
                Hypothesis(np.array([0]), 0.0, (1, 5, 2)),
                Hypothesis(np.array([1]), -0.5, (3, 5, 4)),
            ]
        )
    ]
    ch._next_node = 100
    track = np.repeat([0, 1], n_dets)
    det_ = np.tile(np.arange(n_dets), 2)
    pairs = ScanPairs(
        n_tracks=2,
        n_dets=n_dets,
        track=track,
        det=det_,
        d2_maha=np.ones(track.size),
        log_det_s=np.zeros(track.size),
        dim=np.full(track.size, 2),
        det_dim=np.full(n_dets, 2),
    )
    params = AssociationParams(p_d=0.9, beta_fd=0.01, beta_nt=0.01)
    plan = ch.plan(pairs, params, np.array([7, 7], np.int64))
    assert plan is not None and len(plan.clusters) == 1
    return plan.clusters[0], plan.src


@pytest.mark.parametrize("ranked", [False, True])
@pytest.mark.parametrize("n_dets", [1, 2])
def test_n_scan_pruning_keeps_the_children_of_parents_that_agree_n_scans_back(
    n_dets, ranked, monkeypatch
):
    """N = 2: both parents have ancestor 5 two scans back, so the children of both survive
    (n_dets + 1 each: none or one detection taken); their paths are the last two nodes: the
    parent's own (2 or 4) and the child's."""
    if ranked:
        _ranked_path(monkeypatch)
    cluster, _ = _two_histories(2, n_dets)
    parents = [h.path[-2] for h in cluster.hypotheses]
    assert sorted(parents) == [2] * (n_dets + 1) + [4] * (n_dets + 1)
    assert all(len(h.path) == 2 for h in cluster.hypotheses)


def _ranked_path(monkeypatch):
    """Send every component through the general ranking (factored children, Murty)."""
    import tracker.mht.clusters as clusters

    monkeypatch.setattr(clusters, "_closed_form", lambda *a: None)
    monkeypatch.setattr(clusters, "_batched", lambda one, quiet: (one[:0], quiet))


@pytest.mark.parametrize("ranked", [False, True])
@pytest.mark.parametrize("n_dets", [1, 2, 3])
def test_n_scan_pruning_drops_the_children_of_a_parent_that_differs_n_scans_back(
    n_dets, ranked, monkeypatch
):
    """N = 3: H1's ancestor three scans back (3) is not the best child's (H0's: 1), so only H0's
    children survive, although H1's are within the ratio and the K of the cluster; their paths
    are (5, 2, child). The same in closed form (the batch for one detection, enumeration for
    more) and from the general ranking."""
    if ranked:
        _ranked_path(monkeypatch)
    cluster, src = _two_histories(3, n_dets)
    assert len(cluster.hypotheses) == n_dets + 1
    assert all(h.path[:2] == (5, 2) for h in cluster.hypotheses)
    assert all(src[h.rows].tolist() == [0] for h in cluster.hypotheses)
    # the scores: H0's log score less half of each child's cost, best first
    scores = [h.log_score for h in cluster.hypotheses]
    assert scores == sorted(scores, reverse=True)


@pytest.mark.parametrize("n_dets", [1, 2])
def test_n_scan_pruning_at_n_zero_keeps_the_best_child_only(n_dets):
    """N = 0 decides every scan at once: one hypothesis, the best child, without a path."""
    cluster, src = _two_histories(0, n_dets)
    assert len(cluster.hypotheses) == 1
    assert cluster.hypotheses[0].path == ()
    assert src[cluster.hypotheses[0].rows].tolist() == [0]


def _plain_pairs(n_tracks: int, n_dets: int, track, det, d2) -> ScanPairs:
    """Gated pairs of 2-D detections with the Mahalanobis distances ``d2`` and ln|S| = 0."""
    return ScanPairs(
        n_tracks=n_tracks,
        n_dets=n_dets,
        track=track,
        det=det,
        d2_maha=d2,
        log_det_s=np.zeros(track.size),
        dim=np.full(track.size, 2),
        det_dim=np.full(n_dets, 2),
    )


@pytest.mark.parametrize("seed", range(12))
def test_enumerated_children_equal_enumerated_hypotheses_to_the_bit(seed):
    """The children that a component's enumeration hands out (plain Python) are each parent's
    k best of :func:`~tracker.mht.children.enumerated_hypotheses` (numpy), the same costs to
    the bit, also from 8 detections on (where numpy sums pairwise) and with P_D = 1."""
    from tracker.mht.children import ScanCosts, ScanInput, enumerated_hypotheses
    from tracker.mht.hypotheses import Hypothesis
    from tracker.mht.sources import Component, enumerated

    rng = np.random.default_rng([seed, 77])
    n_pool = int(rng.integers(1, 4))
    n_d = int(rng.integers(2, 12))
    gated = rng.random((n_pool, n_d)) < (2.0 / n_d)
    track, det_ = np.nonzero(gated)
    hit = rng.exponential(5.0, track.size) * 10.0 ** rng.uniform(-3, 3, track.size)
    pairs = _plain_pairs(n_pool, n_d, track, det_, hit)
    miss = math.inf if seed % 4 == 3 else float(rng.uniform(0.5, 5))
    costs = ScanCosts(np.zeros((0, 0)), float(rng.uniform(5, 15)), math.inf, miss)
    parents = [
        Hypothesis(np.arange(n_pool), 0.0, ()),
        Hypothesis(np.array([0]), -1.3, ()),
    ]
    k = int(rng.integers(1, 30))
    dets = np.arange(n_d)
    scan = ScanInput(pairs, hit, costs, np.zeros(n_pool, np.int64))
    source = enumerated(Component(parents, dets, np.arange(track.size)), scan, k)
    expected = []
    for p, h in enumerate(parents):
        m = np.full((n_d, len(h.rows)), np.inf)
        mine = np.isin(track, h.rows)
        m[det_[mine], np.searchsorted(h.rows, track[mine])] = hit[mine]
        ranked = enumerated_hypotheses(AssoLLEntries(m, costs.false, costs.new, costs.miss), k)
        if ranked is None:
            assert source is None
            return
        for cost, labels in ranked:
            td = [-1] * len(h.rows)
            for j in np.flatnonzero(labels >= 0).tolist():
                td[labels[j]] = j
            expected.append((h.log_score - 0.5 * cost, p, td))
    expected.sort(key=lambda c: -c[0])
    got = []
    while (child := source.pop()) is not None:
        got.append(child)
    assert got == [c for c in expected if c[0] > -math.inf]


def _rounded(run):
    return [
        (
            [(i, np.round(x, 6).tolist()) for i, x in tracks],
            sorted(sorted(round(s, 9) for _, s in cl) for cl in clusters),
            round(score, 9),
        )
        for tracks, clusters, score in run
    ]


@pytest.mark.parametrize("seed", range(2))
def test_closed_form_and_enumerated_children_equal_the_ranked_ones(seed, monkeypatch):
    """The children of small components in closed form (one detection) and by enumeration
    (a few) give the same tracks and hypotheses as the general ranking (factored children,
    Murty's method) to rounding, scan after scan on a crowded load."""
    import tracker.mht.clusters as clusters

    fast = _dense_run(40, 400.0, 8, seed)
    monkeypatch.setattr(clusters, "_closed_form", lambda *a: None)
    monkeypatch.setattr(clusters, "_batched", lambda one, quiet: (one[:0], quiet))
    ranked = _dense_run(40, 400.0, 8, seed)
    assert _rounded(fast) == _rounded(ranked)


def _components_of_random_scan(rng, n_comp: int):
    """A scan of ``n_comp`` separate components (pool rows and detections of their own, pairs
    shuffled), each with a few parents (all rows, the first row, the others, none)."""
    from tracker.mht.hypotheses import Hypothesis
    from tracker.mht.sources import Component

    tracks, dets, hits, spec = [], [], [], []
    row0 = det0 = 0
    for _ in range(n_comp):
        n_pool, n_d = int(rng.integers(1, 5)), int(rng.integers(2, 12))
        t, d = np.nonzero(rng.random((n_pool, n_d)) < (2.0 / n_d))
        h = rng.exponential(5.0, t.size) * 10.0 ** rng.uniform(-3, 3, t.size)
        tracks.append(t + row0)
        dets.append(d + det0)
        hits.append(h)
        spec.append((row0, n_pool, det0, n_d))
        row0, det0 = row0 + n_pool, det0 + n_d
    order = rng.permutation(sum(t.size for t in tracks))
    track, det, hit = (np.concatenate(a)[order] for a in (tracks, dets, hits))
    pairs = _plain_pairs(row0, det0, track, det, hit)
    comps = []
    for r0, n_pool, d0, n_d in spec:
        parents = [Hypothesis(np.arange(r0, r0 + n_pool), 0.0, ())]
        if n_pool > 1:
            parents.append(Hypothesis(np.array([r0]), -1.3, ()))
            parents.append(Hypothesis(np.arange(r0 + 1, r0 + n_pool), -1.3, ()))
        parents.append(Hypothesis(np.zeros(0, np.intp), -4.0, ()))
        sel = np.flatnonzero((det >= d0) & (det < d0 + n_d))
        comps.append(Component(parents, np.arange(d0, d0 + n_d), sel))
    return pairs, hit, comps


@pytest.mark.parametrize("seed", range(40))
def test_listed_children_equal_each_components_enumeration_to_the_bit(seed):
    """The children of several components enumerated together (array operations) are those
    that each component's enumeration in Python hands out: the same components enumerated,
    the same children in the same order, scores to the bit and the same detections per row;
    also with an infinite pair cost, P_D = 1 and beta = 0."""
    from tracker.mht.children import ScanCosts, ScanInput
    from tracker.mht.listing import listed_children
    from tracker.mht.sources import enumerated

    rng = np.random.default_rng([seed, 5])
    pairs, hit, comps = _components_of_random_scan(rng, int(rng.integers(1, 5)))
    if seed % 5 == 1 and hit.size:
        hit[0] = math.inf
    miss = math.inf if seed % 4 == 3 else float(rng.uniform(0.5, 5))
    false = math.inf if seed % 7 == 2 else float(rng.uniform(5, 15))
    scan = ScanInput(
        pairs, hit, ScanCosts(np.zeros((0, 0)), false, math.inf, miss), np.zeros(0, np.int64)
    )
    k = int(rng.integers(1, 30))
    batch = listed_children(comps, scan, k)
    first = 0
    for i, comp in enumerate(comps):
        source = enumerated(comp, scan, k)
        assert bool(batch.enumerated[i]) == (source is not None)
        if source is not None:
            expected = []
            while (child := source.pop()) is not None:
                expected.append((child[0], child[1], list(child[2])))
            mine = np.flatnonzero(batch.comp == i)
            dets = batch.track_dets(mine).tolist()
            got, at = [], 0
            for c in mine.tolist():
                n_rows = comp.parents[int(batch.parent[c]) - first].rows.size
                got.append(
                    (float(batch.score[c]), int(batch.parent[c]) - first, dets[at : at + n_rows])
                )
                at += n_rows
            assert got == expected
        first += len(comp.parents)
