"""The tracks of one hypothesis, stored as arrays (one row per track).

Structure-of-arrays storage keeps prediction, gating and the lifecycle vectorised over tracks,
makes a hypothesis cheap to copy (MHT), and releases deleted tracks by compaction so memory does
not grow with the number of scans.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, fields
from typing import overload

import numpy as np
from numpy.typing import NDArray

from tracker.arrays import filled
from tracker.filters.state import CV_2D, StateLayout
from tracker.types import Track, TrackStatus

#: The codes of ``TrackSet.status`` (the TrackStatus integers as plain ints, which numpy
#: compares without the enum's overhead)
TENTATIVE, CONFIRMED, DELETED = (
    int(s) for s in (TrackStatus.TENTATIVE, TrackStatus.CONFIRMED, TrackStatus.DELETED)
)


@dataclass
class TrackSet:
    """Arrays over N tracks. ``history`` holds the hit/miss bits of the last 64 scans (bit 0 is
    the latest scan, 1 = hit); ``score`` is the track's log-likelihood ratio where a score logic
    keeps one (nan otherwise); ``detection`` the scan index of the detection that last updated it
    in the current scan (-1 if none); ``attributes`` (objects) and ``detection_score`` the
    attributes and the confidence of the last detection it took (None and nan for none);
    ``evidence`` the sum of l = ln g_T(s) / g_F(s) over the scores of the detections it took
    (a tracker with a score model, :mod:`tracker.lifecycle.confidence`; 0 without one).

    An IMM tracker (docs/imm.md, "Inside the tracker") also keeps every model's estimate in
    the common state, ``mode_x (N, r, d)`` and ``mode_P (N, r, d, d)``, and the mode
    log-probabilities ``log_mu (N, r)``; ``x`` and ``P`` are then their moment-matched
    combination (:func:`tracker.filters.imm.combine`). A single-model tracker has none (None),
    so that its rows cost no more to select, copy and join."""

    id: NDArray[np.int64]
    x: NDArray[np.float64]
    P: NDArray[np.float64]
    status: NDArray[np.int8]
    hits: NDArray[np.int64]
    misses: NDArray[np.int64]
    consecutive_misses: NDArray[np.int64]
    age: NDArray[np.int64]
    history: NDArray[np.uint64]
    score: NDArray[np.float64]
    max_score: NDArray[np.float64]
    birth_time: NDArray[np.float64]
    detection: NDArray[np.intp]
    attributes: NDArray[np.object_]
    detection_score: NDArray[np.float64]
    evidence: NDArray[np.float64]
    mode_x: NDArray[np.float64] | None = None
    mode_P: NDArray[np.float64] | None = None
    log_mu: NDArray[np.float64] | None = None

    @classmethod
    def empty(cls, dim: int = CV_2D.dim, r: int = 0) -> TrackSet:
        """A set of no tracks of states with ``dim`` entries (and ``r`` IMM models)."""
        modes = (
            None
            if r == 0
            else (np.zeros((0, r, dim)), np.zeros((0, r, dim, dim)), np.zeros((0, r)))
        )
        return cls.new(
            np.zeros(0, np.int64),
            np.zeros((0, dim)),
            np.zeros((0, dim, dim)),
            0.0,
            np.zeros(0, np.intp),
            modes=modes,
        )

    @property
    def r(self) -> int:
        """The number of IMM models of every track (0: a single-model tracker)."""
        return 0 if self.log_mu is None else int(self.log_mu.shape[1])

    @classmethod
    def new(
        cls,
        ids: NDArray[np.int64],
        x: NDArray[np.float64],
        P: NDArray[np.float64],
        time: float,
        detection: NDArray[np.intp],
        score: NDArray[np.float64] | None = None,
        attributes: NDArray[np.object_] | None = None,
        detection_score: NDArray[np.float64] | None = None,
        modes: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None = None,
    ) -> TrackSet:
        """Tentative tracks born from a detection at ``time`` (their first hit), with that
        detection's ``attributes`` and ``detection_score`` (None and nan by default); ``modes``
        the IMM arrays ``(mode_x, mode_P, log_mu)`` (None: a single-model tracker)."""
        n = len(ids)
        s = filled(n, np.nan, float) if score is None else np.asarray(score, float)
        return cls(
            id=np.asarray(ids, np.int64),
            x=np.asarray(x, float),
            P=np.asarray(P, float),
            status=filled(n, TENTATIVE, np.int8),
            hits=filled(n, 1, np.int64),
            misses=np.zeros(n, np.int64),
            consecutive_misses=np.zeros(n, np.int64),
            age=filled(n, 1, np.int64),
            history=filled(n, 1, np.uint64),
            score=s,
            max_score=s.copy(),
            birth_time=filled(n, float(time), float),
            detection=np.asarray(detection, np.intp),
            attributes=filled(n, None, object) if attributes is None else attributes,
            detection_score=(
                filled(n, np.nan, float)
                if detection_score is None
                else np.asarray(detection_score, float)
            ),
            evidence=np.zeros(n),
            **({} if modes is None else dict(zip(_MODE_FIELDS, modes, strict=True))),
        )

    def __len__(self) -> int:
        return int(self.id.shape[0])

    def select(self, index: NDArray | slice) -> TrackSet:
        """The tracks at ``index``: copies for a boolean mask or integer indices, views of these
        arrays for a slice."""
        arrays = self.__dict__
        if type(index) is np.ndarray and index.dtype.kind in "iu":
            # integer rows: the arrays of several axes gathered by take (the same arrays,
            # several times faster than indexing for a few rows), the others by indexing
            return _made(
                {
                    name: arrays[name].take(index, axis=0)
                    if name in _MATRIX_FIELDS
                    else arrays[name][index]
                    for name in self._fields()
                }
            )
        return _made({name: arrays[name][index] for name in self._fields()})

    def _fields(self) -> tuple[str, ...]:
        """The names of the arrays this set has (the IMM arrays only for IMM tracks)."""
        return _FIELDS if self.log_mu is None else _ALL_FIELDS

    def concat(self, other: TrackSet) -> TrackSet:
        """The tracks of ``self`` followed by those of ``other``, as new arrays (a copy of
        ``self`` when ``other`` has no tracks: a scan without births)."""
        if len(other) == 0 and other._fields() == self._fields():
            return self.copy()
        mine, theirs = self.__dict__, other.__dict__
        return _made({name: np.concatenate([mine[name], theirs[name]]) for name in self._fields()})

    def select_concat(self, index: NDArray[np.intp], other: TrackSet) -> TrackSet:
        """The tracks at the integer ``index`` followed by those of ``other``, as new arrays:
        ``self.select(index).concat(other)`` with one copy of the rows instead of two."""
        n = index.size
        out = {}
        mine, theirs = self.__dict__, other.__dict__
        for name in self._fields():
            a, b = mine[name], theirs[name]
            arr = np.empty((n + b.shape[0],) + a.shape[1:], np.result_type(a.dtype, b.dtype))
            np.take(a, index, axis=0, out=arr[:n])
            arr[n:] = b
            out[name] = arr
        return _made(out)

    def write_rows(self, rows: slice, part: TrackSet) -> None:
        """Write, in place, the arrays of ``part`` (a set made from this one's ``rows``, e.g.
        by :meth:`select` of the slice, whose fields some code then replaced) into those rows:
        those that are not still views of this set's arrays."""
        mine, theirs = self.__dict__, part.__dict__
        for name in self._fields():
            dst, src = mine[name], theirs[name]
            if not np.may_share_memory(dst, src):
                dst[rows] = src

    def copy(self, arrays: bool = True) -> TrackSet:
        """A copy; ``arrays=False`` shares the arrays (for a caller that assigns new ones
        instead of writing into them, as the prediction and :meth:`record_scan` do)."""
        mine = self.__dict__
        if not arrays:
            return _made({name: mine[name] for name in self._fields()})
        return _made({name: mine[name].copy() for name in self._fields()})

    def record_scan(self, hit: NDArray[np.bool_]) -> None:
        """Advance the hit/miss counters of existing tracks by one scan.

        New arrays are assigned (nothing is modified in place), so a shallow copy of a TrackSet
        taken before the scan keeps its counters.
        """
        h = hit.astype(np.int64)
        self.hits = self.hits + h
        self.misses = self.misses + (1 - h)
        self.consecutive_misses = np.where(hit, 0, self.consecutive_misses + 1)
        self.age = self.age + 1
        self.history = (self.history << np.uint64(1)) | hit.astype(np.uint64)

    def snapshot(self, time: float, layout: StateLayout = CV_2D) -> TrackList:
        """The tracks as public :class:`~tracker.types.Track` values, built on demand; their
        states have the entries of ``layout``."""
        return TrackList(self, time, layout)

    def track(self, i: int, time: float, layout: StateLayout = CV_2D) -> Track:
        """Row ``i`` as a public :class:`~tracker.types.Track` (its arrays copied)."""
        return Track(
            id=int(self.id[i]),
            status=TrackStatus(int(self.status[i])),
            time=time,
            state=self.x[i].copy(),
            covariance=self.P[i].copy(),
            hits=int(self.hits[i]),
            misses=int(self.misses[i]),
            consecutive_misses=int(self.consecutive_misses[i]),
            age=int(self.age[i]),
            score=float(self.score[i]),
            detection=int(self.detection[i]),
            birth_time=float(self.birth_time[i]),
            layout=layout,
            attributes=self.attributes[i],
            detection_score=float(self.detection_score[i]),
            evidence=float(self.evidence[i]),
            mode_probabilities=None if self.log_mu is None else np.exp(self.log_mu[i]),
        )


#: the IMM arrays of a set of IMM tracks (None otherwise)
_MODE_FIELDS = ("mode_x", "mode_P", "log_mu")
_ALL_FIELDS = tuple(f.name for f in fields(TrackSet))
_FIELDS = tuple(n for n in _ALL_FIELDS if n not in _MODE_FIELDS)
_NO_MODES = dict.fromkeys(_MODE_FIELDS)
#: the arrays of more than one axis (a row per track and more)
_MATRIX_FIELDS = frozenset(("x", "P", *_MODE_FIELDS))


def _made(arrays: dict[str, NDArray]) -> TrackSet:
    """A set of ``arrays`` (every field of a single-model set, or of an IMM set, by name)
    without the dataclass's ``__init__`` (the same fields; an operation on a set runs several
    times a scan, and its keyword arguments cost as much as its handful of rows)."""
    out = object.__new__(TrackSet)
    out.__dict__.update(_NO_MODES)
    out.__dict__.update(arrays)
    return out


class TrackList(Sequence[Track]):
    """The live tracks after a scan, as ``Tracker.step`` returns them: a sequence of
    :class:`~tracker.types.Track`, each built when it is first asked for, over arrays of the
    whole set (``ids``, ``states``, ``covariances``, ``statuses``, read-only) for callers that
    want all tracks at array speed. A scan builds no Track a caller does not ask for;
    iterating, indexing, ``len`` and ``sorted`` work as on a list."""

    def __init__(self, tracks: TrackSet, time: float, layout: StateLayout = CV_2D) -> None:
        self._set = tracks
        self.time = time
        #: the entries of every state (the motion model's state)
        self.layout = layout
        self._built: dict[int, Track] = {}
        for a in (tracks.id, tracks.x, tracks.P, tracks.status):
            a.flags.writeable = False

    @property
    def ids(self) -> NDArray[np.int64]:
        """(N,): every track's id, in increasing order."""
        return self._set.id

    @property
    def states(self) -> NDArray[np.float64]:
        """(N, d): every track's state, its entries those of :attr:`layout`."""
        return self._set.x

    @property
    def covariances(self) -> NDArray[np.float64]:
        """(N, d, d)."""
        return self._set.P

    @property
    def positions(self) -> NDArray[np.float64]:
        """(N, s): every track's position along the state's axes (x, y or x, y, z)."""
        return self._set.x.take(self.layout.position, axis=1)  # (a new array)

    @property
    def detections(self) -> NDArray[np.intp]:
        """(N,): the index in the scan of the detection that updated each track (-1: none)."""
        return self._set.detection

    @property
    def attributes(self) -> NDArray[np.object_]:
        """(N,) objects: the attributes of the detection each track last took (None: none)."""
        return self._set.attributes

    @property
    def detection_scores(self) -> NDArray[np.float64]:
        """(N,): the confidence of the detection each track last took (nan: none)."""
        return self._set.detection_score

    @property
    def evidence(self) -> NDArray[np.float64]:
        """(N,): each track's score evidence, the sum of l over its detections' scores (0
        without a score model; :attr:`TrackSet.evidence`)."""
        return self._set.evidence

    @property
    def mode_probabilities(self) -> NDArray[np.float64] | None:
        """(N, r): every track's IMM mode probabilities mu_j, in the order of the model set's
        motions (None for a single-model tracker)."""
        log_mu = self._set.log_mu
        return None if log_mu is None else np.exp(log_mu)

    @property
    def statuses(self) -> NDArray[np.int8]:
        """Every track's :class:`~tracker.types.TrackStatus` as its integer."""
        return self._set.status

    @property
    def confirmed_mask(self) -> NDArray[np.bool_]:
        """(N,) bool: which tracks are confirmed."""
        return self._set.status == CONFIRMED

    def __len__(self) -> int:
        return len(self._set)

    @overload
    def __getitem__(self, i: int) -> Track: ...

    @overload
    def __getitem__(self, i: slice) -> list[Track]: ...

    def __getitem__(self, i: int | slice) -> Track | list[Track]:
        if isinstance(i, slice):
            return [self[k] for k in range(*i.indices(len(self)))]
        n = len(self)
        k = int(i) + n if int(i) < 0 else int(i)
        if not 0 <= k < n:
            raise IndexError(f"track index {i} out of range for {n} tracks")
        if k not in self._built:
            self._built[k] = self._set.track(k, self.time, self.layout)
        return self._built[k]

    def __iter__(self) -> Iterator[Track]:
        return (self[k] for k in range(len(self)))

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Sequence) and not isinstance(other, str):
            return list(self) == list(other)
        return NotImplemented

    __hash__ = None  # type: ignore[assignment]

    def __add__(self, other: Sequence[Track]) -> list[Track]:
        return list(self) + list(other)

    def __radd__(self, other: Sequence[Track]) -> list[Track]:
        return list(other) + list(self)

    def __repr__(self) -> str:
        return f"TrackList({len(self)} tracks at t = {self.time:g} s)"
