"""popcount_last (tracker.lifecycle.history): set bits among the last n scans of a history,
against Python's bin(x).count("1"), with numpy's bitwise_count and with the 16-bit table."""

from __future__ import annotations

import numpy as np
import pytest

from tracker.lifecycle import history


@pytest.mark.parametrize("fallback", [False, True])
def test_popcount_last_equals_python_count(fallback, monkeypatch):
    if fallback:
        monkeypatch.setattr(history, "_BITWISE_COUNT", None)
    rng = np.random.default_rng(5)
    h = rng.integers(0, 2**63, 200, dtype=np.uint64) * np.uint64(2) + rng.integers(
        0, 2, 200, dtype=np.uint64
    )
    h[:3] = [0, 2**64 - 1, 2**63]
    for n in (1, 3, 4, 15, 16, 17, 33, 63, 64):
        expected = [bin(int(v) & ((1 << n) - 1)).count("1") for v in h]
        got = history.popcount_last(h, n)
        assert got.dtype == np.int64
        np.testing.assert_array_equal(got, expected)
