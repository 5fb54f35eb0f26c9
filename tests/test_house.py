"""The map of the house (docs/development.md, "The house") kept true: every package of the
namespace has its row, the rows' arrows make no circle, and every import of every module
(at the top, deferred inside a function, under TYPE_CHECKING, or importlib.import_module
of a literal name) follows an arrow of the map. Inside the ground floor, config and
strategies stay apart and import circles stay within one (sub-)package."""

from __future__ import annotations

import ast
import re
import tomllib
from dataclasses import dataclass
from functools import cache
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "development.md"
HEADER = "| package | folder | holds | may import |"


@dataclass(frozen=True)
class Import:
    source: str   # the importing module (dotted)
    target: str   # the imported module (dotted; a name imported from a module is the module)
    where: str    # file:line
    kind: str     # "top" | "deferred" | "type"


@cache
def package_dirs() -> dict[str, str]:
    with open(ROOT / "pyproject.toml", "rb") as f:
        return tomllib.load(f)["tool"]["setuptools"]["package-dir"]


@cache
def the_map() -> dict[str, tuple[str, frozenset[str]]]:
    """{package's short name: (folder, the short names it may import)} from the doc's table."""
    lines = DOC.read_text(encoding="utf-8").splitlines()
    assert HEADER in lines, f"{DOC}: no table headed {HEADER!r}"
    rows: dict[str, tuple[str, frozenset[str]]] = {}
    for line in lines[lines.index(HEADER) + 2:]:
        if not line.startswith("|"):
            break
        name, folder, _, may = (c.strip() for c in line.strip("|").split("|"))
        rows[name.strip("`")] = (folder, frozenset(re.findall(r"`([a-z0-9_]+)`", may)))
    return rows


@cache
def modules() -> dict[str, Path]:
    """Every module of the namespace: dotted name -> file (package-dir's folders)."""
    out: dict[str, Path] = {}
    for package, folder in package_dirs().items():
        for path in sorted((ROOT / folder).rglob("*.py*")):
            if path.suffix not in (".py", ".pyi") or "__pycache__" in path.parts:
                continue
            parts = list(path.relative_to(ROOT / folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out.setdefault(".".join([package, *parts]), path)
    return out


def area(module: str) -> str:
    """The package of the map a module belongs to (`climb`: the ground floor)."""
    parts = module.split(".")
    if len(parts) > 1 and f"climb.{parts[1]}" in package_dirs():
        return parts[1]
    return "climb"


def _is_type_checking(test: ast.expr) -> bool:
    return ast.unparse(test) in ("TYPE_CHECKING", "typing.TYPE_CHECKING")


def _imports_of(name: str, path: Path) -> list[Import]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if path.stem == "__init__" else name.rpartition(".")[0]
    found: list[Import] = []

    def visit(node: ast.AST, kind: str) -> None:
        for child in ast.iter_child_nodes(node):
            k = kind
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)) and kind == "top":
                k = "deferred"
            if isinstance(child, ast.If) and _is_type_checking(child.test):
                for stmt in child.body:
                    visit_stmt(stmt, "type")
                for stmt in child.orelse:
                    visit_stmt(stmt, k)
                continue
            visit_stmt(child, k)

    def visit_stmt(node: ast.AST, kind: str) -> None:
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules() else base for a in node.names]
        elif (isinstance(node, ast.Call) and ast.unparse(node.func).endswith("import_module")
              and node.args and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)):
            targets = [node.args[0].value]
        for t in targets:
            if t == "climb" or t.startswith("climb."):
                found.append(Import(name, t, f"{path.relative_to(ROOT)}:{node.lineno}", kind))
        visit(node, kind)

    visit(tree, "top")
    return found


@cache
def imports() -> tuple[Import, ...]:
    return tuple(i for name, path in modules().items() for i in _imports_of(name, path))


def test_every_package_is_on_the_map():
    rows = the_map()
    for package, folder in package_dirs().items():
        short = package.rpartition(".")[2]
        assert short in rows, (f"{package} ({folder}/) is not on the map: add its row to the table of "
                               f"{DOC.relative_to(ROOT)} (what it holds, what it may import)")
        assert rows[short][0] == f"{folder}/", f"{package}: the map says {rows[short][0]}, package-dir {folder}/"
    for name, (_, may) in rows.items():
        assert may <= set(rows), f"{name} may import {sorted(may - set(rows))}, which are not on the map"
        assert name not in may


def test_the_map_has_no_circle():
    rows = the_map()
    done: set[str] = set()

    def walk(name: str, path: tuple[str, ...]) -> None:
        assert name not in path, f"the map's arrows make a circle: {' -> '.join(path + (name,))}"
        if name in done:
            return
        for other in sorted(rows[name][1]):
            walk(other, path + (name,))
        done.add(name)

    for name in rows:
        walk(name, ())


def test_every_import_follows_the_map():
    """Top-level, deferred and TYPE_CHECKING imports alike: no package imports one that
    its row does not name (an upward import, or one across that the map does not allow)."""
    rows = the_map()
    wrong = [f"{i.where}: {i.source} imports {i.target} ({i.kind}); {area(i.source)} may import "
             f"{', '.join(sorted(rows[area(i.source)][1])) or 'nothing'}"
             for i in imports() if area(i.target) != area(i.source)
             and area(i.target) not in rows[area(i.source)][1]]
    assert wrong == [], "\n".join(wrong)


def test_the_reader_sees_deferred_and_type_only_imports():
    """The rule reads what it claims to: record's deferred imports of replay (climb record
    --view), TYPE_CHECKING imports, and import_module of a literal name."""
    kinds = {(i.source, i.target, i.kind) for i in imports()}
    assert ("climb.record.recorder", "climb.replay.live", "deferred") in kinds
    assert ("climb.record", "climb.record.runner", "type") in kinds
    assert any(i.kind == "deferred" and i.source == "climb.config.catalog" for i in imports())
    assert len(modules()) > 100 and all(area(m) in the_map() for m in modules())


def test_config_and_strategies_stay_apart():
    """climb.config reads only climb.strategies.registry, which imports no config and no
    other strategy module: the config <-> strategy circle stays broken."""
    from_config = {i.target for i in imports()
                   if i.source.startswith("climb.config") and i.target.startswith("climb.strategies")}
    assert from_config <= {"climb.strategies.registry"}, sorted(from_config)
    from_registry = {i.target for i in imports() if i.source == "climb.strategies.registry"}
    assert not {t for t in from_registry if t.startswith(("climb.config", "climb.strategies", "climb.strategy"))}


def _home(module: str) -> str:
    """The (sub-)package a module lives in (a package is its own home)."""
    path = modules().get(module)
    return module if path is not None and path.stem == "__init__" else module.rpartition(".")[0]


def test_import_circles_stay_within_one_package():
    """Modules that import each other at run time (top-level or deferred; TYPE_CHECKING
    imports do not run) live in one (sub-)package. An import of a module's own ancestor
    package does not count: Python imports the ancestors first anyway."""
    graph: dict[str, set[str]] = {m: set() for m in modules()}
    for i in imports():
        if i.kind == "type" or i.target not in graph or i.target == i.source:
            continue
        if i.source.startswith(i.target + "."):  # its own ancestor package
            continue
        graph[i.source].add(i.target)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    circles: list[list[str]] = []

    def strong(v: str) -> None:  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len({_home(m) for m in comp}) > 1:
                circles.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            strong(v)
    assert circles == [], "\n".join(" <-> ".join(c) for c in circles)
