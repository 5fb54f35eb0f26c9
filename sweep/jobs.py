"""One trial as a job: what a worker runs, what it sends back, and what is already done.

A job is ``(config JSON, output folder, trial function)``; the trial function is named
``"module:function"`` so any backend (process pool, Ray) can import it in its worker.
The real one is `DEFAULT_TRIAL_FN` (the recorder); tests pass stand-ins.

A trial's file is ``cfg.file_stem + ".mcap"`` and its stem ends in the trial id, a hash of
the resolved config, so the folder itself records which trials are done: `trial_state`
says whether a trial's finished file is there (``done``), only a ``.part`` of it
(``partial``: redo it) or nothing (``todo``).
"""

from __future__ import annotations

import importlib
import json
import time
import traceback
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable

from climb.config import TrialConfig
from climb.errors import ClimbError, SweepError, TrialFileError
from climb.trialfile import PART_SUFFIX, read_trial

DEFAULT_TRIAL_FN = "climb.record.runner:run_trial"

#: A finished file with one of these termination reasons is redone on resume: the trial
#: was stopped from outside (``climb record`` on Ctrl-C), it did not run its course.
INCOMPLETE_REASONS = ("interrupted",)


@dataclass(frozen=True)
class TrialResult:
    """What a worker reports for one trial."""

    trial_id: str
    file_name: str
    """Name of the finished recording in the output folder ('' if none)."""
    termination_reason: str
    """The recorder's ``trial`` metadata (duration | climbed_over | tipped_over | ...) or
    ``failed`` when the trial raised. For progress only: analyze classifies outcomes."""
    wall_s: float
    error: str = ""
    """One line: ``ExceptionType: message`` when the trial raised."""

    @property
    def ok(self) -> bool:
        return not self.error

    def to_dict(self) -> dict:
        return asdict(self)


def trial_file_name(cfg: TrialConfig) -> str:
    return cfg.file_stem + ".mcap"


def resolve_trial_fn(spec: str) -> Callable[[TrialConfig, Path], Path]:
    """``"package.module:function"`` -> the function (imported now)."""
    module_name, _, attr = spec.partition(":")
    if not module_name or not attr:
        raise SweepError(f"trial function {spec!r}: expected 'module:function'")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise SweepError(f"trial function {spec!r}: cannot import {module_name} ({exc})") from exc
    try:
        return getattr(module, attr)
    except AttributeError:
        raise SweepError(f"trial function {spec!r}: {module_name} has no {attr}") from None


def finished_trial_meta(path: Path) -> dict[str, str] | None:
    """The ``trial`` metadata of a finished trial file, or None (missing, damaged, not
    finished).

    Fast path (about 1 ms): the MCAP summary's metadata index, present only in a file
    the writer finished. Anything unexpected falls back to `read_trial`, which reads the
    whole file (about 10 ms) and tolerates damage.
    """
    try:
        from mcap.reader import make_reader

        with open(path, "rb") as fh:
            reader = make_reader(fh)
            if reader.get_summary() is not None:
                for md in reader.iter_metadata():
                    if md.name == "trial":
                        return dict(md.metadata)
    except Exception:  # damaged summary etc.: let the tolerant reader decide
        pass
    try:
        rec = read_trial(path, topics=set())
    except TrialFileError:
        return None
    return rec.metadata.get("trial") if rec.complete else None


def read_termination_reason(path: Path) -> str:
    """The recorder's termination_reason of a finished file ('' if unreadable)."""
    meta = finished_trial_meta(path)
    return (meta or {}).get("termination_reason", "")


def run_job(cfg_json: str, out_dir: str, trial_fn: str = DEFAULT_TRIAL_FN) -> TrialResult:
    """Run one trial in this process; never raises for a failing trial (returns error).

    Top-level and argument-only (JSON string, str paths) so that it pickles for a
    process pool and for Ray.
    """
    t0 = time.perf_counter()
    cfg = TrialConfig.from_dict(json.loads(cfg_json), source="sweep job")
    try:
        fn = resolve_trial_fn(trial_fn)
        path = Path(fn(cfg, Path(out_dir)))
    except Exception as exc:  # one failing trial must not stop the sweep
        if isinstance(exc, ClimbError):
            msg = f"{type(exc).__name__}: {exc}"
        else:
            last = traceback.extract_tb(exc.__traceback__)[-1:]
            where = f" at {Path(last[0].filename).name}:{last[0].lineno}" if last else ""
            msg = f"{type(exc).__name__}: {exc}{where}"
        return TrialResult(cfg.trial_id, "", "failed", time.perf_counter() - t0,
                           msg.splitlines()[0] if msg else type(exc).__name__)
    return TrialResult(cfg.trial_id, path.name, read_termination_reason(path),
                       time.perf_counter() - t0)


def trial_state(cfg: TrialConfig, out_dir: Path) -> str:
    """``done`` (finished file of this trial id that ran its course), ``partial`` (.part,
    a damaged or interrupted file present) or ``todo``."""
    path = out_dir / trial_file_name(cfg)
    part = path.with_name(path.name + PART_SUFFIX)
    if path.exists():
        meta = finished_trial_meta(path) or {}
        if (meta.get("trial_id") == cfg.trial_id
                and meta.get("termination_reason") not in INCOMPLETE_REASONS):
            return "done"
        return "partial"
    return "partial" if part.exists() else "todo"


def clear_partial(cfg: TrialConfig, out_dir: Path) -> list[Path]:
    """Remove the leftovers of an unfinished trial so it can be redone; returns them.

    A ``.part`` file is deleted. A finished-looking file that is damaged or names another
    trial id is kept aside as ``NAME.mcap.invalid`` (never silently deleted).
    """
    path = out_dir / trial_file_name(cfg)
    part = path.with_name(path.name + PART_SUFFIX)
    removed: list[Path] = []
    if part.exists():
        part.unlink()
        removed.append(part)
    if path.exists():
        aside = path.with_name(path.name + ".invalid")
        path.replace(aside)
        removed.append(aside)
    return removed
