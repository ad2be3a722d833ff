"""The single-scan association experiment of the paper's section "Comparison of distances".

For every scenario, N ground-truth states are drawn uniformly in the state volume; every track i
gets a predicted estimate xhat_i ~ N(xi_i, P_i^-) and a measurement z_i ~ N(H xi_i, R_i). The
N x N matrix of a distance between predicted tracks (rows) and measurements (columns) goes to an
exact solver of the linear assignment problem; the correct assignment rate is the fraction of
tracks assigned their own measurement, averaged over all scenarios of a batch. The paper's four
tables (42 cells) are reproduced. docs/paper.md describes the model and its open choices.

One job per module, each built on the library (docs/architecture.md, "Layers"):

* :mod:`~tracker.experiments.paper.cells` -- the 42 table cells and the published values;
* :mod:`~tracker.experiments.paper.settings` -- :class:`PaperSettings`, validated;
* :mod:`~tracker.experiments.paper.draws` -- a block's random numbers (the covariance samplers
  of :mod:`tracker.simulation.covariance`);
* :mod:`~tracker.experiments.paper.inputs` -- predicted states and measurements per model (the
  steady state of :mod:`tracker.filters.steady_state`);
* :mod:`~tracker.experiments.paper.matrices` -- distance matrices
  (:func:`tracker.association.distances.pair_distances`), the mixed H1 + H11 rule of either
  reading;
* :mod:`~tracker.experiments.paper.counting` -- correct assignments
  (:mod:`tracker.association.batch_assignment`);
* :mod:`~tracker.experiments.paper.breakdown` -- the wrong assignments by class (pair
  dimension, parity, rank of the true pair) and the confusion of two distances;
* :mod:`~tracker.experiments.paper.run` -- blocks, batches, worker processes;
* :mod:`~tracker.experiments.paper.results` and :mod:`~tracker.experiments.paper.tables` --
  per-cell rates, JSON records, the printed tables;
* :mod:`~tracker.experiments.paper.plots` -- the paper's three figures (matplotlib).

The ``tracker paper`` sub-command is :mod:`tracker.commands.paper`. Timing of the paper-scale
run (10 batches x 10,000 scenarios, all 42 cells)::

    python benchmarks/bench_paper.py --workers 2
"""

import importlib
from typing import Any

#: The package's names and the module of each, imported on first use (``import
#: tracker.experiments.paper.settings``, as ``tracker --help`` does, then costs nothing more).
_EXPORTS = {
    "PAPER_VALUES": "cells",
    "Cell": "cells",
    "table_cells": "cells",
    "CellResult": "results",
    "PaperResults": "results",
    "run_block": "run",
    "run_experiment": "run",
    "PaperSettings": "settings",
    "format_tables": "tables",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
