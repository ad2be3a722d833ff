"""Measurement models on 2-D and 3-D states: binding by entry name, the 3-D models (``xyz``,
range-azimuth-elevation), and scans of them. The expected numbers are hand-worked geometry,
central finite differences or numpy formulas written here, not the models' own code."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tracker.association.pairs import scan_pairs
from tracker.errors import DetectionError, InputError
from tracker.filters import filterpy_backend, kalman
from tracker.filters.measurement import (
    CV_3D,
    H1,
    H2,
    H11,
    NAMED_MODELS,
    XYZ,
    LinearMeasurement,
    RangeAzimuthElevation,
    RangeBearing,
    measurement_model,
)
from tracker.filters.state import CV_2D, StateLayout
from tracker.scan import make_scan
from tracker.types import Detection

STATE_3D = StateLayout(("x", "y", "z", "vx", "vy", "vz"))
PER_AXIS = StateLayout(("x", "vx", "y", "vy"))
PER_AXIS_3D = StateLayout(("x", "vx", "y", "vy", "z", "vz"))
X_ONLY = StateLayout(("x", "vx"))


def central_differences(f, x: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    """df/dx (n, d) at x (d,) by central differences."""
    cols = [(f(x + eps * e) - f(x - eps * e)) / (2 * eps) for e in np.eye(x.shape[0])]
    return np.stack(cols, axis=-1)


def spd(rng, n: int) -> np.ndarray:
    a = rng.normal(size=(n, n))
    return a @ a.T + n * np.eye(n)


# -- linear models bound to other states --------------------------------------------------------
@pytest.mark.parametrize(
    ("model", "expected"),
    [
        (H1, [[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0]]),
        (H2, [[1, -1, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0]]),
        (H11, [[1, 0, 0, 0, 0, 0]]),
    ],
)
def test_paper_models_on_a_3d_state(model, expected):
    bound = model.for_state(STATE_3D)
    assert bound.H.shape == (model.dim, 6)
    np.testing.assert_array_equal(bound.H, np.array(expected, dtype=float))
    assert bound.state == STATE_3D
    assert bound.name == model.name


@pytest.mark.parametrize(
    ("model", "expected"),
    [
        (H1, [[1, 0, 0, 0], [0, 0, 1, 0]]),
        (H2, [[1, 0, -1, 0], [0, 0, 1, 0]]),
        (H11, [[1, 0, 0, 0]]),
    ],
)
def test_paper_models_on_a_per_axis_state(model, expected):
    bound = model.for_state(PER_AXIS)
    np.testing.assert_array_equal(bound.H, np.array(expected, dtype=float))


def test_bound_h1_measures_x_and_y_and_guesses_z_zero():
    bound = H1.for_state(STATE_3D)
    x = np.array([[3.0, -4.0, 7.0, 1.0, 2.0, 3.0], [0.5, 0.25, -1.0, 0.0, 0.0, 0.0]])
    np.testing.assert_array_equal(bound.h(x), x[:, :2])
    assert bound.jacobian(x).shape == (2, 2, 6)
    np.testing.assert_allclose(bound.position_guess(np.array([3.0, -4.0])), [3.0, -4.0, 0.0])
    per_axis = H1.for_state(PER_AXIS)
    np.testing.assert_array_equal(per_axis.h(np.array([3.0, 1.0, -4.0, 2.0])), [3.0, -4.0])


def test_binding_to_the_papers_state_returns_the_model_itself():
    for model in (H1, H2, H11):
        assert model.for_state(CV_2D) is model
        assert model.for_state(StateLayout(("x", "y", "vx", "vy"))) is model
    rb = RangeBearing((1.0, 2.0))
    assert rb.for_state(CV_2D) is rb
    rae = RangeAzimuthElevation((1.0, 2.0, 3.0))
    assert rae.for_state(CV_3D) is rae
    assert XYZ.for_state(STATE_3D) is XYZ


def test_paper_models_on_the_papers_state_are_unchanged():
    np.testing.assert_array_equal(H1.H, [[1.0, 0, 0, 0], [0, 1.0, 0, 0]])
    np.testing.assert_array_equal(H2.H, [[1.0, -1.0, 0, 0], [0, 1.0, 0, 0]])
    np.testing.assert_array_equal(H11.H, [[1.0, 0, 0, 0]])
    assert H1.state == H2.state == H11.state == CV_2D
    x = np.random.default_rng(3).normal(size=(5, 4))
    np.testing.assert_array_equal(H1.h(x), x[:, :2])
    np.testing.assert_array_equal(H2.h(x), np.stack([x[:, 0] - x[:, 1], x[:, 1]], axis=-1))
    np.testing.assert_array_equal(H11.h(x), x[:, :1])


def test_binding_caches():
    a = H1.for_state(STATE_3D)
    assert H1.for_state(STATE_3D) is a
    assert H1.for_state(StateLayout(("x", "y", "z", "vx", "vy", "vz"))) is a  # an equal layout
    rb = RangeBearing((1.0, 2.0))
    assert rb.for_state(STATE_3D) is rb.for_state(StateLayout(STATE_3D.names))
    rae = RangeAzimuthElevation()
    assert rae.for_state(PER_AXIS_3D) is rae.for_state(PER_AXIS_3D)


def test_bound_models_are_values():
    """A bound model equals another binding of the same model to the same state, and differs
    from the model on another state (detections group by model)."""
    a = H1.for_state(STATE_3D)
    b = LinearMeasurement(H1.H, "H1", state=CV_2D).for_state(STATE_3D)
    assert a == b and hash(a) == hash(b)
    assert a != H1
    assert RangeBearing((1.0, 2.0)).for_state(STATE_3D) == RangeBearing((1.0, 2.0), state=STATE_3D)


def test_a_model_measuring_y_does_not_fit_a_1d_state():
    with pytest.raises(InputError) as err:
        H1.for_state(X_ONLY)
    msg = str(err.value)
    assert "'H1'" in msg and "[x, vx]" in msg and "'y'" in msg
    assert msg == (
        "model: measurement model 'H1' does not fit the motion model's state [x, vx]: "
        "it measures 'y', which the state lacks"
    )
    with pytest.raises(InputError, match=r"'H2' .*\[x, vx\].*'y'"):
        H2.for_state(X_ONLY)
    # H11 reads x alone: it fits
    np.testing.assert_array_equal(H11.for_state(X_ONLY).H, [[1.0, 0.0]])


def test_xyz_on_a_2d_state_names_the_missing_entry():
    with pytest.raises(InputError) as err:
        XYZ.for_state(CV_2D)
    msg = str(err.value)
    assert "'xyz'" in msg and "[x, y, vx, vy]" in msg and "'z'" in msg
    with pytest.raises(InputError, match=r"'xyz'.*\[x, vx\].*it measures 'y' and 'z'"):
        XYZ.for_state(X_ONLY)


def test_linear_model_h_must_have_a_column_per_state_entry():
    with pytest.raises(InputError, match=r"H must have shape \(n, 6\).*\[x, y, z, vx, vy, vz\]"):
        LinearMeasurement(np.eye(3, 4), name="bad", state=STATE_3D)
    with pytest.raises(InputError, match=r"H must have shape \(n, 4\).*'bad'"):
        LinearMeasurement(np.eye(2, 6), name="bad")
    free = LinearMeasurement(np.eye(2, 6), name="free", state=None)
    assert free.for_state(STATE_3D).H.shape == (2, 6)
    with pytest.raises(InputError, match=r"'free' .*\[x, y, vx, vy\].*6 columns.*4 entries"):
        free.for_state(CV_2D)


# -- the 3-D position model -------------------------------------------------------------------
def test_xyz_by_name():
    assert measurement_model("xyz") is XYZ
    assert NAMED_MODELS["xyz"] is XYZ
    assert XYZ.name == "xyz" and XYZ.dim == 3 and XYZ.linear
    assert XYZ.state == StateLayout(("x", "y", "z", "vx", "vy", "vz"))
    np.testing.assert_array_equal(XYZ.H, np.hstack([np.eye(3), np.zeros((3, 3))]))
    x = np.array([1.0, -2.0, 3.5, 4.0, 5.0, 6.0])
    np.testing.assert_array_equal(XYZ.h(x), [1.0, -2.0, 3.5])
    np.testing.assert_allclose(XYZ.position_guess(np.array([1.0, -2.0, 3.5])), [1.0, -2.0, 3.5])
    assert Detection.make([1.0, 2.0, 3.0], np.eye(3), "xyz").model is XYZ
    with pytest.raises(InputError, match="did you mean 'xyz'"):
        measurement_model("xzy")


def test_xyz_on_a_per_axis_state():
    bound = XYZ.for_state(PER_AXIS_3D)
    expected = np.zeros((3, 6))
    expected[0, 0] = expected[1, 2] = expected[2, 4] = 1.0
    np.testing.assert_array_equal(bound.H, expected)
    x = np.array([1.0, 10.0, 2.0, 20.0, 3.0, 30.0])
    np.testing.assert_array_equal(bound.h(x), [1.0, 2.0, 3.0])


# -- range-bearing on other states ------------------------------------------------------------
@pytest.mark.parametrize(
    ("state", "ix", "iy"), [(STATE_3D, 0, 1), (PER_AXIS, 0, 2), (PER_AXIS_3D, 0, 2)]
)
def test_range_bearing_on_other_states(state, ix, iy):
    s = (3.0, -4.0)
    model = RangeBearing(s).for_state(state)
    rng = np.random.default_rng(11)
    for _ in range(5):
        x = rng.normal(size=state.dim) * 20
        dx, dy = x[ix] - s[0], x[iy] - s[1]
        np.testing.assert_allclose(model.h(x), [math.hypot(dx, dy), math.atan2(dy, dx)])
        J = model.jacobian(x)
        assert J.shape == (2, state.dim)
        np.testing.assert_allclose(J, central_differences(model.h, x), atol=1e-8)
    # position_guess: sensor + r (cos b, sin b), z = 0 on a 3-D state
    guess = model.position_guess(np.array([5.0, math.pi / 2]))
    want = [3.0, 1.0, 0.0] if state.has("z") else [3.0, 1.0]
    np.testing.assert_allclose(guess, want, atol=1e-12)


def test_range_bearing_does_not_fit_a_1d_state():
    with pytest.raises(InputError) as err:
        RangeBearing((0.0, 0.0)).for_state(X_ONLY)
    msg = str(err.value)
    assert "'range-bearing'" in msg and "[x, vx]" in msg and "lacks 'y'" in msg


@pytest.mark.parametrize(
    ("make", "n"),
    [
        (lambda p: RangeBearing(p), 2),
        (lambda p: RangeAzimuthElevation(p), 3),
    ],
)
def test_sensor_position_needs_one_finite_number_an_axis(make, n):
    """A sensor's position has as many finite numbers as the entries it measures: 2 for
    range-bearing, 3 for range-azimuth-elevation (a list is stored as a tuple of floats)."""
    assert make([1, 2, 3][:n]).position == (1.0, 2.0, 3.0)[:n]
    for bad in ([0.0] * (n - 1), [0.0] * (n + 1), [0.0] * (n - 1) + [math.inf]):
        with pytest.raises(InputError, match=f"sensor position must be {n} finite numbers"):
            make(bad)


def test_range_bearing_residual_wraps_the_bearing_only():
    """z - z_pred with the bearing difference taken the short way round: from -pi + 0.1 to
    pi - 0.1 is -0.2 rad, not 2 pi - 0.2; the range difference is kept as it is."""
    d = RangeBearing().residual(
        np.array([[10.0, math.pi - 0.1]]), np.array([[4.0, -math.pi + 0.1]])
    )
    np.testing.assert_allclose(d, [[6.0, -0.2]], rtol=0, atol=1e-12)


# -- range-azimuth-elevation ------------------------------------------------------------------
@pytest.mark.parametrize(
    ("sensor", "target", "expected"),
    [
        ((0, 0, 0), (1, 1, math.sqrt(2)), (2.0, math.pi / 4, math.pi / 4)),
        ((0, 0, 0), (0, -2, 0), (2.0, -math.pi / 2, 0.0)),
        ((0, 0, 0), (-3, 0, -4), (5.0, math.pi, -math.asin(0.8))),
        ((1, 2, 3), (4, 6, 3), (5.0, math.atan2(4, 3), 0.0)),
        ((1, 2, 3), (1, 2, 8), (5.0, 0.0, math.pi / 2)),  # straight above
        (
            (10, -5, 2),
            (10 - math.sqrt(3), -4, 2 - 2 * math.sqrt(3)),
            (4.0, 5 * math.pi / 6, -math.pi / 3),
        ),
    ],
)
def test_range_azimuth_elevation_hand_worked(sensor, target, expected):
    model = RangeAzimuthElevation(sensor)
    x = np.array([*target, 1.0, 2.0, 3.0], dtype=float)
    np.testing.assert_allclose(model.h(x), expected, atol=1e-12)


def test_range_azimuth_elevation_numpy_formulas_batched():
    rng = np.random.default_rng(5)
    s = np.array([10.0, -20.0, 5.0])
    model = RangeAzimuthElevation(tuple(s))
    x = rng.normal(size=(4, 3, 6)) * 50
    d = x[..., :3] - s
    want = np.stack(
        [
            np.sqrt((d**2).sum(-1)),
            np.arctan2(d[..., 1], d[..., 0]),
            np.arcsin(d[..., 2] / np.sqrt((d**2).sum(-1))),
        ],
        axis=-1,
    )
    np.testing.assert_allclose(model.h(x), want, rtol=1e-12, atol=1e-12)
    assert model.jacobian(x).shape == (4, 3, 3, 6)


@pytest.mark.parametrize("state", [CV_3D, PER_AXIS_3D, StateLayout(("vz", "z", "y", "omega", "x"))])
def test_range_azimuth_elevation_jacobian_matches_finite_differences(state):
    rng = np.random.default_rng(7)
    model = RangeAzimuthElevation((3.0, -1.0, 2.0)).for_state(state)
    for _ in range(10):
        x = rng.normal(size=state.dim) * 30
        J = model.jacobian(x)
        assert J.shape == (3, state.dim)
        np.testing.assert_allclose(J, central_differences(model.h, x), atol=1e-7)
        # the non-position columns are zero
        other = [i for i, n in enumerate(state.names) if n not in ("x", "y", "z")]
        assert not J[:, other].any()


def test_range_azimuth_elevation_jacobian_is_nan_where_azimuth_is_undefined():
    model = RangeAzimuthElevation((1.0, 2.0, 3.0))
    at_sensor = np.array([1.0, 2.0, 3.0, 5.0, 5.0, 5.0])
    above = np.array([1.0, 2.0, 10.0, 0.0, 0.0, 0.0])
    below = np.array([1.0, 2.0, -10.0, 0.0, 0.0, 0.0])
    J = model.jacobian(np.stack([at_sensor, above, below]))
    assert np.isnan(J[0, :, :2]).all() and np.isnan(J[0, 0, :3]).all()  # at the sensor
    for k in (1, 2):  # on the vertical: the azimuth and elevation rows
        assert np.isnan(J[k, 1:, :2]).all()
        np.testing.assert_array_equal(J[k, 0, :3], [0.0, 0.0, np.sign(J[k, 0, 2])])
    np.testing.assert_allclose(model.h(above)[[0, 2]], [7.0, math.pi / 2])
    np.testing.assert_allclose(model.h(below)[[0, 2]], [13.0, -math.pi / 2])
    # just off the vertical the Jacobian is finite
    assert np.isfinite(model.jacobian(above + [1e-3, 0, 0, 0, 0, 0])).all()


def test_a_track_on_the_vertical_through_the_sensor_forms_no_pair():
    model = RangeAzimuthElevation((0.0, 0.0, 0.0))
    x = np.array([[0.0, 0.0, 100.0, 0.0, 0.0, 0.0], [1.0, 0.0, 100.0, 0.0, 0.0, 0.0]])
    P = np.broadcast_to(np.diag([25.0, 25.0, 25.0, 1.0, 1.0, 1.0]), (2, 6, 6)).copy()
    z = np.array([100.0, 0.0, math.pi / 2 - 0.005])
    det = Detection.make(z, np.diag([4.0, 1e-2, 1e-2]), model)
    scan = make_scan(0.0, [det], CV_3D)
    pairs = scan_pairs(x, P, scan, 0.99)
    assert pairs.track.tolist() == [1]


def test_range_azimuth_elevation_residual_wraps_azimuth_only():
    model = RangeAzimuthElevation()
    d = model.residual(
        np.array([10.0, math.pi - 0.01, 1.5]), np.array([9.0, -math.pi + 0.01, -1.5])
    )
    np.testing.assert_allclose(d, [1.0, -0.02, 3.0], atol=1e-12)
    d = model.residual(np.array([[1.0, -3.0, 0.1]]), np.array([[1.0, 3.0, 0.2]]))
    np.testing.assert_allclose(d, [[0.0, 2 * math.pi - 6.0, -0.1]], atol=1e-12)


def test_range_azimuth_elevation_position_guess_inverts_h():
    rng = np.random.default_rng(9)
    s = (5.0, -7.0, 1.5)
    model = RangeAzimuthElevation(s)
    x = rng.normal(size=(20, 6)) * 40
    np.testing.assert_allclose(model.position_guess(model.h(x)), x[:, :3], atol=1e-9)
    # hand-worked: range 2 at azimuth pi/2, elevation pi/6 from s
    np.testing.assert_allclose(
        model.position_guess(np.array([2.0, math.pi / 2, math.pi / 6])),
        [5.0, -7.0 + math.sqrt(3), 2.5],
        atol=1e-12,
    )
    np.testing.assert_allclose(model.position_guess(np.array([0.0, 1.0, 0.3])), s)
    # along the axes of a per-axis state (x, y, z whatever the order of the entries)
    bound = model.for_state(PER_AXIS_3D)
    np.testing.assert_allclose(bound.position_guess(model.h(x)), x[:, :3], atol=1e-9)


def test_range_azimuth_elevation_z_problem():
    model = RangeAzimuthElevation()
    z = np.array(
        [
            [1.0, 0.0, 0.0],
            [0.0, 3.0, math.pi / 2],
            [1.0, -3.0, -math.pi / 2],
            [-1.0, 0.0, 0.0],
            [1.0, 0.0, 1.6],
            [1.0, 0.0, -1.6],
        ]
    )
    bad, reason = model.z_problem(z)
    assert bad.tolist() == [False, False, False, True, True, True]
    assert reason == "range must be >= 0"
    bad, reason = model.z_problem(z[[0, 4, 3]])
    assert bad.tolist() == [False, True, True] and "elevation" in reason
    bad, reason = model.z_problem(np.array([1.0, 0.0, 2.0]))  # one z
    assert bool(bad) and "elevation" in reason
    assert not model.z_problem(z[:3])[0].any()


def test_range_azimuth_elevation_needs_x_y_and_z():
    with pytest.raises(InputError) as err:
        RangeAzimuthElevation().for_state(CV_2D)
    msg = str(err.value)
    assert "'range-azimuth-elevation'" in msg and "[x, y, vx, vy]" in msg and "lacks 'z'" in msg
    with pytest.raises(InputError, match="lacks 'y' and 'z'"):
        RangeAzimuthElevation(state=X_ONLY)
    with pytest.raises(InputError, match="3 finite numbers"):
        RangeAzimuthElevation((1.0, 2.0))
    with pytest.raises(InputError, match="3 finite numbers"):
        RangeAzimuthElevation((1.0, 2.0, float("nan")))


def test_range_azimuth_elevation_is_a_frozen_value():
    a = RangeAzimuthElevation((1, 2, 3))
    b = RangeAzimuthElevation(np.array([1.0, 2.0, 3.0]))
    assert a == b and hash(a) == hash(b) and {a: 1}[b] == 1
    assert a.position == (1.0, 2.0, 3.0)
    assert a != RangeAzimuthElevation((1, 2, 4))
    assert a != RangeAzimuthElevation((1, 2, 3), name="other")
    assert a != a.for_state(PER_AXIS_3D)
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.position = (0.0, 0.0, 0.0)  # type: ignore[misc]
    assert a.dim == 3 and not a.linear and a.name == "range-azimuth-elevation"


def test_range_azimuth_elevation_ekf_update_matches_filterpy():
    rng = np.random.default_rng(13)
    model = RangeAzimuthElevation((50.0, -20.0, 10.0))
    n = 4
    x = rng.normal(size=(n, 6)) * 100
    P = np.stack([spd(rng, 6) for _ in range(n)])
    z = model.h(x) + rng.normal(size=(n, 3)) * [1.0, 0.01, 0.01]
    R = np.broadcast_to(np.diag([1.0, 1e-4, 1e-4]), (n, 3, 3))
    xu, Pu = kalman.update(x, P, model.residual(z, model.h(x)), model.jacobian(x), R)
    for i in range(n):
        xr, Pr = filterpy_backend.update_one(x[i], P[i], z[i], R[i], model)
        np.testing.assert_allclose(xu[i], xr, atol=1e-8)
        np.testing.assert_allclose(Pu[i], Pr, atol=1e-8)


# -- scans on a 3-D state ---------------------------------------------------------------------
def test_make_scan_binds_h1_and_xyz_to_a_3d_state():
    dets = [
        Detection.make([1.0, 2.0], np.eye(2), H1),
        Detection.make([1.0, 2.0, 3.0], np.eye(3), XYZ),
        Detection.make([4.0, 5.0], np.eye(2), H1),
        Detection.make([4.0, 5.0, 6.0], np.eye(3), "xyz"),
    ]
    scan = make_scan(1.0, dets, STATE_3D)
    assert scan.state == STATE_3D and scan.size == 4
    by_name = {g.model.name: g for g in scan.groups}
    assert set(by_name) == {"H1", "xyz"}
    for g in scan.groups:
        assert g.model.H.shape == (g.model.dim, 6)
        assert g.model.state == STATE_3D
    assert by_name["H1"].index.tolist() == [0, 2]
    assert by_name["xyz"].index.tolist() == [1, 3]
    np.testing.assert_array_equal(by_name["H1"].model.H, np.eye(2, 6))
    np.testing.assert_array_equal(by_name["xyz"].model.H, np.eye(3, 6))
    np.testing.assert_array_equal(scan.dims, [2, 3, 2, 3])


def test_make_scan_names_the_detection_whose_model_does_not_fit():
    dets = [
        Detection.make([1.0, 2.0], np.eye(2), H1),
        Detection.make([1.0, 2.0], np.eye(2), H1),
        Detection.make([1.0, 2.0, 3.0], np.eye(3), XYZ),
    ]
    with pytest.raises(DetectionError) as err:
        make_scan(0.0, dets, CV_2D)
    msg = str(err.value)
    assert msg.startswith("detection 2: ")
    assert "'xyz'" in msg and "[x, y, vx, vy]" in msg and "'z'" in msg
    with pytest.raises(DetectionError, match=r"^detection 0: .*'H1'.*\[x, vx\]"):
        make_scan(0.0, dets[:2], X_ONLY)
    rae = Detection.make([1.0, 0.0, 0.0], np.eye(3), RangeAzimuthElevation())
    with pytest.raises(DetectionError, match=r"^detection 1: .*'range-azimuth-elevation'"):
        make_scan(0.0, [dets[0], rae], CV_2D)


def test_make_scan_rejects_range_azimuth_elevation_outside_its_domain():
    model = RangeAzimuthElevation((0.0, 0.0, 0.0))
    good = Detection.make([10.0, 0.5, 0.2], np.eye(3), model)
    negative = Detection.make([-1.0, 0.5, 0.2], np.eye(3), model)
    steep = Detection.make([10.0, 0.5, 2.0], np.eye(3), model)
    scan = make_scan(0.0, [good, good], CV_3D)
    assert scan.groups[0].model is model
    with pytest.raises(DetectionError, match=r"^detection 1: range must be >= 0"):
        make_scan(0.0, [good, negative, steep], CV_3D)
    with pytest.raises(DetectionError, match=r"^detection 2: elevation must be within"):
        make_scan(0.0, [good, good, steep, negative], CV_3D)
