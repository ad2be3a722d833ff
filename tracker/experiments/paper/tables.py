"""The four tables as text: every cell reproduced +- batch std, published value, difference;
the mixed tables of the other reading, if run; the breakdown of the wrong assignments."""

from __future__ import annotations

import math

from tracker.experiments.paper.breakdown import GROUPS
from tracker.experiments.paper.cells import DISTANCES, MIXED, PER_PAIR, TABLE_TITLES
from tracker.experiments.paper.results import CellResult, PaperResults
from tracker.experiments.paper.settings import PaperSettings

_NAMES = {"maha": "d2_Maha", "asso-ll": "d2_AssoLL", "asso-ll-no-2pi": "d2_AssoLL-n ln2pi"}


#: Width of a table column: two lines per row keep a table of six columns within 100 characters.
_COL = 11
_NAME = 18
_KIND = 14


def standard_error(c: CellResult, settings: PaperSettings) -> float:
    """Standard error of a cell's rate: the larger of the batches' (std / sqrt(batches), which
    a few batches estimate poorly) and the binomial sqrt(p (1 - p) / (N x scenarios x batches))
    of independent assignments."""
    n = settings.batches * settings.scenarios_per_batch * c.cell.n_tracks
    binomial = math.sqrt(max(c.correct_rate * (1.0 - c.correct_rate), 0.0) / n)
    if settings.batches > 1:
        return max(c.batch_std / math.sqrt(settings.batches), binomial)
    return binomial


#: Titles of the mixed tables of the other reading.
READING_TITLES = {"per-measurement": "other reading: every odd measurement 1-D for every track"}


def _sections(readings: tuple[str, ...]) -> list[tuple[int, str]]:
    """(table, reading) in print order: tables 1 and 2, then 3 and 4 of each reading."""
    return [(1, PER_PAIR), (2, PER_PAIR)] + [(t, r) for r in readings for t in (3, 4)]


def _title(table: int, reading: str) -> str:
    if reading == PER_PAIR:
        return TABLE_TITLES[table]
    return f"{TABLE_TITLES[table]},\n  {READING_TITLES[reading]}"


def _benefit_line(
    by: dict[tuple[int, int, str, str, str], CellResult],
    table: int,
    reading: str,
    ns: tuple[int, ...],
) -> str:
    """'n ln 2pi benefit' of a mixed table: d2_AssoLL minus d2_AssoLL - n ln 2pi [pp], per N,
    with the paper's."""
    parts = []
    for n in ns:
        a = by.get((table, n, MIXED, "asso-ll", reading))
        b = by.get((table, n, MIXED, "asso-ll-no-2pi", reading))
        if a is None or b is None:
            continue
        text = f"{100 * (a.correct_rate - b.correct_rate):+.2f}"
        if a.paper_percent is not None and b.paper_percent is not None:
            text += f" ({a.paper_percent - b.paper_percent:+.1f})"
        parts.append(f"N={n} {text}")
    return "  n ln 2pi benefit [pp] (paper): " + ", ".join(parts)


def format_tables(results: PaperResults) -> str:
    """The four tables (and the mixed tables of the other reading if the run has them); each
    row two lines: reproduced +- batch std, then the paper's value and the difference [pp]; under
    a mixed table the n ln 2pi benefit (d2_AssoLL minus d2_AssoLL - n ln 2pi) next to the
    paper's; and the run's standard errors, which say how far sampling alone moves a cell at
    this scale (over the cells of the run's first reading)."""
    by = {
        (c.cell.table, c.cell.n_tracks, c.cell.measurement, c.cell.distance, c.cell.reading): c
        for c in results.cells
    }
    lines: list[str] = []
    ns = results.settings.n_tracks
    readings = tuple(dict.fromkeys(c.cell.reading for c in results.cells if c.cell.mixed))
    for table, reading in _sections(readings or (PER_PAIR,)):
        meas = ("H1", "H2") if table <= 2 else (MIXED,)
        dists = ("maha", "asso-ll") if table <= 2 else DISTANCES
        lines.append(_title(table, reading))
        lines.append("  each cell: reproduced +- batch std [%]; the paper's value, difference [pp]")
        label = " " * (2 + _NAME + _KIND)
        # the mixed tables' measurement (H1, H11) is in their title
        names = [f"N={n} {m}" if table <= 2 else f"N={n}" for n in ns for m in meas]
        header = label + "".join(f"{name:>{_COL}}" for name in names)
        lines.append(header)
        for dist in dists:
            mine = f"  {_NAMES[dist]:<{_NAME}}{'reproduced':<{_KIND}}"
            paper = f"  {'':<{_NAME}}{'paper, diff.':<{_KIND}}"
            for n in ns:
                for m in meas:
                    c = by.get((table, n, m, dist, reading))
                    if c is None:
                        mine += f"{'-':>{_COL}}"
                        paper += f"{'':>{_COL}}"
                        continue
                    mine += f"{f'{100 * c.correct_rate:.1f}+-{100 * c.batch_std:.1f}':>{_COL}}"
                    if c.paper_percent is not None:
                        paper += f"{f'{c.paper_percent:.1f} {c.difference_pp:+.1f}':>{_COL}}"
                    else:
                        paper += f"{'':>{_COL}}"
            lines.append(mine)
            lines.append(paper)
        if table >= 3:
            lines.append(_benefit_line(by, table, reading, ns))
        lines.append("")
    first = readings[0] if readings else PER_PAIR
    cells = [
        c
        for c in results.cells
        if c.difference_pp is not None and (not c.cell.mixed or c.cell.reading == first)
    ]
    if cells:
        diffs = [abs(c.difference_pp) for c in cells]  # type: ignore[arg-type]
        se = [100 * standard_error(c, results.settings) for c in cells]
        miss = sum(d > 1.0 for d in diffs)
        beyond = sum(d > 3 * e for d, e in zip(diffs, se, strict=True))
        lines.append(
            f"max |difference| to the paper: {max(diffs):.2f} pp; "
            f"cells off by more than 1.0 pp: {miss} of {len(diffs)}"
        )
        lines.append(
            f"sampling at this scale: a cell's standard error is {min(se):.2f} to {max(se):.2f} pp;"
        )
        lines.append(f"  cells off by more than 3 standard errors: {beyond} of {len(diffs)}")
        if max(se) > 0.3:
            lines.append(
                "  (a reduced run: differences of a few standard errors are sampling noise;"
            )
            lines.append("  at the paper's scale, 10 x 10,000 scenarios, they are about 0.1 pp)")
    return "\n".join(lines)


def _cell_label(c: CellResult) -> str:
    reading = "" if c.cell.reading == PER_PAIR else "*"
    meas = "mixed" if c.cell.mixed else c.cell.measurement
    return (
        f"{c.cell.table}{reading:<1} {meas:<6}{c.cell.n_tracks:>4}  {_NAMES[c.cell.distance]:<18}"
    )


def format_breakdown(results: PaperResults) -> str:
    """The breakdown of the wrong assignments (``tracker paper --breakdown``): per cell the
    errors [% of tracks] and their shares [% of the errors] by dimension of the chosen and the
    true pair, parity, and rank of the true pair's distance; then the confusion of the cell
    pairs [% of tracks]. Empty if the run has no breakdown."""
    if not results.breakdown:
        return ""
    by_cell = {c.cell: c for c in results.cells}
    lines = [
        "Wrong assignments: errors [% of tracks], then shares of the errors [%]",
        "  dim chosen/true: 1-D or 2-D model of the chosen pair / of the true pair;",
        "  same parity: chosen measurement index of the true one's parity;",
        "  rank: of the true pair's distance in its track's row (1 = smallest);",
        "  * = other reading of the mixed tables (every odd measurement 1-D)",
    ]
    dims = "".join(f"{d:>6}" for d in GROUPS["dimension"])
    ranks = "".join(f"{'r' + r:>6}" for r in GROUPS["rank"])
    lines.append(f"{'table  meas   N  distance':<34}{'errors':>7}{dims}{'same':>6}{ranks}")
    for b in results.breakdown:
        rate = 100 * b.errors / b.tracks if b.tracks else 0.0
        row = f"{_cell_label(by_cell[b.cell]):<34}{rate:>7.1f}"
        row += "".join(f"{100 * b.share('dimension', d):>6.1f}" for d in GROUPS["dimension"])
        row += f"{100 * b.share('parity', 'same'):>6.1f}"
        row += "".join(f"{100 * b.share('rank', r):>6.1f}" for r in GROUPS["rank"])
        lines.append(row)
    lines.append("")
    lines.append("Confusion of two distances on the same scenarios [% of tracks]: wrong under the")
    lines.append("  first only, the second only, both; second minus first rate = first only -")
    lines.append("  second only")
    lines.append(
        f"{'table  meas   N  first':<34}{'second':<19}{'1st only':>9}{'2nd only':>9}{'both':>7}"
    )
    for c in results.confusion:
        t = c.tracks or 1
        row = f"{_cell_label(by_cell[c.first]):<34}{_NAMES[c.second.distance]:<19}"
        row += f"{100 * c.first_only / t:>9.2f}{100 * c.second_only / t:>9.2f}"
        row += f"{100 * c.both / t:>7.1f}"
        lines.append(row)
    return "\n".join(lines)
