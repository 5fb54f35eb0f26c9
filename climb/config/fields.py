"""Frozen config dataclasses from TOML-layout dicts: unknown keys, type checks, nesting.

Generic over the dataclasses (`climb.config.sections` builds its `TrialConfig` with it):
a field typed as a dataclass is a sub-table, a field typed ``tuple[X, ...]`` of a
dataclass X is a list of tables (``[[obstacles]]``), every other field takes a float,
int, bool or str value of its declared type (an int is accepted for a float).
"""

from __future__ import annotations

import dataclasses
from dataclasses import fields
from functools import lru_cache
from typing import Any, get_args, get_origin, get_type_hints

from climb.errors import ConfigError



def flatten_dotted(table: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested tables -> dotted paths: ``{"control": {"strategy": "fa"}}`` ->
    ``{"control.strategy": "fa"}`` (a config's ``to_dict()``, a TOML grid)."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        path = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten_dotted(value, f"{path}."))
        else:
            out[path] = value
    return out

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


def _item_type(expected: Any) -> type | None:
    """X for a field typed ``tuple[X, ...]`` with X a dataclass, else None."""
    if get_origin(expected) is tuple:
        args = get_args(expected)
        item = args[0] if len(args) == 2 and args[1] is Ellipsis else None
        if isinstance(item, type) and dataclasses.is_dataclass(item):
            return item
    return None


@lru_cache(maxsize=None)
def type_hints(cls: type) -> dict[str, Any]:
    """`typing.get_type_hints` of a config dataclass, evaluated once per class (it
    compiles every annotation each call: most of the time building a config took)."""
    return get_type_hints(cls)


_SCALARS = frozenset({float, int, str, bool, type(None)})


@lru_cache(maxsize=None)
def field_names(cls: type) -> tuple[str, ...] | None:
    """The field names of dataclass `cls` (None for any other type), once per class."""
    return tuple(f.name for f in fields(cls)) if dataclasses.is_dataclass(cls) else None


def as_dict(obj: Any) -> Any:
    """`dataclasses.asdict` for the config dataclasses (fields of scalars, nested
    dataclasses and tuples of them), without its deep copies of immutable values: the
    same dicts, values and tuple/list types."""
    t: type = type(obj)
    if t in _SCALARS:
        return obj
    names = field_names(t)
    if names is not None:
        out = {}
        for n in names:
            v = getattr(obj, n)
            out[n] = v if type(v) in _SCALARS else as_dict(v)
        return out
    if isinstance(obj, (tuple, list)):
        return t(as_dict(v) for v in obj)
    if isinstance(obj, dict):
        return {k: as_dict(v) for k, v in obj.items()}
    return obj


def build(cls: type, data: Any, prefix: str = "", source: str = "config",
          list_name: str | None = None) -> Any:
    """``cls(**data)`` with nested tables built and every value checked; a bad key, type
    or value raises a one-line `ConfigError` naming `source` and the dotted field.
    `list_name`: building one table of that list field (its errors name ``list.i.field``)."""
    where = prefix.rstrip(".") or "top level"
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: [{where}] must be a table")
    hints = type_hints(cls)
    known = {f.name for f in fields(cls)}
    for key in data:
        if key not in known:
            from climb.config.catalog import LIST_HINT, did_you_mean

            hint = did_you_mean(f"{prefix}{key}", [f"{prefix}{k}" for k in sorted(known)])
            raise ConfigError(f"{source}: unknown key {prefix + str(key)!r} in [{where}]; "
                              f"{hint + ' ' if hint else ''}({LIST_HINT})")
    kwargs: dict[str, Any] = {}
    for f in fields(cls):
        if f.name not in data:
            continue
        expected = hints[f.name]
        value = data[f.name]
        item = _item_type(expected)
        if item is not None:
            if not isinstance(value, (list, tuple)):
                raise ConfigError(f"{source}: {f.name} must be a list of [[{f.name}]] tables")
            kwargs[f.name] = tuple(build(item, o, prefix=f"{f.name}.{i}.", source=source,
                                         list_name=f.name) for i, o in enumerate(value))
            continue
        if isinstance(expected, type) and dataclasses.is_dataclass(expected):
            kwargs[f.name] = build(expected, value, prefix=f"{prefix}{f.name}.", source=source)
            continue
        ok, coerced = _type_ok(expected, value)
        if not ok:
            raise ConfigError(f"{source}: {prefix}{f.name} = {value!r}: expected {expected.__name__}")
        kwargs[f.name] = coerced
    try:
        return cls(**kwargs)
    except ConfigError as exc:
        msg = str(exc)
        if list_name is not None:
            msg = msg.replace(f"{list_name}.", prefix, 1)
        raise ConfigError(f"{source}: {msg}") from None


def dotted_paths(cls: type, prefix: str = "") -> list[str]:
    """Every dotted field path of a config dataclass (``robot.length_m``, ..., ``seed``);
    list fields (``obstacles``) are left out: set ``obstacles.N.field`` instead."""
    hints = type_hints(cls)
    out: list[str] = []
    for f in fields(cls):
        if _item_type(hints[f.name]) is not None:
            continue
        if dataclasses.is_dataclass(hints[f.name]):
            out.extend(dotted_paths(hints[f.name], f"{prefix}{f.name}."))
        else:
            out.append(f"{prefix}{f.name}")
    return out
