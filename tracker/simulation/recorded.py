"""Recorded data: truth and detections as JSON Lines, written by ``tracker simulate`` and
replayed by ``tracker run SCENARIO --detections FILE``.

``detections.jsonl``, one record per detection, in frame order, scan after scan::

    {"frame": 3, "time": 3.0, "sensor": "radar", "model": "H1", "z": [1.5, -2.25],
     "R": [[25.0, 0.0], [0.0, 25.0]], "origin": 2}

``model`` is a name (``"H1"``, ``"H2"``, ``"H11"``, ``"xyz"``), ``{"matrix": [[...]]}`` (H over
``[x, y, vx, vy]``; with ``"state": [names]`` over that state, ``"state": null`` over any state
of its width), ``{"range_bearing": {"position": [x, y]}}`` or
``{"range_azimuth_elevation": {"position": [x, y, z]}}`` (either with ``"state": [names]`` when
the model is on a state other than its default); ``origin`` is the truth id, -1 for clutter, or
null (unknown; may be left out). A detection may also have ``"score"`` (its confidence, a
number) and ``"attributes"`` (a JSON object: anything else it reports); a scan's detections
without them get nan and null. ``truth.jsonl`` starts with the truth's state layout (the names
of the entries of every ``state``, :class:`~tracker.filters.state.StateLayout`), then one record
per truth object per frame::

    {"state_layout": ["x", "y", "z", "vx", "vy", "vz"]}
    {"frame": 3, "time": 3.0, "id": 2, "state": [x, y, z, vx, vy, vz]}

A scenario with ``tracker.initial_tracks`` also has ``initial_tracks.jsonl``: the tracks' state
layout, then one record per track started from the truth at the first frame (state and
covariance)::

    {"state_layout": ["x", "y", "vx", "vy"]}
    {"frame": 0, "time": 0.0, "target": 2, "x": [x, y, vx, vy], "P": [[...], ...]}

A file without the ``state_layout`` line has the 2-D state ``[x, y, vx, vy]``. A replay checks
the recorded layout against the scenario's (``Scenario.truth_state``; the initial tracks' against
it or the tracker's motion state) and every state's length against the layout.

A sensor with ``partial`` records each detection with its own model (the reduced one or the
sensor's).

Floats are written with ``repr`` (shortest round-trip form), so a replay reads back exactly the
numbers that were simulated. Replay takes the frames, the sensors and their scan schedules from
the scenario file: a scan that produced no detection has no record and is still a scan (every
track counts a miss). The reader checks every line and raises
:class:`~tracker.errors.DetectionError` naming ``file:line`` (and the detection's index within
its scan): bad JSON, unknown or missing fields, wrong types and shapes, NaN or inf, R not
symmetric positive definite, frames or times going backwards, a time that is not the scenario's
time of that frame, a sensor the scenario does not have or that does not scan at that frame, a
state layout that is not the scenario's, a state of another length than its layout's.
"""

from __future__ import annotations

import io
import json
import math
import os
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.typing import NDArray

from tracker.errors import DetectionError, InputError, did_you_mean, shown
from tracker.filters.measurement import (
    NAMED_MODELS,
    LinearMeasurement,
    MeasurementModel,
    RangeAzimuthElevation,
    RangeBearing,
)
from tracker.filters.state import CV_2D, StateLayout
from tracker.io import atomic_open_all, is_regular, read_at_most
from tracker.linalg import PD_RTOL, is_positive_definite
from tracker.scan import MAX_MAGNITUDE, not_pd_reason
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
DETECTION_FIELDS = ("frame", "time", "sensor", "model", "z", "R", "origin", "score", "attributes")
#: The fields every detection record has.
DETECTION_REQUIRED = DETECTION_FIELDS[:6]
TRUTH_FIELDS = ("frame", "time", "id", "state")
INITIAL_TRACKS_FILE = "initial_tracks.jsonl"
INITIAL_TRACK_FIELDS = ("frame", "time", "target", "x", "P")
#: The field of the first record of ``truth.jsonl`` and ``initial_tracks.jsonl``: the names of
#: the entries of their states (a file without it has :data:`~tracker.filters.state.CV_2D`).
LAYOUT_FIELD = "state_layout"
#: The sensor models with a position of their own, by their key in a model record.
POSITIONED_MODELS: dict[str, type] = {
    "range_bearing": RangeBearing,
    "range_azimuth_elevation": RangeAzimuthElevation,
}


# -- the truth of a frame ---------------------------------------------------------------------
def truth_layout(frame: Frame) -> StateLayout:
    """The entries of ``frame.truth_states`` (``Frame.truth_state``; the 2-D ``[x, y, vx, vy]``
    of a frame that does not name its truth's state)."""
    return getattr(frame, "truth_state", CV_2D)


def truth_positions(frame: Frame, axes: tuple[str, ...] | None = None) -> NDArray[np.float64]:
    """The truth positions of ``frame``, (N, s), along ``axes`` (default: every axis of the
    truth's state, x-y or x-y-z)."""
    layout = truth_layout(frame)
    idx = [layout.index(a, "truth") for a in (layout.axes if axes is None else axes)]
    return np.asarray(frame.truth_states, float).reshape(-1, layout.dim)[:, idx]


def _default_state(cls: type) -> StateLayout | None:
    """The state a model class is on unless it is given one."""
    return cls.__dataclass_fields__["state"].default  # type: ignore[attr-defined]


# -- writing ----------------------------------------------------------------------------------
def model_record(model: MeasurementModel) -> str | dict[str, Any]:
    """The JSON value describing ``model`` (the same forms as a scenario file's ``model``)."""
    if isinstance(model, LinearMeasurement):
        named = NAMED_MODELS.get(model.name)
        if named is not None and named == model:
            return model.name
        rec: dict[str, Any] = {"matrix": model.H.tolist()}
        if model.state != CV_2D:
            rec["state"] = None if model.state is None else list(model.state.names)
        return rec
    for key, cls in POSITIONED_MODELS.items():
        if isinstance(model, cls):
            body: dict[str, Any] = {"position": list(model.position)}  # type: ignore[attr-defined]
            if model.state != _default_state(cls):
                body["state"] = list(model.state.names)  # type: ignore[union-attr]
            return {key: body}
    raise TypeError(f"cannot record measurement model {model!r}")


def layout_line(layout: StateLayout) -> str:
    """The first line of ``truth.jsonl`` and ``initial_tracks.jsonl``: the state's entries."""
    return f"{{{json.dumps(LAYOUT_FIELD)}: {json.dumps(list(layout.names))}}}\n"


def frames_truth_layout(frames: list[Frame]) -> StateLayout:
    """The one truth layout of ``frames`` (the 2-D one for no frames); ValueError when frames
    disagree."""
    layouts = {truth_layout(f) for f in frames}
    if len(layouts) > 1:
        raise ValueError(f"the frames have truth states of several layouts: {layouts}")
    return layouts.pop() if layouts else CV_2D


def initial_layout(frames: list[Frame]) -> StateLayout:
    """The layout of the initial tracks of ``frames``: their own (an ``InitialTracks`` with a
    ``state`` layout), else the truth's when their width is the truth's."""
    for f in frames:
        init = f.initial
        if init is None:
            continue
        own = getattr(init, "state", None)
        if isinstance(own, StateLayout):
            return own
        truth = truth_layout(f)
        d = np.shape(init.x)[-1] if np.ndim(init.x) == 2 else truth.dim
        if d == truth.dim:
            return truth
        if d == CV_2D.dim:
            return CV_2D
        raise ValueError(f"initial tracks of {d} entries name no state layout")
    return frames_truth_layout(frames)


def _floats(v: list[float]) -> str:
    """A JSON list of floats in repr precision (what json.dumps writes)."""
    return "[" + ", ".join(map(repr, v)) + "]"


def _matrix(M: list[list[float]]) -> str:
    return "[" + ", ".join(map(_floats, M)) + "]"


def truth_lines(frames: list[Frame]) -> Iterator[str]:
    """The truth's state layout (:func:`layout_line`), then one JSON line per truth object per
    frame."""
    yield layout_line(frames_truth_layout(frames))
    for f in frames:
        head = f'{{"frame": {f.index}, "time": {f.time!r}, "id": '
        for tid, state in zip(f.truth_ids.tolist(), f.truth_states.tolist(), strict=True):
            yield f'{head}{tid}, "state": {_floats(state)}}}\n'


def _extras_text(score: float, attributes: Any) -> str:
    """The optional fields of a detection record: its score and attributes, where it has them."""
    out = "" if math.isnan(score) else f', "score": {score!r}'
    if attributes is not None:
        out += f', "attributes": {json.dumps(dict(attributes), sort_keys=True)}'
    return out


def _mixed_lines(f: Frame, scan: MixedScan) -> Iterator[str]:
    """The lines of a scan that mixes models, in scan order, each with its own model."""
    for d in scan.detections:
        origin = "null" if d.origin is None else str(d.origin)
        yield (
            f'{{"frame": {f.index}, "time": {scan.time!r}, "sensor": {json.dumps(scan.sensor)},'
            f' "model": {json.dumps(model_record(d.model))}, "z": {_floats(d.z.tolist())},'
            f' "R": {_matrix(d.R.tolist())}, "origin": {origin}'
            f"{_extras_text(d.score, d.attributes)}}}\n"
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
            if scan.score is None and scan.attributes is None:
                for z, R, o in zip(scan.z.tolist(), R_text, scan.origin.tolist(), strict=True):
                    origin = "null" if o == UNKNOWN_ORIGIN else str(o)
                    yield f'{head}{_floats(z)}, "R": {R}, "origin": {origin}}}\n'
                continue
            for d, R in zip(scan.detections, R_text, strict=True):
                origin = "null" if d.origin is None else str(d.origin)
                extras = _extras_text(d.score, d.attributes)
                yield f'{head}{_floats(d.z.tolist())}, "R": {R}, "origin": {origin}{extras}}}\n'


def initial_track_lines(frames: list[Frame]) -> Iterator[str]:
    """The tracks' state layout (:func:`layout_line`, :func:`initial_layout`), then one JSON
    line per initial track (``tracker.initial_tracks``) of the frames."""
    yield layout_line(initial_layout(frames))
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


#: Most bytes of a recording file (detections, truth, initial tracks). A regular file is refused
#: by its size before it is read; a pipe, FIFO or device is read once, at most this many bytes.
#: Read back, a detection takes about 4 times its bytes in memory: 100 MB stays near 400 MiB.
MAX_RECORDING_BYTES = 100_000_000
#: Most bytes of one line of a recording (a record with a 3 x 3 R is about 300 bytes).
MAX_LINE_BYTES = 1_000_000


def _open_recording(path: Path) -> IO[bytes]:
    """``path`` open for reading, bounded: a regular file of at most MAX_RECORDING_BYTES, any
    other (a pipe, FIFO, ``/dev/zero``) read once into memory up to that limit; DetectionError
    naming the file and the limit otherwise."""
    try:
        f = path.open("rb")
    except FileNotFoundError:
        raise DetectionError("no such file", str(path)) from None
    except IsADirectoryError:
        raise DetectionError("is a directory, not a JSON Lines file", str(path)) from None
    except OSError as exc:
        raise DetectionError(f"cannot read: {exc.strerror}", str(path)) from None
    too_big = DetectionError(
        f"larger than {MAX_RECORDING_BYTES:,} bytes (the limit of a recording file)", str(path)
    )
    try:
        if is_regular(f):
            if os.fstat(f.fileno()).st_size > MAX_RECORDING_BYTES:
                raise too_big
            return f
        with f:  # read once: a pipe or a FIFO cannot be read again
            data = read_at_most(f, MAX_RECORDING_BYTES)
    except OSError as exc:
        f.close()
        raise DetectionError(f"cannot read: {exc.strerror or exc}", str(path)) from None
    except BaseException:
        f.close()
        raise
    if data is None:
        raise too_big
    return io.BytesIO(data)


def _lines(path: Path) -> Iterator[tuple[int, str]]:
    """(line number, text) of every line; DetectionError for unreadable or binary content, a
    line longer than MAX_LINE_BYTES or a file longer than MAX_RECORDING_BYTES (checked as the
    lines are read, before any is parsed)."""
    f = _open_recording(path)
    total = 0
    with f:
        lineno = 0
        while True:
            raw = f.readline(MAX_LINE_BYTES + 1)
            if not raw:
                break
            lineno += 1
            where = f"{path}:{lineno}"
            total += len(raw)
            if len(raw) > MAX_LINE_BYTES:
                raise DetectionError(
                    f"line longer than {MAX_LINE_BYTES:,} bytes (the limit of a recording line)",
                    where,
                )
            if total > MAX_RECORDING_BYTES:  # a file that grew while it was read
                raise DetectionError(
                    f"larger than {MAX_RECORDING_BYTES:,} bytes (the limit of a recording file)",
                    str(path),
                )
            if b"\x00" in raw:
                raise DetectionError("binary data, not JSON text", where)
            try:
                text = raw.decode("utf-8")
            except UnicodeDecodeError as exc:
                raise DetectionError(f"not UTF-8 text (byte {exc.start})", where) from None
            yield lineno, text.rstrip("\r\n")


def _records(
    path: Path, fields: tuple[str, ...], required: tuple[str, ...], header: bool = False
) -> Iterator:
    """(where, record) of every line, each a JSON object with known fields only; with
    ``header``, a first line ``{"state_layout": [...]}`` is yielded as it is (a record with
    that field elsewhere is an error)."""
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
        if header and LAYOUT_FIELD in rec:
            if lineno != 1:
                raise DetectionError(f"{LAYOUT_FIELD!r} belongs on the first line only", where)
            extra = sorted(k for k in rec if k != LAYOUT_FIELD)
            if extra:
                raise DetectionError(
                    f"the {LAYOUT_FIELD!r} line has no other field, got {shown(extra[0])}", where
                )
            yield where, rec
            continue
        for key in rec:
            if key not in fields:
                hint = did_you_mean(key, fields)
                raise DetectionError(f"unknown field {shown(key)}{hint}", where)
        for key in required:
            if key not in rec:
                raise DetectionError(f"missing field {key!r}", where)
        yield where, rec


#: Largest id, origin or frame of a record: ids are kept as 64-bit signed integers.
MAX_ID = 2**63 - 1


def _int(v: Any, what: str, where: str, low: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise DetectionError(f"{what} must be an integer, got {json.dumps(v)[:40]}", where)
    if v < low:
        raise DetectionError(f"{what} must be >= {low}, got {v}", where)
    if v > MAX_ID:
        unknown = " (an unknown origin is null)" if what == "origin" else ""
        raise DetectionError(
            f"{what} must be <= 2^63 - 1 (a 64-bit signed integer), got {v}{unknown}", where
        )
    return v


def _bounded(values: list[float], what: str, where: str) -> list[float]:
    """``values`` when every entry is within +-MAX_MAGNITUDE (tracker.scan's bound: the
    filter's products of larger values overflow); DetectionError naming the entry otherwise."""
    for i, e in enumerate(values):
        if abs(e) > MAX_MAGNITUDE:
            raise DetectionError(
                f"{what}[{i}] = {e!r} is beyond +-{MAX_MAGNITUDE:g} (tracker.scan.MAX_MAGNITUDE:"
                " the filter's products of such values overflow)",
                where,
            )
    return values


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
    R = [
        _bounded(_vector(r, n, f"{what}[{i}]", where), f"{what}[{i}]", where)
        for i, r in enumerate(v)
    ]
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
        raise DetectionError(not_pd_reason(np.array(R), what), where)
    return R


def _layout(v: Any, what: str, where: str) -> StateLayout:
    """A state layout from a list of entry names."""
    if not isinstance(v, list) or not all(isinstance(n, str) for n in v):
        raise DetectionError(
            f"{what} must be a list of entry names, got {json.dumps(v)[:60]}", where
        )
    try:
        return StateLayout(tuple(v))
    except InputError as exc:
        raise DetectionError(f"{what}: {exc.detail}", where) from None


def _built(make: Any, where: str) -> MeasurementModel:
    """``make()``, its InputError (a state the model does not fit) as a DetectionError."""
    try:
        return make()
    except InputError as exc:
        raise DetectionError(f"model: {exc.detail}", where) from None


def _model(v: Any, where: str) -> MeasurementModel:
    if isinstance(v, str):
        if v not in NAMED_MODELS:
            hint = did_you_mean(v, list(NAMED_MODELS))
            raise DetectionError(f"unknown model {shown(v)}{hint}", where)
        return NAMED_MODELS[v]
    if isinstance(v, dict) and "matrix" in v and set(v) <= {"matrix", "state"}:
        state: StateLayout | None = CV_2D
        if "state" in v:
            state = None if v["state"] is None else _layout(v["state"], "model.state", where)
        H = v["matrix"]
        if not isinstance(H, list) or not H or not all(isinstance(r, list) for r in H):
            raise DetectionError("model matrix must be a list of rows", where)
        width = len(H[0]) if state is None else state.dim
        rows = [_vector(r, width, f"model.matrix[{i}]", where) for i, r in enumerate(H)]
        return _built(lambda: LinearMeasurement(np.array(rows), state=state), where)
    if isinstance(v, dict) and len(v) == 1 and next(iter(v)) in POSITIONED_MODELS:
        key = next(iter(v))
        cls = POSITIONED_MODELS[key]
        n = len(cls.__dataclass_fields__["position"].default)  # type: ignore[attr-defined]
        coords = ", ".join("xyz"[:n])
        body = v[key]
        if not isinstance(body, dict) or not {"position"} <= set(body) <= {"position", "state"}:
            raise DetectionError(
                f"{key} needs exactly {{'position': [{coords}]}} (and a 'state' of entry names "
                "on a state other than its default)",
                where,
            )
        pos = tuple(_vector(body["position"], n, f"model.{key}.position", where))
        if "state" in body:
            on = _layout(body["state"], f"model.{key}.state", where)
            return _built(lambda: cls(position=pos, state=on), where)
        return _built(lambda: cls(position=pos), where)
    raise DetectionError(
        f"model must be a name ({', '.join(NAMED_MODELS)}), {{'matrix': ...}}, "
        + " or ".join(f"{{{k!r}: ...}}" for k in POSITIONED_MODELS),
        where,
    )


def _file_layout(
    records: Iterator, expected: tuple[StateLayout, ...], what: str
) -> tuple[StateLayout, Iterator]:
    """The state layout of a file of records (its first line ``{"state_layout": [...]}``, else
    the 2-D ``[x, y, vx, vy]``) and the remaining records; DetectionError naming the first line
    when the layout is none of ``expected``."""
    first = next(records, None)
    if first is None:
        return expected[0], iter(())
    where, rec = first
    if LAYOUT_FIELD in rec:
        layout = _layout(rec[LAYOUT_FIELD], LAYOUT_FIELD, where)
        rest = records
        said = f"{what} state {layout}"
    else:
        layout = CV_2D
        rest = _chain(first, records)
        said = f"{what} state {layout} (the file has no {LAYOUT_FIELD!r} line)"
    if layout not in expected:
        want = " or ".join(str(e) for e in dict.fromkeys(expected))
        raise DetectionError(f"the recorded {said} is not the scenario's {want}", where)
    return layout, rest


def _chain(first: tuple[str, dict], rest: Iterator) -> Iterator:
    yield first
    yield from rest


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


def read_detections(scenario: Scenario, path: str | Path) -> dict[tuple[int, int], _Rows]:
    """The recorded detections by (frame, sensor index), as :class:`_Rows`."""
    path = Path(path)
    sensors = {s.name: i for i, s in enumerate(scenario.sensors)}
    scheduled = np.zeros((len(scenario.sensors), scenario.frames), bool)
    for i, s in enumerate(scenario.sensors):
        scheduled[i, s.scan_frames] = True
    order = _Order(scenario)
    model_cache: dict[str, MeasurementModel] = {}
    out: dict[tuple[int, int], _Rows] = {}
    for where, rec in _records(path, DETECTION_FIELDS, DETECTION_REQUIRED):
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
        rows = out.setdefault((frame, i), _Rows())
        zs, Rs, origins, reduced = rows.z, rows.R, rows.origin, rows.reduced
        at = f"{where}: detection {len(zs)} (frame {frame}, sensor {name!r})"
        reduced.append(model != sensor.model)
        model = allowed[reduced[-1]]
        n = model.dim
        z = _bounded(_vector(rec["z"], n, "z", at), "z", at)
        z_problem = getattr(model, "z_problem", None)
        if callable(z_problem):
            bad, reason = z_problem(np.array(z))
            if np.any(bad):
                raise DetectionError(f"z: {reason}, got {z[0]!r}", at)
        zs.append(z)
        Rs.append(_covariance(rec["R"], n, at))
        o = rec.get("origin")
        origins.append(UNKNOWN_ORIGIN if o is None else _int(o, "origin", at, -1))
        rows.add_extras(rec, at)
    return out


class _Rows:
    """One scan's recorded detections, field by field: z rows, R matrices, origins, whether
    each is a reduced detection of a sensor with ``partial``, scores (nan: none) and attributes
    (None: none); ``has_score`` / ``has_attributes``: whether any detection has them."""

    def __init__(self) -> None:
        self.z: list = []
        self.R: list = []
        self.origin: list = []
        self.reduced: list = []
        self.score: list[float] = []
        self.attributes: list[dict | None] = []
        self.has_score = self.has_attributes = False

    def add_extras(self, rec: dict, at: str) -> None:
        score = rec.get("score")
        self.score.append(math.nan if score is None else _float(score, "score", at))
        self.has_score |= score is not None
        attributes = rec.get("attributes")
        if attributes is not None and not isinstance(attributes, dict):
            got = json.dumps(attributes)[:40]
            raise DetectionError(f"attributes must be a JSON object, got {got}", at)
        self.attributes.append(attributes)
        self.has_attributes |= attributes is not None

    def scan(self, sensor: str, time: float, model: MeasurementModel, ix: list[int]) -> SensorScan:
        """The scan of the detections ``ix`` (in scan order) of one model."""
        n = model.dim
        return SensorScan(
            sensor,
            time,
            model,
            np.array([self.z[j] for j in ix], float).reshape(len(ix), n),
            np.array([self.R[j] for j in ix], float).reshape(len(ix), n, n),
            np.array([self.origin[j] for j in ix], np.int64),
            score=np.array([self.score[j] for j in ix], float) if self.has_score else None,
            attributes=(tuple(self.attributes[j] for j in ix) if self.has_attributes else None),
        )


def read_truth(
    scenario: Scenario, path: str | Path
) -> list[tuple[NDArray[np.int64], NDArray[np.float64]]]:
    """The recorded truth of every frame of ``scenario``: (ids (N,), states (N, d)) in the
    scenario's truth layout (``Scenario.truth_state``), which the file's must be."""
    path = Path(path)
    order = _Order(scenario)
    ids: list[list[int]] = [[] for _ in range(scenario.frames)]
    states: list[list[list[float]]] = [[] for _ in range(scenario.frames)]
    seen: set[int] = set()
    layout, records = _file_layout(
        _records(path, TRUTH_FIELDS, TRUTH_FIELDS, header=True),
        (scenario_truth_layout(scenario),),
        "truth",
    )
    d = layout.dim
    for where, rec in records:
        prev = order.frame
        frame, _ = order.check(rec, where)
        if frame != prev:
            seen = set()
        tid = _int(rec["id"], "id", where, 0)
        if tid in seen:
            raise DetectionError(f"truth id {tid} appears twice in frame {frame}", where)
        seen.add(tid)
        ids[frame].append(tid)
        states[frame].append(_bounded(_vector(rec["state"], d, "state", where), "state", where))
    return [
        (np.array(i, np.int64), np.array(s, float).reshape(len(s), d))
        for i, s in zip(ids, states, strict=True)
    ]


def scenario_truth_layout(scenario: Scenario) -> StateLayout:
    """The layout of the scenario's truth states (``Scenario.truth_state``; the 2-D one of a
    scenario that does not name it)."""
    return getattr(scenario, "truth_state", CV_2D)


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
    layout = scenario_truth_layout(scenario)
    if truth is not None:
        truth_frames = read_truth(scenario, truth)
    else:
        truth_frames = [(np.zeros(0, np.int64), np.zeros((0, layout.dim)))] * scenario.frames
    scans: list[list[AnyScan]] = [[] for _ in range(scenario.frames)]
    times = scenario.times.tolist()
    for i, s in enumerate(scenario.sensors):
        for k in s.scan_frames.tolist():
            rows = recorded.get((k, i), _Rows())
            if s.partial is None:
                scan = rows.scan(s.name, times[k], s.model, list(range(len(rows.z))))
                if s.platform is not None:  # in the sensor's frame, at the platform's pose
                    scan = replace(scan, pose=s.platform.pose_at(times[k]))
                scans[k].append(scan)
                continue
            red = np.array(rows.reduced, bool)
            idx = (np.flatnonzero(~red), np.flatnonzero(red))
            parts = tuple(
                rows.scan(s.name, times[k], model, ix.tolist())
                for model, ix in zip((s.model, s.partial.model), idx, strict=True)
            )
            origins = np.array(rows.origin, np.int64)
            scans[k].append(MixedScan(s.name, times[k], parts, idx, origins))
    initial = None
    if scenario.tracker.initial_tracks is not None:
        initial = read_initial_tracks(scenario, detections.parent / INITIAL_TRACKS_FILE)
    named = {"truth_state": layout} if "truth_state" in Frame.__dataclass_fields__ else {}
    return [
        Frame(
            k,
            times[k],
            truth_frames[k][0],
            truth_frames[k][1],
            tuple(scans[k]),
            initial if k == 0 else None,
            **named,
        )
        for k in range(scenario.frames)
    ]


def read_initial_tracks(scenario: Scenario, path: Path) -> InitialTracks:
    """The recorded initial tracks (``initial_tracks.jsonl`` beside the detections) of a
    scenario with ``tracker.initial_tracks``: every line at the first frame, distinct targets,
    x finite, P symmetric positive definite, both of the file's state layout, which is the
    scenario's truth state or its tracker's motion state."""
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
    motion = getattr(scenario.tracker.motion, "state", CV_2D)
    layout, records = _file_layout(
        _records(path, INITIAL_TRACK_FIELDS, INITIAL_TRACK_FIELDS, header=True),
        (scenario_truth_layout(scenario), motion),
        "initial tracks'",
    )
    d = layout.dim
    for where, rec in records:
        frame, _ = order.check(rec, where)
        if frame != 0:
            raise DetectionError(f"initial tracks start at frame 0, got frame {frame}", where)
        tid = _int(rec["target"], "target", where, 0)
        if tid in ids:
            raise DetectionError(f"target {tid} has two initial tracks", where)
        ids.append(tid)
        xs.append(_bounded(_vector(rec["x"], d, "x", where), "x", where))
        Ps.append(_covariance(rec["P"], d, where, "P"))
    return InitialTracks(
        np.array(ids, np.int64), np.array(xs, float).reshape(-1, d), np.array(Ps).reshape(-1, d, d)
    )
