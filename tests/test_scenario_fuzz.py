"""Property tests of the scenario loader: generated valid scenarios load (and simulate); their
corruptions raise ScenarioError with file:line in the message, never any other exception."""

from __future__ import annotations

import copy
import math
import re
from typing import Any

import numpy as np
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tracker.errors import ScenarioError
from tracker.simulation.scenario import scenario_from_text
from tracker.simulation.simulate import simulate

FILE = "fuzz.yaml"
LOCATED = re.compile(rf"^{re.escape(FILE)}:\d+: ")
SETTINGS = settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)

finite = st.floats(-1000, 1000, allow_nan=False, allow_infinity=False)
positive = st.floats(0.01, 100, allow_nan=False, allow_infinity=False)


@st.composite
def interval(draw, lo=-1000.0, hi=1000.0, width=1.0):
    a = draw(st.floats(lo, hi - width, allow_nan=False))
    b = draw(st.floats(a + width, hi, allow_nan=False))
    return [a, b]


@st.composite
def covariance(draw, n):
    kind = draw(st.sampled_from(["diag", "matrix", "random"] if n <= 2 else ["diag", "matrix"]))
    if kind == "diag":
        return draw(st.lists(positive, min_size=n, max_size=n))
    if kind == "matrix":
        d = draw(st.lists(positive, min_size=n, max_size=n))
        M = np.diag(d)
        if n == 2:
            rho = draw(st.floats(-0.9, 0.9))
            M[0, 1] = M[1, 0] = rho * math.sqrt(d[0] * d[1])
        return M.tolist()
    lo = draw(st.floats(0.01, 10))
    return {"random": {"variances": [lo, lo + draw(st.floats(0, 10))]}}


def motion():
    return st.one_of(
        st.builds(lambda q: {"q": q}, st.floats(0, 1)),
        covariance(2).map(lambda c: {"V": c}),
    )


@st.composite
def explicit_target(draw, frames, tid):
    birth = draw(st.integers(0, frames - 1))
    t: dict[str, Any] = {"id": tid, "state": draw(st.lists(finite, min_size=4, max_size=4))}
    t["birth_frame"] = birth
    if draw(st.booleans()):
        t["death_frame"] = draw(st.integers(birth + 1, birth + 10))
    t["motion"] = draw(motion())
    return t


@st.composite
def group(draw, frames):
    g: dict[str, Any] = {}
    if draw(st.booleans()):
        g["count"] = draw(st.integers(0, 5))
    else:
        g["birth_rate"] = draw(st.floats(0, 1))
    g["survival"] = draw(st.floats(0, 1))
    g["box"] = {k: draw(interval(-100, 100)) for k in ("x", "y", "vx", "vy")}
    g["motion"] = draw(motion())
    return {"group": g}


@st.composite
def sensor(draw, i):
    model = draw(st.sampled_from(["H1", "H2", "H11", "rb"]))
    s: dict[str, Any] = {"name": f"s{i}"}
    if model == "rb":
        s["model"] = {"range_bearing": {"position": draw(st.lists(finite, min_size=2, max_size=2))}}
        if draw(st.booleans()):
            s["fov"] = {"max_range": draw(st.floats(100, 5000)), "bearing": [-1.0, 1.0]}
        s["noise"] = {"R": draw(st.lists(positive, min_size=2, max_size=2))}
    else:
        s["model"] = model
        s["noise"] = {"R": draw(covariance(1 if model == "H11" else 2))}
    s["p_d"] = draw(st.floats(0.05, 1))
    s["clutter"] = {"rate": draw(st.floats(0, 5))}
    if draw(st.booleans()):
        s["scan"] = {"every": draw(st.integers(1, 3))}
    return s


@st.composite
def scenario_doc(draw):
    frames = draw(st.integers(1, 8))
    doc: dict[str, Any] = {"name": "fuzz", "description": "generated", "seed": draw(st.integers(0))}
    if draw(st.booleans()):
        doc["timing"] = {"frames": frames, "dt": draw(st.floats(0.1, 5))}
    else:
        steps = draw(st.lists(st.floats(0, 3), min_size=frames - 1, max_size=frames - 1))
        doc["timing"] = {"times": np.concatenate([[0.0], np.cumsum(steps)]).tolist()}
    doc["region"] = {"x": draw(interval()), "y": draw(interval())}
    n_t = draw(st.integers(0, 3))
    targets = [draw(explicit_target(frames, i)) for i in range(n_t)]
    targets += [draw(group(frames)) for _ in range(draw(st.integers(0, 2)))]
    doc["targets"] = targets
    doc["sensors"] = [draw(sensor(i)) for i in range(draw(st.integers(1, 3)))]
    doc["tracker"] = {
        "strategy": "gnn-maha",
        "gate": draw(st.floats(0.5, 0.9999)),
        "motion": {"q": draw(st.floats(0, 2))},
        "lifecycle": {"confirm": [2, 3], "delete_misses": draw(st.integers(1, 6))},
    }
    doc["metrics"] = {"gospa": {"c": draw(st.floats(1, 50)), "p": draw(st.floats(1, 3))}}
    return doc


def dump(doc: Any) -> str:
    return yaml.safe_dump(doc, sort_keys=False, default_flow_style=False)


def assert_located(text: str) -> None:
    """Either a valid scenario, or a ScenarioError with the file (and a line unless empty)."""
    try:
        scenario_from_text(text, FILE)
    except ScenarioError as exc:
        msg = str(exc)
        assert LOCATED.match(msg) or msg.startswith(f"{FILE}: the file is empty"), msg


def assert_rejected(doc: Any) -> str:
    text = dump(doc)
    try:
        scenario_from_text(text, FILE)
    except ScenarioError as exc:
        assert LOCATED.match(str(exc)), str(exc)
        return str(exc)
    raise AssertionError(f"accepted a corrupted scenario:\n{text}")


# -- valid scenarios ----------------------------------------------------------------------------
@SETTINGS
@given(scenario_doc())
def test_valid_scenarios_load_and_simulate(doc):
    s = scenario_from_text(dump(doc), FILE)
    timing = doc["timing"]
    assert s.frames == timing.get("frames", len(timing.get("times", [])))
    assert [x.name for x in s.sensors] == [x["name"] for x in doc["sensors"]]
    explicit = [t for t in doc["targets"] if "state" in t]
    assert [t.id for t in s.targets] == [t["id"] for t in explicit]
    for spec, t in zip(s.targets, explicit, strict=True):
        assert spec.state.tolist() == t["state"]
    assert len(s.groups) == len(doc["targets"]) - len(explicit)
    frames = simulate(s)
    assert len(frames) == s.frames
    for f in frames:
        ids = f.truth_ids.tolist()
        assert len(ids) == len(set(ids))


# -- corruptions ------------------------------------------------------------------------------
def leaves(node: Any, path: tuple = ()) -> list[tuple[tuple, Any]]:
    """(path, value) of every scalar in the document."""
    if isinstance(node, dict):
        return [x for k, v in node.items() for x in leaves(v, path + (k,))]
    if isinstance(node, list):
        return [x for i, v in enumerate(node) for x in leaves(v, path + (i,))]
    return [(path, node)]


def mappings(node: Any, path: tuple = ()) -> list[tuple[tuple, dict]]:
    out = []
    if isinstance(node, dict):
        out.append((path, node))
        for k, v in node.items():
            out += mappings(v, path + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += mappings(v, path + (i,))
    return out


def get(doc: Any, path: tuple) -> Any:
    for p in path:
        doc = doc[p]
    return doc


def put(doc: Any, path: tuple, value: Any) -> None:
    get(doc, path[:-1])[path[-1]] = value


def required_paths(doc: dict) -> list[tuple]:
    paths = [("timing",), ("region",), ("sensors",), ("region", "x"), ("region", "y")]
    paths.append(("timing", "dt") if "dt" in doc["timing"] else ("timing", "times"))
    for i, _ in enumerate(doc["sensors"]):
        paths += [("sensors", i, "noise"), ("sensors", i, "noise", "R")]
    for j, t in enumerate(doc["targets"]):
        paths.append(("targets", j, "state") if "state" in t else ("targets", j, "group", "box"))
    return paths


@SETTINGS
@given(scenario_doc(), st.data())
def test_type_swaps_are_rejected(doc, data):
    path, value = data.draw(st.sampled_from(leaves(doc)))
    if isinstance(value, bool):
        new: Any = 3
    elif isinstance(value, int | float):
        new = data.draw(st.sampled_from(["abc", [1, 2], {"a": 1}, True]))
    else:  # strings: names, models, descriptions
        new = data.draw(st.sampled_from([[1, 2], {"a": 1}, 5]))
    bad = copy.deepcopy(doc)
    put(bad, path, new)
    assert_rejected(bad)


@SETTINGS
@given(scenario_doc(), st.data())
def test_deleted_required_keys_are_rejected(doc, data):
    path = data.draw(st.sampled_from(required_paths(doc)))
    bad = copy.deepcopy(doc)
    del get(bad, path[:-1])[path[-1]]
    msg = assert_rejected(bad)
    assert "missing required key" in msg


@SETTINGS
@given(scenario_doc(), st.data())
def test_misspelled_keys_are_rejected_with_a_suggestion(doc, data):
    path, mapping = data.draw(st.sampled_from([m for m in mappings(doc) if m[1]]))
    key = data.draw(st.sampled_from(sorted(mapping)))
    typo = key[:-1] if len(key) > 3 else key + "x"  # drop the last letter, or add one
    bad = copy.deepcopy(doc)
    m = get(bad, path)
    m[typo] = m.pop(key)
    msg = assert_rejected(bad)
    assert f"unknown key {typo!r}" in msg


@SETTINGS
@given(scenario_doc(), st.data())
def test_nan_and_inf_are_rejected(doc, data):
    numeric = [(p, v) for p, v in leaves(doc) if isinstance(v, float)]
    path, _ = data.draw(st.sampled_from(numeric))
    bad = copy.deepcopy(doc)
    put(bad, path, data.draw(st.sampled_from([math.nan, math.inf, -math.inf])))
    msg = assert_rejected(bad)
    assert "finite" in msg


def covariance_paths(doc: dict) -> list[tuple]:
    out = [("sensors", i, "noise", "R") for i in range(len(doc["sensors"]))]
    for j, t in enumerate(doc["targets"]):
        m = t["motion"] if "state" in t else t["group"]["motion"]
        if "V" in m:
            out.append(
                ("targets", j, "motion", "V")
                if "state" in t
                else ("targets", j, "group", "motion", "V")
            )
    return out


@SETTINGS
@given(scenario_doc(), st.data())
def test_bad_covariances_are_rejected(doc, data):
    path = data.draw(st.sampled_from(covariance_paths(doc)))
    cov = get(doc, path)
    n = len(cov) if isinstance(cov, list) else 2
    if isinstance(cov, dict):
        n = 2 if path[-1] == "V" else None
    kind = data.draw(st.sampled_from(["negative", "not_pd", "shape"]))
    bad = copy.deepcopy(doc)
    if n is None:  # a random R of unknown dimension: a negative range
        new: Any = {"random": {"variances": [-1.0, 2.0]}}
    elif kind == "negative":
        new = [-1.0] * n
    elif kind == "not_pd":
        new = [[1.0, 2.0], [2.0, 1.0]] if n == 2 else [[-1.0]]
    else:
        new = np.eye(n + 1).tolist()
    put(bad, path, new)
    msg = assert_rejected(bad)
    assert any(
        w in msg for w in ("variance", "positive definite", "shape", "variances must be > 0")
    ), msg


@SETTINGS
@given(scenario_doc(), st.data())
def test_wrong_shapes_are_rejected(doc, data):
    choices = [("region", "x")]
    choices += [("targets", j, "state") for j, t in enumerate(doc["targets"]) if "state" in t]
    path = data.draw(st.sampled_from(choices))
    bad = copy.deepcopy(doc)
    v = get(bad, path)
    put(bad, path, v + [1.0] if data.draw(st.booleans()) else v[:-1])
    assert "expected a numeric array of shape" in assert_rejected(bad)


@SETTINGS
@given(scenario_doc(), st.data())
def test_truncated_and_damaged_text_never_escapes(doc, data):
    text = dump(doc)
    how = data.draw(st.sampled_from(["bytes", "lines", "flip"]))
    if how == "bytes":
        text = text[: data.draw(st.integers(0, len(text)))]
    elif how == "lines":
        lines = text.splitlines(keepends=True)
        text = "".join(lines[: data.draw(st.integers(0, len(lines)))])
    else:
        i = data.draw(st.integers(0, len(text) - 1))
        c = data.draw(st.sampled_from(list(":-[]{}&*!|>'\"%@`#,? \t\n") + ["\x85", "é"]))
        text = text[:i] + c + text[i + 1 :]
    assert_located(text)


@st.composite
def segment(draw):
    kind = draw(st.sampled_from(["straight", "rate", "g", "climb", "descend"]))
    duration = draw(st.floats(0.1, 20))
    if kind == "straight":
        return {"straight": duration}
    if kind == "rate":
        return {"turn": {"rate": draw(st.floats(-0.5, 0.5))}, "duration": duration}
    if kind == "g":
        side = draw(st.sampled_from(["left", "right"]))
        return {"turn": {"g": draw(st.floats(0.1, 9))}, "duration": duration, "direction": side}
    return {kind: {"rate": draw(st.floats(0.1, 30))}, "duration": duration}


@st.composite
def scenario_doc_3d(draw):
    frames = draw(st.integers(1, 8))
    doc: dict[str, Any] = {
        "seed": draw(st.integers(0, 2**32)),
        "timing": {"frames": frames, "dt": 1.5},
    }
    doc["region"] = {"x": draw(interval()), "y": draw(interval()), "z": draw(interval(0, 2000))}
    targets: list[dict[str, Any]] = []
    for _ in range(draw(st.integers(1, 3))):
        t: dict[str, Any] = {"state": draw(st.lists(finite, min_size=6, max_size=6))}
        if draw(st.booleans()):
            t["motion"] = {"segments": draw(st.lists(segment(), min_size=1, max_size=4))}
            if draw(st.booleans()):
                t["motion"]["q"] = draw(st.floats(0, 1))
        targets.append(t)
    box = {k: draw(interval(-100, 100)) for k in ("x", "y", "z", "vx", "vy", "vz")}
    targets.append({"group": {"count": draw(st.integers(0, 4)), "box": box}})
    doc["targets"] = targets
    sensors: list[dict[str, Any]] = [
        {"name": "p", "model": "xyz", "clutter": {"rate": 2}, "noise": {"R": [4, 4, 4]}},
        {"name": "h", "model": "H1", "noise": {"R": [4, 4]}, "p_d": 0.5},
    ]
    rae: dict[str, Any] = {
        "name": "r",
        "model": {"range_azimuth_elevation": {"position": [0, 0, 0]}},
        "clutter": {"rate": 3},
        "noise": {"R": [25, 1e-4, 1e-4]},
    }
    if draw(st.booleans()):
        rae["fov"] = {"max_range": draw(st.floats(100, 5000)), "elevation_deg": [0, 45]}
    sensors.append(rae)
    doc["sensors"] = sensors
    doc["tracker"] = {"motion": {"model": "cv", "q": draw(st.floats(0, 2))}}
    return doc


@SETTINGS
@given(scenario_doc_3d())
def test_generated_3d_scenarios_load_and_simulate(doc):
    s = scenario_from_text(yaml.safe_dump(doc), FILE)
    assert s.truth_state.names == ("x", "y", "z", "vx", "vy", "vz")
    for f in simulate(s):
        assert f.truth_states.shape[1] == 6 and np.all(np.isfinite(f.truth_states))
        for sc in f.scans:
            assert sc.z.shape[1] == sc.model.dim and np.all(np.isfinite(sc.z))
            if sc.model.name == "range-azimuth-elevation" and sc.size:
                assert np.all(np.abs(sc.z[:, 2]) <= np.pi / 2)
