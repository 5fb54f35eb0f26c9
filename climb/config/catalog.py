"""The config's fields as data: dotted path, default, unit and description, derived from
the dataclasses in `climb.config.sections` and their field docstrings; and the closest
field names for a typo (``did you mean robot.lateral_friction_ratio?``).

Nothing here is written by hand per field: a new field with a docstring appears in
`climb config` by itself. The unit comes from the field's name (`_m`, `_s`, `_deg`, ...,
the project's naming rule); a field without a unit suffix shows none.
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import textwrap
from dataclasses import dataclass, fields
from functools import cache
from typing import Any, get_type_hints

from climb.typos import closest, did_you_mean  # noqa: F401  (re-exported: the names' old home)

#: Unit suffixes of field names (units in names: ``radius_m``, ``omega_rad_s``): a compound
#: unit is its tokens in order, the last one dividing (``_n_m`` N/m, ``_m_s`` m/s,
#: ``_n_s_m`` N s/m, ``_kg_m3`` kg/m^3). `unit_of` takes the longest suffix that matches.
UNIT_SUFFIXES = (("_n_s_m", "N s/m"), ("_kg_m3", "kg/m^3"), ("_rad_s", "rad/s"), ("_n_m", "N/m"),
                 ("_m_s", "m/s"), ("_deg", "deg"), ("_hz", "Hz"), ("_kg", "kg"), ("_n", "N"),
                 ("_m", "m"), ("_s", "s"))
#: The tokens a unit suffix is made of (tests/climb/test_help.py: no field's name ends in
#: one that its unit leaves out).
UNIT_TOKENS = frozenset({"n", "m", "s", "kg", "m3", "rad", "deg", "hz"})

#: Where the user can see every field (used in error messages).
LIST_HINT = "`climb config` lists every field"


@dataclass(frozen=True)
class FieldInfo:
    """One settable config field."""

    path: str
    """Dotted path, as in ``--set path=value`` and experiment files."""
    default: Any
    type_name: str
    unit: str
    """From the name's suffix ("" when the name has none)."""
    doc: str
    """The field's docstring, whitespace-normalised ("" when it has none)."""

    @property
    def summary(self) -> str:
        """The docstring's first sentence."""
        text = self.doc
        for i, c in enumerate(text):
            if c == "." and (i + 1 == len(text) or text[i + 1] == " ") and not text[max(0, i - 2):i].endswith(("e.g", "i.e")):
                return text[:i + 1]
        return text


def unit_of(name: str) -> str:
    """The unit a field's name ends in ("" for none), the longest suffix that matches."""
    found = [(len(suffix), unit) for suffix, unit in UNIT_SUFFIXES if name.endswith(suffix)]
    return max(found)[1] if found else ""


@cache
def field_docs(cls: type) -> dict[str, str]:
    """Field name -> its docstring (the string literal right after the field), read from
    the class's source; {} when the source is not available."""
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    except (OSError, TypeError, SyntaxError):
        return {}
    body = tree.body[0].body if tree.body and isinstance(tree.body[0], ast.ClassDef) else []
    out: dict[str, str] = {}
    for stmt, nxt in zip(body, body[1:]):
        if (isinstance(stmt, ast.AnnAssign) and isinstance(stmt.target, ast.Name)
                and isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant)
                and isinstance(nxt.value.value, str)):
            out[stmt.target.id] = " ".join(nxt.value.value.split())
    return out


def _type_name(t: Any) -> str:
    return getattr(t, "__name__", None) or str(t).replace("typing.", "")


def field_infos(cls: type | None = None, prefix: str = "") -> list[FieldInfo]:
    """Every settable field of the config (the paths of `field_paths`), in declaration
    order, with its default (the paper's, `TrialConfig()`)."""
    if cls is None:
        from climb.config.sections import TrialConfig

        cls = TrialConfig
    hints = get_type_hints(cls)
    docs = field_docs(cls)
    default = cls()
    out: list[FieldInfo] = []
    for f in fields(cls):
        if f.name == "obstacles":
            continue  # a list of tables (docs/scenarios.md), not one field
        t = hints[f.name]
        if isinstance(t, type) and dataclasses.is_dataclass(t):
            out.extend(field_infos(t, f"{prefix}{f.name}."))
        else:
            out.append(FieldInfo(path=f"{prefix}{f.name}", default=getattr(default, f.name),
                                 type_name=_type_name(t), unit=unit_of(f.name),
                                 doc=docs.get(f.name, "")))
    return out


def unknown_field_message(path: str, candidates: list[str] | None = None) -> str:
    """``unknown config field 'x'; did you mean y? (`climb config` lists every field)``."""
    if candidates is None:
        from climb.config.loading import field_paths

        candidates = field_paths()
    hint = did_you_mean(path, candidates)
    return f"unknown config field {path!r}; {hint + ' ' if hint else ''}({LIST_HINT})"


def format_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, float):
        text = f"{v:.6g}"
        return text if any(c in text for c in ".enai") else text + ".0"
    return str(v)


def fields_table(infos: list[FieldInfo], values: dict[str, Any] | None = None,
                 width: int = 100) -> str:
    """A plain-text table: field, default (or the given value), unit, first sentence of
    the description (wrapped to `width`)."""
    rows = [(i.path, format_value(values[i.path] if values and i.path in values else i.default),
             i.unit or "-", i.summary) for i in infos]
    head = ("field", "value" if values else "default", "unit", "description")
    w = [max(len(r[k]) for r in [head, *rows]) for k in range(3)]
    indent = sum(w) + 6
    lines = []
    for r in [head, *rows]:
        left = f"{r[0]:<{w[0]}}  {r[1]:<{w[1]}}  {r[2]:<{w[2]}}  "
        desc = textwrap.wrap(r[3], max(30, width - indent)) or [""]
        lines.append(left + desc[0])
        lines.extend(" " * indent + d for d in desc[1:])
    return "\n".join(lines)
