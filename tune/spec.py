"""Tuning files: the family, its parameters' ranges, the worlds, the objective, the budget
and the pruning stages (the format: docs/tuning.md, "The tuning file").

A ``[stop]`` table (`RaceSpec`) races each candidate against the incumbent with the
stopping rule of analyze/sequential.py (tune/race.py).

``load_tuning(path)`` validates everything before anything runs: a bad key, range or value
stops with one `TuneError` line naming the file, the field and the value (the worlds'
tables, [base] / [random] / [grid], are an experiment file's and give `SweepError`'s lines,
climb/sweep/experiment.py).
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, TypeGuard

from climb.config import load_toml
from climb.config.catalog import did_you_mean
from climb.errors import ConfigError, StrategyError, SweepError, TuneError
from climb.sweep.experiment import unknown_key_message

TOP_LEVEL_KEYS = ("name", "description", "family", "study", "objective", "pruning", "params",
                  "candidates", "stop", "base", "random", "grid")
SAMPLERS = ("tpe", "cmaes")
PRUNERS = ("median", "percentile", "none")
METRICS = ("climb_rate",)
TIE_BREAKS = ("time_to_climb", "none")
KINDS = ("uniform", "loguniform", "int", "choice")
STUDY_KEYS = ("sampler", "seed", "startup_trials", "trials", "hours")
OBJECTIVE_KEYS = ("metric", "tie_break")
PRUNING_KEYS = ("pruner", "stages", "startup_trials", "percentile")
STOP_KEYS = ("alpha", "batch", "margin")


@dataclass(frozen=True)
class ParamSpec:
    """One tuned parameter: ``kind`` uniform | loguniform (float low, high) | int (low,
    high) | choice (values)."""

    name: str
    kind: str
    values: tuple[Any, ...]

    def contains(self, v: Any) -> bool:
        """`v` is one of the choices (of the same type: True is not 1), or within [low, high]."""
        if self.kind == "choice":
            return any(v == c and type(v) is type(c) for c in self.values)
        return self.values[0] <= v <= self.values[1]


@dataclass(frozen=True)
class RaceSpec:
    """The [stop] table of a tuning file: race each candidate against the incumbent (the
    best candidate evaluated on every world so far) with the stopping rule of
    analyze/sequential.py, beside optuna's pruner (tune/race.py)."""

    alpha: float = 0.05
    """Error rate of each race: the chance that a candidate at least as good as the
    incumbent (by `margin`) is stopped, under every look."""
    batch: int = 5
    """Worlds per look (every engine of each world)."""
    margin: float = 0.0
    """A candidate stops when the anytime-valid interval of its climb rate minus the
    incumbent's lies below `margin` (0: it is decided worse; 0.05: it cannot be better
    by 5 points or more)."""

    def looks(self, samples: int) -> list[int]:
        """The numbers of worlds after which a candidate is raced (before the last world)."""
        return list(range(self.batch, samples, self.batch))


@dataclass(frozen=True)
class TuningSpec:
    name: str
    source: str
    description: str
    family: str
    """The family's strategy reference as loaded (``module:Class`` or ``/abs/file.py:Class``)."""
    family_cls: Any
    family_code_sha256: str
    """SHA-256 of the family's module code without docstrings (`climb.record.model_hash`)."""
    params: tuple[ParamSpec, ...]
    fixed: dict[str, Any]
    """Parameters set to one value in [params] (not tuned)."""
    sampler: str = "tpe"
    seed: int = 0
    startup_trials: int = 10
    trials: int = 100
    hours: float = 0.0
    metric: str = "climb_rate"
    tie_break: str = "time_to_climb"
    pruner: str = "median"
    stages: tuple[int, ...] = ()
    """Cumulative world counts after which a candidate may be pruned; the last is every world."""
    prune_startup_trials: int = 5
    percentile: float = 25.0
    worlds_table: dict[str, Any] = field(default_factory=dict)
    """[base], [random], [grid] as read (an experiment file's tables)."""
    samples: int = 0
    trials_per_world: int = 0
    duration_s: float = 0.0
    candidates: tuple[dict[str, Any], ...] = ()
    """[[candidates]]: parameter sets evaluated first, after the family's defaults (each
    complete over the tuned parameters: the ones a table leaves out keep their defaults).
    Not part of `fingerprint`: they choose what is tried, not what a value means."""
    race: RaceSpec | None = None
    """[stop]: race candidates against the incumbent. Not part of `fingerprint`: like the
    pruner it decides which candidates are evaluated on every world, not what a value means."""

    def defaults(self) -> dict[str, Any]:
        """Every family parameter at its default, then the fixed ones."""
        base = self.family_cls.PARAMS
        return {**{f.name: getattr(base, f.name) for f in fields(base)}, **self.fixed}

    def experiment(self, strategy: str):
        """The worlds as an experiment (climb.sweep), every trial run by `strategy`."""
        from climb.sweep.experiment import experiment_from_dict

        return experiment_from_dict({"name": self.name, "description": self.description,
                                     **self.worlds_table}, self.source,
                                    base_overrides={"control.strategy": strategy})

    def fingerprint(self) -> str:
        """What a candidate's value means: the family (and its code), the parameter space,
        the worlds, the objective and the stages. A study resumes only with the same one."""
        doc = {"family": self.family, "family_code": self.family_code_sha256,
               "params": [[p.name, p.kind, list(p.values)] for p in self.params],
               "fixed": self.fixed, "worlds": self.worlds_table, "metric": self.metric,
               "tie_break": self.tie_break, "stages": list(self.stages)}
        return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()


def _number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _int(v: Any) -> TypeGuard[int]:
    return isinstance(v, int) and not isinstance(v, bool)


def _check_keys(table: Any, allowed: tuple[str, ...], where: str) -> dict[str, Any]:
    if not isinstance(table, dict):
        raise TuneError(f"{where} must be a table")
    for key in table:
        if key not in allowed:
            raise TuneError(f"{where}: {unknown_key_message(key, allowed)}")
    return table


def _load_family(name: Any, source: str) -> tuple[str, Any, str]:
    from climb.strategies.loader import load_strategy
    from climb.strategies.registry import resolve_reference

    if not isinstance(name, str) or not name.strip():
        raise TuneError(f"{source}: family = {name!r}: give the family's strategy name or "
                        "module:Class / FILE.py:Class (e.g. family = \"family\")")
    try:
        loaded = load_strategy(resolve_reference(name, Path(source).parent))
    except StrategyError as exc:
        raise TuneError(f"{source}: family = {name!r}: {exc}") from None
    cls = loaded.cls
    params = getattr(cls, "PARAMS", None)
    if params is None or not hasattr(params, "__dataclass_fields__"):
        raise TuneError(f"{source}: family = {name!r}: {cls.__name__} is no family (a family "
                        "class has PARAMS, a dataclass of its parameters' defaults, and takes "
                        "Cls(config, **params); see climb/strategies/family.py)")
    try:
        from climb.record.model_hash import code_digest

        text = Path(loaded.source_path).read_text() if loaded.source_path else ""
        code = hashlib.sha256(code_digest(text)).hexdigest() if text else ""
        if len(loaded.sources) > 1:  # and the modules it imports (climb/strategy.py)
            code = hashlib.sha256(f"{code}\0{loaded.source_sha256}".encode()).hexdigest()
    except (OSError, SyntaxError):
        code = loaded.source_sha256
    return loaded.reference, cls, code


def _check_param(name: str, spec: Any, default: Any, where: str, ranges: dict[str, Any]) -> ParamSpec | Any:
    """A [params] entry: a distribution table (-> ParamSpec) or one value (fixed)."""
    kind_of = "bool" if isinstance(default, bool) else "int" if _int(default) else "float"
    lo_ok, hi_ok = ranges.get(name, (-math.inf, math.inf))

    def check_value(v: Any) -> None:
        ok = (isinstance(v, bool) if kind_of == "bool" else _int(v) if kind_of == "int"
              else _number(v))
        if not ok:
            raise TuneError(f"{where} {name}: value {v!r} must be a{'n' if kind_of == 'int' else ''} "
                            f"{ {'bool': 'boolean', 'int': 'int', 'float': 'number'}[kind_of]}")
        if kind_of != "bool" and not lo_ok <= v <= hi_ok:
            raise TuneError(f"{where} {name}: value {v!r} outside the family's range "
                            f"[{lo_ok}, {hi_ok}]")

    if not isinstance(spec, dict):
        check_value(spec)
        return spec
    kinds = [k for k in KINDS if k in spec]
    if len(kinds) != 1 or len(spec) != 1:
        raise TuneError(f"{where} {name} = {spec!r}: give exactly one of {{ uniform = [low, high] }}, "
                        "{ loguniform = [low, high] }, { int = [low, high] }, { choice = [a, b, ...] } "
                        "or one value (fixed)")
    kind = kinds[0]
    values = spec[kind]
    if not isinstance(values, list) or not values:
        raise TuneError(f"{where} {name}: {kind} = {values!r} must be a non-empty list")
    if kind == "choice":
        for v in values:
            check_value(v)
        if len(set(map(repr, values))) != len(values):
            raise TuneError(f"{where} {name}: choice = {values!r} lists a value twice")
        return ParamSpec(name, kind, tuple(values))
    if kind_of == "bool":
        raise TuneError(f"{where} {name} = {spec!r}: a boolean parameter takes "
                        "{ choice = [true, false] } or one value")
    if kind == "int" and kind_of != "int":
        raise TuneError(f"{where} {name}: int = {values!r}: {name} is a float parameter "
                        "(use uniform or loguniform)")
    if kind in ("uniform", "loguniform") and kind_of == "int":
        raise TuneError(f"{where} {name}: {kind} = {values!r}: {name} is an int parameter "
                        "(use int = [low, high])")
    if len(values) != 2 or not all((_int if kind == "int" else _number)(v) for v in values) \
            or not values[0] < values[1]:
        raise TuneError(f"{where} {name}: {kind} = {values!r}: need [low, high], "
                        f"{'integers' if kind == 'int' else 'numbers'}, low < high")
    if kind == "loguniform" and values[0] <= 0:
        raise TuneError(f"{where} {name}: loguniform = {values!r}: need 0 < low")
    for v in values:
        check_value(v)
    return ParamSpec(name, kind, tuple(values))


def _positive_int(table: dict[str, Any], key: str, default: int, where: str, minimum: int = 1) -> int:
    v = table.get(key, default)
    if not _int(v) or v < minimum:
        raise TuneError(f"{where} {key} = {v!r}: must be an integer >= {minimum}")
    return v


def tuning_from_dict(data: dict[str, Any], source: str) -> TuningSpec:
    """Validate a parsed tuning file (see the module docstring)."""
    for key in data:
        if key not in TOP_LEVEL_KEYS:
            raise TuneError(f"{source}: {unknown_key_message(key, TOP_LEVEL_KEYS, 'a tuning file has')}")
    name = data.get("name")
    if not isinstance(name, str) or not name.strip() or "/" in name:
        raise TuneError(f"{source}: name = {name!r}: give the study's name (no '/'), "
                        "e.g. name = \"robust\"")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise TuneError(f"{source}: description = {description!r}: must be a string")
    family, cls, code = _load_family(data.get("family"), source)

    study = _check_keys(data.get("study", {}), STUDY_KEYS, f"{source}: [study]")
    sampler = study.get("sampler", "tpe")
    if sampler not in SAMPLERS:
        raise TuneError(f"{source}: [study] sampler = {sampler!r}: must be one of {', '.join(SAMPLERS)}")
    seed = _positive_int(study, "seed", 0, f"{source}: [study]", minimum=0)
    startup = _positive_int(study, "startup_trials", 10, f"{source}: [study]", minimum=0)
    trials = _positive_int(study, "trials", 100, f"{source}: [study]")
    hours = study.get("hours", 0.0)
    if not _number(hours) or hours < 0:
        raise TuneError(f"{source}: [study] hours = {hours!r}: must be a number >= 0 (0: no limit)")

    objective = _check_keys(data.get("objective", {}), OBJECTIVE_KEYS, f"{source}: [objective]")
    metric = objective.get("metric", "climb_rate")
    if metric not in METRICS:
        raise TuneError(f"{source}: [objective] metric = {metric!r}: must be one of {', '.join(METRICS)}")
    tie_break = objective.get("tie_break", "time_to_climb")
    if tie_break not in TIE_BREAKS:
        raise TuneError(f"{source}: [objective] tie_break = {tie_break!r}: must be one of "
                        f"{', '.join(TIE_BREAKS)}")

    defaults = cls.PARAMS
    ranges = dict(getattr(sys.modules.get(cls.__module__), "PARAM_RANGES", {}) or {})
    ranges.update(getattr(cls, "PARAM_RANGES", {}) or {})
    raw_params = data.get("params")
    if not isinstance(raw_params, dict) or not raw_params:
        raise TuneError(f"{source}: [params] missing or empty: list the parameters to tune, "
                        "e.g. steer_inner = { uniform = [-1.0, 1.0] }")
    known = [f.name for f in fields(defaults)]
    params: list[ParamSpec] = []
    fixed: dict[str, Any] = {}
    for pname, spec in raw_params.items():
        if pname not in known:
            hint = did_you_mean(str(pname), known)
            raise TuneError(f"{source}: [params] {pname!r} is not a parameter of "
                            f"{cls.__name__}; {hint + ' ' if hint else ''}(its parameters: "
                            f"{', '.join(known)})")
        out = _check_param(pname, spec, getattr(defaults, pname), f"{source}: [params]", ranges)
        if isinstance(out, ParamSpec):
            params.append(out)
        else:
            fixed[pname] = out
    if not params:
        raise TuneError(f"{source}: [params] fixes every parameter: give at least one a range")

    worlds_table: dict[str, Any] = {k: data[k] for k in ("base", "random", "grid") if k in data}
    if "random" not in worlds_table:
        raise TuneError(f"{source}: missing [random]: the tuning worlds (samples = N, seed = S, "
                        "field = { uniform = [low, high] }, ...; as data/experiments/benchmark.toml)")
    grid = worlds_table.get("grid", {})
    if isinstance(grid, dict) and ("control.strategy" in grid or "strategy" in grid.get("control", {})):
        raise TuneError(f"{source}: [grid] control.strategy: the tuner sets the strategy "
                        "(each candidate of the family); list the engines and other fields only")
    base = worlds_table.get("base", {})
    if isinstance(base, dict) and isinstance(base.get("control"), dict) and "strategy" in base["control"]:
        raise TuneError(f"{source}: [base] control.strategy: the tuner sets the strategy; remove it")
    spec = TuningSpec(name=name.strip(), source=source, description=description.strip(),
                      family=family, family_cls=cls, family_code_sha256=code,
                      params=tuple(params), fixed=fixed, sampler=sampler, seed=seed,
                      startup_trials=startup, trials=trials, hours=float(hours), metric=metric,
                      tie_break=tie_break, worlds_table=worlds_table)
    try:
        experiment = spec.experiment(family)   # validates the worlds (SweepError lines)
    except ConfigError as exc:
        raise SweepError(str(exc)) from None
    samples = experiment.random.samples
    per_world = len(experiment) // samples

    pruning = _check_keys(data.get("pruning", {}), PRUNING_KEYS, f"{source}: [pruning]")
    pruner = pruning.get("pruner", "median")
    if pruner not in PRUNERS:
        raise TuneError(f"{source}: [pruning] pruner = {pruner!r}: must be one of {', '.join(PRUNERS)}")
    stages = pruning.get("stages", [])
    if (not isinstance(stages, list) or not all(_int(s) for s in stages)
            or any(b <= a for a, b in zip(stages, stages[1:])) or any(s < 1 for s in stages)):
        raise TuneError(f"{source}: [pruning] stages = {stages!r}: give increasing numbers of "
                        f"worlds >= 1, e.g. [4, 12] (then all {samples})")
    if stages and stages[-1] > samples:
        raise TuneError(f"{source}: [pruning] stages = {stages!r}: {stages[-1]} worlds, but "
                        f"[random] samples = {samples}")
    stages = [s for s in stages if s < samples] + [samples]
    prune_startup = _positive_int(pruning, "startup_trials", 5, f"{source}: [pruning]", minimum=0)
    percentile = pruning.get("percentile", 25.0)
    if not _number(percentile) or not 0 < percentile < 100:
        raise TuneError(f"{source}: [pruning] percentile = {percentile!r}: must be in (0, 100)")
    candidates = _check_candidates(data.get("candidates", []), spec, ranges, source)
    race = _check_race(data["stop"], source) if "stop" in data else None
    from dataclasses import replace

    return replace(spec, candidates=candidates, race=race, pruner=pruner, stages=tuple(stages), prune_startup_trials=prune_startup,
                   percentile=float(percentile), samples=samples, trials_per_world=per_world,
                   duration_s=float(experiment.base.duration_s))


def _check_race(raw: Any, source: str) -> RaceSpec:
    """The [stop] table of a tuning file (docs/tuning.md, "Racing candidates")."""
    where = f"{source}: [stop]"
    table = _check_keys(raw, STOP_KEYS, where)
    alpha = table.get("alpha", 0.05)
    if not _number(alpha) or not 0 < alpha < 1:
        raise TuneError(f"{where} alpha = {alpha!r}: the error rate of each race, a number in "
                        "(0, 1), e.g. 0.05")
    batch = _positive_int(table, "batch", 5, where)
    margin = table.get("margin", 0.0)
    if not _number(margin) or not 0 <= margin < 1:
        raise TuneError(f"{where} margin = {margin!r}: a difference in climb rate in [0, 1) "
                        "(0: stop a candidate decided worse than the incumbent)")
    return RaceSpec(float(alpha), batch, float(margin))


def _check_candidates(raw: Any, spec: TuningSpec, ranges: dict[str, Any],
                      source: str) -> tuple[dict[str, Any], ...]:
    """[[candidates]] tables -> full parameter sets over the tuned parameters, each value
    inside its [params] range (a one-line `TuneError` naming the table and the value)."""
    if not isinstance(raw, list) or not all(isinstance(c, dict) for c in raw):
        raise TuneError(f"{source}: candidates must be [[candidates]] tables of parameter = value")
    tuned = {p.name: p for p in spec.params}
    defaults = spec.defaults()
    out = []
    for i, table in enumerate(raw, 1):
        where = f"{source}: [[candidates]] #{i}:"
        for name, v in table.items():
            if name not in tuned:
                what = "is fixed in [params]" if name in spec.fixed else "is not a tuned parameter"
                raise TuneError(f"{where} {name!r} {what} (tuned: {', '.join(tuned)})")
            p = tuned[name]
            _check_param(name, v, defaults[name], f"{where}", ranges)
            if not p.contains(v):
                raise TuneError(f"{where} {name} = {v!r}: not one of its choices {list(p.values)}"
                                if p.kind == "choice" else
                                f"{where} {name} = {v!r}: outside its range in [params] "
                                f"[{p.values[0]}, {p.values[1]}]")
        full = {name: table.get(name, defaults[name]) for name in tuned}
        for name, p in tuned.items():   # a default left in place must lie in the range too
            v = full[name]
            if p.kind != "choice" and not p.contains(v):
                raise TuneError(f"{where} {name}: its default {v!r} is outside its range in "
                                f"[params] [{p.values[0]}, {p.values[1]}]: give a value")
        out.append(full)
    return tuple(out)


def load_tuning(path: str | Path, *, samples: int | None = None,
                engines: tuple[str, ...] | None = None) -> TuningSpec:
    """Read and validate a tuning file (see the module docstring).

    `samples` (``climb tune --samples N``): only the first N of its [random] worlds, as
    ``climb sweep --samples`` (world i is drawn from its own generator: the same worlds);
    pruning stages at N worlds or more fall away. `engines` (``--engines``): run the worlds
    in these engines only (the [grid]'s ``physics.engine``). Either makes another study
    (other worlds: another fingerprint)."""
    p = Path(path)
    if not p.is_file():
        raise TuneError(f"{path}: no such tuning file")
    try:
        data = load_toml(p)
    except ConfigError as exc:
        raise TuneError(str(exc)) from None
    if samples is not None:
        data = with_samples(data, samples, str(path))
    if engines is not None:
        data = with_engines(data, engines, str(path))
    return tuning_from_dict(data, str(path))


def with_samples(data: dict[str, Any], samples: int, source: str) -> dict[str, Any]:
    """The tuning file's tables with only the first `samples` [random] worlds."""
    table = data.get("random")
    if not isinstance(table, dict):
        raise TuneError(f"--samples {samples}: {source} has no [random] worlds to take the first of")
    have = table.get("samples")
    if not _int(samples) or samples < 1 or (_int(have) and samples > have):
        raise TuneError(f"--samples {samples}: give 1 to {have} ({source}: [random] samples = {have})")
    out = {**data, "random": {**table, "samples": samples}}
    pruning = data.get("pruning")
    if isinstance(pruning, dict) and isinstance(pruning.get("stages"), list):
        stages = [s for s in pruning["stages"] if not _int(s) or s < samples]
        out["pruning"] = {**pruning, "stages": stages}
    return out


def with_engines(data: dict[str, Any], engines: tuple[str, ...], source: str) -> dict[str, Any]:
    """The tuning file's tables with its worlds run in `engines` only."""
    from climb.config.sections import ENGINES

    if not engines:
        raise TuneError(f"--engines: give one or more of {', '.join(ENGINES)}, comma-separated")
    for e in engines:
        if e not in ENGINES:
            hint = did_you_mean(e, ENGINES)
            raise TuneError(f"--engines {','.join(engines)}: {e!r} is not an engine; "
                            f"{hint + ' ' if hint else ''}(engines: {', '.join(ENGINES)})")
    if len(set(engines)) != len(engines):
        raise TuneError(f"--engines {','.join(engines)}: an engine is listed twice")
    grid = dict(data.get("grid") or {})
    physics = grid.get("physics")
    if isinstance(physics, dict) and "engine" in physics:  # [grid.physics] engine = [...]
        grid["physics"] = {k: v for k, v in physics.items() if k != "engine"}
        if not grid["physics"]:
            del grid["physics"]
    grid["physics.engine"] = list(engines)
    return {**data, "grid": grid}
