"""Run an experiment's trials into a folder, resumably.

``run_sweep(experiment, runs_dir, backend)``:

1. plans: a trial whose finished file (same trial id) is in `runs_dir` is skipped; the
   leftovers of an unfinished one (``.part``, or a damaged file, kept as ``.invalid``)
   are cleared and the trial is redone — so an interrupted sweep resumes with no trial
   lost and none duplicated;
2. runs the rest on the backend, updating the progress line as trials finish;
3. on Ctrl-C stops the backend (running trials leave ``.part`` files, redone on the next
   run), prints a summary and re-raises `KeyboardInterrupt`.
"""

from __future__ import annotations

import json
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import TextIO

from climb.config import TrialConfig
from climb.sweep.backends import Backend, Job
from climb.sweep.experiment import Experiment
from climb.sweep.jobs import DEFAULT_TRIAL_FN, TrialResult, clear_partial, trial_file_name, trial_state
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


def plan(configs: tuple[TrialConfig, ...] | list[TrialConfig], runs_dir: Path
         ) -> tuple[list[TrialConfig], list[TrialConfig], list[TrialConfig]]:
    """Split into (done, partial, todo) by what `runs_dir` holds. Reads, never writes."""
    done: list[TrialConfig] = []
    partial: list[TrialConfig] = []
    todo: list[TrialConfig] = []
    for cfg in configs:
        {"done": done, "partial": partial, "todo": todo}[trial_state(cfg, runs_dir)].append(cfg)
    return done, partial, todo


def run_sweep(experiment: Experiment, runs_dir: Path, backend: Backend, *,
              trial_fn: str = DEFAULT_TRIAL_FN, progress_stream: TextIO | None = None,
              tty: bool | None = None) -> SweepOutcome:
    """Record every trial of `experiment` not already in `runs_dir` (see module doc)."""
    t0 = time.monotonic()
    runs_dir.mkdir(parents=True, exist_ok=True)
    done, partial, todo = plan(experiment.configs, runs_dir)
    for cfg in partial:
        clear_partial(cfg, runs_dir)
    done_ids = {c.trial_id for c in done}
    to_run = [c for c in experiment.configs if c.trial_id not in done_ids]
    state = ProgressState(total=len(to_run), workers=backend.workers, skipped=len(done))
    progress = Progress(state, progress_stream, tty)
    outcome = SweepOutcome(paths=[], skipped=len(done), redone=len(partial))
    progress.start(f"sweep {experiment.name!r}: {len(experiment)} trials, {len(done)} already "
                   f"done, {len(partial)} partial to redo, {len(to_run)} to run "
                   f"({backend.description}) -> {runs_dir}")
    jobs = [Job(c.trial_id, json.dumps(c.to_dict()), trial_file_name(c)) for c in to_run]
    try:
        for result in backend.run(jobs, runs_dir, trial_fn):
            outcome.results.append(result)
            progress.update(result)
    except KeyboardInterrupt:
        backend.stop()
        outcome.interrupted = True
    finally:
        progress.close()
        outcome.wall_s = time.monotonic() - t0
    outcome.paths = [runs_dir / trial_file_name(c) for c in experiment.configs
                     if (runs_dir / trial_file_name(c)).exists()]
    progress.message(outcome.summary(len(experiment)))
    for r in outcome.failed:
        progress.message(f"  failed: {r.file_name or r.trial_id}: {r.error}")
    if outcome.interrupted:
        raise KeyboardInterrupt
    return outcome
