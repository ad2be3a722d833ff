"""Truth along segments (closed-form circles, g-turns, climbs), 3-D targets, sensors and clutter,
the tracker's motion models by name, and the 2-D simulation's draws against formulas.

Statistical bounds are stated at about 1e-6 per check (as in test_simulation.py).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from scipy import stats

from tracker.errors import ScenarioError
from tracker.simulation.scenario import scenario_from_text
from tracker.simulation.simulate import simulate
from tracker.types import CLUTTER

G0 = 9.81


def doc2(**over):
    d = {
        "seed": 1,
        "timing": {"frames": 10, "dt": 1.0},
        "region": {"x": [-1000, 1000], "y": [-500, 500]},
        "targets": [],
        "sensors": [{"name": "s", "model": "H1", "p_d": 1.0, "noise": {"R": [25, 25]}}],
    }
    d.update(over)
    return d


def doc3(**over):
    d = {
        "seed": 2,
        "timing": {"frames": 10, "dt": 1.0},
        "region": {"x": [-50000, 50000], "y": [-50000, 50000], "z": [0, 12000]},
        "targets": [],
        "sensors": [{"name": "s", "model": "xyz", "p_d": 1.0, "noise": {"R": [25, 25, 25]}}],
    }
    d.update(over)
    return d


def load(d, file="t.yaml"):
    return scenario_from_text(yaml.safe_dump(d, sort_keys=False), file)


def truth_of(frames, tid=0):
    out = []
    for f in frames:
        (i,) = np.flatnonzero(f.truth_ids == tid)
        out.append(f.truth_states[i])
    return np.array(out)


# -- segments -------------------------------------------------------------------------------


def test_a_turn_at_a_rate_follows_the_circle():
    """Straight 10 s, then 20 s at w = 0.05 rad/s: the heading turns by w t and the position
    stays on the circle of radius v / w whose centre is left of the turn's start."""
    v, w = 100.0, 0.05
    segs = [{"straight": 10}, {"turn": {"rate": w}, "duration": 20}]
    d = doc2(
        timing={"frames": 41, "dt": 1.0},
        region={"x": [-1e5, 1e5], "y": [-1e5, 1e5]},
        targets=[{"state": [0, 0, v, 0], "motion": {"segments": segs}}],
    )
    x = truth_of(simulate(load(d)))
    t = np.arange(41.0)
    # straight leg
    assert np.allclose(x[:11, 0], v * t[:11]) and np.allclose(x[:11, 1], 0)
    # the turn: centre (1000, v / w), heading w (t - 10)
    r = v / w
    centre = np.array([1000.0, r])
    for k in range(10, 31):
        phi = w * (t[k] - 10)
        assert np.hypot(*(x[k, :2] - centre)) == pytest.approx(r, rel=1e-12)
        assert x[k, 0] == pytest.approx(1000 + r * math.sin(phi), abs=1e-8)
        assert x[k, 1] == pytest.approx(r * (1 - math.cos(phi)), abs=1e-8)
        assert math.atan2(x[k, 3], x[k, 2]) == pytest.approx(phi, abs=1e-12)
        assert np.hypot(x[k, 2], x[k, 3]) == pytest.approx(v, rel=1e-13)
    # after the last segment: straight on at the final heading w * 20 = 1 rad
    heading = w * 20
    for k in range(31, 41):
        dt = t[k] - 30
        want = x[30, :2] + dt * v * np.array([math.cos(heading), math.sin(heading)])
        assert np.allclose(x[k, :2], want, atol=1e-8)


def test_a_step_across_segment_boundaries_is_exact():
    """Frames 7 s apart cut through segments: the states are those of frames 1 s apart."""
    segs = [{"straight": 3}, {"turn": {"rate": -0.1}, "duration": 5}, {"straight": 4}]
    tgt = [{"state": [10, -20, 30, 40], "motion": {"segments": segs}}]
    big = dict(region={"x": [-1e5, 1e5], "y": [-1e5, 1e5]}, targets=tgt)
    fine = truth_of(simulate(load(doc2(timing={"frames": 22, "dt": 1.0}, **big))))
    coarse = truth_of(simulate(load(doc2(timing={"frames": 4, "dt": 7.0}, **big))))
    assert np.allclose(coarse, fine[::7], rtol=0, atol=1e-9)


@pytest.mark.parametrize(("g", "direction", "sign"), [(3.0, "left", 1), (4.5, "right", -1)])
def test_a_g_turn_turns_at_g_g0_over_v(g, direction, sign):
    v, T = 200.0, 10.0
    seg = {"turn": {"g": g}, "duration": T, "direction": direction}
    d = doc2(
        timing={"frames": 2, "dt": T},
        region={"x": [-1e5, 1e5], "y": [-1e5, 1e5]},
        targets=[{"state": [0, 0, 0, v], "motion": {"segments": [seg]}}],
    )
    x = truth_of(simulate(load(d)))
    omega = sign * g * G0 / v
    heading = math.atan2(x[1, 3], x[1, 2]) - math.pi / 2
    assert heading == pytest.approx(omega * T, rel=1e-12)
    # centripetal acceleration g g0 on the circle of radius v / omega
    r = v / abs(omega)
    assert v * v / r == pytest.approx(g * G0)
    assert np.hypot(x[1, 0] + sign * r, x[1, 1]) == pytest.approx(r, rel=1e-12)


def test_a_climb_changes_z_by_rate_times_duration_then_levels_off():
    segs = [
        {"straight": 5},
        {"climb": {"rate": 10}, "duration": 15},
        {"descend": {"rate": 4}, "duration": 5},
    ]
    d = doc3(
        timing={"frames": 31, "dt": 1.0},
        targets=[{"state": [0, 0, 5000, 150, 0, 0], "motion": {"segments": segs}}],
    )
    x = truth_of(simulate(load(d)))
    assert np.allclose(x[:6, 2], 5000) and x[5, 5] == 0.0
    assert x[20, 2] == pytest.approx(5000 + 10 * 15)
    assert np.allclose(x[6:21, 5], 10.0)  # the vertical speed during the climb
    assert x[25, 2] == pytest.approx(5000 + 150 - 4 * 5)
    assert np.allclose(x[26:, 5], 0.0) and np.allclose(x[26:, 2], 5130.0)
    assert np.allclose(x[:, 0], 150 * np.arange(31.0)) and np.allclose(x[:, 1], 0)


def test_a_climbing_turn_is_a_helix():
    v, w, c, T = 120.0, 0.1, 5.0, 30.0
    seg = {"turn": {"rate": w}, "climb": {"rate": c}, "duration": T}
    d = doc3(
        timing={"frames": 31, "dt": 1.0},
        targets=[{"state": [0, 0, 1000, v, 0, 0], "motion": {"segments": [seg]}}],
    )
    x = truth_of(simulate(load(d)))
    t = np.arange(31.0)
    r = v / w
    assert np.allclose(x[:, 0], r * np.sin(w * t), atol=1e-8)
    assert np.allclose(x[:, 1], r * (1 - np.cos(w * t)), atol=1e-8)
    assert np.allclose(x[:, 2], 1000 + c * t)


def test_process_noise_on_top_of_segments():
    """x(k+1) - g(x(k)) ~ N(0, Q) for a turn with q on top (g the noise-free step)."""
    q, dt, w = 0.5, 2.0, 0.02
    seg = {"turn": {"rate": w}, "duration": 100}
    box = {"x": [0, 0], "y": [0, 0], "vx": [50, 50], "vy": [0, 0]}
    d = doc2(
        timing={"frames": 2, "dt": dt},
        region={"x": [-1e5, 1e5], "y": [-1e5, 1e5]},
        targets=[{"group": {"count": 4000, "box": box, "motion": {"segments": [seg], "q": q}}}],
    )
    f0, f1 = simulate(load(d))
    th = w * dt
    v = 50.0
    g = np.array(
        [v * math.sin(th) / w, v * (1 - math.cos(th)) / w, v * math.cos(th), v * math.sin(th)]
    )
    e = f1.truth_states - g
    Q = q * np.array(
        [
            [dt**3 / 3, 0, dt**2 / 2, 0],
            [0, dt**3 / 3, 0, dt**2 / 2],
            [dt**2 / 2, 0, dt, 0],
            [0, dt**2 / 2, 0, dt],
        ]
    )
    S = e.T @ e / len(e)
    sd = np.sqrt((np.outer(np.diag(Q), np.diag(Q)) + Q**2) / len(e))
    assert np.all(np.abs(S - Q) < 5.3 * sd)


# -- 3-D truth, detections, clutter --------------------------------------------------------


def test_3d_constant_velocity_noise():
    q, dt = 0.3, 2.0
    box = {k: [0, 0] for k in ("x", "y", "z", "vx", "vy", "vz")}
    d = doc3(
        timing={"frames": 2, "dt": dt},
        targets=[{"group": {"count": 4000, "box": box, "motion": {"q": q}}}],
    )
    s = load(d)
    assert s.truth_state.names == ("x", "y", "z", "vx", "vy", "vz")
    f0, f1 = simulate(s)
    assert f1.truth_state == s.truth_state
    w = f1.truth_states
    block = np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
    Q = q * np.kron(block, np.eye(3))
    S = w.T @ w / len(w)
    sd = np.sqrt((np.outer(np.diag(Q), np.diag(Q)) + Q**2) / len(w))
    assert np.all(np.abs(S - Q) < 5.3 * sd)


def static_3d(n):
    box = {
        "x": [-40000, 40000],
        "y": [-40000, 40000],
        "z": [2000, 10000],
        "vx": [0, 0],
        "vy": [0, 0],
        "vz": [0, 0],
    }
    return [{"group": {"count": n, "box": box}}]


def residuals(frames, h):
    out = []
    for f in frames:
        truth = dict(zip(f.truth_ids.tolist(), f.truth_states, strict=True))
        for sc in f.scans:
            keep = sc.origin != CLUTTER
            zt = h(np.array([truth[o] for o in sc.origin[keep].tolist()]))
            out.append(sc.z[keep] - zt)
    return np.concatenate(out)


def cov_ok(e, R):
    S = e.T @ e / len(e)
    sd = np.sqrt((np.outer(np.diag(R), np.diag(R)) + R**2) / len(e))
    return np.all(np.abs(S - R) < 5.3 * sd)


def test_xyz_detections_have_three_components_and_the_stated_r():
    R = np.array([[25.0, 5, 0], [5, 16, -3], [0, -3, 9]])
    sensors = [{"name": "s", "model": "xyz", "p_d": 1.0, "noise": {"R": R.tolist()}}]
    frames = simulate(load(doc3(targets=static_3d(500), sensors=sensors)))
    sc = frames[0].scans[0]
    assert sc.model.name == "xyz" and sc.z.shape == (500, 3) and sc.R.shape == (500, 3, 3)
    e = residuals(frames, lambda x: x[:, :3])
    assert len(e) == 5000 and cov_ok(e, R)
    assert not cov_ok(e, 1.1 * R)


def test_h1_on_a_3d_scenario_sees_x_and_y():
    sensors = [{"name": "s", "model": "H1", "p_d": 1.0, "noise": {"R": [4, 9]}}]
    frames = simulate(load(doc3(targets=static_3d(500), sensors=sensors)))
    sc = frames[0].scans[0]
    assert sc.model.name == "H1" and sc.z.shape[1] == 2 and sc.model.H.shape == (2, 4)
    assert cov_ok(residuals(frames, lambda x: x[:, :2]), np.diag([4.0, 9.0]))


def rae(x, s):
    d = x[:, :3] - np.asarray(s)
    rho = np.hypot(d[:, 0], d[:, 1])
    return np.stack(
        [np.hypot(rho, d[:, 2]), np.arctan2(d[:, 1], d[:, 0]), np.arctan2(d[:, 2], rho)], axis=1
    )


def test_range_azimuth_elevation_detections_have_the_stated_r():
    pos = [1000.0, -2000.0, 50.0]
    R = np.diag([2500.0, (0.3 * math.pi / 180) ** 2, (0.5 * math.pi / 180) ** 2])
    sensors = [
        {
            "name": "r",
            "model": {"range_azimuth_elevation": {"position": pos}},
            "p_d": 1.0,
            "noise": {"R": np.diag(R).tolist()},
        }
    ]
    frames = simulate(load(doc3(targets=static_3d(500), sensors=sensors)))
    sc = frames[0].scans[0]
    assert sc.model.name == "range-azimuth-elevation" and sc.z.shape == (500, 3)
    e = residuals(frames, lambda x: rae(x, pos))
    e[:, 1] = (e[:, 1] + math.pi) % (2 * math.pi) - math.pi
    assert cov_ok(e, R)


def test_clutter_in_3d_is_uniform_over_the_volume_and_the_densities_follow():
    region = {"x": [-1000, 1000], "y": [0, 500], "z": [100, 300]}
    sensors = [
        {"name": "p", "model": "xyz", "clutter": {"rate": 20}, "noise": {"R": [1, 1, 1]}},
        {
            "name": "r",
            "model": {"range_azimuth_elevation": {"position": [0, 0, 0]}},
            "fov": {
                "min_range": 1000,
                "max_range": 5000,
                "azimuth_deg": [0, 90],
                "elevation_deg": [10, 40],
            },
            "clutter": {"rate": 20},
            "noise": {"R": [1, 1e-6, 1e-6]},
        },
        {
            "name": "v",
            "model": {"range_azimuth_elevation": {"position": [0, 0, 0]}},
            "fov": {"max_range": 5000, "elevation": [0.1, 0.5]},
            "clutter": {"rate": 20, "uniform": "volume"},
            "noise": {"R": [1, 1e-6, 1e-6]},
        },
    ]
    s = load(doc3(timing={"frames": 400, "dt": 1.0}, region=region, sensors=sensors))
    frames = simulate(s)
    zp = np.concatenate([f.scans[0].z for f in frames])
    lo, hi = stats.poisson.interval(1 - 1e-6, 20 * 400)
    assert lo <= len(zp) <= hi
    for j, (a, b) in enumerate(region.values()):
        assert np.all((zp[:, j] >= a) & (zp[:, j] <= b))
        u = (zp[:, j] - a) / (b - a)
        assert stats.kstest(u, "uniform").pvalue > 1e-6
    assert s.beta_fd("p") == pytest.approx(20 / (2000 * 500 * 200))
    zr = np.concatenate([f.scans[1].z for f in frames])
    el = np.radians([10, 40])
    assert np.all((zr[:, 0] >= 1000) & (zr[:, 0] <= 5000))
    assert np.all((zr[:, 1] >= 0) & (zr[:, 1] <= math.pi / 2 + 1e-12))
    assert np.all((zr[:, 2] >= el[0] - 1e-12) & (zr[:, 2] <= el[1] + 1e-12))
    assert stats.kstest((zr[:, 0] - 1000) / 4000, "uniform").pvalue > 1e-6
    assert s.beta_fd("r") == pytest.approx(20 / (4000 * (math.pi / 2) * (el[1] - el[0])))
    # uniform in volume: r^3 and sin(elevation) uniform
    zv = np.concatenate([f.scans[2].z for f in frames])
    assert stats.kstest((zv[:, 0] / 5000) ** 3, "uniform").pvalue > 1e-6
    s0, s1 = math.sin(0.1), math.sin(0.5)
    assert stats.kstest((np.sin(zv[:, 2]) - s0) / (s1 - s0), "uniform").pvalue > 1e-6


def test_3d_fields_of_view():
    sensors = [
        {
            "name": "band",
            "model": "xyz",
            "p_d": 1.0,
            "fov": {"x": [-50000, 50000], "y": [-50000, 50000], "z": [5000, 8000]},
            "noise": {"R": [1, 1, 1]},
        },
        {
            "name": "cone",
            "model": {"range_azimuth_elevation": {"position": [0, 0, 0]}},
            "p_d": 1.0,
            "fov": {"max_range": 30000, "elevation_deg": [10, 30]},
            "noise": {"R": [1, 1e-8, 1e-8]},
        },
    ]
    frames = simulate(load(doc3(targets=static_3d(800), sensors=sensors)))
    f = frames[0]
    truth = dict(zip(f.truth_ids.tolist(), f.truth_states, strict=True))
    band, cone = f.scans
    want = {i for i, x in truth.items() if 5000 <= x[2] <= 8000}
    assert set(band.origin.tolist()) == want
    z = rae(np.array(list(truth.values())), [0, 0, 0])
    ids = np.array(list(truth))
    inside = (z[:, 0] <= 30000) & (z[:, 2] >= math.radians(10)) & (z[:, 2] <= math.radians(30))
    assert set(cone.origin.tolist()) == set(ids[inside].tolist())
    assert 0 < inside.sum() < len(ids)


def test_group_boxes_and_explicit_states_in_3d():
    d = doc3(targets=[{"state": [1, 2, 3, 4, 5, 6]}] + static_3d(5))
    s = load(d)
    (f, *_) = simulate(s)
    assert f.truth_states.shape == (6, 6)
    assert np.array_equal(f.truth_states[0], [1, 2, 3, 4, 5, 6])
    assert np.all((f.truth_states[1:, 2] >= 2000) & (f.truth_states[1:, 2] <= 10000))


# -- validation ------------------------------------------------------------------------------


def error_of(d):
    with pytest.raises(ScenarioError) as e:
        load(d)
    return str(e.value)


def test_a_mixed_2d_3d_target_list_errors_with_file_and_line():
    d = doc3(targets=[{"state": [0, 0, 0, 1, 1, 0]}, {"state": [0, 0, 1, 1]}])
    msg = error_of(d)
    assert msg.startswith("t.yaml:") and "targets[1].state" in msg
    assert "all 2-D or all 3-D" in msg and "targets[0].state has 6 entries (3-D)" in msg
    box2 = {"x": [0, 1], "y": [0, 1], "vx": [0, 1], "vy": [0, 1]}
    msg = error_of(
        doc3(targets=[{"state": [0, 0, 0, 1, 1, 0]}, {"group": {"count": 1, "box": box2}}])
    )
    assert "targets[1].group.box" in msg and "2-D" in msg


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        (lambda d: d["region"].pop("z"), "region: a 3-D scenario"),
        (lambda d: d["sensors"][0].update(model="H11", noise={"R": [1]}), None),
        (
            lambda d: d["targets"][0].update(motion={"model": "ct"}),
            "targets[0].motion.model: unknown value 'ct'",
        ),
        (
            lambda d: d["targets"][0].update(motion={"segments": [{"turn": {"rate": 1}}]}),
            "targets[0].motion.segments[0]: missing required key 'duration'",
        ),
        (
            lambda d: d["targets"][0].update(
                motion={"segments": [{"duration": 1, "turn": {"g": 2, "rate": 1}}]}
            ),
            "segments[0].turn: give exactly one of 'rate'",
        ),
        (
            lambda d: d["targets"][0].update(motion={"segments": [{"duration": -1}]}),
            "segments[0].duration: must be > 0",
        ),
        (
            lambda d: d["targets"][0].update(motion={"segments": [{"straight": 1, "turn": {}}]}),
            "segments[0].turn: 'straight: T' is a whole segment",
        ),
        (
            lambda d: d["targets"][0].update(motion={"segments": [{"duraton": 1}]}),
            "did you mean 'duration'?",
        ),
        (
            lambda d: d["targets"][0].update(motion={"V": {"random": {"variances": [1, 2]}}}),
            "targets[0].motion.V: a random V is available in 2-D scenarios only",
        ),
        (
            lambda d: d["sensors"][0].update(fov={"max_range": 10}),
            "sensors[0].fov: a range field of view needs",
        ),
        (
            lambda d: d["sensors"][0].update(
                model={"range_azimuth_elevation": {"position": [0, 0, 0]}},
                fov={"max_range": 10, "elevation_deg": [-100, 10]},
                noise={"R": [1, 1, 1]},
            ),
            "sensors[0].fov.elevation_deg: the elevation interval must be within",
        ),
        (
            lambda d: d["sensors"][0].update(
                model={"range_azimuth_elevation": {"position": [0, 0, 0]}},
                fov={"max_range": 10, "bearing": [0, 1]},
                noise={"R": [1, 1, 1]},
            ),
            "sensors[0].fov.bearing: unknown key 'bearing'",
        ),
        (
            lambda d: d["sensors"][0].update(noise={"R": [1, 1]}),
            "sensors[0].noise.R: expected a numeric array of shape (3)",
        ),
        (
            lambda d: d["tracker"].update(motion={"model": "cvv", "q": 1}),
            "tracker.motion.model: unknown value 'cvv'; did you mean 'cv'?",
        ),
        (
            lambda d: d["tracker"].update(motion={"model": "ct", "q": 1, "q_omgea": 1}),
            "tracker.motion.q_omgea: unknown key 'q_omgea'; did you mean 'q_omega'?",
        ),
        (lambda d: d["tracker"].update(filter="ufk"), "tracker.filter: unknown value 'ufk'"),
        (
            lambda d: d["tracker"].update(motion={"model": "cv", "q": 1, "axes": "xy"}),
            "tracker.motion: sensor 's': measurement model 'xyz' does not fit",
        ),
    ],
)
def test_3d_validation(change, expected):
    d = doc3(targets=[{"state": [0, 0, 1000, 1, 1, 0]}], tracker={})
    change(d)
    if expected is None:
        load(d)  # a 2-D model on a 3-D scenario is fine
        return
    msg = error_of(d)
    assert msg.startswith("t.yaml:"), msg
    assert expected in msg, msg


def test_2d_scenarios_refuse_3d_keys():
    assert "sensors[0].model: model 'xyz' measures a 3-D position" in error_of(
        doc2(sensors=[{"name": "s", "model": "xyz", "noise": {"R": [1, 1, 1]}}])
    )
    assert "region.z: a 2-D scenario's region has only x and y" in error_of(
        doc2(region={"x": [0, 1], "y": [0, 1], "z": [0, 1]}, targets=[{"state": [0, 0, 0, 0]}])
    )
    seg = {"climb": {"rate": 1}, "duration": 1}
    assert "segments[0].climb: 'climb' needs a 3-D scenario" in error_of(
        doc2(targets=[{"state": [0, 0, 0, 0], "motion": {"segments": [seg]}}])
    )


# -- the tracker's motion model --------------------------------------------------------------


def tracker_motion(motion, three_d, **tracker):
    d = doc3() if three_d else doc2()
    d["tracker"] = {"motion": motion, **tracker}
    return load(d).tracker


def test_cv_follows_the_scenario_dimension():
    from tracker.filters.motion import ConstantVelocity

    assert tracker_motion({"q": 2}, False).motion == ConstantVelocity(q=2.0)
    m3 = tracker_motion({"model": "cv", "q": 2}, True).motion
    assert m3.state.names == ("x", "y", "z", "vx", "vy", "vz")
    V = tracker_motion({"V": [1, 2, 3]}, True).motion.V
    assert np.array_equal(V, np.diag([1.0, 2, 3]))
    spec = tracker_motion({"q": 1}, False)
    assert spec.filter == "ekf"
    assert tracker_motion({"q": 1}, False, filter="ukf").filter == "ukf"


def test_ca_and_singer():
    ca = tracker_motion({"model": "ca", "q": 0.1}, False).motion
    assert ca.state.names == ("x", "y", "vx", "vy", "ax", "ay")
    si = tracker_motion({"model": "singer", "tau": 20, "sigma": 3}, True).motion
    assert si.alpha == pytest.approx(1 / 20) and si.q == pytest.approx(2 / 20 * 9)
    assert len(si.state.names) == 9


def test_turn_models_and_their_vertical_block_in_3d():
    turn = tracker_motion({"model": "turn", "omega": 0.05, "q": 1}, False).motion
    assert turn.state.names == ("x", "y", "vx", "vy") and turn.omega == 0.05
    ct = tracker_motion({"model": "ct", "q": 1, "q_omega": 1e-4}, False).motion
    assert ct.state.names == ("x", "y", "vx", "vy", "omega")
    ct3 = tracker_motion({"model": "ct", "q": 1, "q_omega": 1e-4, "q_z": 0.1}, True).motion
    assert ct3.state.names == ("x", "y", "vx", "vy", "omega", "z", "vz")
    assert ct3.blocks[1].q == 0.1
    blocks = [{"model": "ct", "q": 1, "q_omega": 1e-4}, {"model": "cv", "q": 0.5, "axes": "z"}]
    comb = tracker_motion({"model": "combined", "blocks": blocks}, True).motion
    assert comb.state == ct3.state


# -- the 2-D simulation against formulas ------------------------------------------------------


def test_2d_draws_follow_the_documented_streams():
    """Truth, detection draws, noise, clutter and the detection order of a 2-D scenario
    re-derived from the stream keys and the documented draw order."""
    R = np.array([[25.0, 3.0], [3.0, 16.0]])
    states = np.array([[0, 0, 1, 2], [100, -50, -3, 0.5], [-20, 300, 0, -4]], float)
    d = doc2(
        seed=5,
        timing={"frames": 6, "dt": 0.5},
        targets=[{"state": s.tolist()} for s in states],
        sensors=[{"name": "s", "p_d": 0.8, "clutter": {"rate": 3}, "noise": {"R": R.tolist()}}],
    )
    frames = simulate(load(d))
    rng = np.random.default_rng(np.random.SeedSequence(5, spawn_key=(1,)))
    L = np.linalg.cholesky(R)
    for k, f in enumerate(frames):
        x = states.copy()
        x[:, :2] += 0.5 * k * states[:, 2:]
        assert np.allclose(f.truth_states, x, rtol=0, atol=1e-12)
        det = rng.random(3) < 0.8
        z_t = f.truth_states[det][:, :2] + rng.standard_normal((det.sum(), 2)) @ L.T
        n_c = rng.poisson(3.0)
        lo, hi = np.array([-1000.0, -500.0]), np.array([1000.0, 500.0])
        z_c = lo + (hi - lo) * rng.random((n_c, 2))
        order = rng.permutation(det.sum() + n_c)
        z = np.concatenate([z_t, z_c])[order]
        origin = np.concatenate([np.flatnonzero(det), np.full(n_c, -1)])[order]
        (sc,) = f.scans
        assert np.array_equal(sc.z, z) and np.array_equal(sc.origin, origin)
        assert np.array_equal(sc.R, np.broadcast_to(R, (len(z), 2, 2)))
        assert f.truth_state.names == ("x", "y", "vx", "vy")
