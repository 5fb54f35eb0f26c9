"""Run an experiment with a ``[stop]`` table: its worlds in batches, the stopping rule of
analyze/sequential.py after each batch (docs/sweeps.md, "Studies that stop when decided").

``run_sequential(experiment, runs_dir, backend)``, look by look (``batch``, 2·``batch``,
..., ``max`` worlds):

1. records the trials of the batch's worlds (every strategy and engine of each) with
   `run_sweep` (a trial already finished in `runs_dir` is skipped, a partial one redone,
   as in any sweep);
2. reads the outcome of each new trial with analyze/ (`analyze_paths`; each trial once);
3. replays the rule over every world so far, in world order, from the first look
   (`evaluate_stop`), and stops at the first look at which every comparison is decided in
   every engine, or at ``max``.

**A resume** (the same command again, or with ``max`` raised, a comparison added, another
``margin``) runs the same loop from the first look: the recorded worlds are skipped, never
re-recorded (world i is drawn from its own generator and its trial ids do not depend on
[stop], so it is the same world whatever the batch), and the rule is re-applied from the
start over all recorded worlds in their order. That keeps its error rate: the confidence
sequence of each comparison covers the true difference at every number of worlds at once
(probability >= 1 − alpha), so a look made later, a study extended past its earlier stop,
or a comparison added afterwards only adds looks at the same sequence. What a resume must
not do, and this loop never does, is reorder the worlds or leave some out because of
their outcomes. Changing ``alpha`` makes the claims those of the new alpha.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from climb.errors import SweepError
from climb.sweep.backends import Backend
from climb.sweep.experiment import Experiment
from climb.sweep.jobs import DEFAULT_TRIAL_FN, TrialResult
from climb.sweep.runner import SweepOutcome, run_sweep

if TYPE_CHECKING:
    import polars as pl

    from climb.analyze.sequential import StopReport

#: analyze/'s columns the rule reads (besides the grid's fields).
OUTCOME_COLUMNS = ("trial_id", "control.strategy", "world", "outcome", "status")


@dataclass
class SequentialOutcome:
    """What a [stop] run did: the sweep's outcome over every batch it ran (`paths`: the
    recordings of the worlds up to the last look) and where the rule stands."""

    sweep: SweepOutcome
    report: "StopReport"


def stop_fields(experiment: Experiment) -> tuple[list[str], list[str]]:
    """(group fields, pair fields) of the rule, as the benchmark's tables have them
    (analyze/benchmark_tables.py): one group per combination of the grid's fields other
    than strategy, offset and seed (the engines); trials pair on the world and every grid
    field but the strategy."""
    from climb.analyze.sequential import stop_fields as fields

    return fields(list(dict.fromkeys(f for g in experiment.grids for f in g)))


def outcome_rows(paths: list[Path], experiment: Experiment, workers: int | None) -> "pl.DataFrame":
    """analyze/'s outcome of each recording in `paths`, with its world and the grid's fields."""
    from climb.analyze.batch import analyze_paths
    from climb.sweep.analysis import swept_columns

    frame = swept_columns(analyze_paths(paths, workers=workers), experiment)
    group, pair = stop_fields(experiment)
    keep = list(dict.fromkeys([*OUTCOME_COLUMNS, *group, *pair]))
    return frame.select([c for c in keep if c in frame.columns])


def look_line(report: "StopReport", worlds: int) -> str:
    """``[stop] 60 worlds: pybullet robust vs best_other +21.7 [-1.2, +41.0] undecided;
    ... -> next batch``."""
    from climb.analyze.sequential import BEST_OTHER, decision_text
    from climb.strategies.registry import strategy_label

    parts = []
    for c in report.comparisons:
        b = c.b if c.b == BEST_OTHER else strategy_label(c.b)
        head = f"{c.group_text} " if c.group else ""
        parts.append(f"{head}{strategy_label(c.a)} vs {b} {100 * c.estimate:+.1f} "
                     f"[{100 * c.low:+.1f}, {100 * c.high:+.1f}] "
                     f"{decision_text(c.decision, strategy_label(c.a), b, report.spec.margin)}")
    tail = f"-> {report.summary()}" if report.stopped else "-> next batch"
    return f"[stop] {worlds} worlds: " + "; ".join(parts) + f" {tail}"


def run_sequential(experiment: Experiment, runs_dir: Path, backend: Backend, *,
                   trial_fn: str = DEFAULT_TRIAL_FN, progress_stream: TextIO | None = None,
                   tty: bool | None = None, keep_stale: bool = False,
                   folder_locked: bool = False, workers: int | None = None,
                   on_look: Callable[["StopReport"], None] | None = None,
                   on_result: Callable[[TrialResult], None] | None = None) -> SequentialOutcome:
    """Run `experiment`'s worlds batch by batch until its [stop] rule stops it (module
    docstring). `workers`: analyze/'s processes for each batch's recordings. `on_look`:
    called with the rule's state after every look (``climb sweep`` writes OUT/stop.json).
    Ctrl-C re-raises `KeyboardInterrupt` after the batch's summary (the same command
    resumes)."""
    from climb.locks import FolderLock

    if experiment.stop is None:
        raise SweepError(f"{experiment.source}: no [stop] table to run by")
    if folder_locked:
        return _run(experiment, runs_dir, backend, trial_fn, progress_stream, tty, keep_stale,
                    workers, on_look, on_result)
    with FolderLock(runs_dir):
        return _run(experiment, runs_dir, backend, trial_fn, progress_stream, tty, keep_stale,
                    workers, on_look, on_result)


def _run(experiment: Experiment, runs_dir: Path, backend: Backend, trial_fn: str,
         progress_stream: TextIO | None, tty: bool | None, keep_stale: bool,
         workers: int | None, on_look: Callable[["StopReport"], None] | None,
         on_result: Callable[[TrialResult], None] | None) -> SequentialOutcome:
    import polars as pl

    from climb.analyze.sequential import evaluate_stop

    spec = experiment.stop
    assert spec is not None
    stream = progress_stream or sys.stderr
    t0 = time.monotonic()
    group, pair = stop_fields(experiment)
    total = SweepOutcome(paths=[])
    frames: list[pl.DataFrame] = []
    report = None
    stream.write(f"[stop] {experiment.name!r}: {spec.describe()}; every strategy and engine "
                 f"of {spec.batch} worlds per look\n")
    lo = 0
    for hi in spec.looks():
        try:
            out = run_sweep(experiment.world_configs(lo, hi), runs_dir, backend, trial_fn=trial_fn,
                            progress_stream=stream, tty=tty, keep_stale=keep_stale,
                            folder_locked=True, on_result=on_result)
        except KeyboardInterrupt:
            stream.write(f"[stop] interrupted in worlds {lo}-{hi - 1}: run the same command "
                         "again (the recorded worlds are kept, the rule re-applied from the "
                         "first look)\n")
            raise
        total.results += out.results
        total.skipped += out.skipped
        total.redone += out.redone
        total.paths += out.paths
        if out.paths:
            frames.append(outcome_rows(out.paths, experiment, workers))
        trials = pl.concat(frames, how="diagonal_relaxed") if frames else pl.DataFrame(
            schema={"control.strategy": pl.String, "world": pl.Int64, "outcome": pl.String})
        report = evaluate_stop(trials, spec, group_fields=group, pair_fields=pair, available=hi)
        stream.write(look_line(report, hi) + "\n")
        stream.flush()
        if on_look is not None:
            on_look(report)
        lo = hi
        if report.stopped:
            break
    total.wall_s = time.monotonic() - t0
    assert report is not None  # spec.looks() is never empty
    return SequentialOutcome(total, report)
