"""Interoperability with other tracking frameworks (docs/interop.md).

Each framework is an optional extra and has a module of its own, imported only by name:
``tracker.interop.stonesoup`` (the ``[stonesoup]`` extra) holds the Stone Soup hypothesisers
with the association log-likelihood distance, a Stone Soup tracker on this package's engine and
the converters of detections, ground truth and tracks. Importing :mod:`tracker` or this package
imports no framework.
"""
