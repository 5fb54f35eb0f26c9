"""Many recordings -> one polars DataFrame (one row per file), on a process pool.

    >>> from climb.analyze.batch import analyze_paths, find_trials
    >>> found = find_trials([Path("data/runs")])
    >>> trials = analyze_paths(found.files, workers=4)

Folder scan: ``*.mcap`` recursively, sorted. ``*.mcap.part`` files (a recorder still
writing, or one that crashed) are never treated as finished trials: a folder scan lists
them in `Found.partial` and skips them (the CLI prints a note); name one explicitly to
analyse it (it gets status ``incomplete`` at best). A link that cannot be followed (a
loop, a dangling link) gets a row of its own (status ``not mcap``, saying which).

One trial, one row: a trial id found in several sound files (a backup copy in a
subfolder) is counted once, from the first file in sorted order; the others are skipped
and listed (`Analysis.duplicates`, the CLI prints them) when they hold the same recording
(the same messages, `analyze.metrics.content_digest`), and are an `AnalyzeError` (one line
naming both files) when they do not: which of two different recordings of one trial
counts is not for the analysis to guess. A damaged file (status incomplete, corrupt,
error, ...) keeps its own row, which says what is wrong with it, and is in no rate; a
damaged copy of a trial that is also there whole is named in a note.
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from multiprocessing import get_context
from pathlib import Path
from typing import TYPE_CHECKING, Any

from climb.errors import AnalyzeError

if TYPE_CHECKING:
    import polars

PART_SUFFIX = ".mcap.part"
#: Below this many files a pool's start-up (each worker imports polars) costs more than
#: it saves (docs/benchmarks.md); they are analysed in this process.
POOL_MIN_FILES = 16


@dataclass
class Found:
    """Result of `find_trials`: files to analyse, and `.mcap.part` files skipped."""

    files: list[Path] = field(default_factory=list)
    partial: list[Path] = field(default_factory=list)


def find_trials(paths: list[Path]) -> Found:
    """Expand folders (recursively, ``*.mcap``) and keep named files as they are.

    Raises AnalyzeError for a path that does not exist.
    """
    found = Found()
    seen: set[Path] = set()
    for p in paths:
        p = Path(p)
        if p.is_dir():
            # every entry so named (a folder or a dangling link gets a row that says so),
            # but not the data files of a ROS 2 bag
            files = sorted(q for q in p.rglob("*.mcap") if not _in_bag(q, p))
            found.partial.extend(sorted(q for q in p.rglob("*" + PART_SUFFIX) if q.is_file()))
        elif p.exists() or p.is_symlink():  # a dangling link or a loop: a row says which
            files = [p]
        else:
            raise AnalyzeError(f"{p}: no such file or folder (give recordings or folders of them)")
        for f in files:
            key = _identity(f)
            if key not in seen:
                seen.add(key)
                found.files.append(f)
    return found


def _identity(path: Path) -> Path:
    """The file `path` names (links resolved), or the link itself when it cannot be
    resolved (a loop, a dangling link: it gets a row of its own that says so)."""
    try:
        return path.resolve(strict=True)
    except (OSError, RuntimeError):
        return path.absolute()


def _in_bag(path: Path, root: Path) -> bool:
    """`path` is a storage file of a ROS 2 bag folder (metadata.yaml beside it, under
    `root`): not a climb recording (``climb analyze BAG --ros2-map``, docs/ros2.md)."""
    parent = path.parent
    return (parent / "metadata.yaml").is_file() and (parent == root or root in parent.parents)


def _init_worker() -> None:
    # One polars thread per worker process: the pool already uses every core.
    os.environ["POLARS_MAX_THREADS"] = "1"


def _analyze_one(path: str) -> dict[str, Any]:
    from climb.analyze.metrics import analyze_file
    return analyze_file(path)


def default_workers() -> int:
    return os.cpu_count() or 1


@dataclass(frozen=True)
class Duplicate:
    """A copy of a trial already counted (the same recording under another path)."""

    trial_id: str
    kept: str
    skipped: str
    status: str = ""
    """The status of the row that counts (``ok``, ``incomplete``, ...)."""


@dataclass
class Analysis:
    """What `analyze_tree` returns: one row per trial, and the copies it skipped."""

    trials: polars.DataFrame
    duplicates: list[Duplicate] = field(default_factory=list)
    damaged_copies: list[Duplicate] = field(default_factory=list)
    """Damaged files of a trial that is also there whole (kept as rows of their own:
    ``kept`` is the whole one, ``skipped`` the damaged one, ``status`` its status)."""

    def duplicate_notes(self) -> list[str]:
        """One line per trial found more than once: which file counted, which were skipped."""
        by_id: dict[str, list[Duplicate]] = {}
        for d in self.duplicates:
            by_id.setdefault(d.trial_id, []).append(d)
        return [f"trial {tid} found {len(ds) + 1} times (the same recording"
                f"{', ' + ds[0].status if ds[0].status else ''}): counted {ds[0].kept}; "
                f"skipped {', '.join(d.skipped for d in ds)}"
                for tid, ds in by_id.items()]

    def damaged_copy_of(self) -> dict[str, str]:
        """file -> one clause for each damaged copy of a trial that counts from another."""
        return {d.skipped: f"a damaged copy of trial {d.trial_id}, which counts from {d.kept}"
                for d in self.damaged_copies}


def analyze_paths(paths: list[Path], workers: int | None = None) -> polars.DataFrame:
    """Analyse every file in `paths` (folders are expanded with `find_trials`); one row
    per trial, columns `analyze.metrics.COLUMNS` then the config's dotted paths
    (`analyze_tree`, without the list of skipped copies)."""
    return analyze_tree(paths, workers).trials


def analyze_tree(paths: list[Path], workers: int | None = None) -> Analysis:
    """Analyse every file in `paths` (folders are expanded with `find_trials`); one row
    per trial (module docstring: a copy of a trial already counted is skipped and listed,
    two different recordings of one trial id raise `AnalyzeError`).

    workers: processes (default: every core; 1 = in this process; fewer than
    `POOL_MIN_FILES` files always run in this process). Rows come back in
    the order of the files. Never raises for a bad recording (see the row's status).
    """
    files = [str(f) for f in find_trials([Path(p) for p in paths]).files]
    n_workers = default_workers() if workers is None else int(workers)
    if n_workers < 1:
        raise AnalyzeError(f"--workers {workers}: must be >= 1")
    n_workers = min(n_workers, max(1, len(files)))
    if n_workers == 1 or len(files) < POOL_MIN_FILES:
        rows = [_analyze_one(f) for f in files]
    else:
        chunk = max(1, len(files) // (n_workers * 4))
        with ProcessPoolExecutor(max_workers=n_workers, mp_context=get_context("forkserver"),
                                 initializer=_init_worker) as pool:
            rows = list(pool.map(_analyze_one, files, chunksize=chunk))
    rows, duplicates = one_row_per_trial(rows)
    return Analysis(rows_to_frame(rows), duplicates, damaged_copies(rows))


def damaged_copies(rows: list[dict[str, Any]]) -> list[Duplicate]:
    """The damaged rows (`SOUND` statuses excepted) of trial ids that also have a sound row."""
    sound = {r["trial_id"]: r["file"] for r in rows
             if r.get("trial_id") and r.get("status") in sound_statuses()}
    return [Duplicate(r["trial_id"], sound[r["trial_id"]], r["file"], r.get("status") or "")
            for r in rows if r.get("trial_id") in sound and r.get("status") not in sound_statuses()]


def sound_statuses() -> tuple[str, ...]:
    """Rows of a whole recording: ``ok``, and those with no outcome for a reason of the
    trial's own (stopped by the recorder, diverged); one trial id counts once among them."""
    from climb.analyze.metrics import STOPPED_STATUSES

    return ("ok", *STOPPED_STATUSES)


def _same_row(a: dict[str, Any], b: dict[str, Any]) -> str | None:
    """None when rows `a` and `b` say the same of their trial (all but the file name),
    else the first column that differs."""
    import math

    for key in a.keys() | b.keys():
        if key == "file":
            continue
        va, vb = a.get(key), b.get(key)
        if key == "error" and isinstance(va, str) and isinstance(vb, str):
            va, vb = va.replace(a["file"], "FILE"), vb.replace(b["file"], "FILE")
        if va == vb or (isinstance(va, float) and isinstance(vb, float)
                        and math.isnan(va) and math.isnan(vb)):
            continue
        return key
    return None


def one_row_per_trial(rows: list[dict[str, Any]]) -> tuple[list[dict[str, Any]], list[Duplicate]]:
    """Keep the first sound row of each trial id (rows without one, and damaged ones, are
    all kept); a later sound row of the same id is a skipped `Duplicate` if it holds the same recording (the same
    `analyze.metrics.content_digest`, or without one the same row), an `AnalyzeError` if
    not."""
    from climb.analyze.metrics import CONTENT_KEY

    sound = sound_statuses()

    first: dict[str, dict[str, Any]] = {}
    kept: list[dict[str, Any]] = []
    duplicates: list[Duplicate] = []
    for row in rows:
        tid = row.get("trial_id")
        if not tid or row.get("status") not in sound:  # a damaged file: its own row
            kept.append(row)
            continue
        seen = first.get(tid)
        if seen is None:
            first[tid] = row
            kept.append(row)
            continue
        if seen.get(CONTENT_KEY) and row.get(CONTENT_KEY):
            differs = None if seen[CONTENT_KEY] == row[CONTENT_KEY] else "the messages"
        else:
            differs = _same_row(seen, row)
        if differs == "the messages":
            raise AnalyzeError(
                f"trial {tid}: two different recordings of it, {seen['file']} and {row['file']} "
                "(their messages differ); one trial counts once: move one of them out of the "
                "analysed folders")
        if differs is not None:
            raise AnalyzeError(
                f"trial {tid}: two different recordings of it, {seen['file']} and {row['file']} "
                f"({differs}: {seen.get(differs)!r} vs {row.get(differs)!r}); one trial counts "
                "once: move one of them out of the analysed folders")
        duplicates.append(Duplicate(tid, seen["file"], row["file"], seen.get("status") or ""))
    return kept, duplicates


def rows_to_frame(rows: list[dict[str, Any]]) -> polars.DataFrame:
    """Rows (dicts keyed by COLUMNS) -> DataFrame with the fixed schema, column-wise."""
    import polars as pl

    from climb.analyze.metrics import COLUMNS

    data = {name: pl.Series(name, [r.get(name) for r in rows], dtype=dtype, strict=False)
            for name, dtype in COLUMNS.items()}
    return pl.DataFrame(data)
