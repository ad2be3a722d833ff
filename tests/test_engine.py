"""The scan engine shared by every strategy: confirmed tracks first, then tentative ones, then
births outside the birth gate; per-cluster hypotheses and their pruning."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

import tracker.mht.clusters as clusters
from tracker import AssociationParams, ConstantVelocity, Detection, Tracker, TrackStatus
from tracker.core import CONFIRMED_HIT, STARTED, UNUSED
from tracker.errors import InputError
from tracker.lifecycle.history import HistoryLogic

R = 4.0 * np.eye(2)
MOTION = ConstantVelocity(q=0.5)
H = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0]])


def det(x: float, y: float) -> Detection:
    return Detection.make([x, y], R)


def one_confirmed(strategy: str = "gnn-maha", **kw) -> Tracker:
    """A confirmed track at rest at the origin after five clean scans."""
    params = kw.pop("params", AssociationParams(p_d=0.9, beta_fd=1e-5, beta_nt=1e-5))
    # mht: one hypothesis per cluster (ratio 0.5), so that no less probable history of the
    # track (a wider gate) is in play
    options = {"ratio": 0.5} if strategy == "mht" else None
    tr = Tracker(motion=MOTION, strategy=strategy, params=params, strategy_options=options, **kw)
    for k in range(5):
        tr.step(float(k), [det(0.0, 0.0)])
    (t,) = tr.tracks
    assert t.status == TrackStatus.CONFIRMED
    return tr


def predicted_d2(track, z, dt: float = 1.0) -> float:
    """d2_Maha of ``z`` against ``track`` predicted by ``dt`` (worked independently)."""
    F, Q = MOTION.F(dt), MOTION.Q(dt)
    x, P = F @ track.state, F @ track.covariance @ F.T + Q
    S = H @ P @ H.T + R
    dz = np.asarray(z) - H @ x
    return float(dz @ np.linalg.solve(S, dz))


@pytest.mark.parametrize("strategy", ["gnn-maha", "gnn-assoll", "mht", "jpda"])
def test_a_target_detection_just_outside_the_gate_starts_no_duplicate(strategy):
    """Without re-acquisition (mht and jpda have none; tests/test_reacquire.py has the gnn's
    with it) the detection is used by nobody."""
    tr = one_confirmed(strategy, reacquire=False)
    (t,) = tr.tracks
    gate, birth = stats.chi2.ppf(0.999, 2), stats.chi2.ppf(0.9999, 2)
    # a detection between the assignment gate and the birth gate (found by hand along x)
    x = next(v for v in np.arange(0.0, 50.0, 0.05) if predicted_d2(t, [v, 0.0]) > gate + 0.3)
    assert gate < predicted_d2(t, [x, 0.0]) < birth
    tracks = tr.step(5.0, [det(x, 0.0)])
    assert [u.id for u in tracks] == [t.id] and tracks[0].detection == -1
    assert tr.last_decision.det_kind.tolist() == [UNUSED]
    # with the birth gate no wider than the assignment gate the same detection starts a track
    tr2 = one_confirmed(strategy, birth_gate=0.999)  # no gap between the gates
    tracks = tr2.step(5.0, [det(x, 0.0)])
    assert len(tracks) == 2 and tr2.last_decision.det_kind.tolist() == [STARTED]


@pytest.mark.parametrize("strategy", ["gnn-maha", "gnn-assoll", "mht", "jpda"])
def test_a_tentative_track_cannot_take_a_confirmed_tracks_detection(strategy):
    """The stealing case: the detection is nearer the uncertain tentative track in Mahalanobis
    terms, yet the confirmed track, which takes its detections first, keeps it."""
    tr = one_confirmed(strategy, birth_gate=0.999)
    (c,) = tr.tracks
    tr.step(5.0, [det(0.0, 0.0), det(14.0, 0.0)])  # clutter outside the gate: a tentative track
    conf, tent = sorted(tr.tracks, key=lambda u: u.id)
    assert tent.status == TrackStatus.TENTATIVE and conf.id == c.id
    z = [5.0, 0.0]
    d_conf, d_tent = predicted_d2(conf, z), predicted_d2(tent, z)
    assert d_tent < d_conf < stats.chi2.ppf(0.999, 2)  # Mahalanobis would give it to the newcomer
    tracks = {u.id: u for u in tr.step(6.0, [det(*z)])}
    assert tracks[conf.id].detection == 0 and tracks[tent.id].detection == -1
    assert tr.last_decision.det_kind.tolist() == [CONFIRMED_HIT]
    assert tr.last_decision.det_track_id.tolist() == [conf.id]


def test_start_tracks_new_track_follows_the_label():
    """beta_NT < beta_FD: the association-LL matrix labels a lone detection false, so
    ``start_tracks="new-track"`` starts nothing while "unassigned" starts it; with
    beta_NT > beta_FD both start it."""
    rare = AssociationParams(p_d=0.9, beta_fd=1e-4, beta_nt=1e-6)
    common = AssociationParams(p_d=0.9, beta_fd=1e-6, beta_nt=1e-4)
    scan = [det(0.0, 0.0), det(500.0, 0.0)]
    counts = {}
    for name, params in (("rare", rare), ("common", common)):
        for start in ("unassigned", "new-track"):
            tr = Tracker(strategy="gnn-assoll", params=params, start_tracks=start)
            counts[name, start] = len(tr.step(0.0, scan))
    assert counts == {
        ("rare", "unassigned"): 2,
        ("rare", "new-track"): 0,
        ("common", "unassigned"): 2,
        ("common", "new-track"): 2,
    }


# -- per-cluster hypotheses ---------------------------------------------------------------------


def crossing_scans(seed: int, n_scans: int = 14):
    """Two targets crossing at the origin at scan 7, P_D 0.8, clutter around them."""
    rng = np.random.default_rng(seed)
    scans = []
    for k in range(n_scans):
        t = float(k)
        truth = [(-35.0 + 5.0 * k, 3.0), (35.0 - 5.0 * k, -3.0)]
        dets = [det(*(np.array(p) + rng.normal(0, 2.0, 2))) for p in truth if rng.random() < 0.8]
        for _ in range(rng.poisson(2.0)):
            centre = truth[int(rng.integers(2))]
            dets.append(det(*(np.array(centre) + rng.uniform(-12, 12, 2))))
        scans.append((t, dets))
    return scans


def run_mht(scans, after_scan=None, **options) -> Tracker:
    params = AssociationParams(p_d=0.8, beta_fd=1e-3, beta_nt=1e-4, gate_probability=0.999)
    tr = Tracker(
        motion=MOTION,
        strategy="mht",
        params=params,
        strategy_options={"ratio": 0.0, **options},
        lifecycle=HistoryLogic(2, 3, 6),
    )
    for t, dets in scans:
        tr.step(t, dets)
        if after_scan is not None:
            after_scan(tr)
    return tr


def history_splits(tr: Tracker, depth: int) -> int:
    """Clusters in which two hypotheses hold one target with histories that differ more than
    ``depth`` scans back (bits above the lowest ``depth``)."""
    n = 0
    for c in tr.hypotheses.clusters:
        seen: dict[int, set[int]] = {}
        for h in c.hypotheses:
            ts = tr.pool.select(h.rows)
            for tid, hist in zip(ts.id.tolist(), ts.history.tolist(), strict=True):
                seen.setdefault(tid, set()).add(int(hist) >> depth)
        n += any(len(v) > 1 for v in seen.values())
    return n


@pytest.mark.parametrize("n_scan", [1, 2])
def test_n_scan_pruning_fixes_the_older_associations(n_scan):
    """After every scan, all hypotheses of a cluster agree on each target's detections more than
    N scans back; without the pruning (a larger N) they do not."""
    deep = []
    for seed in range(3):
        scans = crossing_scans(seed)

        def check(tr):
            assert history_splits(tr, n_scan) == 0

        run_mht(scans, check, max_hypotheses=20, n_scan=n_scan)
        run_mht(
            scans, lambda tr: deep.append(history_splits(tr, n_scan)), max_hypotheses=20, n_scan=8
        )
    assert sum(deep) > 0


def test_children_per_parent_cap():
    """children = 1: a parent has one child, so clusters never hold more than one hypothesis
    (merging products of one); children = 3 lets them grow, at most 3 times per scan."""
    sizes1, sizes3 = [], []
    for seed in range(3):
        scans = crossing_scans(seed)

        def sizes(out):
            return lambda tr: out.append([len(c.hypotheses) for c in tr.hypotheses.clusters])

        run_mht(scans, sizes(sizes1), max_hypotheses=20, children=1)
        run_mht(scans, sizes(sizes3), max_hypotheses=20, children=3)
    assert max(max(s, default=1) for s in sizes1) == 1
    assert max(max(s, default=1) for s in sizes3) > 1


def test_small_components_enumerated_equal_the_ranked_ones(monkeypatch):
    """The direct enumeration of small components (one detection in closed form, a few by
    enumeration) gives the same hypotheses as the general ranking (factored children, Murty)."""

    def snapshot(tr):
        return (
            sorted(
                tuple(round(h.log_score, 9) for h in c.hypotheses) for c in tr.hypotheses.clusters
            ),
            [(t.id, t.detection, tuple(t.state.round(9))) for t in tr.tracks],
        )

    def snapshots(scans) -> list:
        out: list = []
        run_mht(scans, lambda tr: out.append(snapshot(tr)), max_hypotheses=8, n_scan=3)
        return out

    for seed in range(3):
        scans = crossing_scans(seed)
        fast = snapshots(scans)
        with monkeypatch.context() as m:  # every component through the general ranking
            m.setattr(clusters, "_closed_form", lambda *a: None)
            m.setattr(clusters, "_batched", lambda one, quiet: (one[:0], quiet))
            slow = snapshots(scans)
        assert fast == slow


@pytest.mark.parametrize("k", [1, 10])
def test_rare_births_are_confirmed_in_clutter(k):
    """beta_NT = 1e-8 << beta_FD = 5e-6 (births rare, as the benchmark load): every one of 20
    targets in Poisson clutter is held by a confirmed track within 6 scans, for K = 1 and
    K = 10, and no target holds two."""
    rng = np.random.default_rng(11)
    n, side = 20, 1000.0
    x = np.concatenate([rng.uniform(-side, side, (n, 2)), rng.uniform(-10, 10, (n, 2))], axis=1)
    F = MOTION.F(1.0)
    params = AssociationParams(
        p_d=0.9, beta_fd=20 / (2 * side) ** 2, beta_nt=1e-8, gate_probability=0.989
    )
    tr = Tracker(
        motion=MOTION,
        strategy="mht",
        strategy_options={"max_hypotheses": k},
        params=params,
        lifecycle=HistoryLogic(3, 4, 5),
    )
    for scan in range(6):
        if scan:
            x = x @ F.T
        seen = rng.random(n) < 0.9
        z = x[seen, :2] + rng.normal(0, 2.0, (int(seen.sum()), 2))
        zc = rng.uniform(-side, side, (rng.poisson(20), 2))
        tracks = tr.step(float(scan), [Detection.make(p, R) for p in np.concatenate([z, zc])])
    est = np.array([t.position for t in tracks if t.status == TrackStatus.CONFIRMED])
    d = np.linalg.norm(x[:, None, :2] - est[None, :, :], axis=-1)
    assert (d.min(axis=1) < 10.0).all()  # every target held
    assert ((d < 10.0).sum(axis=1) == 1).all()  # by one track


def test_densities_from_rates():
    """20 false detections and 0.5 new targets per scan over [-1000, 1000]^2 m with P_D 0.9:
    beta_FD = 20 / 4e6 = 5e-6, beta_NT = 0.9 x 0.5 / 4e6 = 1.125e-7 (worked by hand)."""
    p = AssociationParams.from_rates(4e6, 20.0, 0.5, p_d=0.9)
    assert p.beta_fd == pytest.approx(5e-6, rel=1e-15)
    assert p.beta_nt == pytest.approx(1.125e-7, rel=1e-15)
    assert (p.p_d, p.gate_probability) == (0.9, 0.999)
    for bad in ((0.0, 1.0, 1.0), (1.0, -1.0, 1.0), (1.0, 1.0, float("nan"))):
        with pytest.raises(InputError):
            AssociationParams.from_rates(*bad)


def test_clusters_merge_while_targets_share_detections_and_split_after():
    """Two targets that start 4 m apart and move apart at 2 m/s: their confirmed tracks share
    detections at first (one cluster of both ids), and once they have shared none for N scans
    the cluster splits into one cluster per target, with the same reported tracks."""
    scans = [(float(k), [det(-1.0 * k, 0.0), det(4.0 + 1.0 * k, 0.0)]) for k in range(20)]
    n_ids = []
    reported = []

    def record(tr):
        n_ids.append(
            max((len(set(tr.pool.id[c.rows].tolist())) for c in tr.hypotheses.clusters), default=0)
        )
        reported.append(sorted(t.detection for t in tr.tracks))

    tr = run_mht(scans, record, max_hypotheses=20, n_scan=2)
    assert max(n_ids) == 2  # merged
    assert n_ids[-1] == 1 and len(tr.hypotheses.clusters) == 2  # split again
    assert all(r == [0, 1] for r in reported[2:])  # every scan: each target its own detection
    assert [t.status for t in tr.tracks] == [TrackStatus.CONFIRMED] * 2


@pytest.mark.parametrize("seed", range(6))
def test_cluster_invariants_over_random_scans(seed):
    """Random dense scenes (targets appearing and vanishing, clutter, misses, quick deletion):
    after every scan each pool row belongs to one cluster, a cluster's hypotheses are distinct,
    best first, hold each track id at most once, and the reported tracks are the best
    hypotheses' confirmed tracks and the tentative ones, ids unique."""
    rng = np.random.default_rng(100 + seed)
    params = AssociationParams(p_d=0.8, beta_fd=2e-3, beta_nt=5e-4, gate_probability=0.999)
    tr = Tracker(
        motion=MOTION,
        strategy="mht",
        params=params,
        strategy_options={"max_hypotheses": 6, "n_scan": int(rng.integers(1, 4)), "ratio": 1e-3},
        lifecycle=HistoryLogic(2, 3, 2),
    )
    x = rng.uniform(-30, 30, (6, 2))
    v = rng.normal(0, 2, (6, 2))
    for k in range(25):
        alive = (k // 8 + np.arange(6)) % 3 != 0  # targets come and go
        x = x + v
        dets = [det(*(p + rng.normal(0, 2, 2))) for p in x[alive] if rng.random() < 0.8]
        dets += [det(*rng.uniform(-40, 40, 2)) for _ in range(rng.poisson(3))]
        tracks = tr.step(float(k), dets)
        seen_rows: set[int] = set()
        for c in tr.hypotheses.clusters:
            rows = set(c.rows.tolist())
            assert not rows & seen_rows
            seen_rows |= rows
            keys = [h.rows.tobytes() for h in c.hypotheses]
            assert len(set(keys)) == len(keys)
            scores = [h.log_score for h in c.hypotheses]
            assert scores == sorted(scores, reverse=True)
            for h in c.hypotheses:
                ids = tr.pool.id[h.rows].tolist()
                assert len(set(ids)) == len(ids)
        assert seen_rows == set(range(len(tr.pool)))
        ids = [t.id for t in tracks]
        assert len(set(ids)) == len(ids) == len(tracks)
        best = set(tr.pool.id[tr.hypotheses.best_rows(len(tr.pool))].tolist())
        assert {t.id for t in tracks if t.status == TrackStatus.CONFIRMED} == best


@pytest.mark.parametrize("strategy", ["gnn-maha", "gnn-assoll", "mht", "jpda"])
def test_a_second_target_beside_a_detected_track_starts_a_track(strategy):
    """The birth gate excludes only for confirmed tracks without a detection: a track that took
    its own detection cannot have another, so a detection beside it (inside its birth gate,
    outside its assignment gate) starts a track."""
    tr = one_confirmed(strategy)
    (t,) = tr.tracks
    gate, birth = stats.chi2.ppf(0.999, 2), stats.chi2.ppf(0.9999, 2)
    x = next(v for v in np.arange(0.0, 50.0, 0.05) if predicted_d2(t, [v, 0.0]) > gate + 0.3)
    assert gate < predicted_d2(t, [x, 0.0]) < birth
    tracks = tr.step(5.0, [det(0.0, 0.0), det(x, 0.0)])
    assert len(tracks) == 2
    assert tr.last_decision.det_kind.tolist() == [CONFIRMED_HIT, STARTED]
