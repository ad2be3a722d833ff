"""Which assignments go wrong: a breakdown of the wrongly assigned tracks of a cell.

A track i (row) of a scenario is wrongly assigned when the optimal assignment gives it a
measurement j != i (its own measurement is i). Each wrong track is counted in three groups,
each of which adds up to the cell's number of errors:

* ``dimension``: the dimension of the chosen pair (i, j) and of the true pair (i, i),
  chosen/true: "1/1", "1/2", "2/1", "2/2" (all "2/2" in the 2-D tables);
* ``parity``: whether j has the same parity as i ("same", "different"); the paper's odd
  (1-based) indices are the 0-based even ones, so the parity is the same in either numbering;
* ``rank``: the rank of the true pair's distance d_ii among the distances d_i1 ... d_iN of
  the track's row (1 + the number of smaller ones): "1" (the true measurement was the nearest
  and the assignment still took another), "2", "3", ">3".

Between two cells solved on the same scenarios (d2_Maha and d2_AssoLL; in the mixed tables also
d2_AssoLL and d2_AssoLL - n ln 2pi), the confusion counts the tracks wrong under the first
distance only, under the second only, and under both; the first's errors are first only + both,
the second's second only + both.

Everything is vectorised over the scenarios of a block and the tracks: no loop over pairs.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from tracker.experiments.paper.cells import MIXED, PER_MEASUREMENT, PER_PAIR, Cell

DIMENSION = ("1/1", "1/2", "2/1", "2/2")
PARITY = ("same", "different")
RANK = ("1", "2", "3", ">3")
#: The groups of a cell's breakdown and their classes, in the order of :func:`wrong_counts`.
GROUPS: dict[str, tuple[str, ...]] = {"dimension": DIMENSION, "parity": PARITY, "rank": RANK}
N_COUNTS = sum(len(v) for v in GROUPS.values())
CONFUSION = ("first_only", "second_only", "both")


def pair_dimensions(n: int, measurement: str, reading: str = PER_PAIR) -> NDArray[np.int64]:
    """Dimension (1 or 2) of the measurement model of every pair (track i, measurement j),
    ``(n, n)``: 2 for H1 and H2; mixed "H1+H11", per-pair reading: 1 where i and j are both odd
    (1-based), per-measurement reading: 1 where j is odd, whatever i."""
    dims = np.full((n, n), 2, dtype=np.int64)
    if measurement != MIXED:
        return dims
    if reading == PER_PAIR:
        dims[::2, ::2] = 1
    elif reading == PER_MEASUREMENT:
        dims[:, ::2] = 1
    else:
        raise ValueError(f"unknown reading {reading!r}")
    return dims


def true_ranks(mat: NDArray[np.float64], n: int) -> NDArray[np.int64]:
    """Rank of d_ii in row i of each leading n x n problem of ``mat (B, N, N)``: ``(B, n)``,
    1 + the number of columns j of the row with d_ij < d_ii."""
    sub = mat[:, :n, :n]
    diag = np.diagonal(sub, axis1=1, axis2=2)
    return 1 + np.count_nonzero(sub < diag[:, :, None], axis=2)


def wrong_counts(
    cols: NDArray[np.int64], ranks: NDArray[np.int64], dims: NDArray[np.int64]
) -> NDArray[np.int64]:
    """Counts of the wrongly assigned tracks by class, ``(N_COUNTS,)`` in the order of
    :data:`GROUPS` (dimension, parity, rank), from the assignments ``cols (B, n)`` (row i takes
    column ``cols[b, i]``), the true pairs' ranks ``(B, n)`` and the pairs' dimensions
    ``(n, n)``."""
    n = cols.shape[1]
    rows = np.broadcast_to(np.arange(n), cols.shape)
    wrong = cols != rows
    i = rows[wrong]
    j = cols[wrong]
    chosen = dims[i, j]
    true = dims[i, i]
    dimension = np.bincount(2 * (chosen - 1) + (true - 1), minlength=4)
    same = np.count_nonzero((j - i) % 2 == 0)
    rank = np.bincount(np.minimum(ranks[wrong], 4) - 1, minlength=4)
    return np.concatenate([dimension, [same, i.size - same], rank]).astype(np.int64)


def confusion_counts(cols_a: NDArray[np.int64], cols_b: NDArray[np.int64]) -> NDArray[np.int64]:
    """Tracks wrong under assignment a only, under b only, and under both: ``(3,)``."""
    rows = np.arange(cols_a.shape[1])
    wa = cols_a != rows
    wb = cols_b != rows
    both = np.count_nonzero(wa & wb)
    return np.array(
        [np.count_nonzero(wa) - both, np.count_nonzero(wb) - both, both], dtype=np.int64
    )


def confusion_pairs(cells: Sequence[Cell]) -> list[tuple[int, int]]:
    """Index pairs (first, second) of the cells compared by the confusion: for every table,
    N, measurement and reading, d2_Maha with d2_AssoLL, and d2_AssoLL with d2_AssoLL - n ln
    2pi where both are among ``cells``."""
    index = {c: k for k, c in enumerate(cells)}
    pairs = []
    for k, c in enumerate(cells):
        for first, second in (("maha", "asso-ll"), ("asso-ll", "asso-ll-no-2pi")):
            if c.distance != first:
                continue
            other = Cell(c.table, c.n_tracks, c.measurement, second, c.reading)
            if other in index:
                pairs.append((k, index[other]))
    return sorted(pairs)
