"""Experiment files: a base config and grids (or random worlds) of field values -> the
list of trials (the format: docs/sweeps.md, "Experiment files").

- ``[base]`` (a `TrialConfig` in TOML layout) and one ``[grid]`` or several ``[[grid]]``
  tables (dotted field path -> list of values): the trials are the union of the grids'
  cartesian products over the base, a trial id kept once;
- ``[random]``: `samples` worlds, world i drawn from ``numpy.random.default_rng([seed,
  i])`` (fields in file order, so adding samples keeps the earlier worlds), each run with
  every grid point: a paired design (`Experiment.worlds`: trial id -> world index);
- ``[stop]`` (with [random]): run the worlds in batches and stop when every comparison it
  names is decided (`Experiment.stop`, analyze/sequential.py; run by
  climb/sweep/sequential.py); a run control, not part of any trial's config;
- strategy references resolve against the experiment file's folder, scenario names
  against data/scenarios/ (`climb.config.find_scenario`).

Everything is validated before anything runs: a bad key, field path or value stops with
one `SweepError` line naming the file and the field. `paper_experiment()` is the paper's
Fig. 9 grid (`PAPER_GRID`).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from climb.engines import ENGINES
from climb.config import PAPER_Y0_M, TrialConfig, apply_scenario, field_paths, find_scenario, load_toml
from climb.config.catalog import did_you_mean, unknown_field_message
from climb.config.fields import flatten_dotted
from climb.errors import ConfigError, SweepError

if TYPE_CHECKING:  # analyze/sequential.py imports numpy and polars: only when a [stop] is read
    from climb.analyze.sequential import StopSpec

TOP_LEVEL_KEYS = ("name", "description", "base", "grid", "random", "stop")
STOP_KEYS = ("compare", "margin", "alpha", "batch", "max")
DISTRIBUTIONS = ("uniform", "choice", "normal", "loguniform")

#: The paper's Fig. 9 grid: 9 offsets x seeds 0, 1, 2 x {baseline, fa} = 54 trials on the
#: default config (= data/experiments/paper.toml).
PAPER_GRID: dict[str, list[Any]] = {
    "control.strategy": ["baseline", "fa"],
    "start.y0_m": list(PAPER_Y0_M),
    "seed": [0, 1, 2],
}


@dataclass(frozen=True)
class Experiment:
    """A resolved experiment: every trial's full config, in a stable order."""

    name: str
    source: str
    base: TrialConfig
    grids: tuple[dict[str, tuple[Any, ...]], ...]
    """One dict per grid table: field path -> the values listed (file order)."""
    configs: tuple[TrialConfig, ...]
    description: str = ""
    base_overrides: dict[str, Any] = field(default_factory=dict)
    random: "RandomSpec | None" = None
    worlds: dict[str, int] = field(default_factory=dict)
    """trial id -> index of its sampled world (only with [random])."""
    stop: StopSpec | None = None
    """The [stop] table: run the worlds in batches and stop when every comparison is
    decided (climb/sweep/sequential.py). A run control, not a config field: it never
    enters a trial id."""

    def world_configs(self, lo: int, hi: int) -> "Experiment":
        """The same experiment with only the trials of worlds lo <= i < hi (a batch)."""
        from dataclasses import replace

        configs = tuple(c for c in self.configs if lo <= self.worlds.get(c.trial_id, -1) < hi)
        return replace(self, configs=configs,
                       worlds={c.trial_id: self.worlds[c.trial_id] for c in configs})

    @property
    def sampled_fields(self) -> list[str]:
        """The [random] field paths (file order), [] without [random]."""
        return list(self.random.fields) if self.random else []

    @property
    def swept_fields(self) -> list[str]:
        """Every field path listed in any grid table or [random], first-seen order."""
        out: list[str] = []
        for grid in self.grids:
            out.extend(p for p in grid if p not in out)
        out.extend(p for p in self.sampled_fields if p not in out)
        if self.random and self.random.draws_trial_seed and "seed" not in out:
            out.append("seed")
        return out

    @property
    def trial_ids(self) -> list[str]:
        return [c.trial_id for c in self.configs]

    def __len__(self) -> int:
        return len(self.configs)


def is_uncertainty_experiment(experiment: "Experiment") -> bool:
    """An uncertainty experiment (data/experiments/uncertainty.toml): a [random] table of
    model parameters, and a [grid] that runs the paper's experiment in every sampled model,
    i.e. lists ``start.y0_m`` = exactly the paper's nine offsets and ``control.strategy``
    with "baseline" and at least one other strategy (and ``start.y0_m`` is not sampled).
    Its report leads with analyze/uncertainty.py (the verdict over the prior)."""
    if experiment.random is None or "start.y0_m" in experiment.random.fields:
        return False
    for grid in experiment.grids:
        y0 = grid.get("start.y0_m", ())
        strategies = set(grid.get("control.strategy", ()))
        if (sorted(float(v) for v in y0) == sorted(PAPER_Y0_M) and len(y0) == len(PAPER_Y0_M)
                and "baseline" in strategies and len(strategies) >= 2):
            return True
    return False




def unknown_key_message(key: Any, allowed: list[str] | tuple[str, ...], known_as: str = "known:") -> str:
    """``unknown key 'x'; did you mean y? (KNOWN_AS a, b, c)``: a table of an experiment or
    tuning file with a key it does not take."""
    hint = did_you_mean(str(key), allowed)
    return f"unknown key {key!r}; {hint + ' ' if hint else ''}({known_as} {', '.join(allowed)})"


def _check_grid(grid: Any, where: str, source: str) -> dict[str, tuple[Any, ...]]:
    if not isinstance(grid, dict):
        raise SweepError(f"{source}: [{where}] must be a table of field path = [values]")
    flat = flatten_dotted(grid)
    if not flat:
        raise SweepError(f"{source}: [{where}] is empty: list at least one field, "
                         f"e.g. seed = [0, 1, 2]")
    known = set(field_paths())
    out: dict[str, tuple[Any, ...]] = {}
    for path, values in flat.items():
        if path not in known:
            raise SweepError(f"{source}: [{where}] {unknown_field_message(path)}")
        if not isinstance(values, list):
            raise SweepError(f"{source}: [{where}] {path} = {values!r}: must be a list of values")
        if not values:
            raise SweepError(f"{source}: [{where}] {path} = []: empty list, give at least one value")
        seen: list[Any] = []
        for v in values:
            if isinstance(v, (list, dict)):
                raise SweepError(f"{source}: [{where}] {path}: value {v!r} must be a number, "
                                 f"string or boolean")
            if any(v == s and type(v) is type(s) for s in seen):
                raise SweepError(f"{source}: [{where}] {path}: value {v!r} listed twice")
            seen.append(v)
        out[path] = tuple(values)
    return out


@dataclass(frozen=True)
class Distribution:
    """One [random] field: ``kind`` uniform (low, high) | loguniform (low, high) |
    normal (mean, sd, clip) | choice."""

    kind: str
    params: tuple[Any, ...]
    clip: tuple[float, float] | None = None
    engines: tuple[str, ...] | None = None
    """The engines in which this unknown exists (``engines = [...]``); in the others the
    field keeps its base value (the draw is still made, so the other fields' draws do not
    move). None: every engine."""
    stream: int = 0
    """``stream = N`` (N >= 1): drawn from world i's own generator for that stream,
    ``default_rng([seed, i, N])``, instead of the world's main one: a field added to an
    experiment later moves no other field's draw nor the world's trial seed (0: the main
    generator, fields in file order, then the seed)."""

    def draw(self, rng: Any) -> Any:
        if self.kind == "uniform":
            return round(float(rng.uniform(self.params[0], self.params[1])), 6)
        if self.kind == "loguniform":
            lo, hi = math.log(self.params[0]), math.log(self.params[1])
            return round(math.exp(float(rng.uniform(lo, hi))), 6)
        if self.kind == "normal":
            v = float(rng.normal(self.params[0], self.params[1]))
            if self.clip is not None:
                v = min(max(v, self.clip[0]), self.clip[1])
            return round(v, 6)
        return self.params[int(rng.integers(len(self.params)))]


@dataclass(frozen=True)
class RandomSpec:
    """The [random] table: `samples` worlds from `seed`, one `Distribution` per field."""

    samples: int
    seed: int
    fields: dict[str, Distribution]
    draws_trial_seed: bool = True
    """Each world also draws its trial ``seed`` (unless ``seed`` is listed elsewhere)."""

    def world(self, i: int) -> dict[str, Any]:
        """World i: field path -> value (plus ``seed`` when `draws_trial_seed`)."""
        import numpy as np

        rng = np.random.default_rng([self.seed, i])
        streams: dict[int, Any] = {}
        out = {}
        for path, dist in self.fields.items():
            if dist.stream:
                if dist.stream not in streams:
                    streams[dist.stream] = np.random.default_rng([self.seed, i, dist.stream])
                out[path] = dist.draw(streams[dist.stream])
            else:
                out[path] = dist.draw(rng)
        if self.draws_trial_seed:
            out["seed"] = int(rng.integers(0, 2**31 - 1))
        return out

    def worlds(self) -> list[dict[str, Any]]:
        return [self.world(i) for i in range(self.samples)]


def _number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _flatten_random(table: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Like `flatten_dotted`, but a config field's table (its distribution) is a leaf."""
    known = set(field_paths())
    out: dict[str, Any] = {}
    for key, value in table.items():
        path = f"{prefix}{key}"
        if (isinstance(value, dict) and path not in known
                and not any(k in value for k in DISTRIBUTIONS)):
            out.update(_flatten_random(value, f"{path}."))
        else:
            out[path] = value
    return out


def _check_random(raw: Any, source: str, grid_fields: set[str]) -> RandomSpec:
    where = f"{source}: [random]"
    if not isinstance(raw, dict):
        raise SweepError(f"{where} must be a table: samples = N, seed = S, "
                         f"field = {{ uniform = [low, high] }}, ...")
    raw = dict(raw)
    samples, seed = raw.pop("samples", None), raw.pop("seed", None)
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise SweepError(f"{where} samples = {samples!r}: give the number of worlds, an integer >= 1")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise SweepError(f"{where} seed = {seed!r}: give the sampler's seed, an integer >= 0")
    flat = _flatten_random(raw)
    if not flat:
        raise SweepError(f"{where} lists no field: e.g. \"sphere.radius_m\" = {{ uniform = [0.04, 0.07] }}")
    known = set(field_paths())
    fields_: dict[str, Distribution] = {}
    for path, spec in flat.items():
        if path not in known:
            raise SweepError(f"{where} {unknown_field_message(path)}")
        if path in grid_fields:
            raise SweepError(f"{where} {path} is also listed in [grid]: sample it or list it, not both")
        if not isinstance(spec, dict) or sum(k in spec for k in DISTRIBUTIONS) != 1:
            raise SweepError(f"{where} {path} = {spec!r}: give exactly one of "
                             f"{{ uniform = [low, high] }}, {{ loguniform = [low, high] }}, "
                             f"{{ normal = [mean, sd] }}, {{ choice = [a, b, ...] }}")
        kind = next(k for k in DISTRIBUTIONS if k in spec)
        common = {kind, "engines", "stream"}
        extra = set(spec) - common - {"clip"} if kind == "normal" else set(spec) - common
        if extra:
            raise SweepError(f"{where} {path}: unknown key(s) {', '.join(sorted(extra))} "
                             f"({'clip = [low, high] only with normal' if 'clip' in extra else 'not a distribution parameter'})")
        params = spec[kind]
        if not isinstance(params, list) or not params:
            raise SweepError(f"{where} {path}: {kind} = {params!r} must be a non-empty list")
        clip = None
        if kind == "uniform":
            if len(params) != 2 or not all(_number(v) for v in params) or not params[0] < params[1]:
                raise SweepError(f"{where} {path}: uniform = {params!r}: need [low, high], numbers, low < high")
        elif kind == "loguniform":
            if (len(params) != 2 or not all(_number(v) for v in params)
                    or not 0 < params[0] < params[1]):
                raise SweepError(f"{where} {path}: loguniform = {params!r}: need [low, high], "
                                 f"numbers, 0 < low < high")
        elif kind == "normal":
            if len(params) != 2 or not all(_number(v) for v in params) or not params[1] > 0:
                raise SweepError(f"{where} {path}: normal = {params!r}: need [mean, sd], numbers, sd > 0")
            if "clip" in spec:
                c = spec["clip"]
                if (not isinstance(c, list) or len(c) != 2 or not all(_number(v) for v in c)
                        or not c[0] < c[1]):
                    raise SweepError(f"{where} {path}: clip = {c!r}: need [low, high], low < high")
                clip = (float(c[0]), float(c[1]))
        else:
            if any(isinstance(v, (list, dict)) for v in params):
                raise SweepError(f"{where} {path}: choice values must be numbers, strings or booleans")
        engines = None
        if "engines" in spec:
            e = spec["engines"]
            if (not isinstance(e, list) or not e or any(v not in ENGINES for v in e)
                    or len(set(e)) != len(e)):
                raise SweepError(f"{where} {path}: engines = {e!r}: give a list of distinct engines "
                                 f"from {', '.join(ENGINES)}")
            if path == "physics.engine":
                raise SweepError(f"{where} {path}: engines = ... cannot limit the engine itself")
            engines = tuple(e)
        stream = spec.get("stream", 0)
        if isinstance(stream, bool) or not isinstance(stream, int) or stream < 0:
            raise SweepError(f"{where} {path}: stream = {stream!r}: give an integer >= 1 (the "
                             "field's own generator), or leave it out")
        fields_[path] = Distribution(kind, tuple(params), clip, engines, stream)
    return RandomSpec(samples=samples, seed=seed, fields=fields_,
                      draws_trial_seed="seed" not in grid_fields and "seed" not in fields_)


def _apply_world(cfg: TrialConfig, values: dict[str, Any], i: int, world: dict[str, Any],
                 source: str) -> TrialConfig:
    try:
        return cfg.with_overrides(values, source=source)
    except ConfigError as exc:
        raise SweepError(f"{exc} ([random] world {i}: "
                         + ", ".join(f"{p}={v!r}" for p, v in world.items())
                         + "; narrow the distribution)") from None


def _engine_fields(spec: RandomSpec, world: dict[str, Any], engine: str) -> dict[str, Any]:
    """The draws of the fields limited to some engines (``engines = [...]``) that `engine` has."""
    return {p: world[p] for p, d in spec.fields.items() if d.engines is not None and engine in d.engines}


def world_config(base: TrialConfig, spec: RandomSpec, i: int, source: str) -> TrialConfig:
    """World i of `spec` on `base`, in base's engine: the trial `climb sweep` runs for world
    i at the grid point `base` already holds (`expand_random`'s config; `climb.env`'s
    ``world=``)."""
    world = spec.world(i)
    cfg = _apply_world(base, {p: v for p, v in world.items()
                              if p not in spec.fields or spec.fields[p].engines is None}, i, world, source)
    here = _engine_fields(spec, world, cfg.physics.engine)
    return _apply_world(cfg, here, i, world, source) if here else cfg


def _check_stop(raw: Any, source: str, grids: list[dict[str, tuple[Any, ...]]],
                spec: "RandomSpec | None", base_dir: Path) -> "StopSpec":
    """The [stop] table (docs/sweeps.md, "Studies that stop when decided")."""
    where = f"{source}: [stop]"
    if not isinstance(raw, dict):
        raise SweepError(f"{where} must be a table: compare = [[\"robust\", \"best_other\"]], "
                         "margin = 0.10, alpha = 0.05, batch = 20, max = 400")
    for key in raw:
        if key not in STOP_KEYS:
            raise SweepError(f"{where} {unknown_key_message(key, STOP_KEYS, 'it takes')}")
    if spec is None:
        raise SweepError(f"{where} needs [random] worlds: the rule adds worlds in batches "
                         "(samples = N, seed = S, field = { uniform = [low, high] }, ...)")
    from climb.analyze.sequential import BEST_OTHER, StopSpec
    from climb.strategies.registry import resolve_reference

    strategies = list(dict.fromkeys(v for g in grids for v in g.get("control.strategy", ())))
    if len(strategies) < 2:
        raise SweepError(f"{where} compares strategies: list two or more in [grid] "
                         "\"control.strategy\" = [...]")
    compare = raw.get("compare")
    example = 'e.g. compare = [["robust", "best_other"], ["robust", "fa"]]'
    if not isinstance(compare, list) or not compare:
        raise SweepError(f"{where} compare = {compare!r}: give a list of [A, B] pairs of the "
                         f"grid's strategies, B may be \"{BEST_OTHER}\" ({example})")
    pairs: list[tuple[str, str]] = []
    for item in compare:
        if (not isinstance(item, list) or len(item) != 2
                or not all(isinstance(v, str) and v for v in item)):
            raise SweepError(f"{where} compare: {item!r} is not a pair [A, B] of strategy names "
                             f"({example})")
        names = []
        for pos, v in enumerate(item):
            if v == BEST_OTHER:
                if pos == 0:
                    raise SweepError(f"{where} compare: {item!r}: \"{BEST_OTHER}\" is the second "
                                     "of a pair (A against the per-world best of the others)")
                names.append(v)
                continue
            name = resolve_reference(v, base_dir)
            if name not in strategies:
                shown = [str(x) for x in strategies]
                hint = did_you_mean(v, shown + [BEST_OTHER])
                raise SweepError(f"{where} compare: {v!r} is not a strategy of [grid] "
                                 f"control.strategy; {hint + ' ' if hint else ''}"
                                 f"(its strategies: {', '.join(shown)}; or {BEST_OTHER})")
            names.append(name)
        if names[0] == names[1]:
            raise SweepError(f"{where} compare: {item!r} compares a strategy with itself")
        if tuple(names) in pairs:
            raise SweepError(f"{where} compare: {item!r} is listed twice")
        pairs.append((names[0], names[1]))
    margin = raw.get("margin", 0.0)
    if not _number(margin) or not 0 <= margin < 1:
        raise SweepError(f"{where} margin = {margin!r}: the difference in climb rate that "
                         "matters, a number in [0, 1) (0.10 = 10 points; 0: only a direction decides)")
    alpha = raw.get("alpha", 0.05)
    if not _number(alpha) or not 0 < alpha < 1:
        raise SweepError(f"{where} alpha = {alpha!r}: the error rate of each comparison, "
                         "a number in (0, 1), e.g. 0.05")
    batch = raw.get("batch", 20)
    if isinstance(batch, bool) or not isinstance(batch, int) or batch < 1:
        raise SweepError(f"{where} batch = {batch!r}: worlds per look, an integer >= 1")
    most = raw.get("max", spec.samples)
    if isinstance(most, bool) or not isinstance(most, int) or most < 1:
        raise SweepError(f"{where} max = {most!r}: the most worlds to run, an integer >= 1")
    if most > spec.samples:
        raise SweepError(f"{where} max = {most}: more than [random] samples = {spec.samples}; "
                         f"raise samples too (world i is the same world whatever samples is)")
    return StopSpec(tuple(pairs), float(margin), float(alpha), batch, most)


def expand_random(base: TrialConfig, spec: RandomSpec, grids: list[dict[str, tuple[Any, ...]]],
                  source: str) -> tuple[tuple[TrialConfig, ...], dict[str, int]]:
    """World by world: every grid point (in `expand` order) applied to the sampled world.
    Returns the configs and trial id -> world index."""
    configs: list[TrialConfig] = []
    worlds: dict[str, int] = {}
    limited = {p for p, d in spec.fields.items() if d.engines is not None}
    for i, world in enumerate(spec.worlds()):
        world_base = _apply_world(base, {p: v for p, v in world.items() if p not in limited}, i, world, source)
        for cfg in (expand(world_base, grids, source) if grids else (world_base,)):
            here = _engine_fields(spec, world, cfg.physics.engine)
            if here:
                cfg = _apply_world(cfg, here, i, world, source)
            if cfg.trial_id not in worlds:
                worlds[cfg.trial_id] = i
                configs.append(cfg)
    return tuple(configs), worlds


def _resolve_strategy_values(grid: dict[str, tuple[Any, ...]], base_dir: Path) -> dict[str, tuple[Any, ...]]:
    if "control.strategy" not in grid:
        return grid
    from climb.strategies.registry import resolve_reference

    out = dict(grid)
    out["control.strategy"] = tuple(resolve_reference(v, base_dir) if isinstance(v, str) else v
                                    for v in grid["control.strategy"])
    return out


def check_strategies(configs: tuple[TrialConfig, ...], source: str) -> None:
    """Load every strategy of the experiment once (in this process), so a missing file or
    class stops the sweep before any trial runs."""
    from climb.errors import StrategyError
    from climb.strategies.loader import load_strategy

    for name in dict.fromkeys(c.control.strategy for c in configs):
        try:
            load_strategy(name)
        except StrategyError as exc:
            raise SweepError(f"{source}: {exc}") from None


def expand(base: TrialConfig, grids: list[dict[str, tuple[Any, ...]]],
           source: str) -> tuple[TrialConfig, ...]:
    """Every trial of the grids (cartesian product each, union over grids, first wins).

    Order: grid by grid, the product in the order the fields are listed (the last field
    varies fastest). Raises `SweepError` naming the first combination a config refuses.
    """
    configs: list[TrialConfig] = []
    seen: set[str] = set()
    scenarios: dict[str, TrialConfig] = {}
    here = Path(source).resolve().parent
    for grid in grids:
        paths = list(grid)
        for combo in itertools.product(*(grid[p] for p in paths)):
            overrides = dict(zip(paths, combo))
            try:
                start = base
                name = overrides.pop("scenario", None)
                if name is not None:
                    if name not in scenarios:
                        f = find_scenario(str(name), (here.parent / "scenarios", here))
                        scenarios[name] = apply_scenario(base, load_toml(f), source=str(f),
                                                         label=Path(str(name)).stem)
                    start = scenarios[name]
                cfg = start.with_overrides(overrides, source=source)
            except ConfigError as exc:
                raise SweepError(f"{exc} (grid point "
                                 + ", ".join(f"{p}={v!r}" for p, v in overrides.items())
                                 + ")") from None
            if cfg.trial_id not in seen:
                seen.add(cfg.trial_id)
                configs.append(cfg)
    return tuple(configs)


def experiment_from_dict(data: dict[str, Any], source: str,
                         base_overrides: dict[str, Any] | None = None) -> Experiment:
    """Validate a parsed experiment file and resolve all its trials.

    `base_overrides` (dotted paths, e.g. from ``--set``) are applied to ``[base]`` before
    the grid; a field that is also swept keeps the grid's values.
    """
    for key in data:
        if key not in TOP_LEVEL_KEYS:
            raise SweepError(f"{source}: {unknown_key_message(key, TOP_LEVEL_KEYS, 'an experiment file has')}")
    name = data.get("name")
    if not isinstance(name, str) or not name.strip():
        raise SweepError(f"{source}: missing name = \"...\" (names the sweep and its report)")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise SweepError(f"{source}: description must be a string")
    base_table = data.get("base", {})
    if not isinstance(base_table, dict):
        raise SweepError(f"{source}: [base] must be a table (a TrialConfig in TOML layout)")
    from climb.strategies.registry import resolve_reference

    base_dir = Path(source).parent if source not in ("built-in", "") else Path.cwd()
    try:
        base = TrialConfig.from_dict(base_table, source=f"{source} [base]")
        if ":" in base.control.strategy:
            base = base.with_overrides({"control.strategy": resolve_reference(
                base.control.strategy, base_dir)}, source=f"{source} [base]")
        if base_overrides:
            ov = dict(base_overrides)
            if isinstance(ov.get("control.strategy"), str):
                ov["control.strategy"] = resolve_reference(ov["control.strategy"])
            base = base.with_overrides(ov, source=f"{source} --set")
    except ConfigError as exc:
        raise SweepError(str(exc)) from None
    raw_grid = data.get("grid")
    raw_random = data.get("random")
    if raw_grid is None and raw_random is None:
        raise SweepError(f"{source}: missing [grid] (field path = [values], e.g. seed = [0, 1, 2])"
                         " or [random]")
    if raw_grid is None:
        grids = []
    elif isinstance(raw_grid, list):
        if not raw_grid:
            raise SweepError(f"{source}: [[grid]] is empty")
        grids = [_check_grid(g, f"grid #{i + 1}", source) for i, g in enumerate(raw_grid)]
    else:
        grids = [_check_grid(raw_grid, "grid", source)]
    grids = [_resolve_strategy_values(g, base_dir) for g in grids]
    random_spec = None
    worlds: dict[str, int] = {}
    if raw_random is not None:
        random_spec = _check_random(raw_random, source, {p for g in grids for p in g})
        configs, worlds = expand_random(base, random_spec, grids, source)
    else:
        configs = expand(base, grids, source)
    stop = None
    if "stop" in data:
        stop = _check_stop(data["stop"], source, grids, random_spec, base_dir)
    check_strategies(configs, source)
    return Experiment(name=name.strip(), source=source, base=base, grids=tuple(grids),
                      configs=configs, description=description.strip(),
                      base_overrides=dict(base_overrides or {}), random=random_spec,
                      worlds=worlds, stop=stop)


def load_experiment(path: str | Path, base_overrides: dict[str, Any] | None = None,
                    samples: int | None = None) -> Experiment:
    """Read, validate and resolve an experiment file (see the module docstring).

    `samples` (``climb sweep --samples N``): only the first N of the [random] worlds; world
    i is drawn from its own generator, so these are the file's worlds 0..N-1, and a later
    run of the whole file in the same folder keeps their trials. A [stop] ``max`` above N
    becomes N."""
    try:
        data = load_toml(path)
    except ConfigError as exc:
        raise SweepError(str(exc)) from None
    if samples is not None:
        table = data.get("random")
        if not isinstance(table, dict):
            raise SweepError(f"--samples {samples}: {path} has no [random] worlds to take the first of")
        have = table.get("samples")
        if not isinstance(samples, int) or samples < 1 or (isinstance(have, int) and samples > have):
            raise SweepError(f"--samples {samples}: give 1 to {have} ({path}: [random] samples = {have})")
        data = {**data, "random": {**table, "samples": samples}}
        stop = data.get("stop")
        if isinstance(stop, dict) and isinstance(stop.get("max"), int) and stop["max"] > samples:
            data["stop"] = {**stop, "max": samples}  # --samples N: at most N worlds
    return experiment_from_dict(data, str(path), base_overrides)


def experiment_from_grid(name: str, grid: dict[str, list[Any]], *,
                         base: TrialConfig | None = None, description: str = "",
                         source: str = "built-in") -> Experiment:
    """Build an experiment in code (the same validation as a file)."""
    base = base or TrialConfig()
    grids = [_check_grid(grid, "grid", source)]
    return Experiment(name=name, source=source, base=base, grids=tuple(grids),
                      configs=expand(base, grids, source), description=description)


def paper_experiment(base_overrides: dict[str, Any] | None = None) -> Experiment:
    """The paper's 54 trials (`PAPER_GRID`, optionally on a modified base config)."""
    return experiment_from_dict(
        {"name": "paper",
         "description": "The paper's Fig. 9 grid: 9 offsets x 3 seeded trials x "
                        "{baseline, fa}, default config.",
         "grid": PAPER_GRID}, "climb paper", base_overrides)
