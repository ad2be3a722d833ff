"""Path arrays (tracker.mht.table): the hypotheses' paths right-aligned in one int array give
the tuples, the ancestors N scans back and the children's paths that the tuples give."""

from __future__ import annotations

import numpy as np
import pytest

from tracker.mht.hypotheses import ancestor
from tracker.mht.table import ancestors, child_paths, joined_paths, path_array, path_tuples


def _random_paths(rng, n: int, longest: int) -> list[tuple[int, ...]]:
    return [
        tuple(int(v) for v in rng.integers(0, 50, int(rng.integers(0, longest + 1))))
        for _ in range(n)
    ]


@pytest.mark.parametrize("seed", range(20))
def test_path_arrays_equal_the_tuples(seed):
    rng = np.random.default_rng([seed, 5])
    longest = int(rng.integers(0, 5))
    paths = _random_paths(rng, int(rng.integers(0, 12)), longest)
    arr = path_array(paths)
    assert path_tuples(arr) == paths
    wide = path_array(paths, longest + 2)
    assert path_tuples(wide) == paths
    other = _random_paths(rng, 3, longest + 1)
    assert path_tuples(joined_paths([arr, path_array(other)])) == paths + other
    for n in range(5):
        assert ancestors(wide, n).tolist() == [ancestor(p, n) for p in paths]
        nodes = np.arange(100, 100 + len(paths))
        want = [(p + (v,))[-n:] if n else () for p, v in zip(paths, nodes.tolist(), strict=True)]
        assert path_tuples(child_paths(arr, nodes, n)) == want
