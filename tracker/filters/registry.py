"""The filters by name: ``Tracker(filter="ekf" | "ukf", filter_backend="batched" |
"filterpy")`` (:mod:`tracker.filters.gaussian` for the protocol)."""

from __future__ import annotations

from tracker.errors import InputError
from tracker.filters.gaussian import ExtendedKalmanFilter, Filter, FilterBackend

#: The filters by name (:func:`make_filter`).
FILTER_NAMES = ("ekf", "ukf")


def make_filter(spec: str | Filter = "ekf", backend: FilterBackend = "batched") -> Filter:
    """The filter ``spec`` (a name of :data:`FILTER_NAMES` or a :class:`Filter`), through
    filterpy's per-track objects with ``backend="filterpy"``."""
    if backend not in ("batched", "filterpy"):
        raise InputError(
            f"unknown filter backend {backend!r} (known: batched, filterpy)", "filter_backend"
        )
    if isinstance(spec, str):
        if spec not in FILTER_NAMES:
            raise InputError(
                f"unknown filter {spec!r} (known: {', '.join(FILTER_NAMES)})", "filter"
            )
        if spec == "ekf":
            made: Filter = ExtendedKalmanFilter()
        else:
            from tracker.filters.unscented import UnscentedKalmanFilter

            made = UnscentedKalmanFilter()
    elif all(callable(getattr(spec, m, None)) for m in ("predict", "project", "update")):
        made = spec
    else:
        raise InputError(f"must be a filter name or a Filter, got {spec!r}", "filter")
    if backend == "filterpy":
        from tracker.filters.filterpy_backend import FilterpyFilter

        return FilterpyFilter(made)
    return made
