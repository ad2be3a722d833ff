"""The registry of association strategies: names selectable in the API, scenario files and the CLI.

The built-in strategies are listed here, not registered as a side effect of importing their
modules. A strategy is a frozen dataclass whose fields are its options (each checked in its
``__post_init__``, :mod:`tracker.association.options`), so that the names of the options are
known without building one and every bad option is an :class:`~tracker.errors.OptionError`
naming its key. :func:`register_strategy` adds a strategy of one's own: a dataclass in the same
way, or any callable returning an :class:`~tracker.association.strategy.AssociationStrategy`.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
from collections.abc import Callable, Mapping

from tracker.association.strategy import AssociationStrategy
from tracker.errors import InputError, OptionError, did_you_mean, shown

StrategyFactory = Callable[..., AssociationStrategy]

# The built-in strategies by "module:class". A module is imported when its strategy is first
# asked for, so that ``import tracker`` does not pay for the MHT's and JPDA's modules when a
# program uses neither (tracker/__init__.py resolves its names of them in the same way).
_BUILT_IN: dict[str, str] = {
    "gnn-maha": "tracker.association.gnn:GnnMahalanobis",
    "gnn-assoll": "tracker.association.assoll:GnnAssoLL",
    "mht": "tracker.mht.strategy:MhtStrategy",
    "jpda": "tracker.association.jpda_strategy:JpdaStrategy",
}
_REGISTRY: dict[str, StrategyFactory | str] = dict(_BUILT_IN)


def _resolved(name: str) -> StrategyFactory:
    """The factory registered under ``name``, importing a built-in one's module on first use."""
    entry = _REGISTRY[name]
    if isinstance(entry, str):
        module, _, attr = entry.partition(":")
        entry = getattr(importlib.import_module(module), attr)
        _REGISTRY[name] = entry
    return entry


def register_strategy(name: str, factory: StrategyFactory) -> None:
    """Make a strategy selectable by ``name`` in the API, scenario files and the CLI."""
    if not isinstance(name, str) or not name:
        raise InputError(f"a strategy name must be a non-empty string, got {name!r}", "name")
    if not callable(factory):
        raise InputError(f"the factory of {name!r} is not callable: {factory!r}", "factory")
    _REGISTRY[name] = factory


def strategy_names() -> list[str]:
    """The names of every selectable strategy (built in and registered), sorted."""
    return sorted(_REGISTRY)


def _factory(name: str, where: str) -> StrategyFactory:
    try:
        return _resolved(name)
    except (KeyError, TypeError):
        hint = did_you_mean(str(name), list(_REGISTRY))
        raise InputError(
            f"unknown strategy {shown(name)} (known: {', '.join(strategy_names())}){hint}", where
        ) from None


def option_names(name: str, where: str = "strategy") -> list[str] | None:
    """The options of strategy ``name`` (the fields of its dataclass, or its factory's keyword
    parameters); None when its factory accepts any keyword."""
    factory = _factory(name, where)
    if isinstance(factory, type) and dataclasses.is_dataclass(factory):
        return [f.name for f in dataclasses.fields(factory) if f.init]
    params = inspect.signature(factory).parameters.values()
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params):
        return None
    return [p.name for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]


def make_strategy(
    name: str, where: str = "strategy", options: Mapping[str, object] | None = None, **kw: object
) -> AssociationStrategy:
    """The strategy registered under ``name`` with ``options`` (a mapping, or keywords).

    An unknown name or option raises InputError (with a did-you-mean); a bad value raises the
    strategy's OptionError, whose ``key`` names the option.
    """
    factory = _factory(name, where)
    opts = {**(options or {}), **kw}
    known = option_names(name, where)
    if known is not None:
        for key in opts:
            if key not in known:
                hint = did_you_mean(str(key), known)
                raise OptionError(
                    f"unknown option {shown(key)} for strategy {name!r} "
                    f"(known: {', '.join(known) or 'none'}){hint}",
                    str(key),
                )
    try:
        return factory(**opts)
    except TypeError as exc:  # a user factory's own signature check
        raise InputError(f"bad options for strategy {name!r}: {exc}", where) from None
