"""Reliability, long runs (docs/reliability.md): memory does not grow with the number of scans.

A reduced version of benchmarks/bench_long_run.py (100,000 scans there): 5,000 scans of the
same births/deaths load through gnn-maha, tracks streamed to a CSV on disk. The Python heap
traced by tracemalloc after 1,250 scans and after 5,000 scans differ by less than 256 KiB,
while some 5,000 tracks were started and deleted (at ~500 bytes per kept track record a leak
of the deleted tracks would add megabytes)."""

from __future__ import annotations

import csv
import importlib.util
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_long_run.py"


def load_bench():
    spec = importlib.util.spec_from_file_location("bench_long_run", BENCH)
    mod = importlib.util.module_from_spec(spec)
    assert spec.loader is not None
    sys.modules.setdefault("bench_long_run", mod)  # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_memory_does_not_grow_over_5k_scans(tmp_path):
    bench = load_bench()
    out = tmp_path / "tracks.csv"
    records = bench.long_run(
        5_000, out, "gnn-maha", (1_250, 5_000), trace=True, report=lambda s: None
    )
    first, last = records
    assert last["tracks_started"] > 4_000  # births and deaths (clutter tracks) happened
    grew = last["traced_mib"] - first["traced_mib"]
    print(records)
    assert grew < 0.25, records
    # the file on disk is complete: one header and every row parses
    with out.open() as f:
        rows = list(csv.reader(f))
    assert rows[0][:3] == ["frame", "time", "track_id"]
    assert int(rows[-1][0]) == 4_999
    assert not list(tmp_path.glob(".*.tmp"))
