"""A user-registered strategy runs through Tracker and tracker compare; the Joseph form of the
update where it differs from (I - K H) P."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import tracker.strategies as strategies
from tracker import Detection, GnnMahalanobis, Tracker, register_strategy
from tracker.errors import InputError
from tracker.experiments.compare.study import compare
from tracker.filters import kalman
from tracker.linalg import cholesky_lower, solve_lower

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


@dataclass(frozen=True)
class Nearest(GnnMahalanobis):
    """A user's strategy: gnn-maha under another name, with one option of its own."""

    label: str = "mine"


@pytest.fixture
def registered(monkeypatch):
    monkeypatch.setattr(strategies, "_REGISTRY", dict(strategies._REGISTRY))
    register_strategy("nearest", Nearest)
    return "nearest"


def test_a_registered_strategy_tracks_through_the_tracker(registered):
    """Registered by name, with its own option: the same tracks as the strategy it wraps."""
    rng = np.random.default_rng(2)
    R = 4.0 * np.eye(2)
    scans = [
        [Detection.make([5.0 * k + 30.0 * j, 2.0 * j] + rng.normal(0, 2, 2), R) for j in range(3)]
        for k in range(8)
    ]
    mine = Tracker(strategy=registered, strategy_options={"label": "x"})
    theirs = Tracker(strategy="gnn-maha")
    assert isinstance(mine.strategy, Nearest) and mine.strategy.label == "x"
    for k, scan in enumerate(scans):
        a, b = mine.step(float(k), scan), theirs.step(float(k), scan)
    np.testing.assert_array_equal(a.ids, b.ids)
    np.testing.assert_array_equal(a.states, b.states)
    with pytest.raises(InputError, match="factory"):
        register_strategy("broken", 3)  # type: ignore[arg-type]


def test_a_registered_strategy_runs_in_tracker_compare(registered, tmp_path):
    """`tracker compare` with the registered name and its option next to gnn-maha, on the same
    detections: the same per-frame metrics."""
    out = tmp_path / "study"
    compare(
        SCENARIOS / "crossing.yaml",
        f"{registered}:label=y,gnn-maha",
        1,
        out,
        plots=False,
        quiet=True,
    )
    with open(out / "metrics.csv") as f:
        rows = list(csv.DictReader(f))
    by = {}
    for row in rows:
        by.setdefault(row["strategy"], []).append(row)
    assert set(by) == {f"{registered}:label=y", "gnn-maha"}
    mine, theirs = by[f"{registered}:label=y"], by["gnn-maha"]
    assert len(mine) == len(theirs) > 0
    for a, b in zip(mine, theirs, strict=True):
        assert {k: v for k, v in a.items() if k != "strategy"} == {
            k: v for k, v in b.items() if k != "strategy"
        }


@pytest.mark.parametrize("n", [1, 2, 3])
@pytest.mark.parametrize("factored", [False, True])
def test_the_joseph_form_keeps_a_precise_measurement_where_i_minus_kh_loses_it(n, factored):
    """A vague prior (variance 1e8) and a precise measurement (variance 1e-8) of n position
    entries: in floating point K H = 1 exactly, so (I - K H) P leaves variance 0, while the
    Joseph form (I - K H) P (I - K H)^T + K R K^T keeps the posterior variance
    P R / (P + R) ~ R of the closed form (and a positive definite covariance)."""
    d = 6
    P = np.diag([1e8] * d)[None]
    x = np.zeros((1, d))
    H = np.eye(n, d)[None]
    R = 1e-8 * np.eye(n)[None]
    z = np.full((1, n), 3.0)
    dz = z - x[:, :n]
    if factored:
        L = cholesky_lower(H @ P @ np.swapaxes(H, -1, -2) + R)
        x_new, P_new = kalman.update_factored(x, P, H, R, L, solve_lower(L, dz))
    else:
        x_new, P_new = kalman.update(x, P, dz, H, R)
    exact = 1e8 * 1e-8 / (1e8 + 1e-8)
    np.testing.assert_allclose(np.diag(P_new[0])[:n], exact, rtol=1e-6)
    np.testing.assert_allclose(np.diag(P_new[0])[n:], 1e8, rtol=1e-12)
    np.testing.assert_allclose(x_new[0, :n], 3.0, rtol=1e-12)
    assert np.all(np.linalg.eigvalsh(P_new[0]) > 0)


def test_the_mht_and_jpda_modules_load_on_first_use():
    """``import tracker`` leaves the MHT's and JPDA's modules unloaded; naming a strategy, or
    ``tracker.MhtStrategy``, loads the module and gives its class."""
    import subprocess
    import sys

    probe = (
        "import sys, tracker\n"
        "heavy = lambda: sorted(m for m in sys.modules if m.startswith(('tracker.mht', "
        "'tracker.association.jpda')))\n"
        "print(heavy())\n"
        "s = tracker.make_strategy('jpda')\n"
        "print(type(s).__module__, 'tracker.association.jpda_strategy' in heavy())\n"
        "from tracker.mht.strategy import MhtStrategy\n"
        "print(tracker.MhtStrategy is MhtStrategy, type(tracker.make_strategy('mht')).__name__)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True
    ).stdout.splitlines()
    assert out == [
        "[]",
        "tracker.association.jpda_strategy True",
        "True MhtStrategy",
    ]
    with pytest.raises(AttributeError, match="no attribute 'Nope'"):
        import tracker

        _ = tracker.Nope  # type: ignore[attr-defined]
