"""Loading a `TrialConfig`: TOML files, dotted overrides, dotted field paths and values."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from climb.config.fields import dotted_paths
from climb.config.sections import TrialConfig
from climb.errors import ConfigError


def field_paths(cls: type = TrialConfig, prefix: str = "") -> list[str]:
    """Every dotted field path of the config (``robot.length_m``, ..., ``seed``)."""
    return dotted_paths(cls, prefix)


def field_value(cfg: TrialConfig, path: str) -> Any:
    """The value of dotted field `path` in `cfg` (``field_value(cfg, "robot.length_m")``)."""
    node: Any = cfg.to_dict()
    for part in path.split("."):
        node = node[part]
    return node


#: Tables and arrays nest at most this deep in a TOML file climb reads (its deepest own
#: layout is 3: ``[random]``, a field, its distribution's list); deeper is refused in one
#: line before anything walks it.
MAX_TOML_DEPTH = 32


def load_toml(path: str | Path) -> dict[str, Any]:
    """The TOML file at `path` as dicts; one-line `ConfigError` for a missing or
    unreadable file, bytes that are not UTF-8, bad TOML and nesting deeper than
    `MAX_TOML_DEPTH` (every command that reads TOML reads it here: config files,
    experiments, scenarios, tuning files, ROS 2 maps)."""
    p = Path(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError:
        raise ConfigError(f"{p}: no such config file") from None
    except IsADirectoryError:
        raise ConfigError(f"{p}: is a folder, not a TOML file") from None
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read ({exc.strerror})") from exc
    return parse_toml(raw, str(p))


def parse_toml(raw: bytes | str, source: str) -> dict[str, Any]:
    """`load_toml` of bytes already read (`source` names them in errors)."""
    if isinstance(raw, bytes):
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            line = raw[:exc.start].count(b"\n") + 1
            raise ConfigError(f"{source}: not UTF-8 text (byte 0x{raw[exc.start]:02x} on line "
                              f"{line}); TOML files are UTF-8: save it as UTF-8") from None
    else:
        text = raw
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{source}: not valid TOML ({exc})") from exc
    except RecursionError:
        data = None
    if data is None or nesting_depth(data) > MAX_TOML_DEPTH:
        raise ConfigError(f"{source}: not a TOML file climb reads (arrays or tables nested "
                          f"more than {MAX_TOML_DEPTH} levels deep)")
    return data


def nesting_depth(value: Any) -> int:
    """How deep dicts and lists nest in `value` (a scalar: 0), without recursion."""
    deepest, stack = 0, [(value, 0)]
    while stack:
        v, d = stack.pop()
        if isinstance(v, dict):
            v = list(v.values())
        if isinstance(v, list):
            deepest = max(deepest, d + 1)
            if d + 1 <= MAX_TOML_DEPTH:
                stack.extend((x, d + 1) for x in v)
    return deepest


def load_config(path: str | Path | None = None, overrides: dict[str, Any] | None = None) -> TrialConfig:
    """Defaults, then the TOML file (if any), then dotted overrides.

    A strategy file reference in the TOML file (``strategy = "mine.py:Cautious"``) is
    resolved against the TOML file's folder (`climb.strategy.resolve_reference`)."""
    cfg = TrialConfig()
    if path is not None:
        cfg = TrialConfig.from_dict(load_toml(path), source=str(path))
        if ":" in cfg.control.strategy:
            from climb.strategies.registry import resolve_reference

            resolved = resolve_reference(cfg.control.strategy, Path(path).parent)
            if resolved != cfg.control.strategy:
                cfg = cfg.with_overrides({"control.strategy": resolved}, source=str(path))
    if overrides:
        cfg = cfg.with_overrides(overrides)
    return cfg
