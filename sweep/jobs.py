"""One trial as a job: what a worker runs, what it sends back, and what is already done.

A job is ``(config JSON, output folder, trial function)``; the trial function is named
``"module:function"`` so any backend (process pool, Ray) can import it in its worker.
The real one is `DEFAULT_TRIAL_FN` (the recorder); tests pass stand-ins.

A trial's file is ``cfg.file_stem + ".mcap"`` and its stem ends in the trial id, a hash of
the resolved config, so the folder itself records which trials are done: `trial_state`
says whether a trial's finished file is there (``done``), only a ``.part`` of it
(``partial``: redo it) or nothing (``todo``). A folder recorded before the engine entered
the names (issue 33) holds ``cfg.legacy_file_stem + ".mcap"`` instead: both names of a
trial are looked for (`trial_file_names`), so such a folder resumes without re-recording.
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
    """The name a new recording of `cfg` gets."""
    return cfg.file_stem + ".mcap"


def trial_file_names(cfg: TrialConfig) -> tuple[str, str]:
    """Every name a recording of `cfg` may have: today's (`trial_file_name`) first, then
    the one without the engine that recordings made before issue 33 have."""
    return (cfg.file_stem + ".mcap", cfg.legacy_file_stem + ".mcap")


def finished_trial_file(cfg: TrialConfig, out_dir: Path) -> Path | None:
    """The finished-looking file of `cfg` in `out_dir` under either name, or None."""
    for name in trial_file_names(cfg):
        if (out_dir / name).exists():
            return out_dir / name
    return None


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
        made = fn(cfg, Path(out_dir))  # `record.runner.TrialResult`, or a path (a trial_fn of tests)
    except Exception as exc:  # one failing trial must not stop the sweep
        if isinstance(exc, ClimbError):
            msg = f"{type(exc).__name__}: {exc}"
        else:
            last = traceback.extract_tb(exc.__traceback__)[-1:]
            where = f" at {Path(last[0].filename).name}:{last[0].lineno}" if last else ""
            msg = f"{type(exc).__name__}: {exc}{where}"
        return TrialResult(cfg.trial_id, "", "failed", time.perf_counter() - t0,
                           msg.splitlines()[0] if msg else type(exc).__name__)
    path = Path(getattr(made, "path", made))
    reason = getattr(made, "reason", None)
    return TrialResult(cfg.trial_id, path.name, reason if reason is not None else read_termination_reason(path),
                       time.perf_counter() - t0)


def current_provenance(cfg: TrialConfig) -> dict[str, str]:
    """What a new recording of `cfg` would carry: ``strategy_sha256`` (the strategy's
    fingerprint now: its source and the modules it imports, climb/strategy.py),
    ``strategy_sources`` (their list) and ``model_sha256`` (climb's model code now,
    record/model_hash.py); and, not recorded, ``strategy_unseen``: what the fingerprint
    cannot follow (one line each)."""
    from climb.record.model_hash import model_sha256
    from climb.strategies.loader import load_strategy

    try:
        loaded = load_strategy(cfg.control.strategy)
    except ClimbError:  # cannot be loaded now: the trial itself will say why
        return {"strategy_sha256": "", "strategy_sources": "{}", "model_sha256": model_sha256(),
                "strategy_unseen": ""}
    return {"strategy_sha256": loaded.source_sha256,
            "strategy_sources": json.dumps(dict(loaded.sources), sort_keys=True),
            "model_sha256": model_sha256(), "strategy_unseen": "\n".join(loaded.unseen)}


def stale_reason(meta: dict[str, str], now: dict[str, str]) -> str:
    """Why a finished trial's recording would not be made by the code of today ('' if it
    would): its strategy source or climb's model code differ from `now`
    (`current_provenance`). A recording by climb's recorder (it names ``climb_version``)
    without ``model_sha256`` predates the hash: its model code is unknown, so it is stale."""
    old_sha = meta.get("strategy_sha256")
    if old_sha is not None and now.get("strategy_sha256") and old_sha != now["strategy_sha256"]:
        return "strategy source changed"  # its file, or a module it imports
    old_model = meta.get("model_sha256")
    if old_model is None:
        return "made before climb recorded its model code" if "climb_version" in meta else ""
    if old_model != now.get("model_sha256"):
        return "climb's model code changed"
    return ""


def trial_state(cfg: TrialConfig, out_dir: Path, now: dict[str, str] | None = None) -> str:
    """``done`` (finished file of this trial id that ran its course), ``live`` (its
    ``.part`` is locked by a live process: another climb is recording it now), ``partial``
    (.part, a damaged or interrupted file present), ``stale:REASON`` (finished, but made by
    another strategy source or model code, see `stale_reason`; only when `now` is given)
    or ``todo``."""
    from climb.locks import part_is_live

    parts = [out_dir / (name + PART_SUFFIX) for name in trial_file_names(cfg)]
    if any(part.exists() and part_is_live(part) for part in parts):
        return "live"
    path = finished_trial_file(cfg, out_dir)
    if path is not None:
        meta = finished_trial_meta(path) or {}
        if (meta.get("trial_id") == cfg.trial_id
                and meta.get("termination_reason") not in INCOMPLETE_REASONS):
            why = stale_reason(meta, now) if now is not None else ""
            return f"stale:{why}" if why else "done"
        return "partial"
    return "partial" if any(part.exists() for part in parts) else "todo"


def clear_partial(cfg: TrialConfig, out_dir: Path, aside_suffix: str = ".invalid") -> list[Path]:
    """Remove the leftovers of an unfinished trial so it can be redone; returns them.

    A ``.part`` file is deleted unless a live process holds it (climb/locks.py). A
    finished-looking file that is damaged or names another trial id is kept aside as
    ``NAME.mcap.invalid`` (a stale one as ``NAME.mcap.stale``: never silently deleted, and
    never over an earlier generation: the next is ``NAME.mcap.stale.2``, climb/locks.py).
    """
    from climb.locks import keep_aside, remove_if_not_live

    removed: list[Path] = []
    for name in trial_file_names(cfg):  # today's name and the one before issue 33
        path = out_dir / name
        part = path.with_name(path.name + PART_SUFFIX)
        if part.exists():
            if not remove_if_not_live(part):
                raise SweepError(f"{part}: being written by another live process; wait for it")
            removed.append(part)
        if path.exists():
            removed.append(keep_aside(path, aside_suffix))
    return removed
