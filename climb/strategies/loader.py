"""Loading a strategy: from its name or reference to its class (`load_strategy`), with the
fingerprint of its source (climb/strategies/fingerprint.py) for the recording's metadata
(``strategy_reference``, ``strategy_sha256``, ``strategy_sources``).
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import inspect
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from climb.errors import StrategyError
from climb.strategies.contract import Strategy, exception_line
from climb.strategies.fingerprint import _fingerprint, _sha256_file, strategy_sources
from climb.strategies.registry import _is_file_target, check_name, is_reference, is_replay, lookup
from climb.typos import did_you_mean

__all__ = ["LoadedStrategy", "load_strategy"]


@dataclass(frozen=True)
class LoadedStrategy:
    """A strategy class found from its name or reference."""

    name: str
    """As given in the config (a registered name or a reference)."""
    reference: str
    """``module:Class`` or ``/abs/path/file.py:Class`` actually loaded."""
    cls: type
    source_path: str
    source_sha256: str
    """The strategy's fingerprint (hex; '' if it has no source): the SHA-256 of the file that
    defines the class, or, when it imports modules of its own package, folder or climb,
    of the list of `sources` (module docstring)."""
    sources: tuple[tuple[str, str], ...] = ()
    """(label, SHA-256) of every source file the fingerprint covers, the defining file
    first (labels: paths from the package's or folder's parent, ``mypkg/helper.py``)."""
    unseen: tuple[str, ...] = ()
    """What the fingerprint cannot follow, one line each (``mypkg/x.py:12 imports a module
    by a name computed at run time``)."""

    def build(self, config: Any) -> Strategy:
        """``cls(config)``; any exception becomes a one-line `StrategyError`."""
        try:
            obj = self.cls(config)
        except Exception as exc:
            raise StrategyError(f"strategy {self.name!r}: {self.cls.__name__}(config) raised "
                                f"{exception_line(exc)}") from exc
        if not callable(getattr(obj, "step", None)):
            raise StrategyError(f"strategy {self.name!r}: {self.cls.__name__} has no step(obs) method")
        return obj


def _load_file(name: str, target: str, attr: str) -> tuple[type, str]:
    path = Path(target).expanduser()
    if not path.is_absolute():
        path = Path.cwd() / path
    if not path.is_file():
        raise StrategyError(f"strategy {name!r}: no such file {path}")
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    mod_name = f"climb_user_strategy_{path.stem}_{digest[:12]}"
    module = sys.modules.get(mod_name)
    if module is None:
        spec = importlib.util.spec_from_file_location(mod_name, path)
        if spec is None or spec.loader is None:
            raise StrategyError(f"strategy {name!r}: {path} is not a Python file")
        module = importlib.util.module_from_spec(spec)
        sys.modules[mod_name] = module
        try:
            spec.loader.exec_module(module)
        except Exception as exc:
            sys.modules.pop(mod_name, None)
            raise StrategyError(f"strategy {name!r}: importing {path.name} raised "
                                f"{exception_line(exc)}") from exc
    return _get_class(name, module, attr, path.name), str(path)


def _load_module(name: str, target: str, attr: str) -> tuple[type, str]:
    try:
        module = importlib.import_module(target)
    except ImportError as exc:
        raise StrategyError(f"strategy {name!r}: cannot import module {target} ({exc})") from exc
    except Exception as exc:
        raise StrategyError(f"strategy {name!r}: importing {target} raised {exception_line(exc)}") from exc
    cls = _get_class(name, module, attr, target)
    try:
        src = inspect.getsourcefile(cls) or ""
    except TypeError:
        src = ""
    return cls, src


def _get_class(name: str, module: Any, attr: str, where: str) -> type:
    obj = module
    for part in attr.split("."):
        owner, obj = obj, getattr(obj, part, None)
        if obj is None:
            classes = [n for n, v in vars(owner).items()
                       if inspect.isclass(v) and not n.startswith("_")]
            hint = did_you_mean(part, classes)
            raise StrategyError(f"strategy {name!r}: {where} defines no {attr}"
                                + (f"; {hint}" if hint else ""))
    if not inspect.isclass(obj):
        raise StrategyError(f"strategy {name!r}: {attr} in {where} is not a class")
    if not callable(getattr(obj, "step", None)):
        raise StrategyError(f"strategy {name!r}: class {attr} has no step(obs) method")
    return obj


def load_strategy(name: str) -> LoadedStrategy:
    """Find the class for a registered name or reference (or ``replay:FILE``, whose file is
    read now); raises a one-line `StrategyError` naming the strategy (missing file / module
    / class, no ``step``; a recording without commands to replay)."""
    check_name(name)
    reference = lookup(name)
    if is_replay(name):  # the playback of a recording: its file is checked now, in one line
        from climb.strategies.replay import Replay
        from climb.strategies.replay import fingerprint as replay_fingerprint

        digest, sources = replay_fingerprint(name)
        return LoadedStrategy(name=name, reference=reference, cls=Replay,
                              source_path=str(Path(__file__).with_name("replay.py")),
                              source_sha256=digest, sources=sources)
    if not is_reference(reference):
        raise StrategyError(f"strategy {name!r}: registered as {reference!r}, expected module:Class")
    target, _, attr = reference.rpartition(":")
    if _is_file_target(target):
        cls, src = _load_file(name, target, attr)
        module = None
    else:
        cls, src = _load_module(name, target, attr)
        module = getattr(cls, "__module__", None) or target
    path, digest = _sha256_file(src)
    if not digest:
        return LoadedStrategy(name=name, reference=reference, cls=cls, source_path=path,
                              source_sha256=digest)
    files, unseen = strategy_sources(Path(path), module)
    fingerprint, sources = _fingerprint(files)
    return LoadedStrategy(name=name, reference=reference, cls=cls, source_path=path,
                          source_sha256=fingerprint, sources=sources, unseen=tuple(unseen))
