"""The four tables as text: every cell reproduced +- batch std, published value, difference."""

from __future__ import annotations

from tracker.experiments.paper.cells import DISTANCES, TABLE_TITLES
from tracker.experiments.paper.results import PaperResults

_NAMES = {"maha": "d2_Maha", "asso-ll": "d2_AssoLL", "asso-ll-no-2pi": "d2_AssoLL-n ln2pi"}


def format_tables(results: PaperResults) -> str:
    """The four tables, each cell: reproduced +- batch std | paper | difference [pp]."""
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
        lines.append("  each cell: reproduced +- batch std (paper, difference) [%, pp]")
        header = f"  {'':<18}" + "".join(f"{f'N={n} {m}':>28}" for n in ns for m in meas)
        lines.append(header)
        for dist in dists:
            row = f"  {_NAMES[dist]:<18}"
            for n in ns:
                for m in meas:
                    c = by.get((table, n, m, dist))
                    if c is None:
                        row += f"{'-':>28}"
                        continue
                    txt = f"{100 * c.correct_rate:5.1f}+-{100 * c.batch_std:.1f}"
                    if c.paper_percent is not None:
                        txt += f" ({c.paper_percent:4.1f}, {c.difference_pp:+.1f})"
                    row += f"{txt:>28}"
            lines.append(row)
        lines.append("")
    diffs = [abs(d) for c in results.cells if (d := c.difference_pp) is not None]
    if diffs:
        miss = sum(d > 1.0 for d in diffs)
        lines.append(
            f"max |difference| to the paper: {max(diffs):.2f} pp; "
            f"cells off by more than 1.0 pp: {miss} of {len(diffs)}"
        )
    return "\n".join(lines)
