"""The study: optuna asks for candidates of the family, the sweep machinery evaluates them.

``run_study(spec, out, backend, ...)``:

- the study lives in ``OUT/study.db`` (optuna's RDB storage, one SQLite file), so it
  resumes after a crash or Ctrl-C (``--resume``) and opens in optuna's dashboard
  (``optuna-dashboard sqlite:///OUT/study.db``);
- a new study's first candidate is the family's defaults (where they lie in the ranges);
- each candidate is one small strategy file, ``OUT/candidates/NNNN/strategy.py`` (NNNN =
  optuna's trial number), a subclass of the family with its parameters fixed; its trials
  are the tuning file's worlds (`TuningSpec.experiment`), run stage by stage (the first
  worlds first, `TuningSpec.stages`) by ``climb.sweep.runner.run_sweep`` on the given
  backend (process pool or Ray) into ``OUT/candidates/NNNN/runs/`` and kept there;
- after each stage `climb analyze`'s outcomes give the climb rate so far, reported to
  optuna as the intermediate value (step = worlds so far); the pruner stops a candidate
  that is clearly worse; a candidate evaluated on every world gets its value
  (`Score.value`: the climb rate, ties broken by the time to climb);
- with a ``[stop]`` table, a candidate is also raced against the incumbent (the best
  candidate evaluated on every world) after every ``batch`` worlds: it stops, told to
  optuna as pruned, as soon as the anytime-valid interval of its climb rate minus the
  incumbent's on the same worlds lies below the margin (tune/race.py);
- a candidate interrupted (Ctrl-C, a crash) stays RUNNING in the study and is continued
  first on ``--resume``, with the same number, folder and finished recordings.
"""

from __future__ import annotations

import dataclasses
import errno
import io
import json
import sys
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from climb.errors import TuneError
from climb.outfiles import disk_is_full, os_error_hint
from climb.sweep.jobs import DEFAULT_TRIAL_FN, TrialResult
from climb.sweep.progress import format_duration
from climb.tune.spec import TuningSpec

STUDY_DB = "study.db"
CANDIDATES = "candidates"
#: The columns of analyze/ a candidate's result keeps per trial.
RESULT_COLUMNS = ("trial_id", "file", "physics.engine", "outcome", "failure_mode",
                  "t_outcome_s", "status")


# ----------------------------------------------------------------- the objective (pure)
@dataclass(frozen=True)
class Score:
    """A candidate on some worlds: ``climbed`` of ``n`` trials (analyze's outcome
    ``climbed``; any other outcome or none counts as not climbed), and the mean time to
    climb of the climbed ones."""

    climbed: int
    n: int
    mean_t_climb_s: float | None = None

    @property
    def rate(self) -> float:
        return self.climbed / self.n if self.n else 0.0

    def value(self, duration_s: float, tie_break: str = "time_to_climb") -> float:
        """The objective: k/n, plus, with the tie break, (1 - mean t_climb / duration) /
        (2n) (less than one trial's 1/n, so it only orders candidates that climb equally
        often: the faster one first)."""
        if tie_break == "none" or not self.climbed or not self.n or self.mean_t_climb_s is None:
            return self.rate
        frac = min(max(self.mean_t_climb_s / duration_s, 0.0), 1.0) if duration_s > 0 else 1.0
        return self.rate + (1.0 - frac) / (2 * self.n)

    def text(self) -> str:
        t = f", mean time to climb {self.mean_t_climb_s:.2f} s" if self.mean_t_climb_s is not None else ""
        return f"climbed {self.climbed}/{self.n} ({100 * self.rate:.1f} %){t}"


def trial_score(frozen) -> Score:
    """The `Score` a study trial carries (its ``score`` user attribute)."""
    d = frozen.user_attrs.get("score") or {}
    return Score(int(d.get("climbed", 0)), int(d.get("n", 0)), d.get("mean_t_climb_s"))


def score_rows(rows: list[dict[str, Any]]) -> Score:
    """`Score` of analyze/ rows (dicts with ``outcome`` and ``t_outcome_s``)."""
    times = [float(r["t_outcome_s"]) for r in rows
             if r.get("outcome") == "climbed" and r.get("t_outcome_s") is not None]
    k = sum(1 for r in rows if r.get("outcome") == "climbed")
    return Score(k, len(rows), sum(times) / len(times) if times else None)


# ----------------------------------------------------------------- candidates on disk
def candidate_dir(out: Path, number: int) -> Path:
    return out / CANDIDATES / f"{number:04d}"


def candidate_source(spec: TuningSpec, number: int, params: dict[str, Any]) -> str:
    """The strategy file of one candidate: the family with `params` fixed."""
    lines = [f'"""Candidate {number:04d} of the climb tune study {spec.name!r} '
             f'({spec.source}; optuna trial number {number} in OUT/study.db).',
             "",
             f"Written by climb tune: the family {spec.family} with every parameter fixed here.",
             '"""', "", "from climb.strategy import load_strategy", "", "PARAMS = {"]
    lines += [f"    {k!r}: {v!r}," for k, v in params.items()]
    lines += ["}", "", f"_Family = load_strategy({spec.family!r}).cls", "", "",
              "class Candidate(_Family):", "    def __init__(self, config):",
              "        super().__init__(config, **PARAMS)", ""]
    return "\n".join(lines)


def write_candidate(spec: TuningSpec, out: Path, number: int, params: dict[str, Any]) -> str:
    """Write (once) the candidate's strategy file; returns its strategy reference."""
    folder = candidate_dir(out, number)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "strategy.py"
    text = candidate_source(spec, number, params)
    if not path.exists():
        path.write_text(text)
    elif path.read_text() != text:
        raise TuneError(f"{path}: holds other parameters than candidate {number} of the study; "
                        "the folder was changed by hand (move it aside to re-evaluate)")
    return f"{path.resolve()}:Candidate"


# ----------------------------------------------------------------- progress
@dataclass
class TuneState:
    budget: int
    finished: int = 0
    """Candidates finished (complete, pruned, failed) in the study, this run's included."""
    at_start: int = 0
    complete: int = 0
    pruned: int = 0
    failed: int = 0
    best: str = "-"
    current: int | None = None
    stage: int = 0
    stages: int = 1
    stage_done: int = 0
    stage_total: int = 0
    started_s: float = field(default_factory=time.monotonic)
    racing: bool = False
    """The study races candidates ([stop]): the line shows how many were raced out."""
    raced: int = 0

    def eta_s(self, now_s: float) -> float | None:
        done = self.finished - self.at_start
        if done <= 0:
            return None
        return (now_s - self.started_s) / done * max(0, self.budget - self.finished)


def format_tune_line(s: TuneState, now_s: float) -> str:
    """``[12/200 candidates] pruned 3 failed 0 | best #7 climbed 41/60 (68.3 %) | #12 stage
    2/3 23/54 trials | 14m10s, ETA 3h05m``."""
    raced = f" raced {s.raced}" if s.racing else ""
    line = (f"[{s.finished}/{s.budget} candidates] pruned {s.pruned}{raced} failed {s.failed} | "
            f"best {s.best}")
    if s.current is not None:
        line += (f" | #{s.current} stage {s.stage}/{s.stages} "
                 f"{s.stage_done}/{s.stage_total} trials")
    return line + f" | {format_duration(now_s - s.started_s)}, ETA {format_duration(s.eta_s(now_s))}"


class TuneProgress:
    """The progress line on `stream` (stderr): rewritten in place on a TTY as trials finish,
    else one line per finished candidate."""

    def __init__(self, state: TuneState, stream: TextIO | None = None, tty: bool | None = None):
        self.state = state
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty() if tty is None else tty
        self._open = False

    def message(self, text: str) -> None:
        if self._open:
            self.stream.write("\r\x1b[K")
            self._open = False
        self.stream.write(text + "\n")
        self.stream.flush()

    def draw(self) -> None:
        if self.tty:
            self.stream.write("\r\x1b[K" + format_tune_line(self.state, time.monotonic()))
            self.stream.flush()
            self._open = True

    def trial_done(self, result: TrialResult) -> None:
        self.state.stage_done += 1
        self.draw()

    def candidate_done(self, text: str) -> None:
        line = format_tune_line(self.state, time.monotonic())
        self.message(f"{text}\n  {line}" if not self.tty else text)
        self.draw()

    def close(self) -> None:
        if self._open:
            self.stream.write("\n")
            self.stream.flush()
            self._open = False


# ----------------------------------------------------------------- optuna
def _quiet_optuna():
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    warnings.filterwarnings("ignore", message=".*is already reported.*")
    return optuna


def make_sampler(spec: TuningSpec, offset: int = 0):
    """TPE (default) or CMA-ES (optuna's CmaEsSampler; categorical parameters are sampled
    by TPE beside it). Seeded with the study seed plus `offset` (the candidates already in
    the study), so a resumed study does not repeat its first draws."""
    optuna = _quiet_optuna()
    seed = spec.seed + offset
    tpe = optuna.samplers.TPESampler(seed=seed, n_startup_trials=spec.startup_trials,
                                     multivariate=True)
    if spec.sampler == "cmaes":
        return optuna.samplers.CmaEsSampler(seed=seed, n_startup_trials=spec.startup_trials,
                                            independent_sampler=tpe,
                                            warn_independent_sampling=False)
    return tpe


def make_pruner(spec: TuningSpec):
    optuna = _quiet_optuna()
    if spec.pruner == "none" or len(spec.stages) < 2:
        return optuna.pruners.NopPruner()
    if spec.pruner == "percentile":
        return optuna.pruners.PercentilePruner(spec.percentile,
                                               n_startup_trials=spec.prune_startup_trials)
    return optuna.pruners.MedianPruner(n_startup_trials=spec.prune_startup_trials)


def storage_url(out: Path) -> str:
    return f"sqlite:///{(out / STUDY_DB).resolve()}"


def distribution(p) -> Any:
    optuna = _quiet_optuna()
    d = optuna.distributions
    if p.kind == "uniform":
        return d.FloatDistribution(float(p.values[0]), float(p.values[1]))
    if p.kind == "loguniform":
        return d.FloatDistribution(float(p.values[0]), float(p.values[1]), log=True)
    if p.kind == "int":
        return d.IntDistribution(int(p.values[0]), int(p.values[1]))
    return d.CategoricalDistribution(list(p.values))


def suggest(trial, spec: TuningSpec) -> dict[str, Any]:
    """Every tuned parameter from optuna, the fixed ones and the family's defaults beside."""
    out = spec.defaults()
    for p in spec.params:
        if p.kind in ("uniform", "loguniform"):
            out[p.name] = trial.suggest_float(p.name, float(p.values[0]), float(p.values[1]),
                                              log=p.kind == "loguniform")
        elif p.kind == "int":
            out[p.name] = trial.suggest_int(p.name, int(p.values[0]), int(p.values[1]))
        else:
            out[p.name] = trial.suggest_categorical(p.name, list(p.values))
    return out


def default_params_in_space(spec: TuningSpec) -> dict[str, Any] | None:
    """The family's defaults for the tuned parameters, if every one lies in its range."""
    d = spec.defaults()
    if not all(p.contains(d[p.name]) for p in spec.params):
        return None
    return {p.name: d[p.name] for p in spec.params}


#: The first 16 bytes of every SQLite 3 database file.
SQLITE_HEADER = b"SQLite format 3\x00"


def _first_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split("\n", 1)[0].split())
    return (text[:200] or type(exc).__name__)


def check_study_db(db: Path) -> None:
    """One-line `TuneError` for a ``study.db`` that cannot be a study: empty (it is never
    rewritten: the study it held may be elsewhere), or not an SQLite database."""
    try:
        with db.open("rb") as fh:
            head = fh.read(len(SQLITE_HEADER))
    except OSError as exc:
        raise TuneError(f"{db}: cannot read ({exc.strerror or exc})") from exc
    if not head:
        raise TuneError(f"{db}: empty (0 bytes), no study to continue; it is kept: delete it "
                        "to start a new study there, or give another --out")
    if head != SQLITE_HEADER:
        raise TuneError(f"{db}: not an SQLite database (its first bytes are not SQLite's "
                        "header), so no study climb can continue; restore it from a backup, "
                        "or give another --out (or delete it) to start a new study")


def open_study(spec: TuningSpec, out: Path, resume: bool, budget: int | None):
    """Create (or, with `resume`, load) the study in ``OUT/study.db``."""
    optuna = _quiet_optuna()
    db = out / STUDY_DB
    if resume and not db.exists():
        raise TuneError(f"--resume: no study in {out} ({db} is missing); run without --resume "
                        "to start one")
    if not resume and db.exists():
        raise TuneError(f"{out}: holds a study already ({db}); continue it with --resume, or "
                        "give another --out")
    out.mkdir(parents=True, exist_ok=True)
    if resume:
        check_study_db(db)
    try:
        storage = optuna.storages.RDBStorage(storage_url(out))
        names = [s.study_name for s in optuna.get_all_study_summaries(storage)] if resume else []
        if resume and spec.name in names:
            study = optuna.load_study(study_name=spec.name, storage=storage)
            _ = study.trials, study.user_attrs  # every table read once: damage shows here
    except Exception as exc:  # sqlalchemy's errors for a damaged database: one line
        raise TuneError(f"{db}: cannot read the study ({_first_line(exc)}): the file is "
                        "damaged; restore it from a backup, or give another --out (or delete "
                        "it) to start a new study") from None
    if resume:
        if spec.name not in names:
            raise TuneError(f"{db}: has no study {spec.name!r} (the tuning file's name); it has "
                            f"{', '.join(names) or 'none'}")
        was = study.user_attrs.get("fingerprint")
        if was != spec.fingerprint():
            raise TuneError(f"{spec.source}: its family, parameter ranges, worlds, objective or "
                            f"stages (or the family's code) changed since the study in {out} "
                            "began; its candidates would not be comparable: give another --out "
                            "(the budget, sampler and pruner may change on --resume)")
        study.sampler = make_sampler(spec, offset=len(study.trials))
        study.pruner = make_pruner(spec)
        if budget is not None:
            study.set_user_attr("budget", budget)
        enqueue_fixed(study, spec, int(study.user_attrs.get("budget", spec.trials)))
        return study
    study = optuna.create_study(storage=storage, study_name=spec.name, direction="maximize",
                                sampler=make_sampler(spec), pruner=make_pruner(spec))
    attrs: dict[str, Any] = {"fingerprint": spec.fingerprint(), "source": spec.source, "family": spec.family,
             "stages": list(spec.stages), "samples": spec.samples,
             "trials_per_world": spec.trials_per_world, "duration_s": spec.duration_s,
             "objective": f"{spec.metric}, ties: {spec.tie_break}",
             "budget": budget if budget is not None else spec.trials}
    for k, v in attrs.items():
        study.set_user_attr(k, v)
    study.set_user_attr(ENQUEUED, 0)
    enqueue_fixed(study, spec, attrs["budget"])
    return study


#: Study user attribute: how many of `fixed_queue` are queued so far (a study made before
#: it existed queued them all at once).
ENQUEUED = "enqueued"


def fixed_queue(spec: TuningSpec) -> list[tuple[dict[str, Any], str]]:
    """The candidates evaluated before the sampler's, in order, with their notes: the
    family's defaults (where they lie in the ranges), then the file's [[candidates]]."""
    out = []
    first = default_params_in_space(spec)
    if first is not None:
        out.append((first, "the family's defaults"))
    out += [(params, f"[[candidates]] #{i} of the tuning file")
            for i, params in enumerate(spec.candidates, 1)]
    return out


def enqueue_fixed(study, spec: TuningSpec, budget: int) -> int:
    """Queue (optuna's enqueue_trial) those of `fixed_queue` not queued yet that fit the
    `budget` (candidates in the study in all), keeping one place for the sampler while
    none of its candidates is in the study: a budget of 3 is the defaults, one
    [[candidates]] and one sampled candidate (the rest are queued when --resume raises the
    budget). Returns how many were queued now."""
    queue = fixed_queue(spec)
    done = int(study.user_attrs.get(ENQUEUED, len(queue)))
    trials = study.get_trials(deepcopy=False)
    sampled = sum(1 for t in trials if "note" not in t.user_attrs)
    room = budget - len(trials) - (1 if budget >= 2 and sampled == 0 else 0)
    n = max(0, min(len(queue) - done, room))
    for params, note in queue[done:done + n]:
        study.enqueue_trial(params, user_attrs={"note": note})
    if n:
        study.set_user_attr(ENQUEUED, done + n)
    return n


def write_manifest(spec: TuningSpec, out: Path, backend_desc: str) -> None:
    """``OUT/tune.json``: what the study runs (for a reader; the study itself is study.db)."""
    (out / "tune.json").write_text(json.dumps(
        {"name": spec.name, "source": spec.source, "family": spec.family,
         "fingerprint": spec.fingerprint(), "stages": list(spec.stages),
         "samples": spec.samples, "trials_per_world": spec.trials_per_world,
         "backend": backend_desc, "dashboard": f"optuna-dashboard {storage_url(out)}"}, indent=1))


class CandidateFailed(Exception):
    pass


class Raced(Exception):
    """A candidate stopped by the race ([stop], tune/race.py): told to optuna as pruned."""


@dataclass
class StudyOutcome:
    study: Any
    new: int = 0
    failed: list[str] = field(default_factory=list)
    interrupted: bool = False
    wall_s: float = 0.0


def _counts(study) -> tuple[int, int, int, int]:
    from optuna.trial import TrialState

    states = [t.state for t in study.get_trials(deepcopy=False)]
    c, p, f = (states.count(TrialState.COMPLETE), states.count(TrialState.PRUNED),
               states.count(TrialState.FAIL))
    return c + p + f, c, p, f


def _best_text(study) -> str:
    try:
        b = study.best_trial
    except ValueError:
        return "-"
    sc = trial_score(b)
    return (f"#{b.number} climbed {sc.climbed}/{sc.n} ({100 * sc.rate:.1f} %)" if sc.n
            else f"#{b.number} {b.value:.4f}")


def evaluate(trial, spec: TuningSpec, out: Path, backend, progress: TuneProgress,
             reported: dict[int, float], trial_fn: str = DEFAULT_TRIAL_FN) -> float:
    """Run one candidate stage by stage (module docstring); returns its value, raises
    ``optuna.TrialPruned`` or `CandidateFailed`."""
    import optuna

    from climb.analyze.batch import analyze_paths
    from climb.sweep.runner import run_sweep

    number = trial.number
    params = suggest(trial, spec)
    reference = write_candidate(spec, out, number, params)
    experiment = spec.experiment(reference)
    runs = candidate_dir(out, number) / "runs"
    rows: list[dict[str, Any]] = []
    slot = _slots(experiment)
    incumbent = incumbent_rows(trial.study, out) if spec.race is not None else None
    looks = set(spec.race.looks(spec.samples)) if spec.race is not None and incumbent else set()
    if incumbent:
        trial.set_user_attr("incumbent", incumbent[0])
    stages = set(spec.stages)
    steps = sorted(stages | looks)
    lo = 0
    st = progress.state
    st.current, st.stages = number, len(steps)
    for i, hi in enumerate(steps):
        configs = tuple(c for c in experiment.configs if lo <= experiment.worlds[c.trial_id] < hi)
        st.stage, st.stage_done, st.stage_total = i + 1, 0, len(configs)
        progress.draw()
        sub = dataclasses.replace(experiment, configs=configs,
                                  worlds={c.trial_id: experiment.worlds[c.trial_id] for c in configs})
        outcome = run_sweep(sub, runs, backend, trial_fn=trial_fn, progress_stream=io.StringIO(),
                            tty=False, on_result=progress.trial_done)
        if outcome.failed:
            r = outcome.failed[0]
            raise CandidateFailed(f"{len(outcome.failed)} trial(s) failed, e.g. "
                                  f"{r.file_name or r.trial_id}: {r.error}")
        frame = analyze_paths(outcome.paths, workers=1)
        world_of = {c.trial_id: experiment.worlds[c.trial_id] for c in configs}
        for row in frame.select([c for c in RESULT_COLUMNS if c in frame.columns]).iter_rows(named=True):
            trial_id = str(row.get("trial_id"))
            row["world"] = world_of.get(trial_id)
            row["slot"] = slot.get(trial_id)
            rows.append(row)
        score = score_rows(rows)
        last = hi == steps[-1]
        _write_result(out, number, params, rows, score, spec, state="complete" if last else "running")
        trial.set_user_attr("score", {"climbed": score.climbed, "n": score.n, "worlds": hi,
                                      "mean_t_climb_s": score.mean_t_climb_s})
        if hi in stages and hi not in reported:
            trial.report(score.rate, step=hi)
            reported[hi] = score.rate
        if hi in stages and not last and trial.should_prune():
            _write_result(out, number, params, rows, score, spec, state="pruned")
            raise optuna.TrialPruned(f"climb rate {score.rate:.3f} after {hi} worlds")
        if hi in looks and incumbent is not None and spec.race is not None:
            from climb.tune.race import race

            verdict = race(rows, incumbent[1], spec.race, hi)
            if verdict.stop:
                _write_result(out, number, params, rows, score, spec, state="raced")
                trial.set_user_attr("raced", verdict.to_dict(incumbent[0]))
                if hi not in reported:
                    trial.report(score.rate, step=hi)
                    reported[hi] = score.rate
                raise Raced(verdict.text(incumbent[0], spec.race.margin))
        lo = hi
    return score.value(spec.duration_s, spec.tie_break)


def _slots(experiment) -> dict[str, int]:
    """trial id -> its place among its world's trials (the same for every candidate: the
    worlds' configs differ only in the strategy), which pairs two candidates' trials."""
    seen: dict[int, int] = {}
    out = {}
    for c in experiment.configs:
        w = experiment.worlds[c.trial_id]
        out[c.trial_id] = seen.get(w, 0)
        seen[w] = out[c.trial_id] + 1
    return out


def incumbent_rows(study, out: Path) -> tuple[int, list[dict[str, Any]]] | None:
    """(number, per-trial rows) of the best candidate evaluated on every world (optuna's
    best trial), from its ``result.json``; None before the first one (or if its result
    is missing)."""
    try:
        best = study.best_trial
    except ValueError:
        return None
    try:
        doc = json.loads((candidate_dir(out, best.number) / "result.json").read_text())
    except (OSError, ValueError):
        return None
    return best.number, list(doc.get("trials") or [])


def _write_result(out: Path, number: int, params: dict[str, Any], rows: list[dict[str, Any]],
                  score: Score, spec: TuningSpec, state: str) -> None:
    doc = {"candidate": number, "state": state, "params": params, "climbed": score.climbed,
           "n": score.n, "rate": score.rate, "mean_t_climb_s": score.mean_t_climb_s,
           "value": score.value(spec.duration_s, spec.tie_break), "trials": rows}
    path = candidate_dir(out, number) / "result.json"
    tmp = path.with_name("result.json.part")
    tmp.write_text(json.dumps(doc, indent=1, default=str))
    tmp.replace(path)


def _race_text(spec: TuningSpec) -> str:
    r = spec.race
    if r is None:
        return ""
    return (f", raced against the incumbent every {r.batch} worlds ([stop] alpha {r.alpha:g}"
            f"{f', margin {r.margin:g}' if r.margin else ''})")


def run_study(spec: TuningSpec, out: Path, backend, *, budget: int | None = None,
              resume: bool = False, progress_stream: TextIO | None = None,
              tty: bool | None = None, trial_fn: str = DEFAULT_TRIAL_FN) -> StudyOutcome:
    """Run the study in `out` until `budget` candidates (complete, pruned or failed) are
    in it (module docstring). Ctrl-C stops the running candidate (it is continued on
    --resume) and re-raises `KeyboardInterrupt`. `trial_fn`: the sweep's trial function
    (tests pass a stand-in)."""
    from climb.locks import FolderLock

    with FolderLock(out, what="climb tune"):
        try:
            return _run_study(spec, out, backend, budget, resume, progress_stream, tty, trial_fn)
        except storage_errors() as exc:   # the study database could not be written
            raise TuneError(storage_failed(out, exc)) from None


_KEPT = ("the study keeps every candidate told so far and this one as running: free some "
         "space, then run the same command with --resume")


def storage_errors() -> tuple[type[BaseException], ...]:
    """What optuna's SQLite storage raises when the study cannot be written (a full disk, a
    locked or damaged file)."""
    import sqlite3

    import optuna
    import sqlalchemy.exc

    return (optuna.exceptions.StorageInternalError, sqlalchemy.exc.SQLAlchemyError, sqlite3.Error)


def storage_failed(out: Path, exc: BaseException) -> str:
    """The one line for a study database that could not be written."""
    cause = exc.__cause__ or exc
    text = " ".join(str(getattr(cause, "orig", None) or cause).split())[:160]
    if disk_is_full(out):
        text = os_error_hint(OSError(errno.ENOSPC, ""))
    return f"{out / 'study.db'}: the study could not be written ({text}); {_KEPT}"


def _trial_id(optuna, out: Path, study_name: str, number: int) -> int:
    """The storage's id of candidate `number` (to continue it), by optuna's public storage
    API: the frozen trial's own id is a private attribute."""
    storage = optuna.storages.RDBStorage(storage_url(out))
    return storage.get_trial_id_from_study_id_trial_number(storage.get_study_id_from_name(study_name), number)


def _run_study(spec, out, backend, budget, resume, progress_stream, tty, trial_fn) -> StudyOutcome:
    optuna = _quiet_optuna()
    from optuna.trial import TrialState

    t0 = time.monotonic()
    study = open_study(spec, out, resume, budget)
    write_manifest(spec, out, backend.description)
    total = int(study.user_attrs.get("budget", spec.trials))
    finished, complete, pruned, failed = _counts(study)
    raced = sum(1 for t in study.get_trials(deepcopy=False) if "raced" in t.user_attrs)
    state = TuneState(budget=total, finished=finished, at_start=finished, complete=complete,
                      pruned=pruned - raced, failed=failed, best=_best_text(study),
                      racing=spec.race is not None, raced=raced)
    progress = TuneProgress(state, progress_stream, tty)
    result = StudyOutcome(study)
    leftovers = [t for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,))]
    progress.message(f"tune {spec.name!r}: {spec.samples} worlds x {spec.trials_per_world} "
                     f"trials per candidate (stages {', '.join(map(str, spec.stages))} worlds), "
                     f"{len(spec.params)} parameters, {spec.sampler} sampler, {spec.pruner} "
                     f"pruner{_race_text(spec)}; {finished} of {total} candidates done"
                     + (f", continuing #{', #'.join(str(t.number) for t in leftovers)}"
                        if leftovers and finished < total else "")
                     + f" ({backend.description}) -> {out}")
    deadline = t0 + spec.hours * 3600 if spec.hours > 0 else None
    try:
        while state.finished < total:
            if deadline is not None and time.monotonic() > deadline:
                progress.message(f"[study] hours = {spec.hours}: time budget reached")
                break
            if leftovers:
                frozen = leftovers.pop(0)
                trial = optuna.trial.Trial(study, _trial_id(optuna, out, spec.name, frozen.number))
                reported = dict(frozen.intermediate_values)
            else:
                trial, reported = study.ask(), {}
            try:
                value = evaluate(trial, spec, out, backend, progress, reported, trial_fn)
            except Raced as exc:
                study.tell(trial, state=TrialState.PRUNED)
                state.raced += 1
                what = f"#{trial.number} raced out after {max(reported)} worlds: {exc}"
            except optuna.TrialPruned:
                study.tell(trial, state=TrialState.PRUNED)
                state.pruned += 1
                what = f"#{trial.number} pruned after {max(reported)} worlds: climb rate {reported[max(reported)]:.3f}"
            except CandidateFailed as exc:
                if disk_is_full(out):   # every next candidate would fail the same way
                    raise TuneError(f"candidate #{trial.number}: {exc}; {_KEPT}") from None
                trial.set_user_attr("error", str(exc))
                study.tell(trial, state=TrialState.FAIL)
                state.failed += 1
                result.failed.append(f"#{trial.number}: {exc}")
                what = f"#{trial.number} failed: {exc}"
            else:
                study.tell(trial, value)
                state.complete += 1
                sc = trial_score(study.trials[trial.number])
                what = f"#{trial.number} complete: {sc.text()}, value {value:.4f}"
            result.new += 1
            state.finished += 1
            state.current = None
            state.best = _best_text(study)
            progress.candidate_done(what)
    except KeyboardInterrupt:
        result.interrupted = True
        progress.message(f"interrupted: candidate #{state.current} is kept as running and "
                         "continued first by the same command with --resume"
                         if state.current is not None else
                         "interrupted between candidates: the same command with --resume goes on")
        raise
    finally:
        progress.close()
        result.wall_s = time.monotonic() - t0
    return result
