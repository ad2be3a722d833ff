"""The multi-frame comparison of association strategies behind ``tracker compare``.

The entry point is :func:`compare` (module :mod:`~tracker.experiments.compare.study`); the other
modules hold one step each:

==============  ==================================================================
study           ``compare(...)``: options, settings, resume, compute, merge, report
backends        where runs are computed: this process, worker processes, Dask
job             one Monte-Carlo run: simulate once, track with every strategy, score
track           one strategy over one run's frames, recorded per scan (``FrameRecord``)
metrics         the frame columns and run values of one (strategy, run)
store           the output directory: settings, run files, merged CSV files
stats           bootstrap intervals inside each metric's range, paired differences
report          summary.json and summary.md
plot            the PNG plots (matplotlib)
progress        the progress line on stderr
==============  ==================================================================

Trackers are built and stepped through the frames by :mod:`tracker.runner` (the same builder
and frame loop as ``tracker run``); see docs/architecture.md.
"""

from tracker.experiments.compare.study import CompareOutcome, compare, parse_strategies

__all__ = ["CompareOutcome", "compare", "parse_strategies"]
