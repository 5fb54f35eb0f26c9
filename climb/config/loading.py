"""Loading a `TrialConfig`: TOML files, nested dicts with type checks, dotted overrides."""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import fields
from pathlib import Path
from typing import Any, get_type_hints

from climb.config.sections import ObstacleConfig, TrialConfig
from climb.errors import ConfigError


def _type_ok(expected: Any, value: Any) -> tuple[bool, Any]:
    if expected is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return False, value
        return True, float(value)
    if expected is int:
        return (isinstance(value, int) and not isinstance(value, bool)), value
    if expected is bool:
        return isinstance(value, bool), value
    if expected is str:
        return isinstance(value, str), value
    return True, value


def _build(cls: type, data: Any, prefix: str, source: str) -> Any:
    where = prefix.rstrip(".") or "top level"
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: [{where}] must be a table")
    hints = get_type_hints(cls)
    known = {f.name for f in fields(cls)}
    for key in data:
        if key not in known:
            raise ConfigError(f"{source}: unknown key {prefix}{key!r} in [{where}] "
                              f"(known: {', '.join(sorted(known))})")
    kwargs: dict[str, Any] = {}
    for f in fields(cls):
        if f.name not in data:
            continue
        expected = hints[f.name]
        value = data[f.name]
        if f.name == "obstacles" and cls is TrialConfig:
            if not isinstance(value, (list, tuple)):
                raise ConfigError(f"{source}: obstacles must be a list of [[obstacles]] tables")
            kwargs[f.name] = tuple(_build(ObstacleConfig, o, prefix=f"obstacles.{i}.", source=source)
                                   for i, o in enumerate(value))
            continue
        if dataclasses.is_dataclass(expected):
            kwargs[f.name] = _build(expected, value, prefix=f"{prefix}{f.name}.", source=source)
            continue
        ok, coerced = _type_ok(expected, value)
        if not ok:
            raise ConfigError(f"{source}: {prefix}{f.name} = {value!r}: expected {expected.__name__}")
        kwargs[f.name] = coerced
    try:
        return cls(**kwargs)
    except ConfigError as exc:
        msg = str(exc)
        if cls is ObstacleConfig:
            msg = msg.replace("obstacles.", prefix, 1)
        raise ConfigError(f"{source}: {msg}") from None


def field_paths(cls: type = TrialConfig, prefix: str = "") -> list[str]:
    """Every dotted field path of the config (``robot.length_m``, ..., ``seed``)."""
    hints = get_type_hints(cls)
    out: list[str] = []
    for f in fields(cls):
        if f.name == "obstacles":
            continue  # a list: set obstacles.N.field, or sweep whole scenarios (docs/scenarios.md)
        if dataclasses.is_dataclass(hints[f.name]):
            out.extend(field_paths(hints[f.name], f"{prefix}{f.name}."))
        else:
            out.append(f"{prefix}{f.name}")
    return out


def field_value(cfg: TrialConfig, path: str) -> Any:
    """The value of dotted field `path` in `cfg` (``field_value(cfg, "robot.length_m")``)."""
    node: Any = cfg.to_dict()
    for part in path.split("."):
        node = node[part]
    return node


def load_toml(path: str | Path) -> dict[str, Any]:
    p = Path(path)
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"{p}: no such config file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p}: not valid TOML ({exc})") from exc
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read ({exc.strerror})") from exc


def load_config(path: str | Path | None = None, overrides: dict[str, Any] | None = None) -> TrialConfig:
    """Defaults, then the TOML file (if any), then dotted overrides.

    A strategy file reference in the TOML file (``strategy = "mine.py:Cautious"``) is
    resolved against the TOML file's folder (`climb.strategy.resolve_reference`)."""
    cfg = TrialConfig()
    if path is not None:
        cfg = TrialConfig.from_dict(load_toml(path), source=str(path))
        if ":" in cfg.control.strategy:
            from climb.strategy import resolve_reference

            resolved = resolve_reference(cfg.control.strategy, Path(path).parent)
            if resolved != cfg.control.strategy:
                cfg = cfg.with_overrides({"control.strategy": resolved}, source=str(path))
    if overrides:
        cfg = cfg.with_overrides(overrides)
    return cfg
