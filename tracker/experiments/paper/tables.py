"""The four tables as text: every cell reproduced +- batch std, published value, difference."""

from __future__ import annotations

import math

from tracker.experiments.paper.cells import DISTANCES, TABLE_TITLES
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


def format_tables(results: PaperResults) -> str:
    """The four tables; each row two lines: reproduced +- batch std, then the paper's value and
    the difference [pp]; and the run's standard errors, which say how far sampling alone moves a
    cell at this scale."""
    by = {
        (c.cell.table, c.cell.n_tracks, c.cell.measurement, c.cell.distance): c
        for c in results.cells
    }
    lines: list[str] = []
    ns = results.settings.n_tracks
    for table in (1, 2, 3, 4):
        meas = ("H1", "H2") if table <= 2 else ("H1+H11",)
        dists = ("maha", "asso-ll") if table <= 2 else DISTANCES
        lines.append(TABLE_TITLES[table])
        lines.append("  each cell: reproduced +- batch std [%]; the paper's value, difference [pp]")
        label = " " * (2 + _NAME + _KIND)
        header = label + "".join(f"{f'N={n} {m}':>{_COL}}" for n in ns for m in meas)
        lines.append(header)
        for dist in dists:
            mine = f"  {_NAMES[dist]:<{_NAME}}{'reproduced':<{_KIND}}"
            paper = f"  {'':<{_NAME}}{'paper, diff.':<{_KIND}}"
            for n in ns:
                for m in meas:
                    c = by.get((table, n, m, dist))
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
        lines.append("")
    cells = [c for c in results.cells if c.difference_pp is not None]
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
