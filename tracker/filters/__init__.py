"""Per-track estimation: states, motion models, measurement models and the Gaussian filters.

* :mod:`~tracker.filters.state` -- a state's entries by name (:class:`StateLayout`).
* :mod:`~tracker.filters.motion` -- motion models: constant velocity (the paper's appendix),
  constant acceleration, Singer, Ornstein-Uhlenbeck velocity, coordinated turns, combined
  blocks, a user's linear model.
* :mod:`~tracker.filters.measurement` -- H1, H2, H11, xyz, any linear H, range-bearing,
  range-azimuth-elevation.
* :mod:`~tracker.filters.gaussian` -- the Filter protocol and the (extended) Kalman filter;
  :mod:`~tracker.filters.unscented` -- the unscented one; :mod:`~tracker.filters.registry` --
  a filter by name.
* :mod:`~tracker.filters.kalman` -- batched predict / Joseph-form update.
* :mod:`~tracker.filters.pda` -- the moments of a track's mixture of alternatives (PDA).
* :mod:`~tracker.filters.imm` -- the interacting multiple model filter, batched (model set:
  :mod:`~tracker.filters.imm_models`; likelihoods: :mod:`~tracker.filters.imm_likelihood`).
* :mod:`~tracker.filters.filterpy_backend` -- the same filters through filterpy's objects.
* :mod:`~tracker.filters.steady_state` -- the closed-form steady-state P^- of the CV filter.
"""
