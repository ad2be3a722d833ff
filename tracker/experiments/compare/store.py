"""The comparison's output directory: settings, one durable file per finished run, the merge.

Layout of ``DIR``::

    settings.json        what was asked (scenario content hash, strategies, runs, seed, mot)
    runs/run-00012.json  one finished run (every strategy), written atomically when it finishes
    metrics.csv          every frame row, sorted by (strategy, run, frame), merged at the end
    runs.csv             every run value, sorted by (strategy, run)

Run files survive an interruption; ``--resume`` reads ``settings.json``, checks that the new
settings equal it but for the number of runs, and computes only the runs whose files are missing
or unreadable: a larger ``--runs`` adds runs to a finished study.

Every run file carries the identity of the study it belongs to (:func:`run_identity`: format,
scenario content hash, seed, compared trackers, MOT metrics, run index and package version), so
a run file copied in from another study (another seed, scenario or strategy set) or written by
another version is never merged: ``--resume`` computes that run again and names the file
(:func:`finished_runs`). A ``settings.json`` that is not a settings object (corrupt, ``null``) is
named and written anew; the run files are then checked by their own identity.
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
from tracker.version import __version__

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
    """The SHA-256 of a file's bytes (the scenario a study was made from). For a scenario read
    once (a pipe, a FIFO: it cannot be read again) hash the bytes read: :func:`bytes_sha256`."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def bytes_sha256(data: bytes) -> str:
    """The SHA-256 of ``data``, hex."""
    return hashlib.sha256(data).hexdigest()


#: The settings a run's result depends on (with the run index and the package version).
IDENTITY_KEYS = ("format", "scenario_sha256", "strategies", "seed", "mot")


def run_identity(settings: CompareSettings, run: int) -> dict[str, Any]:
    """The ``study`` entry of run ``run``'s file: what its result depends on (equal identities
    give equal results, docs/reliability.md)."""
    return {
        "format": settings.format,
        "scenario_sha256": settings.scenario_sha256,
        "strategies": list(settings.strategies),
        "seed": settings.seed,
        "mot": settings.mot,
        "run": run,
        "version": __version__,
    }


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


def prepare(out: Path, settings: CompareSettings, resume: bool, force: bool = False) -> list[str]:
    """Create ``out`` for ``settings``; with ``resume`` check them against ``settings.json``;
    with ``force`` start afresh over a previous comparison (:func:`clear`). Returns notices
    (a corrupt ``settings.json`` written anew)."""
    notices: list[str] = []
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
        old, problem = _read_settings(path)
        if problem is not None:
            # the run files identify themselves: each is checked against the new settings
            notices.append(f"{path}: {problem}; written anew, the run files are checked one by one")
            atomic_write_text(path, settings.to_json())
            old = json.loads(settings.to_json())
        new = json.loads(settings.to_json())
        # runs may differ: run r is seeded from (seed, r) whatever the number of runs, so
        # --resume with more runs adds runs to a finished study (and with fewer merges fewer)
        for key in IDENTITY_KEYS:
            if old.get(key) != new[key]:
                what = "scenario file content" if key == "scenario_sha256" else key
                raise InputError(
                    f"--resume: {what} differs ({new[key]!r} now, {old.get(key)!r} there)",
                    str(path),
                )
    elif resume and out.exists() and any(out.iterdir()):
        raise InputError("--resume: no settings.json here, nothing to resume", str(out))
    (out / "runs").mkdir(parents=True, exist_ok=True)
    old, problem = _read_settings(path) if path.exists() else ({}, "missing")
    if problem is not None or old.get("runs") != settings.runs:
        atomic_write_text(path, settings.to_json())
    return notices


def _read_settings(path: Path) -> tuple[dict[str, Any], str | None]:
    """``settings.json`` as a dict, or ({}, what is wrong with it): unreadable, not JSON, not
    an object, or without the identity's fields."""
    try:
        old = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        return {}, f"cannot read it ({exc})"
    if not isinstance(old, dict):
        return {}, f"not a settings object (holds {type(old).__name__})"
    missing = [k for k in (*IDENTITY_KEYS, "runs") if k not in old]
    if missing:
        return {}, f"not a settings object (no {', '.join(missing)})"
    return old, None


def write_run(out: Path, result: dict[str, Any], settings: CompareSettings) -> None:
    """Write one run's result atomically (a run is either complete on disk or absent), with
    the study's identity (:func:`run_identity`) as its ``study`` entry."""
    run = int(result["run"])
    record = {"study": run_identity(settings, run), **result}
    atomic_write_text(run_path(out, run), json.dumps(record) + "\n")


def run_problem(out: Path, run: int, settings: CompareSettings) -> str | None:
    """Why run ``run``'s file is not a finished run of the study of ``settings`` (None when it
    is; "missing" when there is no file): not JSON, not a result, of another study (its
    ``study`` identity differs: the first differing field), or without a strategy or a run
    metric of ``settings``."""
    path = run_path(out, run)
    try:
        result = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return "missing"
    except (OSError, ValueError) as exc:
        return f"not readable JSON ({exc})"
    if not isinstance(result, dict):
        return f"not a run result (holds {type(result).__name__})"
    study = result.get("study")
    if not isinstance(study, dict):
        return "carries no study identity (written by another version)"
    for key, want in run_identity(settings, run).items():
        if study.get(key) != want:
            what = "scenario file content" if key == "scenario_sha256" else key
            got = study.get(key)
            return f"belongs to another study: {what} {got!r} there, {want!r} here"
    strategies = result.get("strategies")
    if result.get("run") != run or not isinstance(strategies, dict):
        return "not a run result (no run or strategies)"
    if set(strategies) != set(settings.strategies):
        return "not a run result of these strategies"
    wanted = set(settings.run_metrics)
    for name, entry in strategies.items():  # a run file without every run metric: again
        values = entry.get("values") if isinstance(entry, dict) else None
        frames = entry.get("frames") if isinstance(entry, dict) else None
        if not isinstance(values, dict) or not wanted <= set(values):
            return f"lacks run metrics of {name}"
        if not isinstance(frames, dict) or not _frames_complete(frames):
            return f"lacks frame columns of {name}"
        if not all(_is_number(values[m]) for m in wanted):
            return f"has a run metric of {name} that is not a number"
    if not isinstance(result.get("seed"), str):
        return "not a run result (no seed)"
    return None


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _frames_complete(frames: dict[str, Any]) -> bool:
    """Every frame column present, each a list of one length."""
    columns = ("frame", "time", *FRAME_COLUMNS)
    if not all(isinstance(frames.get(c), list) for c in columns):
        return False
    return len({len(frames[c]) for c in columns}) == 1


def read_run(out: Path, run: int, settings: CompareSettings) -> dict[str, Any] | None:
    """A finished run's result, or None when its file is missing or not a complete result of
    the study of ``settings`` (:func:`run_problem`)."""
    if run_problem(out, run, settings) is not None:
        return None
    return json.loads(run_path(out, run).read_text(encoding="utf-8"))


def finished_runs(
    out: Path, settings: CompareSettings, rejected: list[str] | None = None
) -> set[int]:
    """The runs of the study whose result files are complete and match ``settings``; each file
    present but not such a run is named with its problem in ``rejected`` (it is computed
    again)."""
    done = set()
    for r in range(settings.runs):
        problem = run_problem(out, r, settings)
        if problem is None:
            done.add(r)
        elif problem != "missing" and rejected is not None:
            rejected.append(f"{run_path(out, r)}: {problem}; computed again")
    return done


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
