"""The search: optuna asks for candidate models, the data is re-simulated under each.

``run_search(space, data, out, backend, ...)``, the `climb tune` machinery:

- the study lives in ``OUT/study.db`` (optuna's RDB storage, one SQLite file): it resumes
  after Ctrl-C or a crash (``--resume``; a candidate that was running is finished first,
  with the re-simulations already on disk) and opens in ``optuna-dashboard``;
- the first candidate is the base model (the fitted fields' [base] values, where they lie
  in the ranges): the error before calibration; the base model is evaluated either way
  (`reference`, ``OUT/reference.json``);
- candidates are asked in batches (``--batch``, default the number of workers), and every
  re-simulation of a batch runs in one sweep on the backend (process pool, Ray, or this
  process with ``--workers 1``), into ``OUT/runs/``;
- TPE (default) or CMA-ES (optuna's CmaEsSampler, TPE for ``choice`` fields), minimising
  the residual's RMS (m); each candidate keeps, as user attributes, every recording's RMS
  and sum of squares (what the bootstrap over recordings resamples, calibrate/intervals.py);
- only the re-simulations of the base model and of the best candidate so far are kept in
  OUT/runs/ (the report overlays them); ``--keep-runs`` keeps every candidate's.

The objective is `climb.calibrate.residual` (trajectories) or, with ``--target-outcomes``,
`climb.calibrate.outcomes` (a table of which offsets climbed): both are a function of the
candidate's values that returns a value to minimise and attributes to keep.
"""

from __future__ import annotations

import json
import math
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, TextIO

from climb.calibrate.space import CalibrationSpace
from climb.errors import CalibrateError
from climb.tune.study import StudyOutcome as SearchOutcome  # what a search did: climb tune's

STUDY_DB = "study.db"
RUNS = "runs"
SAMPLERS = ("tpe", "cmaes")


def quiet_optuna() -> Any:
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    return optuna


def make_sampler(kind: str, seed: int, startup: int) -> Any:
    optuna = quiet_optuna()
    tpe = optuna.samplers.TPESampler(seed=seed, n_startup_trials=startup, multivariate=True)
    if kind == "cmaes":
        return optuna.samplers.CmaEsSampler(seed=seed, n_startup_trials=startup, independent_sampler=tpe,
                                            warn_independent_sampling=False)
    return tpe


def distributions(space: CalibrationSpace) -> dict[str, Any]:
    d = quiet_optuna().distributions
    out: dict[str, Any] = {}
    for f in space.fields:
        if f.kind == "choice":
            out[f.path] = d.CategoricalDistribution(list(f.values))
        else:
            out[f.path] = d.FloatDistribution(f.low, f.high, log=f.kind == "loguniform")
    return out


def suggest(trial: Any, space: CalibrationSpace) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for f in space.fields:
        if f.kind == "choice":
            out[f.path] = trial.suggest_categorical(f.path, list(f.values))
        else:
            out[f.path] = trial.suggest_float(f.path, f.low, f.high, log=f.kind == "loguniform")
    return out


def storage_url(out: Path) -> str:
    return f"sqlite:///{(out / STUDY_DB).resolve()}"


@dataclass
class ObjectiveResult:
    """What an objective gives back for one candidate."""

    value: float
    """To minimise (inf: the candidate failed)."""
    attrs: dict[str, Any] = field(default_factory=dict)
    """Kept with the candidate in the study (JSON-ready)."""
    keep: list[Path] = field(default_factory=list)
    """Files that may be deleted when the candidate is neither the best nor the reference."""
    error: str = ""


#: (candidates, on_trial) -> one result each, in order: the objective of a batch
#: (`on_trial` is called as each of its trials finishes: the progress line).
BatchObjective = Callable[[list[dict[str, Any]], Callable[[Any], None]], list[ObjectiveResult]]


def open_study(name: str, out: Path, fingerprint: str, resume: bool, sampler: Any,
               attrs: dict[str, Any]) -> Any:
    """Create (or, with `resume`, load and check) the study in ``OUT/study.db``."""
    optuna = quiet_optuna()
    from climb.tune.study import check_study_db

    db = out / STUDY_DB
    if resume and not db.exists():
        raise CalibrateError(f"--resume: no study in {out} ({db} is missing); run without --resume to start one")
    if not resume and db.exists():
        raise CalibrateError(f"{out}: holds a calibration already ({db}); continue it with --resume, "
                             "or give another --out")
    out.mkdir(parents=True, exist_ok=True)
    if resume:
        from climb.errors import TuneError

        try:
            check_study_db(db)
        except TuneError as exc:
            raise CalibrateError(str(exc)) from None
    try:
        storage = optuna.storages.RDBStorage(storage_url(out))
        if resume:
            names = [s.study_name for s in optuna.get_all_study_summaries(storage)]
            if name not in names:
                raise CalibrateError(f"{db}: has no calibration {name!r}; it has {', '.join(names) or 'none'}")
            study = optuna.load_study(study_name=name, storage=storage, sampler=sampler)
            if study.user_attrs.get("fingerprint") != fingerprint:
                raise CalibrateError(f"{out}: its calibration was made with another space, data or objective "
                                     "(the fingerprint differs); its candidates would not compare: give another --out")
            return study
        study = optuna.create_study(storage=storage, study_name=name, direction="minimize", sampler=sampler)
    except CalibrateError:
        raise
    except Exception as exc:
        text = " ".join(str(exc).split())[:200]
        raise CalibrateError(f"{db}: cannot open the study ({text}); give another --out") from None
    study.set_user_attr("fingerprint", fingerprint)
    for k, v in attrs.items():
        study.set_user_attr(k, v)
    return study


def _best(study: Any) -> Any | None:
    try:
        return study.best_trial
    except ValueError:
        return None


def run_search(space: CalibrationSpace, objective: BatchObjective, out: Path, *, budget: int,
               fingerprint: str, attrs: dict[str, Any], sampler: str = "tpe", seed: int = 0,
               batch: int = 1, resume: bool = False, first: dict[str, Any] | None = None,
               keep_runs: bool = False, keep_always: list[Path] | None = None,
               progress_stream: TextIO | None = None, tty: bool | None = None,
               per_candidate: int = 1, what: str = "re-simulations") -> SearchOutcome:
    """Run the study in `out` until `budget` candidates are in it (module docstring).
    `first`: the candidate evaluated first (the base model). Ctrl-C leaves the running
    batch as running trials (continued on ``--resume``) and re-raises KeyboardInterrupt."""
    optuna = quiet_optuna()
    from optuna.trial import TrialState

    from climb.tune.study import TuneProgress, TuneState

    t0 = time.monotonic()
    startup = max(4, min(10, budget // 5))
    study = open_study(space.name, out, fingerprint, resume, make_sampler(sampler, seed + _n(out), startup), attrs)
    trials = study.get_trials(deepcopy=False)
    if not trials and first is not None and all(f.contains(first[f.path]) for f in space.fields):
        study.enqueue_trial(first, user_attrs={"note": "the base model"})
    done = [t for t in trials if t.state in (TrialState.COMPLETE, TrialState.FAIL)]
    leftovers = [t for t in trials if t.state == TrialState.RUNNING]
    best = _best(study)
    state = TuneState(budget=budget, finished=len(done), at_start=len(done),
                      complete=sum(t.state == TrialState.COMPLETE for t in done),
                      failed=sum(t.state == TrialState.FAIL for t in done),
                      best=_best_text(best), stages=1)
    progress = TuneProgress(state, progress_stream, tty)
    result = SearchOutcome(study)
    keep_always = [p.resolve() for p in (keep_always or [])]
    kept_best: list[Path] = list(map(Path, best.user_attrs.get("runs", []))) if best else []
    progress.message(f"calibrate {space.name!r}: {len(space.fields)} field(s), {sampler} sampler, "
                     f"{per_candidate} {what} per candidate, batches of {batch}; {len(done)} of "
                     f"{budget} candidates done -> {out}")
    try:
        while state.finished < budget:
            n = min(batch, budget - state.finished)
            asked: list[Any] = []
            while leftovers and len(asked) < n:
                frozen = leftovers.pop(0)
                asked.append(optuna.trial.Trial(study, frozen._trial_id))
            while len(asked) < n:
                asked.append(study.ask())
            params = [suggest(t, space) for t in asked]
            state.current, state.stage, state.stage_done = asked[0].number, 1, 0
            state.stage_total = per_candidate * len(asked)
            progress.draw()
            results = objective(params, progress.trial_done)
            for trial, p, res in zip(asked, params, results):
                for k, v in res.attrs.items():
                    trial.set_user_attr(k, v)
                if res.error or not math.isfinite(res.value):
                    trial.set_user_attr("error", res.error or "no value")
                    study.tell(trial, state=TrialState.FAIL)
                    state.failed += 1
                    result.failed.append(f"#{trial.number}: {res.error}")
                    what_line = f"#{trial.number} failed: {res.error}"
                else:
                    trial.set_user_attr("runs", [str(x) for x in res.keep])
                    study.tell(trial, res.value)
                    state.complete += 1
                    what_line = f"#{trial.number}: {res.value:.5g} (" + ", ".join(
                        f"{k.split('.')[-1]}={v:.4g}" if isinstance(v, float) else f"{k.split('.')[-1]}={v}"
                        for k, v in p.items()) + ")"
                    new_best = _best(study)
                    if new_best is not None and new_best.number == trial.number:
                        if not keep_runs:
                            _drop(kept_best, keep_always)
                        kept_best = list(res.keep)
                    elif not keep_runs:
                        _drop(res.keep, keep_always)
                result.new += 1
                state.finished += 1
                state.best = _best_text(_best(study))
                progress.candidate_done(what_line)
            state.current = None
    except KeyboardInterrupt:
        result.interrupted = True
        progress.message("interrupted: the running candidates are kept and continued first by the "
                         "same command with --resume")
        raise
    finally:
        progress.close()
        result.wall_s = time.monotonic() - t0
    return result


def _n(out: Path) -> int:
    """Candidates already in the study (the sampler's seed moves on a resume, so a resumed
    study does not repeat its first draws)."""
    db = out / STUDY_DB
    if not db.exists():
        return 0
    try:
        optuna = quiet_optuna()
        storage = optuna.storages.RDBStorage(storage_url(out))
        return sum(s.n_trials for s in optuna.get_all_study_summaries(storage))
    except Exception:
        return 0


def _drop(paths: list[Path], keep: list[Path]) -> None:
    for p in paths:
        if Path(p).resolve() in keep:
            continue
        try:
            Path(p).unlink()
        except OSError:
            pass


def _best_text(best: Any) -> str:
    if best is None:
        return "-"
    return f"#{best.number} {best.value:.5g}"


def completed(study: Any) -> list[Any]:
    """The study's complete candidates, in order."""
    from optuna.trial import TrialState

    return [t for t in study.get_trials(deepcopy=False) if t.state == TrialState.COMPLETE]


def write_json(path: Path, doc: dict[str, Any]) -> None:
    from climb.outfiles import write_text

    write_text(path, json.dumps(doc, indent=1, default=str), what=path.name, error=CalibrateError)
