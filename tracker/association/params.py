"""The parameters of the joint association probability of a scan (the paper's
eq_joint_association_probability): P_D, beta_FD, beta_NT and the gate probability."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tracker.errors import InputError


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
                raise InputError(f"{key} must be a number, got {v!r}", key)
        if not 0.0 < self.p_d <= 1.0:
            raise InputError(f"p_d must be in (0, 1], got {self.p_d}", "p_d")
        for key in ("beta_fd", "beta_nt"):
            v = getattr(self, key)
            if not (np.isfinite(v) and v >= 0.0):
                raise InputError(f"{key} must be finite and >= 0, got {v}", key)
        if not 0.0 < self.gate_probability <= 1.0:
            raise InputError(
                f"gate probability must be in (0, 1], got {self.gate_probability}",
                "gate_probability",
            )
