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
  (:func:`tracker.association.distances.pair_distances`), the mixed H1 + H11 rule;
* :mod:`~tracker.experiments.paper.counting` -- correct assignments
  (:mod:`tracker.association.batch_assignment`);
* :mod:`~tracker.experiments.paper.run` -- blocks, batches, worker processes;
* :mod:`~tracker.experiments.paper.results` and :mod:`~tracker.experiments.paper.tables` --
  per-cell rates, JSON records, the printed tables;
* :mod:`~tracker.experiments.paper.plots` -- the paper's three figures (matplotlib).

The ``tracker paper`` sub-command is :mod:`tracker.commands.paper`. Timing of the paper-scale
run (10 batches x 10,000 scenarios, all 42 cells)::

    python benchmarks/bench_paper.py --workers 2
"""

from tracker.experiments.paper.cells import PAPER_VALUES, Cell, table_cells
from tracker.experiments.paper.results import CellResult, PaperResults
from tracker.experiments.paper.run import run_block, run_experiment
from tracker.experiments.paper.settings import PaperSettings
from tracker.experiments.paper.tables import format_tables

__all__ = [
    "PAPER_VALUES",
    "Cell",
    "CellResult",
    "PaperResults",
    "PaperSettings",
    "format_tables",
    "run_block",
    "run_experiment",
    "table_cells",
]
