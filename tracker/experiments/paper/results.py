"""Results of the experiment: per-cell rates from the counts of correct assignments, and the
breakdown of the wrong ones (:mod:`tracker.experiments.paper.breakdown`)."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tracker.experiments.paper.breakdown import CONFUSION, GROUPS, confusion_pairs
from tracker.experiments.paper.cells import PER_PAIR, Cell
from tracker.experiments.paper.settings import PaperSettings


def cell_fields(cell: Cell) -> dict[str, Any]:
    """The fields naming a cell in the JSON records; ``reading`` only for a mixed cell of the
    other reading (a record without it is of the paper's reading)."""
    d: dict[str, Any] = {
        "table": cell.table,
        "covariance": cell.covariance,
        "n_tracks": cell.n_tracks,
        "measurement": cell.measurement,
        "distance": cell.distance,
    }
    if cell.reading != PER_PAIR:
        d["reading"] = cell.reading
    return d


@dataclass(frozen=True)
class CellResult:
    """Result of one table cell: rates are fractions in [0, 1]."""

    cell: Cell
    correct_rate: float
    batch_std: float
    batch_rates: tuple[float, ...]

    @property
    def paper_percent(self) -> float | None:
        """The published rate of the cell in percent (None where the paper has none)."""
        return self.cell.paper_percent

    @property
    def difference_pp(self) -> float | None:
        """Reproduced minus published, in percentage points."""
        p = self.paper_percent
        return None if p is None else 100.0 * self.correct_rate - p

    def record(self) -> dict[str, Any]:
        """The cell's JSON record: its fields, the correct-assignment rate and the batch standard
        deviation."""
        return {
            **cell_fields(self.cell),
            "correct_rate": self.correct_rate,
            "batch_std": self.batch_std,
        }


@dataclass(frozen=True)
class CellBreakdown:
    """The wrong assignments of one cell over all batches: ``tracks`` = scenarios x N,
    ``errors`` = wrongly assigned tracks, ``counts`` group -> class -> tracks (every group adds
    up to ``errors``; :data:`tracker.experiments.paper.breakdown.GROUPS`)."""

    cell: Cell
    tracks: int
    errors: int
    counts: dict[str, dict[str, int]]

    def share(self, group: str, name: str) -> float:
        """Fraction of the errors in a class (0 without errors)."""
        return self.counts[group][name] / self.errors if self.errors else 0.0

    def record(self) -> dict[str, Any]:
        """The breakdown's JSON record: the cell's fields, tracks, errors and the error counts by
        class."""
        return {
            **cell_fields(self.cell),
            "tracks": self.tracks,
            "errors": self.errors,
            **self.counts,
        }


@dataclass(frozen=True)
class Confusion:
    """Tracks wrong under the ``first`` cell's distance only, the ``second``'s only, and both
    (same scenarios, same N, measurement and reading)."""

    first: Cell
    second: Cell
    tracks: int
    first_only: int
    second_only: int
    both: int

    def record(self) -> dict[str, Any]:
        """The confusion's JSON record: the cells' fields, the two distances and the three
        counts."""
        d = cell_fields(self.first)
        del d["distance"]
        return {
            **d,
            "first": self.first.distance,
            "second": self.second.distance,
            "tracks": self.tracks,
            "first_only": self.first_only,
            "second_only": self.second_only,
            "both": self.both,
        }


@dataclass(frozen=True)
class PaperResults:
    """Everything one ``tracker paper`` run produced: settings, the cells' results and, with the
    breakdown, its classes and the confusions between distances."""

    settings: PaperSettings
    cells: tuple[CellResult, ...]
    elapsed_s: float = 0.0
    workers: int = 1
    solver: str = ""
    #: With the breakdown: one per cell, in the order of ``cells``; and the cell pairs.
    breakdown: tuple[CellBreakdown, ...] = ()
    confusion: tuple[Confusion, ...] = ()

    def to_json(self) -> dict[str, Any]:
        """The run as the JSON that ``tracker paper --json`` writes."""
        out: dict[str, Any] = {
            "settings": self.settings.to_dict(),
            "results": [c.record() for c in self.cells],
        }
        if self.breakdown:
            out["breakdown"] = [b.record() for b in self.breakdown]
            out["confusion"] = [c.record() for c in self.confusion]
        return out


def summarise(
    settings: PaperSettings,
    cells: Sequence[Cell],
    counts: NDArray[np.int64],
    elapsed: float = 0.0,
    workers: int = 1,
    solver: str = "",
) -> PaperResults:
    """Per-cell mean and batch standard deviation from counts ``(batches, cells)``."""
    results = []
    for k, cell in enumerate(cells):
        rates = counts[:, k] / (settings.scenarios_per_batch * cell.n_tracks)
        std = float(np.std(rates, ddof=1)) if len(rates) > 1 else 0.0
        results.append(CellResult(cell, float(rates.mean()), std, tuple(float(r) for r in rates)))
    return PaperResults(settings, tuple(results), elapsed, workers, solver)


def with_breakdown(
    results: PaperResults,
    correct: NDArray[np.int64],
    wrong: NDArray[np.int64],
    confusion: NDArray[np.int64],
) -> PaperResults:
    """``results`` with the breakdown: ``correct (cells,)``, ``wrong (cells, N_COUNTS)`` and
    ``confusion (pairs, 3)``, counts summed over all batches
    (:func:`tracker.experiments.paper.run.run_block_counts`)."""
    s = results.settings
    cells = [c.cell for c in results.cells]
    per_cell = []
    for k, cell in enumerate(cells):
        tracks = s.batches * s.scenarios_per_batch * cell.n_tracks
        errors = tracks - int(correct[k])
        counts: dict[str, dict[str, int]] = {}
        at = 0
        for group, names in GROUPS.items():
            counts[group] = {name: int(wrong[k, at + q]) for q, name in enumerate(names)}
            at += len(names)
        per_cell.append(CellBreakdown(cell, tracks, errors, counts))
    pairs = []
    for p, (a, b) in enumerate(confusion_pairs(cells)):
        first_only, second_only, both = (int(v) for v in confusion[p])
        tracks = per_cell[a].tracks
        pairs.append(Confusion(cells[a], cells[b], tracks, first_only, second_only, both))
    assert len(CONFUSION) == confusion.shape[1]
    return dataclasses.replace(results, breakdown=tuple(per_cell), confusion=tuple(pairs))
