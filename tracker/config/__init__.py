"""Parsing of the scenario file's sections that configure the tracker: ``tracker`` (strategy,
options, gate, densities, motion, births; :mod:`tracker.config.tracker_section`) and its
``lifecycle`` and ``initiation`` (:mod:`tracker.config.lifecycle`).

This package sits above the pieces it configures (core, lifecycle, strategies) and below the
simulation, whose scenario file holds these sections (docs/architecture.md, "Layers").
"""
