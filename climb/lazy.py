"""A package's public names imported on first use (PEP 562), so that importing a package
for one light module does not load its engines, matplotlib or rerun."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any


def lazy_exports(package: str, home: dict[str, str]
                 ) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` for `package`: name -> the module it lives in (`home`)."""
    def getattr_(name: str) -> Any:
        if name not in home:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(importlib.import_module(home[name]), name)

    def dir_() -> list[str]:
        return sorted(home)

    return getattr_, dir_
