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
