"""The cells of the paper's four result tables and their published values.

====  ============  ===========  =====================================================
table covariance    measurement  distances
====  ============  ===========  =====================================================
1     steady-state  H1, H2       d2_Maha, d2_AssoLL
2     arbitrary     H1, H2       d2_Maha, d2_AssoLL
3     steady-state  H1 + H11     d2_Maha, d2_AssoLL, d2_AssoLL - n ln 2pi
4     arbitrary     H1 + H11     d2_Maha, d2_AssoLL, d2_AssoLL - n ln 2pi
====  ============  ===========  =====================================================

The published values are those of the paper's tables tab_results_steady_state_H1H2,
tab_results_arbitrary_H1H2, tab_results_steady_state_different_dimensions and
tab_results_arbitrary_shape_different_dimensions.

Two readings of the mixed tables (docs/paper.md, "The mixed tables"): ``per-pair``, the paper's
text and the default (a pair (track i, measurement j) is 1-D when i and j are both odd), and
``per-measurement`` (every odd measurement is 1-D, for every track). The 2-D tables do not
depend on the reading.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

COVARIANCES = ("steady-state", "arbitrary")
DISTANCES = ("maha", "asso-ll", "asso-ll-no-2pi")
MEASUREMENTS = ("H1", "H2", "H1+H11")

#: Readings of the mixed tables: which (track, measurement) pairs are scored with the 1-D H11.
PER_PAIR = "per-pair"
PER_MEASUREMENT = "per-measurement"
READINGS = (PER_PAIR, PER_MEASUREMENT)
MIXED = "H1+H11"
#: The measurement part of the key of a mixed matrix, per reading (the paper's reading keeps
#: the plain "H1+H11").
MIXED_KEYS = {PER_PAIR: MIXED, PER_MEASUREMENT: f"{MIXED} {PER_MEASUREMENT}"}

#: (table, n_tracks, measurement, distance) -> published correct assignment rate [%].
PAPER_VALUES: dict[tuple[int, int, str, str], float] = {}


def _fill_paper_values() -> None:
    two_d = {
        1: {
            "maha": (79.3, 79.8, 49.8, 50.9, 34.5, 35.6),
            "asso-ll": (81.9, 82.3, 55.0, 56.0, 40.5, 41.5),
        },
        2: {
            "maha": (72.3, 70.8, 39.2, 37.6, 25.9, 24.7),
            "asso-ll": (72.4, 70.8, 39.4, 37.8, 26.2, 24.9),
        },
    }
    for table, rows in two_d.items():
        for distance, values in rows.items():
            for k, value in enumerate(values):
                n = (10, 30, 50)[k // 2]
                meas = ("H1", "H2")[k % 2]
                PAPER_VALUES[(table, n, meas, distance)] = value
    mixed = {
        3: {
            "maha": (72.1, 40.2, 27.4),
            "asso-ll": (79.8, 53.4, 40.9),
            "asso-ll-no-2pi": (79.0, 51.7, 39.2),
        },
        4: {
            "maha": (65.7, 32.6, 21.4),
            "asso-ll": (73.2, 42.3, 29.4),
            "asso-ll-no-2pi": (72.2, 40.7, 28.2),
        },
    }
    for table, mixed_rows in mixed.items():
        for distance, mixed_values in mixed_rows.items():
            for n, value in zip((10, 30, 50), mixed_values, strict=True):
                PAPER_VALUES[(table, n, "H1+H11", distance)] = value


_fill_paper_values()

TABLE_COVARIANCE = {1: "steady-state", 2: "arbitrary", 3: "steady-state", 4: "arbitrary"}
TABLE_TITLES = {
    1: "Table 1: correct assignment rate [%], tracks in steady state",
    2: "Table 2: correct assignment rate [%], tracks with arbitrary covariance shape",
    3: "Table 3: steady state, one- and two-dimensional measurements (H1, H11)",
    4: "Table 4: arbitrary covariance shape, one- and two-dimensional measurements (H1, H11)",
}


@dataclass(frozen=True, order=True)
class Cell:
    """One cell of the paper's tables; ``reading`` (one of :data:`READINGS`) matters for the
    mixed tables 3 and 4 only and is :data:`PER_PAIR` in the 2-D tables."""

    table: int
    n_tracks: int
    measurement: str
    distance: str
    reading: str = PER_PAIR

    @property
    def covariance(self) -> str:
        """The covariance set of the cell's table (the paper's R and P^- of that table)."""
        return TABLE_COVARIANCE[self.table]

    @property
    def mixed(self) -> bool:
        """Whether the cell is of a mixed table (1-D and 2-D measurements, tables 3 and 4)."""
        return self.measurement == MIXED

    @property
    def key(self) -> tuple[str, str, str]:
        """(covariance, measurement, distance): the distance matrix this cell is solved on (a
        mixed matrix of the other reading has the measurement ``"H1+H11 per-measurement"``)."""
        meas = MIXED_KEYS[self.reading] if self.mixed else self.measurement
        return (self.covariance, meas, self.distance)

    @property
    def paper_percent(self) -> float | None:
        """The published value of this table position (whatever the reading)."""
        return PAPER_VALUES.get((self.table, self.n_tracks, self.measurement, self.distance))


def table_cells(
    n_tracks: Sequence[int] = (10, 30, 50), readings: Sequence[str] = (PER_PAIR,)
) -> tuple[Cell, ...]:
    """The cells of the four tables in print order (42 cells for N in {10, 30, 50}); with
    several ``readings``, the mixed tables of each reading in turn (18 cells more each)."""
    cells: list[Cell] = []
    for table in (1, 2):
        for distance in ("maha", "asso-ll"):
            for n in n_tracks:
                for meas in ("H1", "H2"):
                    cells.append(Cell(table, n, meas, distance))
    for reading in readings:
        for table in (3, 4):
            for distance in DISTANCES:
                for n in n_tracks:
                    cells.append(Cell(table, n, MIXED, distance, reading))
    return tuple(cells)
