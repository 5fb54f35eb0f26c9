"""Many recordings -> one polars DataFrame (one row per file), on a process pool.

    >>> from climb.analyze.batch import analyze_paths, find_trials
    >>> found = find_trials([Path("data/runs")])
    >>> trials = analyze_paths(found.files, workers=4)

Folder scan: ``*.mcap`` recursively, sorted. ``*.mcap.part`` files (a recorder still
writing, or one that crashed) are never treated as finished trials: a folder scan lists
them in `Found.partial` and skips them (the CLI prints a note); name one explicitly to
analyse it (it gets status ``incomplete`` at best).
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
        elif p.exists():
            files = [p]
        else:
            raise AnalyzeError(f"{p}: no such file or folder (give recordings or folders of them)")
        for f in files:
            key = f.resolve()
            if key not in seen:
                seen.add(key)
                found.files.append(f)
    return found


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


def analyze_paths(paths: list[Path], workers: int | None = None) -> polars.DataFrame:
    """Analyse every file in `paths` (folders are expanded with `find_trials`); one row
    per file, columns `analyze.metrics.COLUMNS` then the config's dotted paths.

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
    return rows_to_frame(rows)


def rows_to_frame(rows: list[dict[str, Any]]) -> polars.DataFrame:
    """Rows (dicts keyed by COLUMNS) -> DataFrame with the fixed schema, column-wise."""
    import polars as pl

    from climb.analyze.metrics import COLUMNS

    data = {name: pl.Series(name, [r.get(name) for r in rows], dtype=dtype, strict=False)
            for name, dtype in COLUMNS.items()}
    return pl.DataFrame(data)
