"""Experiment files: a base config and a grid of field values -> the list of trials.

An experiment file is TOML::

    name = "sensitivity"                 # required: names the report
    description = "..."                  # optional, one paragraph for the report

    [base]                               # optional: a TrialConfig in TOML layout
    duration_s = 20.0
    control.rate_hz = 60                 # dotted keys or [base.control] sub-tables

    [grid]                               # dotted field path -> list of values
    "control.strategy" = ["baseline", "fa"]
    "start.y0_m" = [-0.1425, 0.0]
    seed = [0, 1, 2]

The trials are the cartesian product of the ``[grid]`` lists applied to ``[base]``.
Instead of one ``[grid]`` table a file may hold several ``[[grid]]`` tables (an array of
tables): the trials are then the union of their products, with duplicates (same trial id)
kept once — the natural layout for a one-parameter-at-a-time sensitivity study. Every
key of a grid is a field path of `climb.config.field_paths()`; unquoted dotted keys
(``control.strategy = [...]``) mean the same as quoted ones.

A grid may list ``scenario = ["slope-10", "log-30deg", ...]``: each value names a scenario
file (``data/scenarios/<name>.toml``, or a path to a .toml file) whose tables are laid over
``[base]`` before the grid's other fields (docs/scenarios.md); the trial's ``scenario``
label is the file's own ``scenario`` key or its name.

Everything is validated before anything runs: unknown keys or field paths, empty or
non-list values, repeated values and values a `TrialConfig` refuses all stop with one
`SweepError` line naming the file and the field.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from climb.config import TrialConfig, apply_scenario, field_paths, find_scenario, load_toml
from climb.errors import ConfigError, SweepError

TOP_LEVEL_KEYS = ("name", "description", "base", "grid")

#: Fields that index a trial rather than describe a modelling choice: the heat maps put
#: y0 on one axis and draw one panel per strategy; seeds are the repetitions.
INDEX_FIELDS = ("control.strategy", "start.y0_m", "seed")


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

    @property
    def swept_fields(self) -> list[str]:
        """Every field path listed in any grid table, first-seen order."""
        out: list[str] = []
        for grid in self.grids:
            out.extend(p for p in grid if p not in out)
        return out

    @property
    def trial_ids(self) -> list[str]:
        return [c.trial_id for c in self.configs]

    def __len__(self) -> int:
        return len(self.configs)


def _flatten(table: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"control": {"strategy": [...]}}`` -> ``{"control.strategy": [...]}``."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        path = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flatten(value, f"{path}."))
        else:
            out[path] = value
    return out


def _check_grid(grid: Any, where: str, source: str) -> dict[str, tuple[Any, ...]]:
    if not isinstance(grid, dict):
        raise SweepError(f"{source}: [{where}] must be a table of field path = [values]")
    flat = _flatten(grid)
    if not flat:
        raise SweepError(f"{source}: [{where}] is empty: list at least one field, "
                         f"e.g. seed = [0, 1, 2]")
    known = set(field_paths())
    out: dict[str, tuple[Any, ...]] = {}
    for path, values in flat.items():
        if path not in known:
            raise SweepError(f"{source}: [{where}] unknown config field {path!r} "
                             f"(see `climb.config.field_paths()`, e.g. start.y0_m, seed)")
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
            raise SweepError(f"{source}: unknown key {key!r} (known: {', '.join(TOP_LEVEL_KEYS)})")
    name = data.get("name")
    if not isinstance(name, str) or not name.strip():
        raise SweepError(f"{source}: missing name = \"...\" (names the sweep and its report)")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise SweepError(f"{source}: description must be a string")
    base_table = data.get("base", {})
    if not isinstance(base_table, dict):
        raise SweepError(f"{source}: [base] must be a table (a TrialConfig in TOML layout)")
    try:
        base = TrialConfig.from_dict(base_table, source=f"{source} [base]")
        if base_overrides:
            base = base.with_overrides(base_overrides, source=f"{source} --set")
    except ConfigError as exc:
        raise SweepError(str(exc)) from None
    raw_grid = data.get("grid")
    if raw_grid is None:
        raise SweepError(f"{source}: missing [grid] (field path = [values], e.g. seed = [0, 1, 2])")
    if isinstance(raw_grid, list):
        if not raw_grid:
            raise SweepError(f"{source}: [[grid]] is empty")
        grids = [_check_grid(g, f"grid #{i + 1}", source) for i, g in enumerate(raw_grid)]
    else:
        grids = [_check_grid(raw_grid, "grid", source)]
    configs = expand(base, grids, source)
    return Experiment(name=name.strip(), source=source, base=base, grids=tuple(grids),
                      configs=configs, description=description.strip(),
                      base_overrides=dict(base_overrides or {}))


def load_experiment(path: str | Path, base_overrides: dict[str, Any] | None = None) -> Experiment:
    """Read, validate and resolve an experiment file (see the module docstring)."""
    try:
        data = load_toml(path)
    except ConfigError as exc:
        raise SweepError(str(exc)) from None
    return experiment_from_dict(data, str(path), base_overrides)


def experiment_from_grid(name: str, grid: dict[str, list[Any]], *,
                         base: TrialConfig | None = None, description: str = "",
                         source: str = "built-in") -> Experiment:
    """Build an experiment in code (the same validation as a file)."""
    base = base or TrialConfig()
    grids = [_check_grid(grid, "grid", source)]
    return Experiment(name=name, source=source, base=base, grids=tuple(grids),
                      configs=expand(base, grids, source), description=description)
