"""The one tracker builder of ``tracker run`` and ``tracker compare``: a
:class:`~tracker.core.Tracker` from a scenario's tracker section and an optional strategy,
given as a registered name or a variant label ``NAME:KEY=VALUE,...``
(:mod:`~tracker.runner.variants`)."""

from __future__ import annotations

import copy
from typing import Any

from tracker.association.params import AssociationParams
from tracker.config.tracker_section import TrackerSpec
from tracker.core import Tracker
from tracker.errors import InputError, did_you_mean
from tracker.runner.variants import parse_variant
from tracker.simulation.scenario import Scenario


def build_tracker(scenario: Scenario, strategy: str | None = None, **kwargs: Any) -> Tracker:
    """A Tracker configured from the scenario's tracker section (:func:`tracker_from_spec`
    with the first sensor's P_D, beta_FD, beta_NT and the gate)."""
    return tracker_from_spec(scenario.tracker, scenario.association_params(), strategy, **kwargs)


def tracker_from_spec(
    spec: TrackerSpec,
    params: AssociationParams,
    strategy: str | None = None,
    **kwargs: Any,
) -> Tracker:
    """A Tracker configured from a tracker section ``spec`` (a scenario's or a ``tracker
    track`` configuration's) with ``params``; ``strategy`` overrides its strategy (``kwargs``
    go to :class:`~tracker.core.Tracker`, e.g. ``filter_backend``).

    Strategy options: without ``strategy``, the scenario's ``tracker.options``. With a name or
    a variant ``NAME:KEY=VALUE,...``, the variant's options are added to the scenario's when
    NAME is the scenario's strategy and replace them otherwise (a bare name of another
    strategy gets that strategy's defaults). An unknown name or option raises InputError.

    Motion model and filter: the scenario's ``tracker.motion`` and ``tracker.filter``, or the
    variant's ``motion=NAME`` (a model of the scenario's ``tracker.motions``) and
    ``filter=NAME``; re-acquisition the scenario's ``tracker.reacquire`` or the variant's
    ``reacquire=true|false``.

    For a scenario ``params`` are those of the first sensor; the frame loop
    (:func:`tracker.runner.loop.track_frames`) gives every scan its sensor's.
    """
    name, options = spec.strategy, dict(spec.strategy_options)
    motion = spec.motion
    filter_name = getattr(spec, "filter", "ekf")
    reacquire = getattr(spec, "reacquire", True)
    if strategy is not None:
        variant = parse_variant(strategy, where="strategy")
        base = options if variant.name == spec.strategy else {}
        name, options = variant.name, {**base, **dict(variant.options)}
        if variant.motion is not None:
            motions = getattr(spec, "motions", {})
            if variant.motion not in motions:
                hint = did_you_mean(variant.motion, list(motions))
                raise InputError(
                    f"{strategy!r}: the scenario's tracker.motions has no model "
                    f"{variant.motion!r} (it has: {', '.join(motions) or 'none'}){hint}",
                    "strategy",
                )
            motion = motions[variant.motion]
        if variant.filter is not None:
            filter_name = variant.filter
        if variant.reacquire is not None:
            reacquire = variant.reacquire
    kwargs.setdefault("filter", filter_name)
    kwargs.setdefault("score_model", getattr(spec, "score_model", None))
    kwargs.setdefault("birth_model", getattr(spec, "birth_model", None))
    return Tracker(
        motion=motion,
        strategy=name,
        strategy_options=options,
        params=params,
        lifecycle=spec.lifecycle,
        initiation=copy.deepcopy(spec.initiation),  # an initiation may keep per-tracker memory
        start_tracks=spec.start_tracks,
        birth_gate=spec.birth_gate,
        reacquire=reacquire,
        **kwargs,
    )
