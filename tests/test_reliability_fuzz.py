"""Reliability, fuzzing (docs/reliability.md): random scans through every strategy, random line
corruptions of a recording, random distances at extreme magnitudes, scenario covariances at
extreme scales. Only the project's documented errors may escape, and every assignment is a
valid one (each detection used at most once, each track at most once)."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tracker.association.distances import asso_ll_sq, mahalanobis_sq
from tracker.association.strategy import AssociationParams
from tracker.core import Tracker
from tracker.errors import DetectionError, InputError, ScenarioError
from tracker.filters.measurement import H1, H11, RangeBearing
from tracker.linalg import is_positive_definite
from tracker.simulation.recorded import read_recording, write_recording
from tracker.simulation.scenario import scenario_from_text
from tracker.simulation.simulate import simulate
from tracker.types import Detection

FUZZ = settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)
STRATEGIES = ["gnn-maha", "gnn-assoll", "mht", "jpda"]
RB = RangeBearing((50.0, -20.0))
MODELS = [H1, H11, RB]


def scan_strategy():
    """One random scan: detections of mixed models, z near a few centres (so that gates are
    sometimes shared), variances from 1e-6 to 1e6, some detections duplicated."""

    @st.composite
    def scan(draw, seed):
        rng = np.random.default_rng(seed)
        m = draw(st.integers(0, 6))
        dets = []
        for _ in range(m):
            model = MODELS[draw(st.integers(0, 2))]
            scale = 10.0 ** draw(st.integers(-6, 6))
            A = rng.normal(size=(model.dim, model.dim))
            R = (A @ A.T + 0.1 * np.eye(model.dim)) * scale
            centre = rng.choice([0.0, 30.0, 500.0])
            p = centre + rng.normal(size=2) * 5
            if model is RB:
                z = RB.h(np.array([p[0], p[1], 0.0, 0.0]))
            else:
                z = p[: model.dim]
            dets.append(Detection(np.asarray(z, float), R, model))
            if draw(st.booleans()) and draw(st.booleans()):
                dets.append(dets[-1])  # a duplicate
        return dets

    return scan


@st.composite
def run_case(draw):
    seed = draw(st.integers(0, 2**32 - 1))
    p_d = draw(st.sampled_from([0.3, 0.9, 0.999, 1.0]))
    beta_fd = draw(st.sampled_from([0.0, 1e-9, 1e-5, 1e-2]))
    beta_nt = draw(st.sampled_from([0.0, 1e-9, 1e-5, 1e-2]))
    n = draw(st.integers(1, 5))
    scans = [draw(scan_strategy()(seed + k)) for k in range(n)]
    dts = draw(st.lists(st.sampled_from([0.0, 0.5, 1.0, 7.0]), min_size=n, max_size=n))
    return p_d, beta_fd, beta_nt, scans, np.cumsum(dts)


def valid_assignment(t: Tracker, n_dets: int) -> None:
    tracks = t.tracks
    det = np.array([tr.detection for tr in tracks], dtype=int)
    hit = det[det >= 0]
    assert len(hit) == len(set(hit.tolist())), "a detection updates two tracks"
    assert (hit < n_dets).all()
    assert len({tr.id for tr in tracks}) == len(tracks), "a track id twice"
    for tr in tracks:
        assert np.isfinite(tr.state).all() and np.isfinite(tr.covariance).all()
        assert np.array_equal(tr.covariance, tr.covariance.T)
        d = np.sqrt(np.diag(tr.covariance))
        assert np.linalg.eigvalsh(tr.covariance / np.outer(d, d))[0] > 0
    d = t.last_decision
    assert d is not None and d.det_track_id.shape == (n_dets,)
    used = d.det_track_id[d.det_track_id >= 0]
    assert len(used) == len(set(used.tolist())), "a track takes two detections"


@FUZZ
@pytest.mark.parametrize("strategy", STRATEGIES)
@given(case=run_case())
def test_random_scans_through_every_strategy(strategy, case):
    p_d, beta_fd, beta_nt, scans, times = case
    params = AssociationParams(p_d=p_d, beta_fd=beta_fd, beta_nt=beta_nt)
    t = Tracker(strategy=strategy, params=params)
    for time, dets in zip(times, scans, strict=True):
        try:
            t.step(float(time), dets)
        except InputError as exc:
            # the documented no-hypothesis cases only; the tracker is unchanged and usable
            assert exc.where in ("p_d", "beta_fd"), exc
            assert p_d == 1.0 or beta_fd == beta_nt == 0.0
            continue
        valid_assignment(t, len(dets))


# -- recorded detections: random line corruptions ------------------------------------------------
REC_SCENARIO = """
timing: {frames: 4, dt: 1.0}
region: {x: [-500, 500], y: [-500, 500]}
targets:
  - {id: 0, state: [0, 0, 5, 1]}
  - {id: 1, state: [100, -50, -3, 2]}
sensors:
  - {name: a, model: H1, noise: {R: [[4, 1], [1, 9]]}, clutter: {rate: 2}}
  - {name: b, model: {range_bearing: {position: [0, -400]}}, noise: {R: [25, 0.0001]}}
"""


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    scenario = scenario_from_text(REC_SCENARIO, "rec.yaml")
    out = tmp_path_factory.mktemp("rec")
    write_recording(simulate(scenario, 3), out)
    return scenario, (out / "detections.jsonl").read_text(), (out / "truth.jsonl").read_text()


CORRUPTIONS = [
    "truncate",
    "drop_char",
    "flip_char",
    "nan",
    "inf",
    "neg",
    "huge",
    "string",
    "null",
    "swap_lines",
    "duplicate_line",
    "blank",
    "bom",
    "singular_R",
    "neg_range",
]


@settings(max_examples=400, deadline=None, derandomize=True)
@given(data=st.data())
def test_corrupted_recordings_raise_located_detection_errors(recording, tmp_path_factory, data):
    scenario, det_text, truth_text = recording
    which = data.draw(st.sampled_from(["detections", "truth"]))
    lines = (det_text if which == "detections" else truth_text).splitlines(keepends=True)
    i = data.draw(st.integers(0, len(lines) - 1))
    how = data.draw(st.sampled_from(CORRUPTIONS))
    line = lines[i]
    numbers = list(re.finditer(r"-?\d+(\.\d+)?(e[-+]?\d+)?", line))
    num = data.draw(st.sampled_from(numbers)) if numbers else None
    if how == "truncate":
        line = line[: data.draw(st.integers(0, len(line) - 2))] + "\n"
    elif how == "drop_char":
        k = data.draw(st.integers(0, len(line) - 2))
        line = line[:k] + line[k + 1 :]
    elif how == "flip_char":
        k = data.draw(st.integers(0, len(line) - 2))
        line = line[:k] + data.draw(st.sampled_from(list('{}[],:"x0 -'))) + line[k + 1 :]
    elif how in ("nan", "inf", "neg", "huge", "string", "null") and num is not None:
        new = {
            "nan": "NaN",
            "inf": "Infinity",
            "neg": "-1",
            "huge": "1e400",
            "string": '"7"',
            "null": "null",
        }[how]
        line = line[: num.start()] + new + line[num.end() :]
    elif how == "swap_lines" and len(lines) > 1:
        j = (i + 1) % len(lines)
        lines[i], lines[j] = lines[j], lines[i]
        line = lines[i]
    elif how == "duplicate_line":
        lines.insert(i, line)
    elif how == "blank":
        line = "\n"
    elif how == "bom":
        line = "\ufeff" + line
    elif how == "singular_R" and which == "detections":
        rec = json.loads(line)
        if len(rec["R"]) == 2:
            rec["R"] = [[0.01, 0.03], [0.03, 0.09]]  # rank 1 (rounds to a positive pivot)
        line = json.dumps(rec) + "\n"
    elif how == "neg_range" and which == "detections":
        rec = json.loads(line)
        if rec["sensor"] == "b":
            rec["z"][0] = -rec["z"][0] - 1.0
        line = json.dumps(rec) + "\n"
    lines[i] = line
    d = tmp_path_factory.mktemp("bad")
    (d / "detections.jsonl").write_text(
        "".join(lines) if which == "detections" else det_text, encoding="utf-8"
    )
    (d / "truth.jsonl").write_text("".join(lines) if which == "truth" else truth_text)
    try:
        frames = read_recording(scenario, d / "detections.jsonl")
    except DetectionError as exc:
        assert re.match(rf"^{re.escape(str(d))}/(detections|truth)\.jsonl:\d+: ", str(exc)), exc
        return
    # accepted: it must still be a valid recording the tracker can take
    t = Tracker(params=scenario.association_params())
    for f in frames:
        for s in f.scans:
            t.step(s.time, s)


# -- distances at random shapes and magnitudes -------------------------------------------------
@settings(max_examples=200, deadline=None, derandomize=True)
@given(
    n=st.integers(1, 8),
    batch=st.lists(st.integers(1, 3), min_size=0, max_size=2),
    log_scale=st.floats(-250, 250),
    log_dz=st.floats(-150, 150),
    seed=st.integers(0, 2**32 - 1),
)
def test_distances_random_shapes_and_magnitudes(n, batch, log_scale, log_dz, seed):
    rng = np.random.default_rng(seed)
    shape = tuple(batch)
    A = rng.normal(size=shape + (n, n))
    S = (A @ np.swapaxes(A, -1, -2) + 0.5 * np.eye(n)) * 10.0**log_scale
    dz = rng.normal(size=shape + (n,)) * 10.0 ** (log_scale / 2 + log_dz / 10)
    d2 = mahalanobis_sq(dz, S)
    assert d2.shape == shape
    flatS, flatz = S.reshape(-1, n, n), dz.reshape(-1, n)
    ref = np.array([z @ np.linalg.solve(M, z) for M, z in zip(flatS, flatz, strict=True)])
    with np.errstate(over="ignore"):
        np.testing.assert_allclose(d2.reshape(-1), ref, rtol=1e-7)
    a = asso_ll_sq(dz, S, 0.5).reshape(-1)
    logdet = np.array([np.linalg.slogdet(M)[1] for M in flatS])
    expect = ref + logdet + n * math.log(2 * math.pi) - 2 * math.log(0.5)
    np.testing.assert_allclose(a, expect, rtol=1e-7, atol=1e-7 * np.abs(logdet).max())
    assert is_positive_definite(S).all()


# -- scenario covariances at extreme scales -----------------------------------------------------
SCALE_SCENARIO = """
timing: {{frames: 3, dt: 1.0}}
region: {{x: [-2e7, 2e7], y: [-2e7, 2e7]}}
targets: [{{id: 0, state: [1e7, -1e7, 1.0, 0.0]}}]
sensors:
  - name: s
    model: H1
    noise: {{R: [[{a}, {c}], [{c}, {b}]]}}
"""


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    la=st.floats(-12, 14), lb=st.floats(-12, 14), rho=st.sampled_from([0.0, 0.5, -0.99, 1.0, -1.0])
)
def test_scenario_covariance_at_extreme_scales(la, lb, rho):
    a, b = 10.0**la, 10.0**lb
    c = rho * math.sqrt(a * b)
    text = SCALE_SCENARIO.format(a=repr(a), b=repr(b), c=repr(c))
    if abs(rho) == 1.0:
        with pytest.raises(
            ScenarioError, match=r"^s.yaml:\d+: sensors\[0\].noise.R: matrix is not"
        ):
            scenario_from_text(text, "s.yaml")
        return
    s = scenario_from_text(text, "s.yaml")
    frames = simulate(s)
    t = Tracker(params=s.association_params())
    for f in frames:
        for scan in f.scans:
            t.step(scan.time, scan)
    for tr in t.tracks:
        assert np.isfinite(tr.state).all()
