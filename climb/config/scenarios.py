"""Scenario files: where a scenario name is looked up, and laying a scenario over a config."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from climb.config.sections import TrialConfig
from climb.errors import ConfigError

#: Where scenario names (``scenario = ["log-30deg", ...]`` in an experiment grid) are
#: looked up: data/scenarios/ of the working directory, then of the repository.
SCENARIO_DIRS = (Path("data/scenarios"), Path(__file__).resolve().parents[2] / "data" / "scenarios")


def find_scenario(name: str, extra_dirs: tuple[Path, ...] = ()) -> Path:
    """The file of scenario `name`: a path to a .toml file, or a name in `SCENARIO_DIRS`."""
    cand = Path(name)
    if cand.suffix == ".toml":
        for base in (*extra_dirs, Path(".")):
            if (base / cand).is_file():
                return base / cand
        if cand.is_file():
            return cand
        raise ConfigError(f"scenario {name!r}: no such file")
    dirs = (*extra_dirs, *SCENARIO_DIRS)
    for d in dirs:
        if (d / f"{name}.toml").is_file():
            return d / f"{name}.toml"
    raise ConfigError(f"scenario {name!r}: no {name}.toml in {', '.join(str(d) for d in dirs)}")


def _merge(base: dict[str, Any], top: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for k, v in top.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def apply_scenario(cfg: TrialConfig, data: dict[str, Any], source: str, label: str = "") -> TrialConfig:
    """`cfg` with a scenario file's tables laid over it (a table merges key by key, the
    obstacles list replaces); ``scenario`` defaults to `label` (the file's stem)."""
    merged = _merge(cfg.to_dict(), data)
    if not data.get("scenario") and label:
        merged["scenario"] = label
    return TrialConfig.from_dict(merged, source=source)
