"""Where strategies are found by name: climb's own (a fixed table, `CLIMB`), classes a
program `register`s, and the entry point group ``climb.strategies`` of installed packages.

Naming a strategy (``control.strategy``, ``climb record --strategy``, a sweep's grid):

- a registered name: the built-ins `BUILTIN` (``baseline``, ``fa``, ``fa_dwell``,
  ``edge_steer``, ``robust``: climb/strategies/builtin.py and robust.py) and climb's other
  named classes (``family``, ``robust_contacts``, ``robust_wide``), or a name a package registers in the
  entry point group ``climb.strategies``
  (``[project.entry-points."climb.strategies"] cautious = "mypkg.strategies:Cautious"``),
  or one given to `register` in this process;
- ``path/to/file.py:Class``: a Python file (relative paths: see `resolve_reference`);
- ``package.module:Class``: an importable module;
- ``replay:FILE.mcap``: the built-in playback of a recording's track commands, open loop
  (climb/strategies/replay.py; `climb calibrate` re-simulates recordings with it).

A registered name is looked up to a ``module:Class`` reference, so built-ins go through
the same loader (climb/strategies/loader.py) as everyone's. Nothing here imports a
strategy: the config validates names against this table without loading any class.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from climb.errors import StrategyError
from climb.typos import did_you_mean

__all__ = ["BUILTIN", "CLIMB", "ENTRY_POINT_GROUP", "REPLAY", "REPLAY_PREFIX", "check_name",
           "is_reference", "is_replay", "register", "registered_names", "resolve_reference",
           "strategy_label"]

ENTRY_POINT_GROUP = "climb.strategies"
#: ``replay:FILE.mcap`` (climb/strategies/replay.py) and the class that plays it.
REPLAY_PREFIX = "replay:"
REPLAY = "climb.strategies.replay:Replay"

#: climb's built-in strategies, the ones every study runs: name -> ``module:Class``
#: (tests/climb/test_builtin_strategies.py checks that each resolves to its class).
BUILTIN: dict[str, str] = {
    "baseline": "climb.strategies.builtin:Baseline",
    "fa": "climb.strategies.builtin:PaperFA",
    "fa_dwell": "climb.strategies.builtin:DwellFA",
    "edge_steer": "climb.strategies.builtin:EdgeSteer",
    "robust": "climb.strategies.robust:Robust",
}
#: Every name climb itself registers: the built-ins, the tuned family (``family``, its
#: parameters from the config's tuning fields) and ``robust_contacts`` (robust without the
#: sphere's centre).
CLIMB: dict[str, str] = {**BUILTIN, "family": "climb.strategies.family:ClimbFamily",
                         "robust_contacts": "climb.strategies.robust:RobustContacts",
                         "robust_wide": "climb.strategies.robust:RobustWide"}
#: Every registered name -> ``module:Class`` (`register`; entry points are added by
#: `registered_names`).
_REGISTRY: dict[str, str] = dict(CLIMB)

_C = TypeVar("_C", bound=type)


def register(name: str) -> Callable[[_C], _C]:
    """Class decorator: register a strategy class (taking ``Cls(config)``) under `name`,
    as ``module:Class``, in this process. A name is registered once."""
    def deco(cls: _C) -> _C:
        reference = f"{cls.__module__}:{cls.__qualname__}"
        if _REGISTRY.get(name, reference) != reference:
            raise StrategyError(f"strategy name {name!r} is registered already "
                                f"({_REGISTRY[name]}); pick another name for {reference}")
        _REGISTRY[name] = reference
        return cls
    return deco


def is_replay(name: object) -> bool:
    """True for ``replay:FILE`` (the playback of a recording, climb/strategies/replay.py)."""
    return isinstance(name, str) and name.startswith(REPLAY_PREFIX)


def is_reference(name: str) -> bool:
    """True for ``something:Class`` (a file or module reference) and ``replay:FILE``,
    False for a plain name."""
    if is_replay(name):
        return True
    target, sep, attr = name.rpartition(":")
    return bool(sep and target and attr)


def _is_file_target(target: str) -> bool:
    return target.endswith(".py") or "/" in target or "\\" in target


def registered_names() -> dict[str, str]:
    """Every registered name -> reference: the built-ins and `register`ed classes, then
    entry points (which cannot replace either)."""
    out = dict(_REGISTRY)
    try:
        from importlib.metadata import entry_points

        for ep in entry_points(group=ENTRY_POINT_GROUP):
            out.setdefault(ep.name, ep.value)
    except Exception:  # broken metadata of some other package: the built-ins still work
        pass
    return out


def check_name(name: str) -> None:
    """Syntax check for config validation (nothing imported): a registered name or a
    ``target:Class`` reference. Raises `StrategyError`."""
    if not isinstance(name, str) or not name.strip():
        raise StrategyError(f"control.strategy = {name!r}: give a strategy name or FILE.py:Class")
    if is_replay(name) and not name[len(REPLAY_PREFIX):].strip():
        raise StrategyError(f"control.strategy = {name!r}: name the recording to replay, "
                            "replay:FILE.mcap")
    if is_reference(name) or name in _REGISTRY:
        return
    names = registered_names()
    if name not in names:
        hint = did_you_mean(name, list(names))
        raise StrategyError(f"control.strategy = {name!r}: not a registered strategy; "
                            f"{hint + ' ' if hint else ''}(known: {', '.join(names)}; or your "
                            f"own class, FILE.py:Class / package.module:Class)")


def resolve_reference(name: str, base_dir: str | Path | None = None) -> str:
    """The canonical form stored in the config: names and module references unchanged; a
    file reference with a relative path made absolute against `base_dir` (default: the
    current directory). `climb record` and ``--set`` resolve against the current directory,
    an experiment file's [base]/[grid] against the experiment file's folder, a ``--config``
    TOML against its folder."""
    if is_replay(name):
        if not name[len(REPLAY_PREFIX):].strip():
            return name  # check_name says what is missing
        p = Path(name[len(REPLAY_PREFIX):]).expanduser()
        if not p.is_absolute():
            p = Path(base_dir or Path.cwd()) / p
        return f"{REPLAY_PREFIX}{p.resolve()}"
    if not is_reference(name):
        return name
    target, _, attr = name.rpartition(":")
    if not _is_file_target(target):
        return name
    p = Path(target).expanduser()
    if not p.is_absolute():
        p = Path(base_dir or Path.cwd()) / p
    return f"{p.resolve()}:{attr}"


def strategy_label(name: str) -> str:
    """Short display name: ``/a/b/my.py:Cautious`` -> ``my.Cautious``, ``replay:/a/b/X.mcap``
    -> ``replay.X``; names unchanged. Safe in file names (no path separators or colons)."""
    if is_replay(name):
        stem = Path(name[len(REPLAY_PREFIX):]).name
        return "replay." + (stem[:-5] if stem.endswith(".mcap") else stem).replace(":", ".")
    if not is_reference(name):
        return name
    target, _, attr = name.rpartition(":")
    if _is_file_target(target):
        return f"{Path(target).stem}.{attr}"
    return f"{target}.{attr}"


def lookup(name: str) -> str:
    """The ``module:Class`` of a registered name (a reference is returned as it is,
    ``replay:FILE`` gives the playback's class `REPLAY`); a
    registered name needs no look at the installed entry points (a scan of every
    distribution's metadata: ~10 ms)."""
    if is_replay(name):
        return REPLAY
    if is_reference(name):
        return name
    return _REGISTRY.get(name) or registered_names()[name]
