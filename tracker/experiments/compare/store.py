"""The comparison's output directory: settings, one durable file per finished run, the merge.

Layout of ``DIR``::

    settings.json        what was asked (scenario content hash, strategies, runs, seed, mot)
    runs/run-00012.json  one finished run (every strategy), written atomically when it finishes
    metrics.csv          every frame row, sorted by (strategy, run, frame), merged at the end
    runs.csv             every run value, sorted by (strategy, run)

Run files survive an interruption; ``--resume`` reads ``settings.json``, checks that the new
settings equal it but for the number of runs, and computes only the runs whose files are missing
or unreadable: a larger ``--runs`` adds runs to a finished study.
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from tracker.errors import InputError
from tracker.experiments.compare.metrics import FRAME_COLUMNS, KEY_COLUMNS, MOT_METRICS, RUN_METRICS
from tracker.io import atomic_open_all, atomic_write_text

FORMAT = 2  # 2: frame column and run value duplicate_tracks


@dataclass(frozen=True)
class CompareSettings:
    """What a comparison computes; equal settings give equal results."""

    scenario: str
    scenario_sha256: str
    strategies: tuple[str, ...]
    runs: int
    seed: int
    mot: bool
    format: int = FORMAT

    def to_json(self) -> str:
        """settings.json as text (the study's identity: a resume must match it)."""
        d = asdict(self)
        d["strategies"] = list(self.strategies)
        return json.dumps(d, indent=2) + "\n"

    @property
    def run_metrics(self) -> list[str]:
        """The metrics of every run's result: the run metrics, and the MOT metrics when asked
        for."""
        return list(RUN_METRICS) + (list(MOT_METRICS) if self.mot else [])


def file_sha256(path: str | Path) -> str:
    """The SHA-256 of a file's bytes (the scenario a study was made from)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def run_path(out: Path, run: int) -> Path:
    """The file of run ``run``'s result in the study directory ``out``."""
    return out / "runs" / f"run-{run:05d}.json"


#: The files a comparison writes into its directory (``--force`` removes these and no others).
OWN_FILES = ("settings.json", "metrics.csv", "runs.csv", "summary.json", "summary.md")


def clear(out: Path) -> None:
    """Remove a previous comparison from ``out``: its settings, run files, merged files and
    plots; any other file in the directory is left alone."""
    for name in OWN_FILES:
        (out / name).unlink(missing_ok=True)
    for pattern, sub in (("run-*.json", "runs"), ("*.png", "plots")):
        folder = out / sub
        if folder.is_dir():
            for f in folder.glob(pattern):
                f.unlink()


def prepare(out: Path, settings: CompareSettings, resume: bool, force: bool = False) -> None:
    """Create ``out`` for ``settings``; with ``resume`` check them against ``settings.json``;
    with ``force`` start afresh over a previous comparison (:func:`clear`)."""
    path = out / "settings.json"
    if force and path.exists():
        clear(out)
    if path.exists():
        if not resume:
            raise InputError(
                "already holds a comparison; give --resume to continue it, --force to replace it,"
                " or another --out",
                str(out),
            )
        try:
            old = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise InputError(f"cannot read it: {exc}", str(path)) from None
        new = json.loads(settings.to_json())
        # runs may differ: run r is seeded from (seed, r) whatever the number of runs, so
        # --resume with more runs adds runs to a finished study (and with fewer merges fewer)
        for key in ("format", "scenario_sha256", "strategies", "seed", "mot"):
            if old.get(key) != new[key]:
                what = "scenario file content" if key == "scenario_sha256" else key
                raise InputError(
                    f"--resume: {what} differs ({new[key]!r} now, {old.get(key)!r} there)",
                    str(path),
                )
    elif resume and out.exists() and any(out.iterdir()):
        raise InputError("--resume: no settings.json here, nothing to resume", str(out))
    (out / "runs").mkdir(parents=True, exist_ok=True)
    if (
        not path.exists()
        or json.loads(path.read_text(encoding="utf-8")).get("runs") != settings.runs
    ):
        atomic_write_text(path, settings.to_json())


def write_run(out: Path, result: dict[str, Any]) -> None:
    """Write one run's result atomically (a run is either complete on disk or absent)."""
    atomic_write_text(run_path(out, int(result["run"])), json.dumps(result) + "\n")


def read_run(out: Path, run: int, settings: CompareSettings) -> dict[str, Any] | None:
    """A finished run's result, or None when its file is missing or not a complete result (for
    the strategies and the run metrics of ``settings``)."""
    try:
        result = json.loads(run_path(out, run).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    strategies = result.get("strategies") if isinstance(result, dict) else None
    if result.get("run") != run or not isinstance(strategies, dict):
        return None
    if set(strategies) != set(settings.strategies):
        return None
    wanted = set(settings.run_metrics)
    for entry in strategies.values():  # a run file without every run metric is computed again
        values = entry.get("values") if isinstance(entry, dict) else None
        if not isinstance(values, dict) or not wanted <= set(values):
            return None
    return result


def finished_runs(out: Path, settings: CompareSettings) -> set[int]:
    """The runs of the study whose result files are complete and match ``settings``."""
    return {r for r in range(settings.runs) if read_run(out, r, settings) is not None}


def _cell(v: Any) -> str:
    if isinstance(v, bool):
        return str(int(v))
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else repr(v)
    return str(v)


def merge(out: Path, settings: CompareSettings) -> list[dict[str, Any]]:
    """Write ``metrics.csv`` and ``runs.csv`` from the run files; return the run results."""
    results = []
    for r in range(settings.runs):
        res = read_run(out, r, settings)
        if res is None:
            raise InputError(f"run {r} has no result file; --resume computes it", str(out))
        results.append(res)
    names = sorted(settings.strategies)
    metrics = settings.run_metrics
    # both files stream to disk and are renamed as a set: never a mix of old and new
    with atomic_open_all(out / "metrics.csv", out / "runs.csv") as (f_metrics, f_runs):
        w = csv.writer(f_metrics, lineterminator="\n")
        w.writerow([*KEY_COLUMNS, *FRAME_COLUMNS])
        for name in names:
            for res in results:
                cols = res["strategies"][name]["frames"]
                for k in range(len(cols["frame"])):
                    w.writerow(
                        [name, res["run"], cols["frame"][k], _cell(cols["time"][k])]
                        + [_cell(cols[c][k]) for c in FRAME_COLUMNS]
                    )
        w = csv.writer(f_runs, lineterminator="\n")
        w.writerow(["strategy", "run", "seed", *metrics])
        for name in names:
            for res in results:
                v = res["strategies"][name]["values"]
                w.writerow([name, res["run"], res["seed"]] + [_cell(float(v[m])) for m in metrics])
    return results
