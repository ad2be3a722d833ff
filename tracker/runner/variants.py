"""Strategy variants: ``NAME`` or ``NAME:KEY=VALUE,KEY=VALUE``, the strategies that
:func:`~tracker.runner.build.build_tracker` accepts and ``tracker compare --strategies`` lists.

``tracker compare --strategies gnn-assoll,gnn-assoll:log_det=false,mht:max_hypotheses=1`` compares
three trackers: each entry is a registered strategy name, optionally followed by ``:`` and its
options. In the comma-separated list, an entry that holds ``=`` but no ``:`` continues the
options of the entry before it, so ``gnn-assoll:log_det=false,dim_term=false`` is one variant
with two options (a strategy name never holds ``=``).

Values: ``true`` / ``false`` (any case) are booleans, ``none`` / ``null`` is None, whole numbers
are integers, other numbers floats, anything else a string. The variant's label (its name in the
outputs) is its canonical text, ``NAME:KEY=VALUE,...`` with the keys in the order given.

A variant's options are added to the scenario's ``tracker.options`` when the scenario's strategy
is the same name, and replace them otherwise; a bare name gets the scenario's options for its own
strategy, the defaults for any other (:func:`~tracker.runner.build.build_tracker`).

Three keys are the tracker's, not the strategy's, so that one study compares motion models,
filters and the engine's re-acquisition on the same detections as it compares strategies:
``motion=NAME`` takes the motion model of that name from the scenario's ``tracker.motions``
(docs/scenarios.md), ``filter=ekf|ukf`` the filter, and ``reacquire=true|false`` replaces the
scenario's ``tracker.reacquire`` (docs/lifecycle.md, "Re-acquisition"):
``gnn-assoll:motion=cv,gnn-assoll:motion=ct,filter=ukf,gnn-assoll:reacquire=false``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from tracker.errors import InputError
from tracker.filters.registry import FILTER_NAMES
from tracker.strategies import make_strategy, option_names, strategy_names

WHERE = "--strategies"

#: The keys of a variant that configure the tracker rather than its strategy.
TRACKER_KEYS = ("motion", "filter", "reacquire")


@dataclass(frozen=True)
class Variant:
    """One compared tracker: a registered strategy name and the options given to it, and the
    scenario's motion model (by its name in ``tracker.motions``), filter and re-acquisition it
    uses (None: the scenario's ``tracker.motion``, ``tracker.filter`` and
    ``tracker.reacquire``)."""

    name: str
    options: tuple[tuple[str, Any], ...] = ()
    motion: str | None = None
    filter: str | None = None
    reacquire: bool | None = None

    @property
    def label(self) -> str:
        """The variant as it is written on the command line and in results: ``NAME`` or
        ``NAME:KEY=VALUE,...`` (the tracker's keys last)."""
        items = [f"{k}={_text(v)}" for k, v in self.options]
        items += [f"{k}={v}" for k, v in (("motion", self.motion), ("filter", self.filter)) if v]
        if self.reacquire is not None:
            items.append(f"reacquire={_text(self.reacquire)}")
        if not items:
            return self.name
        return self.name + ":" + ",".join(items)


def _text(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if v is None:
        return "none"
    return str(v)


def parse_value(text: str) -> Any:
    """An option value from its text (see the module docstring)."""
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    if low in ("none", "null"):
        return None
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def _split(text: str | list[str] | tuple[str, ...]) -> list[str]:
    """The entries of the list, with option-only items joined to the entry before them."""
    items = [s.strip() for s in text.split(",")] if isinstance(text, str) else list(text)
    entries: list[str] = []
    for item in (s.strip() for s in items):
        if not item:
            continue
        if "=" in item and ":" not in item:
            if not entries or ":" not in entries[-1]:
                raise InputError(f"option {item!r} follows no NAME:KEY=VALUE entry", WHERE)
            entries[-1] += "," + item
        else:
            entries.append(item)
    return entries


def parse_variant(text: str, where: str = WHERE) -> Variant:
    """One entry ``NAME`` or ``NAME:KEY=VALUE,...``, checked against the registry and the
    strategy's options (InputError naming ``where``, by default ``--strategies``)."""
    name, sep, rest = text.partition(":")
    name = name.strip()
    known = strategy_names()
    if name not in known:
        raise InputError(f"unknown strategy {name!r} (registered: {', '.join(known)})", where)
    if not sep:
        return Variant(name)
    options: dict[str, Any] = {}
    tracker_keys: dict[str, str] = {}
    keys = option_names(name, where)
    for item in rest.split(","):
        key, eq, value = (s.strip() for s in item.partition("="))
        if not eq or not key or not value:
            raise InputError(f"{text!r}: expected KEY=VALUE, got {item.strip()!r}", where)
        if key in TRACKER_KEYS:
            if key in tracker_keys:
                raise InputError(f"{text!r}: {key!r} is given more than once", where)
            if key == "filter" and value not in FILTER_NAMES:
                raise InputError(
                    f"{text!r}: unknown filter {value!r} (known: {', '.join(FILTER_NAMES)})",
                    where,
                )
            if key == "reacquire" and value.lower() not in ("true", "false"):
                raise InputError(f"{text!r}: reacquire must be true or false, got {value!r}", where)
            tracker_keys[key] = value
            continue
        if keys is not None and key not in keys:
            raise InputError(
                f"{text!r}: unknown option {key!r} for strategy {name!r}"
                f" (known: {', '.join(keys) or 'none'})",
                where,
            )
        if key in options:
            raise InputError(f"{text!r}: option {key!r} is given more than once", where)
        options[key] = parse_value(value)
    try:
        make_strategy(name, where, **options)
    except InputError as exc:
        raise InputError(f"{text!r}: {exc.detail}", where) from None
    except (TypeError, ValueError) as exc:
        raise InputError(f"{text!r}: {exc}", where) from None
    reacquire = tracker_keys.get("reacquire")
    return Variant(
        name,
        tuple(options.items()),
        tracker_keys.get("motion"),
        tracker_keys.get("filter"),
        None if reacquire is None else reacquire.lower() == "true",
    )


def parse_variants(text: str | list[str] | tuple[str, ...]) -> tuple[Variant, ...]:
    """The variants of a ``--strategies`` list; at least one, no label twice."""
    variants = [parse_variant(e) for e in _split(text)]
    if not variants:
        raise InputError("give at least one strategy name", WHERE)
    labels = [v.label for v in variants]
    dup = sorted({s for s in labels if labels.count(s) > 1})
    if dup:
        raise InputError(f"strategy {dup[0]!r} is given more than once", WHERE)
    return tuple(variants)
