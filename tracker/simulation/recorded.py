"""Recorded data: truth and detections as JSON Lines, written by ``tracker simulate`` and
replayed by ``tracker run SCENARIO --detections FILE``.

``detections.jsonl``, one record per detection, in frame order, scan after scan::

    {"frame": 3, "time": 3.0, "sensor": "radar", "model": "H1", "z": [1.5, -2.25],
     "R": [[25.0, 0.0], [0.0, 25.0]], "origin": 2}

``model`` is a name (``"H1"``, ``"H2"``, ``"H11"``), ``{"matrix": [[...]]}`` or
``{"range_bearing": {"position": [x, y]}}``; ``origin`` is the truth id, -1 for clutter, or null
(unknown; may be left out). ``truth.jsonl``, one record per truth object per frame::

    {"frame": 3, "time": 3.0, "id": 2, "state": [x, y, vx, vy]}

A scenario with ``tracker.initial_tracks`` also has ``initial_tracks.jsonl``, one record per
track started from the truth at the first frame (state and covariance)::

    {"frame": 0, "time": 0.0, "target": 2, "x": [x, y, vx, vy], "P": [[...], ...]}

A sensor with ``partial`` records each detection with its own model (the reduced one or the
sensor's).

Floats are written with ``repr`` (shortest round-trip form), so a replay reads back exactly the
numbers that were simulated. Replay takes the frames, the sensors and their scan schedules from
the scenario file: a scan that produced no detection has no record and is still a scan (every
track counts a miss). The reader checks every line and raises
:class:`~tracker.errors.DetectionError` naming ``file:line`` (and the detection's index within
its scan): bad JSON, unknown or missing fields, wrong types and shapes, NaN or inf, R not
symmetric positive definite, frames or times going backwards, a time that is not the scenario's
time of that frame, a sensor the scenario does not have or that does not scan at that frame.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tracker.errors import DetectionError, did_you_mean, shown
from tracker.filters.measurement import (
    NAMED_MODELS,
    LinearMeasurement,
    MeasurementModel,
    RangeBearing,
)
from tracker.io import atomic_open_all
from tracker.linalg import PD_RTOL, is_positive_definite
from tracker.simulation.frames import (
    UNKNOWN_ORIGIN,
    AnyScan,
    Frame,
    InitialTracks,
    MixedScan,
    SensorScan,
)
from tracker.simulation.scenario import Scenario

TRUTH_FILE = "truth.jsonl"
DETECTIONS_FILE = "detections.jsonl"
DETECTION_FIELDS = ("frame", "time", "sensor", "model", "z", "R", "origin")
TRUTH_FIELDS = ("frame", "time", "id", "state")
INITIAL_TRACKS_FILE = "initial_tracks.jsonl"
INITIAL_TRACK_FIELDS = ("frame", "time", "target", "x", "P")


# -- writing ----------------------------------------------------------------------------------
def model_record(model: MeasurementModel) -> str | dict[str, Any]:
    """The JSON value describing ``model`` (the same forms as a scenario file's ``model``)."""
    if isinstance(model, LinearMeasurement):
        named = NAMED_MODELS.get(model.name)
        if named is not None and named == model:
            return model.name
        return {"matrix": model.H.tolist()}
    if isinstance(model, RangeBearing):
        return {"range_bearing": {"position": list(model.position)}}
    raise TypeError(f"cannot record measurement model {model!r}")


def _floats(v: list[float]) -> str:
    """A JSON list of floats in repr precision (what json.dumps writes, faster)."""
    return "[" + ", ".join(map(repr, v)) + "]"


def _matrix(M: list[list[float]]) -> str:
    return "[" + ", ".join(map(_floats, M)) + "]"


def truth_lines(frames: list[Frame]) -> Iterator[str]:
    """One JSON line per truth object per frame."""
    for f in frames:
        head = f'{{"frame": {f.index}, "time": {f.time!r}, "id": '
        for tid, state in zip(f.truth_ids.tolist(), f.truth_states.tolist(), strict=True):
            yield f'{head}{tid}, "state": {_floats(state)}}}\n'


def _mixed_lines(f: Frame, scan: MixedScan) -> Iterator[str]:
    """The lines of a scan that mixes models, in scan order, each with its own model."""
    for d in scan.detections:
        origin = "null" if d.origin is None else str(d.origin)
        yield (
            f'{{"frame": {f.index}, "time": {scan.time!r}, "sensor": {json.dumps(scan.sensor)},'
            f' "model": {json.dumps(model_record(d.model))}, "z": {_floats(d.z.tolist())},'
            f' "R": {_matrix(d.R.tolist())}, "origin": {origin}}}\n'
        )


def detection_lines(frames: list[Frame]) -> Iterator[str]:
    """One JSON line per detection, frame after frame and scan after scan."""
    for f in frames:
        for scan in f.scans:
            if isinstance(scan, MixedScan):
                yield from _mixed_lines(f, scan)
                continue
            head = (
                f'{{"frame": {f.index}, "time": {scan.time!r}, "sensor": {json.dumps(scan.sensor)},'
                f' "model": {json.dumps(model_record(scan.model))}, "z": '
            )
            if scan.size and scan.R.strides[0] == 0:  # one R for the whole scan
                R_text = [_matrix(scan.R[0].tolist())] * scan.size
            else:
                R_text = [_matrix(R) for R in scan.R.tolist()]
            for z, R, o in zip(scan.z.tolist(), R_text, scan.origin.tolist(), strict=True):
                origin = "null" if o == UNKNOWN_ORIGIN else str(o)
                yield f'{head}{_floats(z)}, "R": {R}, "origin": {origin}}}\n'


def initial_track_lines(frames: list[Frame]) -> Iterator[str]:
    """One JSON line per initial track (``tracker.initial_tracks``) of the frames."""
    for f in frames:
        if f.initial is None:
            continue
        head = f'{{"frame": {f.index}, "time": {f.time!r}, "target": '
        init = f.initial
        for tid, x, P in zip(
            init.target_ids.tolist(), init.x.tolist(), init.P.tolist(), strict=True
        ):
            yield f'{head}{tid}, "x": {_floats(x)}, "P": {_matrix(P)}}}\n'


def write_recording(frames: list[Frame], out_dir: str | Path) -> tuple[Path, Path]:
    """Write ``truth.jsonl`` and ``detections.jsonl`` into ``out_dir`` (created), atomically,
    and ``initial_tracks.jsonl`` when the frames start tracks from the truth.

    The files are streamed to temporary files and renamed only once all are complete: an
    error or an interruption while writing leaves the previous files as they were.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    truth, dets = out / TRUTH_FILE, out / DETECTIONS_FILE
    if any(f.initial is not None for f in frames):
        with atomic_open_all(truth, dets, out / INITIAL_TRACKS_FILE) as (ft, fd, fi):
            ft.writelines(truth_lines(frames))
            fd.writelines(detection_lines(frames))
            fi.writelines(initial_track_lines(frames))
        return truth, dets
    with atomic_open_all(truth, dets) as (ft, fd):
        ft.writelines(truth_lines(frames))
        fd.writelines(detection_lines(frames))
    return truth, dets


# -- reading ----------------------------------------------------------------------------------
def _reject_constant(name: str) -> None:
    raise ValueError(f"{name} is not allowed")


def _lines(path: Path) -> Iterator[tuple[int, str]]:
    """(line number, text) of every line; DetectionError for unreadable or binary content."""
    try:
        f = path.open("rb")
    except FileNotFoundError:
        raise DetectionError("no such file", str(path)) from None
    except IsADirectoryError:
        raise DetectionError("is a directory, not a JSON Lines file", str(path)) from None
    except OSError as exc:
        raise DetectionError(f"cannot read: {exc.strerror}", str(path)) from None
    with f:
        for lineno, raw in enumerate(f, 1):
            where = f"{path}:{lineno}"
            if b"\x00" in raw:
                raise DetectionError("binary data, not JSON text", where)
            try:
                text = raw.decode("utf-8")
            except UnicodeDecodeError as exc:
                raise DetectionError(f"not UTF-8 text (byte {exc.start})", where) from None
            yield lineno, text.rstrip("\r\n")


def _records(path: Path, fields: tuple[str, ...], required: tuple[str, ...]) -> Iterator:
    """(where, record) of every line, each a JSON object with known fields only."""
    for lineno, text in _lines(path):
        where = f"{path}:{lineno}"
        if not text.strip():
            raise DetectionError("empty line", where)
        try:
            rec = json.loads(text, parse_constant=_reject_constant)
        except ValueError as exc:
            raise DetectionError(f"not valid JSON: {exc}", where) from None
        except RecursionError:
            raise DetectionError("not valid JSON: nested too deeply", where) from None
        if not isinstance(rec, dict):
            raise DetectionError(f"expected a JSON object, got {type(rec).__name__}", where)
        for key in rec:
            if key not in fields:
                hint = did_you_mean(key, fields)
                raise DetectionError(f"unknown field {shown(key)}{hint}", where)
        for key in required:
            if key not in rec:
                raise DetectionError(f"missing field {key!r}", where)
        yield where, rec


def _int(v: Any, what: str, where: str, low: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise DetectionError(f"{what} must be an integer, got {json.dumps(v)[:40]}", where)
    if v < low:
        raise DetectionError(f"{what} must be >= {low}, got {v}", where)
    return v


def _float(v: Any, what: str, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise DetectionError(f"{what} must be a number, got {json.dumps(v)[:40]}", where)
    f = float(v)
    if not math.isfinite(f):
        raise DetectionError(f"{what} must be finite, got {f}", where)
    return f


def _vector(v: Any, n: int, what: str, where: str) -> list[float]:
    if not isinstance(v, list) or len(v) != n:
        raise DetectionError(f"{what} must be a list of {n} numbers", where)
    return [_float(e, f"{what}[{i}]", where) for i, e in enumerate(v)]


def _covariance(v: Any, n: int, where: str, what: str = "R") -> list[list[float]]:
    if not isinstance(v, list) or len(v) != n or not all(isinstance(r, list) for r in v):
        raise DetectionError(f"{what} must be a {n} x {n} list of lists", where)
    R = [_vector(r, n, f"{what}[{i}]", where) for i, r in enumerate(v)]
    scale = max(abs(e) for row in R for e in row)
    for i in range(n):
        for j in range(i):
            if abs(R[i][j] - R[j][i]) > 1e-9 * scale:
                raise DetectionError(f"{what} is not symmetric", where)
    # the test of tracker.scan (is_positive_definite), unrolled for the usual n <= 2 so that
    # a long recording reads fast; the same floating-point operations, hence the same verdict
    if n == 1:
        pd = R[0][0] > 0.0
    elif n == 2:
        pd = R[0][0] > 0.0
        if pd:
            l10 = R[1][0] / math.sqrt(R[0][0])
            pd = R[1][1] - l10 * l10 > PD_RTOL * R[1][1]
    else:
        pd = bool(is_positive_definite(np.array(R)))
    if not pd:
        raise DetectionError(
            f"{what} is not positive definite (singular to within {PD_RTOL:g}: e.g. a correlation "
            "of +-1)",
            where,
        )
    return R


def _model(v: Any, where: str) -> MeasurementModel:
    if isinstance(v, str):
        if v not in NAMED_MODELS:
            hint = did_you_mean(v, list(NAMED_MODELS))
            raise DetectionError(f"unknown model {shown(v)}{hint}", where)
        return NAMED_MODELS[v]
    if isinstance(v, dict) and set(v) == {"matrix"}:
        H = v["matrix"]
        if not isinstance(H, list) or not H or not all(isinstance(r, list) for r in H):
            raise DetectionError("model matrix must be a list of rows", where)
        rows = [_vector(r, 4, f"model.matrix[{i}]", where) for i, r in enumerate(H)]
        return LinearMeasurement(np.array(rows))
    if isinstance(v, dict) and set(v) == {"range_bearing"}:
        rb = v["range_bearing"]
        if not isinstance(rb, dict) or set(rb) != {"position"}:
            raise DetectionError("range_bearing needs exactly {'position': [x, y]}", where)
        pos = _vector(rb["position"], 2, "model.range_bearing.position", where)
        return RangeBearing(position=(pos[0], pos[1]))
    raise DetectionError(
        "model must be a name (H1, H2, H11), {'matrix': ...} or {'range_bearing': ...}", where
    )


class _Order:
    """Checks that frames and times never go backwards and match the scenario's frames."""

    def __init__(self, scenario: Scenario) -> None:
        self.times = scenario.times.tolist()
        self.frame = -1
        self.time = -math.inf

    def check(self, rec: dict, where: str) -> tuple[int, float]:
        frame = _int(rec["frame"], "frame", where, 0)
        time = _float(rec["time"], "time", where)
        if time < self.time:
            raise DetectionError(f"time goes backwards ({time!r} after {self.time!r})", where)
        if frame < self.frame:
            raise DetectionError(f"frame goes backwards ({frame} after {self.frame})", where)
        if frame >= len(self.times):
            raise DetectionError(
                f"frame {frame} is beyond the scenario's last frame {len(self.times) - 1}", where
            )
        if time != self.times[frame]:
            raise DetectionError(
                f"time {time!r} is not the scenario's time of frame {frame} "
                f"({self.times[frame]!r})",
                where,
            )
        self.frame, self.time = frame, time
        return frame, time


def read_detections(
    scenario: Scenario, path: str | Path
) -> dict[tuple[int, int], tuple[list, list, list, list]]:
    """The recorded detections by (frame, sensor index): (z rows, R matrices, origins, whether
    each is a reduced detection of a sensor with ``partial``)."""
    path = Path(path)
    sensors = {s.name: i for i, s in enumerate(scenario.sensors)}
    scheduled = np.zeros((len(scenario.sensors), scenario.frames), bool)
    for i, s in enumerate(scenario.sensors):
        scheduled[i, s.scan_frames] = True
    order = _Order(scenario)
    model_cache: dict[str, MeasurementModel] = {}
    out: dict[tuple[int, int], tuple[list, list, list, list]] = {}
    for where, rec in _records(path, DETECTION_FIELDS, DETECTION_FIELDS[:-1]):
        frame, _ = order.check(rec, where)
        name = rec["sensor"]
        if not isinstance(name, str) or name not in sensors:
            hint = did_you_mean(str(name), list(sensors))
            raise DetectionError(
                f"sensor {json.dumps(name)[:40]} is not a sensor of the scenario{hint}", where
            )
        i = sensors[name]
        if not scheduled[i, frame]:
            raise DetectionError(f"sensor {name!r} does not scan at frame {frame}", where)
        sensor = scenario.sensors[i]
        allowed = [sensor.model] + ([sensor.partial.model] if sensor.partial else [])
        key = json.dumps(rec["model"], sort_keys=True)
        model = model_cache.get(key)
        if model is None:
            model = _model(rec["model"], where)
            model_cache[key] = model
        if model not in allowed:
            raise DetectionError(
                f"model {key[:60]} is not sensor {name!r}'s model in the scenario", where
            )
        zs, Rs, origins, reduced = out.setdefault((frame, i), ([], [], [], []))
        at = f"{where}: detection {len(zs)} (frame {frame}, sensor {name!r})"
        reduced.append(model != sensor.model)
        model = allowed[reduced[-1]]
        n = model.dim
        z = _vector(rec["z"], n, "z", at)
        z_problem = getattr(model, "z_problem", None)
        if callable(z_problem):
            bad, reason = z_problem(np.array(z))
            if np.any(bad):
                raise DetectionError(f"z: {reason}, got {z[0]!r}", at)
        zs.append(z)
        Rs.append(_covariance(rec["R"], n, at))
        o = rec.get("origin")
        origins.append(UNKNOWN_ORIGIN if o is None else _int(o, "origin", at, -1))
    return out


def read_truth(
    scenario: Scenario, path: str | Path
) -> list[tuple[NDArray[np.int64], NDArray[np.float64]]]:
    """The recorded truth of every frame of ``scenario``: (ids (N,), states (N, 4))."""
    path = Path(path)
    order = _Order(scenario)
    ids: list[list[int]] = [[] for _ in range(scenario.frames)]
    states: list[list[list[float]]] = [[] for _ in range(scenario.frames)]
    seen: set[int] = set()
    for where, rec in _records(path, TRUTH_FIELDS, TRUTH_FIELDS):
        prev = order.frame
        frame, _ = order.check(rec, where)
        if frame != prev:
            seen = set()
        tid = _int(rec["id"], "id", where, 0)
        if tid in seen:
            raise DetectionError(f"truth id {tid} appears twice in frame {frame}", where)
        seen.add(tid)
        ids[frame].append(tid)
        states[frame].append(_vector(rec["state"], 4, "state", where))
    return [
        (np.array(i, np.int64), np.array(s, float).reshape(len(s), 4))
        for i, s in zip(ids, states, strict=True)
    ]


def read_recording(
    scenario: Scenario, detections: str | Path, truth: str | Path | None = None
) -> list[Frame]:
    """The frames of a recording: the scenario's frames and scan schedules, the recorded
    detections, and the truth from ``truth`` (default: ``truth.jsonl`` beside the detections,
    if it exists; otherwise no truth objects)."""
    detections = Path(detections)
    if truth is None:
        beside = detections.parent / TRUTH_FILE
        truth = beside if beside.exists() and beside != detections else None
    recorded = read_detections(scenario, detections)
    if truth is not None:
        truth_frames = read_truth(scenario, truth)
    else:
        truth_frames = [(np.zeros(0, np.int64), np.zeros((0, 4)))] * scenario.frames
    scans: list[list[AnyScan]] = [[] for _ in range(scenario.frames)]
    times = scenario.times.tolist()
    for i, s in enumerate(scenario.sensors):
        for k in s.scan_frames.tolist():
            zs, Rs, origins, reduced = recorded.get((k, i), ([], [], [], []))
            if s.partial is None:
                scans[k].append(_scan(s.name, times[k], s.model, zs, Rs, origins))
                continue
            red = np.array(reduced, bool)
            idx = (np.flatnonzero(~red), np.flatnonzero(red))
            parts = tuple(
                _scan(
                    s.name,
                    times[k],
                    model,
                    [zs[j] for j in ix.tolist()],
                    [Rs[j] for j in ix.tolist()],
                    [origins[j] for j in ix.tolist()],
                )
                for model, ix in zip((s.model, s.partial.model), idx, strict=True)
            )
            scans[k].append(MixedScan(s.name, times[k], parts, idx, np.array(origins, np.int64)))
    initial = None
    if scenario.tracker.initial_tracks is not None:
        initial = read_initial_tracks(scenario, detections.parent / INITIAL_TRACKS_FILE)
    return [
        Frame(
            k,
            times[k],
            truth_frames[k][0],
            truth_frames[k][1],
            tuple(scans[k]),
            initial if k == 0 else None,
        )
        for k in range(scenario.frames)
    ]


def _scan(
    sensor: str, time: float, model: MeasurementModel, zs: list, Rs: list, origins: list
) -> SensorScan:
    """A scan of one model from the recorded rows."""
    n = model.dim
    return SensorScan(
        sensor,
        time,
        model,
        np.array(zs, float).reshape(len(zs), n),
        np.array(Rs, float).reshape(len(Rs), n, n),
        np.array(origins, np.int64),
    )


def read_initial_tracks(scenario: Scenario, path: Path) -> InitialTracks:
    """The recorded initial tracks (``initial_tracks.jsonl`` beside the detections) of a
    scenario with ``tracker.initial_tracks``: every line at the first frame, distinct targets,
    x finite, P symmetric positive definite."""
    if not path.exists():
        raise DetectionError(
            f"the scenario starts tracks from the truth (tracker.initial_tracks) and the "
            f"recording has no {INITIAL_TRACKS_FILE} (record it with tracker simulate)",
            str(path),
        )
    order = _Order(scenario)
    ids: list[int] = []
    xs: list[list[float]] = []
    Ps: list[list[list[float]]] = []
    for where, rec in _records(path, INITIAL_TRACK_FIELDS, INITIAL_TRACK_FIELDS):
        frame, _ = order.check(rec, where)
        if frame != 0:
            raise DetectionError(f"initial tracks start at frame 0, got frame {frame}", where)
        tid = _int(rec["target"], "target", where, 0)
        if tid in ids:
            raise DetectionError(f"target {tid} has two initial tracks", where)
        ids.append(tid)
        xs.append(_vector(rec["x"], 4, "x", where))
        Ps.append(_covariance(rec["P"], 4, where, "P"))
    return InitialTracks(
        np.array(ids, np.int64), np.array(xs, float).reshape(-1, 4), np.array(Ps).reshape(-1, 4, 4)
    )
