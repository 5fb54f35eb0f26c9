"""Strategies: the contract a strategy keeps, where strategies are found, and climb's own.

- `climb.strategies.contract`: `Observation` (what a strategy sees), `Command` (what it
  returns), the `Strategy` protocol, `check_command`;
- `climb.strategies.registry`: names -> ``module:Class`` (climb's table, `register`,
  the ``climb.strategies`` entry points), reference syntax; imports no strategy;
- `climb.strategies.loader`: `load_strategy` (name or reference -> class, with its
  fingerprint, `climb.strategies.fingerprint`);
- the built-ins: `builtin` (``baseline``, ``fa``, ``fa_dwell``, ``edge_steer``),
  `family` (the family `climb tune` searches) and `robust` (its tuned member).

``from climb.strategy import Command, Observation`` (the module strategy authors import)
re-exports the contract and the loader. Names here are imported on first use.
"""

from typing import TYPE_CHECKING

from climb.lazy import lazy_exports

_HOME = {
    "Command": "climb.strategies.contract",
    "Observation": "climb.strategies.contract",
    "Strategy": "climb.strategies.contract",
    "check_command": "climb.strategies.contract",
    "exception_line": "climb.strategies.contract",
    "BUILTIN": "climb.strategies.registry",
    "ENTRY_POINT_GROUP": "climb.strategies.registry",
    "check_name": "climb.strategies.registry",
    "is_reference": "climb.strategies.registry",
    "register": "climb.strategies.registry",
    "registered_names": "climb.strategies.registry",
    "resolve_reference": "climb.strategies.registry",
    "strategy_label": "climb.strategies.registry",
    "LoadedStrategy": "climb.strategies.loader",
    "load_strategy": "climb.strategies.loader",
}
__all__ = ["BUILTIN", "Command", "ENTRY_POINT_GROUP", "LoadedStrategy", "Observation", "Strategy",
           "check_command", "check_name", "exception_line", "is_reference", "load_strategy",
           "register", "registered_names", "resolve_reference", "strategy_label"]
if TYPE_CHECKING:  # the checker sees the names themselves, so a misspelt one fails lint
    from climb.strategies.contract import Command, Observation, Strategy, check_command, exception_line
    from climb.strategies.loader import LoadedStrategy, load_strategy
    from climb.strategies.registry import (BUILTIN, ENTRY_POINT_GROUP, check_name, is_reference, register,
                                           registered_names, resolve_reference, strategy_label)
else:
    __getattr__, __dir__ = lazy_exports(__name__, _HOME)
