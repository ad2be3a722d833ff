"""Simulation against closed forms: detection rate, clutter, noise, random covariances, births,
truth motion, ids and origins, fields of view, scan schedules and determinism.

Bounds are stated at a false-alarm level of about 1e-6 per check (scipy.stats intervals), so a
correct simulation fails with negligible probability and a wrong one (a wrong P_D, rate or R)
fails with certainty at these sample sizes.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy import stats

from tracker.simulation.covariance import RandomFrameCovariance, rotated_diagonal
from tracker.simulation.recorded import detection_lines, truth_lines
from tracker.simulation.scenario import scenario_from_text
from tracker.simulation.simulate import simulate
from tracker.types import CLUTTER

ALPHA = 1e-6
ROOT = Path(__file__).resolve().parents[1]


def scenario(**over):
    """A small scenario as a dict (no targets, one H1 sensor); ``over`` replaces top keys."""
    doc = {
        "seed": 1,
        "timing": {"frames": 10, "dt": 1.0},
        "region": {"x": [-1000, 1000], "y": [-500, 500]},
        "targets": [],
        "sensors": [{"name": "s", "model": "H1", "p_d": 0.9, "noise": {"R": [25, 25]}}],
    }
    doc.update(over)
    return scenario_from_text(yaml.safe_dump(doc), "test.yaml")


def static_group(n, **extra):
    g = {"count": n, "box": {"x": [-900, 900], "y": [-400, 400], "vx": [0, 0], "vy": [0, 0]}}
    g.update(extra)
    return {"group": g}


def all_scans(frames, sensor=None):
    return [s for f in frames for s in f.scans if sensor is None or s.sensor == sensor]


def binom_ok(k, n, p):
    lo, hi = stats.binom.interval(1 - ALPHA, n, p)
    return lo <= k <= hi


def test_detection_rate_is_p_d():
    s = scenario(
        timing={"frames": 50, "dt": 1.0},
        targets=[static_group(200)],
        sensors=[{"name": "s", "model": "H1", "p_d": 0.7, "noise": {"R": [1, 1]}}],
    )
    frames = simulate(s)
    n_det = sum(s.size for s in all_scans(frames))
    assert binom_ok(n_det, 200 * 50, 0.7)
    # and not a nearby P_D
    assert not binom_ok(n_det, 200 * 50, 0.72)


def test_clutter_count_is_poisson_and_uniform_over_the_region():
    rate, n_frames = 7.0, 2000
    s = scenario(
        timing={"frames": n_frames, "dt": 1.0},
        sensors=[{"name": "s", "model": "H1", "clutter": {"rate": rate}, "noise": {"R": [1, 1]}}],
    )
    scans = all_scans(simulate(s))
    counts = np.array([sc.size for sc in scans])
    assert len(counts) == n_frames
    lo, hi = stats.poisson.interval(1 - ALPHA, rate * n_frames)
    assert lo <= counts.sum() <= hi
    # dispersion index: sum (n - mean)^2 / mean ~ chi2(N - 1) for Poisson counts
    disp = np.sum((counts - rate) ** 2) / rate
    lo, hi = stats.chi2.interval(1 - ALPHA, n_frames)
    assert lo <= disp <= hi
    z = np.concatenate([sc.z for sc in scans])
    assert stats.kstest(z[:, 0], stats.uniform(-1000, 2000).cdf).pvalue > ALPHA
    assert stats.kstest(z[:, 1], stats.uniform(-500, 1000).cdf).pvalue > ALPHA
    assert all((sc.origin == CLUTTER).all() for sc in scans)


@pytest.mark.parametrize("uniform", ["measurement", "area"])
def test_range_bearing_clutter_over_the_field_of_view(uniform):
    sensor = {
        "name": "rb",
        "model": {"range_bearing": {"position": [100, -50]}},
        "fov": {"min_range": 200, "max_range": 1200, "bearing": [0.5, 2.0]},
        "clutter": {"rate": 20, "uniform": uniform},
        "noise": {"R": [1, 1e-4]},
    }
    s = scenario(timing={"frames": 500, "dt": 1.0}, sensors=[sensor])
    z = np.concatenate([sc.z for sc in all_scans(simulate(s))])
    assert stats.kstest(z[:, 1], stats.uniform(0.5, 1.5).cdf).pvalue > ALPHA
    if uniform == "measurement":
        assert stats.kstest(z[:, 0], stats.uniform(200, 1000).cdf).pvalue > ALPHA
    else:  # uniform in area: r^2 uniform in [r_min^2, r_max^2]
        r2 = z[:, 0] ** 2
        assert stats.kstest(r2, stats.uniform(200**2, 1200**2 - 200**2).cdf).pvalue > ALPHA
    # volume in measurement space: (1200 - 200) x 1.5 rad
    assert s.beta_fd("rb") == pytest.approx(20 / 1500.0)


def residuals(frames, sensor="s"):
    """(z - H x_truth, R) of every target detection (H1)."""
    res, Rs = [], []
    for f in frames:
        truth = dict(zip(f.truth_ids.tolist(), f.truth_states, strict=True))
        for sc in f.scans:
            if sc.sensor != sensor:
                continue
            for z, R, o in zip(sc.z, sc.R, sc.origin.tolist(), strict=True):
                if o != CLUTTER:
                    res.append(z - truth[o][:2])
                    Rs.append(R)
    return np.array(res), np.array(Rs)


def test_measurement_noise_covariance_is_r():
    R = np.array([[25.0, 10.0], [10.0, 16.0]])
    s = scenario(
        timing={"frames": 40, "dt": 1.0},
        targets=[static_group(250)],
        sensors=[{"name": "s", "model": "H1", "p_d": 1.0, "noise": {"R": R.tolist()}}],
    )
    r, Rs = residuals(simulate(s))
    n = len(r)
    assert n == 250 * 40
    assert np.all(Rs == R)
    # mean: each component N(0, R_ii / n)
    assert np.all(np.abs(r.mean(axis=0)) < 5.3 * np.sqrt(np.diag(R) / n))
    # sample covariance entries: Var(S_ij) = (R_ii R_jj + R_ij^2) / n for Gaussian data
    S = r.T @ r / n
    sd = np.sqrt((np.outer(np.diag(R), np.diag(R)) + R**2) / n)
    assert np.all(np.abs(S - R) < 5.3 * sd)


def test_random_r_is_the_one_the_detection_carries():
    """With a random R per detection, whitening each residual by its own R gives N(0, I)."""
    sensor = {
        "name": "s",
        "p_d": 1.0,
        "noise": {"R": {"random": {"variances": [[1, 4], [9, 16]]}}},
    }
    s = scenario(timing={"frames": 20, "dt": 1.0}, targets=[static_group(200)], sensors=[sensor])
    r, Rs = residuals(simulate(s))
    d2 = np.einsum("ni,nij,nj->n", r, np.linalg.inv(Rs), r)
    assert stats.kstest(d2, stats.chi2(2).cdf).pvalue > ALPHA
    # against a wrong R (the mean of the ranges, unrotated) the whitened residuals are not chi2
    R_mean = np.diag([2.5, 12.5])
    d2_wrong = np.einsum("ni,ij,nj->n", r, np.linalg.inv(R_mean), r)
    assert stats.kstest(d2_wrong, stats.chi2(2).cdf).pvalue < ALPHA


def test_random_rotated_diagonal_r_has_eigenvalues_in_the_ranges():
    sensor = {
        "name": "s",
        "clutter": {"rate": 30},
        "noise": {"R": {"random": {"variances": [[1, 4], [9, 16]]}}},
    }
    s = scenario(timing={"frames": 100, "dt": 1.0}, sensors=[sensor])
    Rs = np.concatenate([sc.R for sc in all_scans(simulate(s))])
    assert len(Rs) > 2500
    assert np.allclose(Rs, np.swapaxes(Rs, 1, 2))
    w, U = np.linalg.eigh(Rs)  # ascending eigenvalues
    assert np.all((w[:, 0] >= 1) & (w[:, 0] <= 4))
    assert np.all((w[:, 1] >= 9) & (w[:, 1] <= 16))
    # each eigenvalue uniform in its range, the major axis at a uniform angle mod pi
    assert stats.kstest(w[:, 0], stats.uniform(1, 3).cdf).pvalue > ALPHA
    assert stats.kstest(w[:, 1], stats.uniform(9, 7).cdf).pvalue > ALPHA
    angle = np.arctan2(U[:, 1, 1], U[:, 0, 1]) % math.pi
    assert stats.kstest(angle, stats.uniform(0, math.pi).cdf).pvalue > ALPHA


def test_poisson_births_and_geometric_lifetimes():
    rate, survival, n_frames, last_birth = 0.5, 0.9, 2300, 1999
    group = {
        "group": {
            "birth_rate": rate,
            "last_birth_frame": last_birth,
            "survival": survival,
            "box": {"x": [0, 1], "y": [0, 1], "vx": [0, 0], "vy": [0, 0]},
        }
    }
    explicit = {"id": 7, "state": [0, 0, 0, 0], "birth_frame": 3, "death_frame": 5}
    s = scenario(timing={"frames": n_frames, "dt": 1.0}, targets=[explicit, group])
    first, last = {}, {}
    for f in simulate(s):
        for i in f.truth_ids.tolist():
            first.setdefault(i, f.index)
            last[i] = f.index
    assert first.pop(7) == 3 and last.pop(7) == 4
    assert min(first) == 8  # group ids follow the largest explicit id
    ids = sorted(first)
    assert ids == list(range(8, 8 + len(ids)))
    births = np.bincount([first[i] for i in ids], minlength=n_frames)
    assert births[last_birth + 1 :].sum() == 0
    b = births[: last_birth + 1]
    lo, hi = stats.poisson.interval(1 - ALPHA, rate * b.size)
    assert lo <= b.sum() <= hi
    disp = np.sum((b - rate) ** 2) / rate
    assert stats.chi2.sf(disp, b.size) > ALPHA and stats.chi2.cdf(disp, b.size) > ALPHA
    # ids increase with the birth frame
    assert all(first[a] <= first[c] for a, c in zip(ids, ids[1:], strict=False))
    # frames alive L ~ geometric(1 - survival): mean 1 / (1 - s), variance s / (1 - s)^2
    L = np.array([last[i] - first[i] + 1 for i in ids])
    p = 1 - survival
    assert abs(L.mean() - 1 / p) < 5.3 * math.sqrt(survival / p**2 / len(L))
    ks = stats.kstest(L, stats.geom(p).cdf)
    assert ks.statistic < 1.63 / math.sqrt(len(L)) + stats.geom(p).pmf(1)  # discrete KS bound


def test_truth_motion_matches_the_constant_velocity_model():
    """x(k+1) - F x(k) ~ N(0, Q): continuous q and discrete V forms (paper appendix)."""
    dt, q = 2.0, 0.5
    V = np.array([[0.3, 0.1], [0.1, 0.2]])
    box = {"x": [-100, 100], "y": [-100, 100], "vx": [-5, 5], "vy": [-5, 5]}
    groups = [
        {"group": {"count": 3000, "box": box, "motion": {"q": q}}},
        {"group": {"count": 3000, "box": box, "motion": {"V": V.tolist()}}},
    ]
    s = scenario(timing={"frames": 2, "dt": dt}, targets=groups)
    f0, f1 = simulate(s)
    assert (f0.truth_ids == f1.truth_ids).all()
    F = np.array([[1, 0, dt, 0], [0, 1, 0, dt], [0, 0, 1, 0], [0, 0, 0, 1.0]])
    w = f1.truth_states - f0.truth_states @ F.T
    wq, wv = w[:3000], w[3000:]
    # continuous white-noise acceleration, per axis [[dt^3/3, dt^2/2], [dt^2/2, dt]] q
    Q = q * np.array(
        [
            [dt**3 / 3, 0, dt**2 / 2, 0],
            [0, dt**3 / 3, 0, dt**2 / 2],
            [dt**2 / 2, 0, dt, 0],
            [0, dt**2 / 2, 0, dt],
        ]
    )
    S = wq.T @ wq / 3000
    sd = np.sqrt((np.outer(np.diag(Q), np.diag(Q)) + Q**2) / 3000)
    assert np.all(np.abs(S - Q) < 5.3 * sd)
    # discrete model: position increment = dt^2/2 a, velocity increment = dt a, a ~ N(0, V)
    a = wv[:, 2:] / dt
    assert np.allclose(wv[:, :2], dt**2 / 2 * a)
    S = a.T @ a / 3000
    sd = np.sqrt((np.outer(np.diag(V), np.diag(V)) + V**2) / 3000)
    assert np.all(np.abs(S - V) < 5.3 * sd)


def test_noise_free_targets_move_in_straight_lines_and_die_on_time():
    targets = [
        {"state": [1, 2, 3, -4], "motion": {"q": 0}},
        {"id": 5, "state": [0, 0, 1, 1], "birth_frame": 2, "death_frame": 4},
    ]
    s = scenario(timing={"times": [0, 0.5, 2, 2.25, 5]}, targets=targets)
    frames = simulate(s)
    assert [f.truth_ids.tolist() for f in frames] == [[0], [0], [0, 5], [0, 5], [0]]
    for f in frames:
        assert np.array_equal(f.truth_states[0], [1 + 3 * f.time, 2 - 4 * f.time, 3, -4])
    assert np.allclose(frames[3].truth_states[1], [0.25, 0.25, 1, 1])


def test_origins_and_field_of_view():
    """Every detection's origin is a truth id alive at that frame (at most once per scan) or
    clutter; targets outside the field of view are never detected."""
    sensor = {
        "name": "s",
        "p_d": 1.0,
        "fov": {"x": [0, 1000], "y": [-500, 500]},
        "clutter": {"rate": 5},
        "noise": {"R": [1, 1]},
    }
    box = {"x": [-900, 900], "y": [-400, 400], "vx": [-5, 5], "vy": [-5, 5]}
    s = scenario(
        targets=[{"group": {"count": 100, "box": box, "motion": {"q": 0}}}], sensors=[sensor]
    )
    for f in simulate(s):
        inside = set(f.truth_ids[f.truth_states[:, 0] >= 0].tolist())
        (sc,) = f.scans
        o = sc.origin[sc.origin != CLUTTER].tolist()
        assert len(o) == len(set(o))
        assert set(o) == inside  # P_D = 1 inside, 0 outside
        zc = sc.z[sc.origin == CLUTTER]
        assert np.all((zc[:, 0] >= 0) & (zc[:, 0] <= 1000))  # clutter over the field of view


def test_scan_schedules():
    sensors = [
        {"name": "a", "noise": {"R": [1, 1]}},
        {"name": "b", "model": "H11", "noise": {"R": [1]}, "scan": {"every": 3, "offset": 1}},
        {"name": "c", "noise": {"R": [1, 1]}, "scan": {"times": [0.5, 3.0]}},
        {"name": "d", "noise": {"R": [1, 1]}, "scan": {"frames": [0, 4]}},
    ]
    s = scenario(timing={"times": [0, 0.5, 1, 2, 3, 4, 5.5]}, sensors=sensors)
    frames = simulate(s)
    got = [[sc.sensor for sc in f.scans] for f in frames]
    assert got == [["a", "d"], ["a", "b", "c"], ["a"], ["a"], ["a", "b", "c", "d"], ["a"], ["a"]]
    assert all(sc.time == f.time for f in frames for sc in f.scans)
    # beta_NT: births per scan scale with the frames between scans (7 frames, 2 scans of b);
    # volumes: the region area 2000 x 1000 for H1, its width 2000 for H11
    assert s.beta_nt("b") / s.beta_nt("a") == pytest.approx((7 / 2) * (2000 * 1000) / 2000)


def recording(s, seed=None):
    frames = simulate(s, seed)
    return "".join(truth_lines(frames)), "".join(detection_lines(frames))


def test_same_seed_identical_different_seed_different():
    s = scenario_from_text((ROOT / "scenarios" / "heterogeneous_sensors.yaml").read_text())
    a, b = recording(s), recording(s)
    assert a == b
    c = recording(s, seed=s.seed + 1)
    assert c[0] != a[0] and c[1] != a[1]


def test_adding_a_sensor_does_not_change_the_truth_or_the_other_sensors():
    box = {"x": [-900, 900], "y": [-400, 400], "vx": [-5, 5], "vy": [-5, 5]}
    targets = [{"group": {"count": 20, "box": box, "motion": {"q": 0.1}, "survival": 0.95}}]
    one = [{"name": "s", "clutter": {"rate": 3}, "noise": {"R": [25, 25]}}]
    two = one + [{"name": "t", "model": "H11", "clutter": {"rate": 3}, "noise": {"R": [4]}}]
    fa = simulate(scenario(targets=targets, sensors=one))
    fb = simulate(scenario(targets=targets, sensors=two))
    assert "".join(truth_lines(fa)) == "".join(truth_lines(fb))
    for x, y in zip(fa, fb, strict=True):
        assert np.array_equal(x.scans[0].z, y.scans[0].z)
        assert len(y.scans) == 2


def test_group_ids_are_unique_and_never_reused():
    s = scenario_from_text((ROOT / "scenarios" / "births_deaths.yaml").read_text())
    seen_dead: set[int] = set()
    alive_prev: set[int] = set()
    for f in simulate(s):
        ids = f.truth_ids.tolist()
        assert len(ids) == len(set(ids))
        assert not (set(ids) & seen_dead)
        seen_dead |= alive_prev - set(ids)
        alive_prev = set(ids)
    assert min(i for f in simulate(s) for i in f.truth_ids.tolist() if i > 2) == 3


def test_rotated_diagonal_equals_the_matrix_product():
    rng = np.random.default_rng(21)
    d, theta = rng.uniform(0.1, 5.0, (3, 4, 2)), rng.uniform(0, 2 * math.pi, (3, 4))
    C, L = rotated_diagonal(d, theta)
    c, s = np.cos(theta), np.sin(theta)
    U = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)
    D = np.zeros((3, 4, 2, 2))
    D[..., 0, 0], D[..., 1, 1] = d[..., 0], d[..., 1]
    np.testing.assert_allclose(C, U @ D @ np.swapaxes(U, -1, -2), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(L @ np.swapaxes(L, -1, -2), C, rtol=1e-12, atol=1e-14)


def test_random_frame_covariance_rotates_every_block_by_one_angle():
    ranges = np.array([[[1.0, 4.0], [9.0, 16.0]], [[0.1, 0.2], [30.0, 40.0]]])
    C, L = RandomFrameCovariance(ranges).sample(np.random.default_rng(5), 3000)
    assert C.shape == L.shape == (3000, 4, 4)
    np.testing.assert_allclose(L @ np.swapaxes(L, 1, 2), C, rtol=1e-12, atol=1e-12)
    assert np.all(C[:, :2, 2:] == 0.0) and np.all(C[:, 2:, :2] == 0.0)
    for blk, (lo, hi) in zip((slice(0, 2), slice(2, 4)), ((1, 16), (0.1, 40)), strict=True):
        w = np.linalg.eigvalsh(C[:, blk, blk])
        assert np.all((w >= lo - 1e-12) & (w <= hi + 1e-12))
    # both blocks share the angle: the eigenvector of block 2 for its first diagonal entry
    # (the small variance) is the eigenvector of block 1 for its first entry (the small one)
    _, U1 = np.linalg.eigh(C[:, :2, :2])
    _, U2 = np.linalg.eigh(C[:, 2:, 2:])
    np.testing.assert_allclose(np.abs(np.sum(U1[:, :, 0] * U2[:, :, 0], axis=1)), 1.0, atol=1e-9)
    # the draw order: block variances (m, 2) one block after the other, then the angles
    C2, _ = RandomFrameCovariance(ranges).sample(np.random.default_rng(6), 5)
    ref = np.random.default_rng(6)
    d1 = ref.uniform([1.0, 9.0], [4.0, 16.0], (5, 2))
    d2 = ref.uniform([0.1, 30.0], [0.2, 40.0], (5, 2))
    theta = ref.uniform(0.0, 2 * math.pi, 5)
    c, s = np.cos(theta), np.sin(theta)
    U = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)
    for d, blk in ((d1, slice(0, 2)), (d2, slice(2, 4))):
        D = np.zeros((5, 2, 2))
        D[:, 0, 0], D[:, 1, 1] = d[:, 0], d[:, 1]
        want = U @ D @ np.swapaxes(U, 1, 2)
        np.testing.assert_allclose(C2[:, blk, blk], want, rtol=1e-12, atol=1e-12)
