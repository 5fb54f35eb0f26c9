"""The strategy API, as strategy authors import it (``from climb.strategy import Command,
Observation``): the contract (`climb.strategies.contract`), the registry
(`climb.strategies.registry`) and the loader (`climb.strategies.loader`) under one name.
Everything lives in `climb.strategies` (its docstring has the map)."""

from climb.config.sections import CRAWLER_MEAN, GROUND_POINTS, SUPPORT_HULL
from climb.geometry import RobotFrame
from climb.strategies.contract import (
    Command,
    Observation,
    Strategy,
    check_command,
    exception_line,
)
from climb.strategies.loader import LoadedStrategy, load_strategy
from climb.strategies.registry import (
    BUILTIN,
    ENTRY_POINT_GROUP,
    check_name,
    is_reference,
    register,
    registered_names,
    resolve_reference,
    strategy_label,
)

__all__ = ["BUILTIN", "CRAWLER_MEAN", "ENTRY_POINT_GROUP", "GROUND_POINTS", "SUPPORT_HULL",
           "Command", "LoadedStrategy", "Observation", "RobotFrame", "Strategy", "check_command",
           "check_name", "exception_line", "is_reference", "load_strategy", "register",
           "registered_names", "resolve_reference", "strategy_label"]
