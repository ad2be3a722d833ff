"""A failed ``Tracker.step`` changes nothing (docs/reliability.md): the step is made to fail at
each of its parts in turn (after the part has done its work, the harshest case), under every
strategy, both track logics and both initiations; the scan is then repeated, and every later
scan must give what a tracker that never saw the failed call gives, bit for bit.
"""

from __future__ import annotations

import contextlib

import numpy as np
import pytest

from tracker import AssociationParams, Detection, Tracker
from tracker.lifecycle.history import HistoryLogic
from tracker.lifecycle.one_point import OnePointInitiation
from tracker.lifecycle.score import ScoreLogic
from tracker.lifecycle.two_point import TwoPointInitiation

PARAMS = AssociationParams(p_d=0.9, beta_fd=1e-5, beta_nt=1e-5)
STRATEGIES = ("gnn-maha", "gnn-assoll", "mht", "jpda")
FAILED_SCANS = (1, 3)  # the two-point initiation pairs at 1; every target is held by 3


class Injected(RuntimeError):
    """The failure put into a step."""


def scans(seed: int = 4) -> list[tuple[float, list[Detection]]]:
    """Eight scans of three targets (two of them close) with misses and clutter."""
    rng = np.random.default_rng(seed)
    R = np.diag([4.0, 4.0])
    out = []
    for k in range(8):
        t = float(k)
        truth = [(10.0 * t, 0.0), (10.0 * t, 12.0), (300.0 - 8.0 * t, 200.0 + 5.0 * t)]
        dets = [
            Detection.make(np.array(p) + rng.normal(0.0, 2.0, 2), R)
            for p in truth
            if rng.random() < 0.9
        ]
        dets += [Detection.make(rng.uniform(-200.0, 500.0, 2), R) for _ in range(2)]
        out.append((t, dets))
    return out


def make_tracker(strategy: str, logic: str, initiation: str) -> Tracker:
    lifecycle = ScoreLogic.from_params(PARAMS) if logic == "score" else HistoryLogic()
    init = (
        TwoPointInitiation(max_speed=40.0, position_std=10.0)
        if initiation == "two-point"
        else OnePointInitiation(velocity_std=15.0)
    )
    return Tracker(strategy=strategy, params=PARAMS, lifecycle=lifecycle, initiation=init)


def outputs(tracks) -> list[tuple]:
    """Everything a step returns, as comparable values."""
    return [
        (t.id, t.status, t.state.tobytes(), t.covariance.tobytes(), t.hits, t.misses)
        for t in tracks
    ]


def parts(tracker: Tracker):
    """(name, object, attribute) of every part of a step that may raise after it has run."""
    return [
        ("prediction", tracker.filter, "predict"),
        ("confirmed tracks' hypotheses", tracker.hypotheses, "plan"),
        ("tentative tracks", tracker, "_tentative"),
        ("births", tracker, "_births"),
        ("initiation", tracker.initiation, "initiate"),
        ("update", tracker, "_update"),
        ("track logic", tracker.lifecycle, "update"),
    ]


@contextlib.contextmanager
def failing_after(owner, name: str):
    """``owner.name`` runs, then raises :class:`Injected` (patched on the class, so that
    frozen dataclasses and bound methods alike are reached)."""
    cls = owner if isinstance(owner, type) else type(owner)
    original = getattr(cls, name)

    def broken(self, *args, **kwargs):
        original(self, *args, **kwargs)
        raise Injected(name)

    setattr(cls, name, broken)
    try:
        yield
    finally:
        setattr(cls, name, original)


@pytest.mark.parametrize("initiation", ["one-point", "two-point"])
@pytest.mark.parametrize("logic", ["history", "score"])
@pytest.mark.parametrize("strategy", STRATEGIES)
def test_a_step_failing_at_any_part_changes_nothing(strategy, logic, initiation):
    data = scans()
    reference = make_tracker(strategy, logic, initiation)
    want = [outputs(reference.step(t, d)) for t, d in data]
    assert all(want[k] for k in range(2, len(data)))  # tracks to compare
    names = [p for p, _, _ in parts(make_tracker(strategy, logic, initiation))]
    failed_in = set()
    for failed in FAILED_SCANS:
        for part in names:
            tracker = make_tracker(strategy, logic, initiation)
            got = []
            for k, (t, d) in enumerate(data):
                if k == failed:
                    owner, name = next((o, n) for p, o, n in parts(tracker) if p == part)
                    try:
                        with failing_after(owner, name):
                            tracker.step(t, d)  # a part a scan does not reach: no failure
                    except Injected:
                        failed_in.add(part)
                        got.append(outputs(tracker.step(t, d)))  # the scan again
                        continue
                    got.append(outputs(tracker.state.snapshot(t, tracker.layout)))
                    continue
                got.append(outputs(tracker.step(t, d)))
            assert got == want, f"scan {failed}: a failure in {part}"
    assert failed_in == set(names)  # every part failed in one of the scans


def test_a_failed_step_keeps_a_two_point_memory():
    """The issue's case: a score logic that refuses beta_FD = 0 after the births, with a
    two-point initiation: repeating the scan with good params starts the track on time."""
    data = scans()
    bad = AssociationParams(p_d=0.9, beta_fd=0.0, beta_nt=1e-5)
    reference = make_tracker("gnn-maha", "score", "two-point")
    want = [outputs(reference.step(t, d)) for t, d in data]
    tracker = make_tracker("gnn-maha", "score", "two-point")
    got = []
    for k, (t, d) in enumerate(data):
        if k == 1:
            pending = tracker.initiation.pending  # type: ignore[attr-defined]
            with pytest.raises(Exception, match="beta_fd"):
                tracker.step(t, d, params=bad)
            assert tracker.initiation.pending == pending  # type: ignore[attr-defined]
        got.append(outputs(tracker.step(t, d)))
    assert got == want
