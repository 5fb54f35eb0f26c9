"""Re-simulating the data under a candidate model: the configs, and their evaluation.

A candidate (field -> value) and a recording give one trial config (`sim_config`): the
space's base model with the candidate's values, the recording's start
(`climb.calibrate.data.Recording.start`) and control rate, the playback of its commands
(``control.strategy = "replay:FILE"``), ``duration_s`` = the horizon (or the recording's
length, if shorter) and no early stop. Each is an ordinary climb trial, recorded by
``climb.sweep.runner.run_sweep`` on the sweep's backends (the process pool, Ray, or
`InlineBackend` in this process), so a candidate's re-simulations are recordings that
climb analyze and climb replay read, and an interrupted evaluation resumes from the
trials already on disk. `evaluate` runs a batch of candidates at once (every trial of the
batch in one pool) and returns each one's residuals.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np

from climb.calibrate.data import Recording, track_of_file
from climb.calibrate.residual import residual_vector, rms_m, sse
from climb.calibrate.space import CalibrationSpace
from climb.config import TrialConfig
from climb.errors import CalibrateError, ClimbError, SweepError
from climb.sweep.jobs import DEFAULT_TRIAL_FN, TrialResult, run_job


def sim_config(space: CalibrationSpace, rec: Recording, values: dict[str, Any]) -> TrialConfig:
    """The trial that re-simulates `rec` under the candidate `values` (module docstring).
    A fitted field wins over the recording's start or rate."""
    ov: dict[str, Any] = {k: v for k, v in rec.start.items() if k not in values}
    if rec.rate_hz is not None and "control.rate_hz" not in values:
        ov["control.rate_hz"] = rec.rate_hz
    ov.update(values)
    ov["control.strategy"] = rec.replay
    ov["duration_s"] = round(min(space.objective.horizon_s, rec.duration_s) + 1e-9, 9)
    ov["stop_early"] = False
    try:
        return space.base.with_overrides(ov, source=f"{rec.label} under the candidate")
    except ClimbError as exc:
        raise CalibrateError(f"{rec.label}: cannot be re-simulated with "
                             + ", ".join(f"{k} = {v!r}" for k, v in values.items()) + f": {exc}") from None


class InlineBackend:
    """The trials one after another in this process (``--workers 1``): no pool to start,
    which for short re-simulations costs more than the trials (a sweep backend:
    `climb.sweep.backends.Backend`)."""

    workers = 1

    @property
    def description(self) -> str:
        return "in this process"

    def run(self, jobs: list, out_dir: Path, trial_fn: str) -> Iterator[TrialResult]:
        for job in jobs:
            yield run_job(job.cfg_json, str(out_dir), trial_fn)

    def stop(self) -> None:
        pass


@dataclass
class Evaluation:
    """One candidate on every recording."""

    values: dict[str, Any]
    residuals: list[np.ndarray] = field(default_factory=list)
    """Per recording, in the data's order."""
    paths: list[Path] = field(default_factory=list)
    """Per recording: its re-simulation."""
    error: str = ""

    @property
    def rms_m(self) -> float:
        return rms_m(self.residuals) if not self.error else math.inf

    @property
    def per_recording_rms_m(self) -> list[float]:
        return [rms_m([r]) for r in self.residuals]

    def sse(self) -> list[tuple[float, int]]:
        return [sse(r) for r in self.residuals]


def evaluate(space: CalibrationSpace, data: list[Recording], candidates: list[dict[str, Any]],
             runs_dir: Path, backend: Any, *, on_result: Callable[[TrialResult], None] | None = None,
             trial_fn: str = DEFAULT_TRIAL_FN) -> list[Evaluation]:
    """Re-simulate every recording under each candidate (one sweep for the batch) into
    `runs_dir` and compute the residuals; a candidate whose trials failed gets `error`."""
    from climb.sweep.experiment import Experiment
    from climb.sweep.runner import run_sweep

    with_contacts = space.objective.contact_weight_m > 0
    per: list[list[TrialConfig]] = [[sim_config(space, rec, c) for rec in data] for c in candidates]
    configs = tuple({cfg.trial_id: cfg for row in per for cfg in row}.values())
    exp = Experiment(name=f"calibrate {space.name}", source=space.source, base=space.base, grids=(),
                     configs=configs)
    try:
        outcome = run_sweep(exp, runs_dir, backend, trial_fn=trial_fn, progress_stream=io.StringIO(),
                            tty=False, on_result=on_result)
    except SweepError as exc:
        raise CalibrateError(str(exc)) from None
    failed = {r.trial_id: r.error for r in outcome.failed}
    from climb.sweep.jobs import finished_trial_file

    out = []
    for cand, row in zip(candidates, per):
        ev = Evaluation(dict(cand))
        for rec, cfg in zip(data, row):
            if cfg.trial_id in failed:
                ev.error = f"{rec.label}: {failed[cfg.trial_id]}"
                break
            path = finished_trial_file(cfg, runs_dir)
            if path is None:
                ev.error = f"{rec.label}: its re-simulation was not recorded"
                break
            ev.paths.append(path)
            ev.residuals.append(residual_vector(rec.track, track_of_file(path, with_contacts), space.objective))
        out.append(ev)
    return out


__all__ = ["Evaluation", "InlineBackend", "evaluate", "sim_config"]
