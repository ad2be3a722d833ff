"""Results of the experiment: per-cell rates from the counts of correct assignments."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tracker.experiments.paper.cells import Cell
from tracker.experiments.paper.settings import PaperSettings


@dataclass(frozen=True)
class CellResult:
    """Result of one table cell: rates are fractions in [0, 1]."""

    cell: Cell
    correct_rate: float
    batch_std: float
    batch_rates: tuple[float, ...]

    @property
    def paper_percent(self) -> float | None:
        return self.cell.paper_percent

    @property
    def difference_pp(self) -> float | None:
        """Reproduced minus published, in percentage points."""
        p = self.paper_percent
        return None if p is None else 100.0 * self.correct_rate - p

    def record(self) -> dict[str, Any]:
        return {
            "table": self.cell.table,
            "covariance": self.cell.covariance,
            "n_tracks": self.cell.n_tracks,
            "measurement": self.cell.measurement,
            "distance": self.cell.distance,
            "correct_rate": self.correct_rate,
            "batch_std": self.batch_std,
        }


@dataclass(frozen=True)
class PaperResults:
    settings: PaperSettings
    cells: tuple[CellResult, ...]
    elapsed_s: float = 0.0
    workers: int = 1
    solver: str = ""

    def to_json(self) -> dict[str, Any]:
        return {
            "settings": self.settings.to_dict(),
            "results": [c.record() for c in self.cells],
        }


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
