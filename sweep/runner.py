"""Run an experiment's trials into a folder, resumably.

``run_sweep(experiment, runs_dir, backend)``:

1. plans: a trial whose finished file (same trial id) is in `runs_dir` is skipped; the
   leftovers of an unfinished one (``.part``, or a damaged file, kept as ``.invalid``)
   are cleared and the trial is redone — so an interrupted sweep resumes with no trial
   lost and none duplicated;
2. runs the rest on the backend, updating the progress line as trials finish;
3. on Ctrl-C (or SIGTERM) stops the backend (running trials leave ``.part`` files, redone on the next
   run), prints a summary and re-raises `KeyboardInterrupt`.
"""

from __future__ import annotations

import json
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, TextIO, cast

from climb.config import TrialConfig
from climb.sweep.backends import Backend, Job
from climb.sweep.experiment import Experiment
from climb.sweep.jobs import (DEFAULT_TRIAL_FN, TrialResult, clear_partial, current_provenance,
                              finished_trial_file, trial_file_name, trial_state)
from climb.sweep.progress import Progress, ProgressState, format_duration


@dataclass
class SweepOutcome:
    """What a sweep run did (results of this run only; `paths` covers every trial)."""

    paths: list[Path]
    """The finished recording of every trial of the experiment that has one, in
    experiment order (skipped and newly recorded alike)."""
    results: list[TrialResult] = field(default_factory=list)
    skipped: int = 0
    redone: int = 0
    wall_s: float = 0.0
    interrupted: bool = False

    @property
    def failed(self) -> list[TrialResult]:
        return [r for r in self.results if not r.ok]

    def summary(self, total: int) -> str:
        counts = Counter(r.termination_reason for r in self.results if r.ok)
        outcomes = ", ".join(f"{k} {v}" for k, v in sorted(counts.items())) or "none"
        state = "interrupted" if self.interrupted else "finished"
        text = (f"sweep {state} in {format_duration(self.wall_s)}: {len(self.paths)}/{total} "
                f"trials recorded ({self.skipped} already done, "
                f"{len(self.results) - len(self.failed)} new, {len(self.failed)} failed"
                f"{f', {self.redone} partial redone' if self.redone else ''}); "
                f"recorder outcomes of new trials: {outcomes}")
        if self.interrupted:
            text += "; run the same command again to resume"
        return text


@dataclass
class Plan:
    """What `runs_dir` holds for each trial of an experiment (`plan_states`)."""

    done: list[TrialConfig] = field(default_factory=list)
    partial: list[TrialConfig] = field(default_factory=list)
    todo: list[TrialConfig] = field(default_factory=list)
    stale: list[tuple[TrialConfig, str]] = field(default_factory=list)
    """Finished, but made by another strategy source or model code: (config, why)."""
    live: list[TrialConfig] = field(default_factory=list)
    """Being recorded by another live process now (its .part is locked)."""
    notes: list[str] = field(default_factory=list)
    """What the resume cannot check (`unseen_notes`)."""

    def stale_text(self) -> str:
        counts = Counter(why for _, why in self.stale)
        return ", ".join(f"{why}: {n}" for why, n in sorted(counts.items()))


def unseen_notes(plan: Plan, now_by_strategy: dict[str, dict[str, str]]) -> list[str]:
    """One line per strategy of finished trials whose fingerprint cannot follow all it
    depends on (`climb.strategy.LoadedStrategy.unseen`): a change there is not seen."""
    done = Counter(c.control.strategy for c in plan.done)
    out = []
    for name, n in done.items():
        unseen = (now_by_strategy.get(name) or {}).get("strategy_unseen", "")
        if unseen:
            first = unseen.splitlines()
            more = f" (+{len(first) - 1} more)" if len(first) > 1 else ""
            out.append(f"{n} finished trials of strategy {name} kept as done, but its "
                       f"fingerprint cannot see everything it depends on: {first[0]}{more}; "
                       "if that changed, delete those recordings to record them again")
    return out


def plan_states(configs, runs_dir: Path, *, check_stale: bool = True) -> Plan:
    """Sort every trial by what `runs_dir` holds (`climb.sweep.jobs.trial_state`); reads,
    never writes. `check_stale`: compare each finished file's strategy and model hashes
    with today's code (`current_provenance`, one strategy load per distinct strategy)."""
    out = Plan()
    now_by_strategy: dict[str, dict[str, str]] = {}
    for cfg in configs:
        now = None
        if check_stale:
            now = now_by_strategy.get(cfg.control.strategy)
            if now is None:
                now = now_by_strategy[cfg.control.strategy] = current_provenance(cfg)
        state = trial_state(cfg, runs_dir, now)
        if state.startswith("stale:"):
            out.stale.append((cfg, state[len("stale:"):]))
        else:
            {"done": out.done, "partial": out.partial, "todo": out.todo,
             "live": out.live}[state].append(cfg)
    out.notes = unseen_notes(out, now_by_strategy)
    return out


def plan(configs: tuple[TrialConfig, ...] | list[TrialConfig], runs_dir: Path
         ) -> tuple[list[TrialConfig], list[TrialConfig], list[TrialConfig]]:
    """Split into (done, partial, todo) by what `runs_dir` holds, without the stale check
    (a trial being recorded by another process counts as partial). Reads, never writes."""
    p = plan_states(configs, runs_dir, check_stale=False)
    return p.done, p.partial + p.live, p.todo


def run_sweep(experiment: Experiment, runs_dir: Path, backend: Backend, *,
              trial_fn: str = DEFAULT_TRIAL_FN, progress_stream: TextIO | None = None,
              tty: bool | None = None, keep_stale: bool = False,
              folder_locked: bool = False,
              on_result: Callable[[TrialResult], None] | None = None) -> SweepOutcome:
    """Record every trial of `experiment` not already in `runs_dir` (see module doc).

    One sweep per folder: a second one refuses in one line (`climb.locks.FolderLock`).
    A finished trial made by another strategy source or model code is stale: re-recorded
    (its old file kept as ``NAME.mcap.stale``), or kept as done with `keep_stale`.
    `folder_locked`: the caller holds that lock already (`climb sweep` holds it over the
    manifest and the analysis too). `on_result`: called with each trial's result as it
    finishes (`climb tune`'s progress line)."""
    from climb.locks import FolderLock

    if folder_locked:
        return _run_sweep(experiment, runs_dir, backend, trial_fn, progress_stream, tty,
                          keep_stale, on_result)
    with FolderLock(runs_dir):
        return _run_sweep(experiment, runs_dir, backend, trial_fn, progress_stream, tty,
                          keep_stale, on_result)


def _run_sweep(experiment, runs_dir, backend, trial_fn, progress_stream, tty, keep_stale,
               on_result=None):
    t0 = time.monotonic()
    p = plan_states(experiment.configs, runs_dir)
    done, partial = list(p.done), p.partial
    notes: list[str] = list(p.notes)
    if p.stale and keep_stale:
        done += [c for c, _ in p.stale]
        notes.append(f"{len(p.stale)} finished trials are stale ({p.stale_text()}); kept as "
                     "results (--keep-stale)")
    elif p.stale:
        for cfg, _ in p.stale:
            clear_partial(cfg, runs_dir, aside_suffix=".stale")
        notes.append(f"{len(p.stale)} finished trials are stale ({p.stale_text()}): "
                     "re-recording them (old files kept as NAME.mcap.stale; --keep-stale "
                     "keeps them as results instead)")
    if p.live:
        notes.append(f"{len(p.live)} trials are being recorded by another process now: "
                     "skipped (run the same command again later)")
    for cfg in partial:
        clear_partial(cfg, runs_dir)
    skip_ids = {c.trial_id for c in done} | {c.trial_id for c in p.live}
    to_run = [c for c in experiment.configs if c.trial_id not in skip_ids]
    state = ProgressState(total=len(to_run), workers=backend.workers, skipped=len(done))
    progress = Progress(state, progress_stream, tty)
    outcome = SweepOutcome(paths=[], skipped=len(done), redone=len(partial))
    for note in notes:
        progress.message(note)
    progress.start(f"sweep {experiment.name!r}: {len(experiment)} trials, {len(done)} already "
                   f"done, {len(partial)} partial to redo, {len(to_run)} to run "
                   f"({backend.description}) -> {runs_dir}")
    jobs = [Job(c.trial_id, json.dumps(c.to_dict()), trial_file_name(c)) for c in to_run]
    stopped_by: KeyboardInterrupt | None = None
    try:
        for result in backend.run(jobs, runs_dir, trial_fn):
            outcome.results.append(result)
            progress.update(result)
            if on_result is not None:
                on_result(result)
    except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM (climb/cli.py: Terminated)
        backend.stop()
        outcome.interrupted = True
        stopped_by = exc
    finally:
        progress.close()
        outcome.wall_s = time.monotonic() - t0
    found = (finished_trial_file(c, runs_dir) for c in experiment.configs)  # either name
    outcome.paths = [p for p in found if p is not None]
    progress.message(outcome.summary(len(experiment)))
    for r in outcome.failed:
        progress.message(f"  failed: {r.file_name or r.trial_id}: {r.error}")
    if outcome.interrupted:
        raise cast(KeyboardInterrupt, stopped_by)  # set with interrupted
    return outcome
