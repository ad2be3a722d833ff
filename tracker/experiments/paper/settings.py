"""The experiment's parameters (:class:`PaperSettings`); docs/paper.md gives the reasoning
behind the defaults."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

from tracker.errors import InputError, did_you_mean
from tracker.experiments.paper.cells import PER_MEASUREMENT, PER_PAIR, READINGS

#: Values of ``PaperSettings.mixed_reading``: one reading, or both (in one run, on the same
#: draws).
MIXED_READINGS = (*READINGS, "both")


@dataclass(frozen=True)
class PaperSettings:
    """Parameters of the experiment. Ranges are closed intervals ``(low, high)`` of variances.

    ``dt`` [s] and ``v_var`` [(m/s^2)^2] enter the steady state only through V dt^4 (the
    position block of P^- depends on the maneuvering index sigma_v dt^2 / sigma_r), so they
    trade off. ``p_vel_var`` [(m/s)^2] does not affect any table (all measurement models see
    position only); it shapes the velocity part of the arbitrary P^- for completeness.

    ``mixed_reading`` says which pairs of the mixed tables are 1-D: ``"per-pair"`` (the
    paper's text: track and measurement both odd), ``"per-measurement"`` (every odd
    measurement, for every track) or ``"both"`` (the mixed tables of each, on the same draws).
    """

    batches: int = 10
    scenarios_per_batch: int = 10_000
    seed: int = 0
    n_tracks: tuple[int, ...] = (10, 30, 50)
    dt: float = 1.0
    r_var: tuple[float, float] = (0.01, 12.0)
    v_var: tuple[float, float] = (0.001, 4.0)
    p_pos_var: tuple[float, float] = (0.01, 43.0)
    p_vel_var: tuple[float, float] = (0.01, 25.0)
    pos_half_width: float = 20.0
    vel_half_width: float = 40.0
    #: Scenarios drawn from one random stream (a fixed unit: results do not depend on workers).
    rng_block: int = 100
    mixed_reading: str = PER_PAIR

    @property
    def readings(self) -> tuple[str, ...]:
        """The readings of the mixed tables this run computes, the paper's first."""
        if self.mixed_reading == "both":
            return (PER_PAIR, PER_MEASUREMENT)
        return (self.mixed_reading,)

    def validate(self) -> None:
        """Raise :class:`InputError` naming the first bad field (``where`` = the field name)."""
        for name in ("batches", "scenarios_per_batch", "rng_block"):
            value = getattr(self, name)
            if not _is_int(value) or value < 1:
                raise InputError(f"must be an integer >= 1, got {value!r}", where=name)
            if value > LIMITS[name]:
                raise InputError(f"must be at most {LIMITS[name]:,}, got {value:,}", where=name)
        if self.batches * self.scenarios_per_batch > MAX_SCENARIOS:
            raise InputError(
                f"batches x scenarios_per_batch must be at most {MAX_SCENARIOS:,} (the paper's "
                f"scale is 100,000), got {self.batches * self.scenarios_per_batch:,}",
                where="scenarios_per_batch",
            )
        if not _is_int(self.seed) or self.seed < 0 or self.seed >= 2**128:
            raise InputError(f"must be an integer in [0, 2^128), got {self.seed!r}", where="seed")
        if not self.n_tracks or any(not _is_int(n) or n < 2 or n > 1000 for n in self.n_tracks):
            raise InputError(f"every N must be in [2, 1000], got {self.n_tracks}", where="n_tracks")
        if not (math.isfinite(self.dt) and self.dt > 0):
            raise InputError(f"must be a finite number > 0, got {self.dt}", where="dt")
        for name in ("r_var", "v_var", "p_pos_var", "p_vel_var"):
            lo, hi = getattr(self, name)
            if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi):
                raise InputError(f"need 0 < LOW <= HIGH (finite), got {lo} {hi}", where=name)
        if not isinstance(self.mixed_reading, str) or self.mixed_reading not in MIXED_READINGS:
            raise InputError(
                f"unknown reading {self.mixed_reading!r}; known: {', '.join(MIXED_READINGS)}"
                + did_you_mean(self.mixed_reading, MIXED_READINGS),
                where="mixed_reading",
            )
        for name in ("pos_half_width", "vel_half_width"):
            w = getattr(self, name)
            if not (math.isfinite(w) and w > 0):
                raise InputError(f"must be a finite number > 0, got {w}", where=name)
        self._check_steady_state()

    def _check_steady_state(self) -> None:
        """The steady-state P^- (equation (11), :func:`~tracker.filters.steady_state.
        steady_state_prediction_cov`) of the extreme draws must be finite and positive definite
        in double precision, else every cost of the steady-state tables is NaN: it depends on
        the maneuvering index lam = sqrt(q) dt^2 (q = V / R), and fails beyond about 1e8. The
        extremes: V and R at the corners of their ranges, isotropic and crossed (one axis at
        q = v_hi / r_lo, the other at v_lo / r_hi). InputError naming ``dt``."""
        import numpy as np

        from tracker.filters.steady_state import steady_state_prediction_cov
        from tracker.linalg import is_positive_definite

        (r_lo, r_hi), (v_lo, v_hi) = self.r_var, self.v_var
        cases = [(np.diag([v, v]), np.diag([r, r])) for v in (v_lo, v_hi) for r in (r_lo, r_hi)]
        cases.append((np.diag([v_hi, v_lo]), np.diag([r_lo, r_hi])))
        V = np.stack([c[0] for c in cases])
        R = np.stack([c[1] for c in cases])
        try:
            with np.errstate(all="ignore"):
                P = steady_state_prediction_cov(self.dt, V, R)
            ok = bool(np.isfinite(P).all() and is_positive_definite(P).all())
        except (OverflowError, FloatingPointError, ZeroDivisionError, np.linalg.LinAlgError):
            ok = False
        if not ok:
            # log10 of the largest maneuvering index, in logs: dt^2 itself may overflow
            big = self.dt >= 1.0
            v, r = (v_hi, r_lo) if big else (v_lo, r_hi)
            lam = 0.5 * math.log10(v / r) + 2.0 * math.log10(self.dt)
            raise InputError(
                f"dt = {self.dt:g} s with v_var {'up' if big else 'down'} to {v:g} and r_var"
                f" {'down' if big else 'up'} to {r:g} gives a maneuvering index"
                f" sqrt(V / R) dt^2 of about 1e{lam:.0f}: the steady-state covariance P^- is"
                " not finite and positive definite in double precision; use a"
                f" {'smaller' if big else 'larger'} dt (or narrower v_var / r_var)",
                where="dt",
            )

    def to_dict(self) -> dict[str, Any]:
        """The settings as JSON-ready values (tuples as lists)."""
        d = asdict(self)
        for key in ("n_tracks", "r_var", "v_var", "p_pos_var", "p_vel_var"):
            d[key] = list(d[key])
        return d


#: Upper bounds of the run's size, so that a mistyped number fails at once instead of running
#: for days or exhausting memory: 100 times the paper's scale at most.
LIMITS = {"batches": 100_000, "scenarios_per_batch": 10_000_000, "rng_block": 1_000_000}
MAX_SCENARIOS = 10_000_000


def _is_int(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)
