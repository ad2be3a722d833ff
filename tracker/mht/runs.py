"""Index arithmetic over runs: segments of a flat array given by their starts and lengths,
and positions within runs of equal labels (the flat arrays of a scan's hypotheses and
children)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def ranges(starts: NDArray[np.intp], lengths: NDArray[np.intp]) -> NDArray[np.intp]:
    """The indices ``starts[i], ..., starts[i] + lengths[i] - 1`` of every segment ``i``,
    concatenated."""
    ends = np.cumsum(lengths)
    total = int(ends[-1]) if ends.size else 0
    return np.repeat(starts - (ends - lengths), lengths) + np.arange(total)


def within(lengths: NDArray[np.intp]) -> NDArray[np.intp]:
    """Per item of consecutive segments of ``lengths`` its position in its segment (0, 1, ...
    for each segment, concatenated)."""
    return ranges(np.zeros(lengths.size, np.intp), lengths)


def run_starts(labels: NDArray[np.intp]) -> NDArray[np.intp]:
    """Where each run of equal consecutive ``labels`` starts (``labels`` not empty)."""
    return np.flatnonzero(np.r_[True, labels[1:] != labels[:-1]])


def rank_in_run(labels: NDArray[np.intp]) -> NDArray[np.intp]:
    """Per item, how many items of its run of equal consecutive ``labels`` come before it."""
    n = labels.size
    if n == 0:
        return np.zeros(0, np.intp)
    start = run_starts(labels)
    return np.arange(n) - np.repeat(start, np.diff(np.r_[start, n]))


def rank_in_group(labels: NDArray[np.intp]) -> NDArray[np.intp]:
    """Per item, how many earlier items have its label."""
    order = np.argsort(labels, kind="stable")
    rank = np.empty(labels.size, np.intp)
    rank[order] = rank_in_run(labels[order])
    return rank


def sorted_unique(a: NDArray) -> NDArray:
    """``np.unique(a)`` of an integer array: its distinct values in increasing order, from one
    sort and a comparison of neighbours (numpy's unique hashes them first, several times
    slower at a scan's tens of thousands of values); other dtypes by ``np.unique`` itself."""
    a = np.asarray(a)
    if a.dtype.kind not in "iub":
        return np.unique(a)
    s = np.sort(a, axis=None)
    if s.size < 2:
        return s
    keep = np.empty(s.size, bool)
    keep[0] = True
    np.not_equal(s[1:], s[:-1], out=keep[1:])
    return s[keep]
