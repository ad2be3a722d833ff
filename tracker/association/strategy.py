"""The pluggable association strategy: its Protocol, the hypothesis it returns, its parameters.

A strategy turns the gated pairs of a scan (:class:`~tracker.association.pairs.ScanPairs`) into
ranked joint hypotheses. Each hypothesis labels every detection with the index of the track it
updates, or with ``FALSE_TRACK`` (declared clutter) or ``NEW_TRACK`` (starts a tentative track);
a track that no detection names is missed. Single-hypothesis strategies return one hypothesis;
the k-best machinery asks for more (docs/strategies.md: strategies are points on one axis).
The registry of named strategies is :mod:`tracker.strategies`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from tracker.association.pairs import ScanPairs
from tracker.errors import InputError

#: Label of a detection declared a false detection (clutter) by the hypothesis.
FALSE_TRACK = -1
#: Label of a detection that starts a new (tentative) track.
NEW_TRACK = -2


@dataclass(frozen=True)
class AssociationParams:
    """Parameters of the joint association probability (paper eq_joint_association_probability).

    p_d : detection probability P_D of an established track.
    beta_fd : false-detection density beta_FD: expected false detections per scan per unit of
        measurement-space volume (per m^2 for a 2-D position sensor).
    beta_nt : new-track density beta_NT (P_D included, as in the paper and Reid): expected
        detections of new targets per scan per unit volume.
    gate_probability : P_G of the chi-square gate on d2_Maha.

    The defaults (1e-6 each) are one false detection and about one new target per scan per
    km^2 of a 2-D position sensor; :meth:`from_rates` derives both from the rates and the
    surveillance region of an application.
    """

    @classmethod
    def from_rates(
        cls,
        volume: float,
        false_per_scan: float,
        births_per_scan: float,
        p_d: float = 0.9,
        gate_probability: float = 0.999,
    ) -> AssociationParams:
        """Densities from a stated model: ``false_per_scan`` false detections and
        ``births_per_scan`` new targets per scan, uniform over a region of measurement-space
        ``volume`` (e.g. 4e6 m^2 for [-1000, 1000]^2 m): beta_FD = false / V and
        beta_NT = P_D births / V (a new target is detected with probability P_D)."""
        if not (np.isfinite(volume) and volume > 0):
            raise InputError(f"volume must be finite and > 0, got {volume}", "volume")
        for key, v in (("false_per_scan", false_per_scan), ("births_per_scan", births_per_scan)):
            if not (np.isfinite(v) and v >= 0):
                raise InputError(f"{key} must be finite and >= 0, got {v}", key)
        return cls(
            p_d=p_d,
            beta_fd=false_per_scan / volume,
            beta_nt=p_d * births_per_scan / volume,
            gate_probability=gate_probability,
        )

    p_d: float = 0.9
    beta_fd: float = 1e-6
    beta_nt: float = 1e-6
    gate_probability: float = 0.999

    def __post_init__(self) -> None:
        for key in ("p_d", "beta_fd", "beta_nt", "gate_probability"):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, int | float | np.floating | np.integer):
                raise InputError(f"{key} must be a number, got {v!r}", f"tracker.{key}")
        if not 0.0 < self.p_d <= 1.0:
            raise InputError(f"p_d must be in (0, 1], got {self.p_d}", "tracker.p_d")
        for key in ("beta_fd", "beta_nt"):
            v = getattr(self, key)
            if not (np.isfinite(v) and v >= 0.0):
                raise InputError(f"{key} must be finite and >= 0, got {v}", f"tracker.{key}")
        if not 0.0 < self.gate_probability <= 1.0:
            raise InputError(
                f"gate probability must be in (0, 1], got {self.gate_probability}", "tracker.gate"
            )


@dataclass(frozen=True)
class Assignment:
    """One joint association hypothesis of a scan.

    det_track : int array (N_D,)
        For each detection: the track index it updates, ``FALSE_TRACK`` or ``NEW_TRACK``.
    cost : float
        The quantity the strategy minimised (lower is better); comparable within one strategy.
    """

    det_track: NDArray[np.intp]
    cost: float

    def track_detection(self, n_tracks: int) -> NDArray[np.intp]:
        """For each track the detection that updates it, -1 for a missed track."""
        return track_detection(self.det_track, n_tracks)


def track_detection(det_track: NDArray[np.intp], n_tracks: int) -> NDArray[np.intp]:
    """The inverse of a hypothesis's labels ``det_track`` (N_D,): for each of ``n_tracks``
    tracks the detection that updates it, -1 for a missed track."""
    out = np.full(n_tracks, -1, dtype=np.intp)
    assigned = np.flatnonzero(det_track >= 0)
    out[det_track[assigned]] = assigned
    return out


@runtime_checkable
class AssociationStrategy(Protocol):
    """Ranks the joint hypotheses of a scan; ``k`` asks for up to the k best."""

    @property
    def name(self) -> str:
        """The name it is selected by (``tracker.strategies``)."""

    def assign(self, pairs: ScanPairs, params: AssociationParams, k: int = 1) -> list[Assignment]:
        """Up to ``k`` joint hypotheses of the scan's gated ``pairs``, best first (at least one, or
        InputError when none is possible)."""
