"""A strategy's fingerprint: the SHA-256 of the source it depends on, so that a resumed
sweep redoes the trials of a strategy whose code changed (docs/recording-format.md,
"The strategy's fingerprint").

The fingerprint covers the file that defines the class and every module it imports from
its own package or folder and from climb, except climb's strategy API and model code
(`API_MODULES`: `model_sha256` covers those); `strategy_sources` lists them and what
cannot be followed (a module imported by a name computed at run time).
"""

from __future__ import annotations

import ast
import hashlib
import importlib
import importlib.util
import sys
from pathlib import Path
from typing import Any

#: climb's modules that a strategy uses as its contract (this API, the geometry and
#: stability it computes with, the config it is given, the errors, the message schemas):
#: `strategy_sources` does not follow them; ``model_sha256`` covers their code.
API_MODULES = ("climb.strategy", "climb.strategies.contract", "climb.strategies.registry",
               "climb.strategies.loader", "climb.strategies.fingerprint",
               "climb.geometry", "climb.stability", "climb.config", "climb.errors",
               "climb.schemas", "climb.typos", "climb.engines")


def _is_api(module: str) -> bool:
    return any(module == m or module.startswith(m + ".") for m in API_MODULES)


def _type_checking_only(node: Any) -> bool:
    test = getattr(node, "test", None)
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(tree: Any) -> tuple[list[tuple[str, int, tuple[str, ...], int]], list[int]]:
    """The imports of a module's syntax tree, ``if TYPE_CHECKING:`` blocks left out:
    (module or '', relative level, names imported from it, line) each; and the lines of
    calls that import a module by a computed name (importlib.import_module, __import__)."""
    found: list[tuple[str, int, tuple[str, ...], int]] = []
    dynamic: list[int] = []
    stack = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.If) and _type_checking_only(node):
            stack.extend(node.orelse)
            continue
        if isinstance(node, ast.Import):
            found.extend((a.name, 0, (), node.lineno) for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            found.append((node.module or "", node.level, tuple(a.name for a in node.names),
                          node.lineno))
        elif isinstance(node, ast.Call):
            f = node.func
            fname = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else ""
            if fname in ("import_module", "__import__"):
                arg = node.args[0] if node.args else None
                if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                    found.append((arg.value, 0, (), node.lineno))
                else:
                    dynamic.append(node.lineno)
        stack.extend(ast.iter_child_nodes(node))
    return found, dynamic


class _Scope:
    """Where a strategy's own modules live: a package (by name) or a folder of modules."""

    def __init__(self, package: str | None, folder: Path) -> None:
        self.package = package
        self.folder = folder
        """The package's folder (its __init__.py's), or the folder of the modules."""

    def label(self, path: Path) -> str:
        base = self.folder.parent if self.package else self.folder
        try:
            return path.relative_to(base).as_posix()
        except ValueError:
            return path.name

    def find(self, module: str) -> Path | None:
        """The source file of `module` if it is one of this scope's, else None."""
        parts = module.split(".")
        if self.package is not None:
            if parts[0] != self.package:
                return None
            loaded = sys.modules.get(module)
            src = getattr(loaded, "__file__", None) if loaded is not None else None
            if src:
                return Path(src)
            try:
                spec = importlib.util.find_spec(module)
            except Exception:  # a parent that does not import, a name that is no module
                return None
            return Path(spec.origin) if spec is not None and spec.origin else None
        here = self.folder
        for part in parts[:-1]:
            here = here / part
        for candidate in (here / parts[-1] / "__init__.py", here / f"{parts[-1]}.py"):
            if candidate.is_file():
                return candidate
        return None


def _package_of(module: str, path: Path) -> str:
    """The package a module's relative imports start from."""
    return module if path.name == "__init__.py" else module.rpartition(".")[0]


def strategy_sources(source: Path, module: str | None) -> tuple[list[tuple[str, Path]], list[str]]:
    """The source files a strategy depends on (module docstring): (label, path) of the file
    that defines it (`source`; its module name `module`, None for a file reference), then
    of every module it imports from its own package or folder and from climb (not
    `API_MODULES`), sorted by label; and what cannot be followed."""
    source = source.resolve()
    top = (module or "").split(".")[0]
    pkg = sys.modules.get(top) if module else None
    scopes = []
    if pkg is not None and getattr(pkg, "__path__", None) and module:
        scopes.append(_Scope(top, Path(list(pkg.__path__)[0]).resolve()))
    else:
        scopes.append(_Scope(None, source.parent))
    import climb

    if not (scopes[0].package == "climb"):
        scopes.append(_Scope("climb", Path(climb.__file__).resolve().parent))
    found: dict[Path, str] = {}
    unseen: list[str] = []
    queue: list[tuple[Path, str | None, _Scope]] = [(source, module, scopes[0])]
    while queue:
        path, mod, scope = queue.pop()
        if path in found:
            continue
        found[path] = scope.label(path)
        try:
            tree = ast.parse(path.read_bytes())
        except (OSError, SyntaxError, ValueError):
            continue
        imports, dynamic = _imports(tree)
        unseen += [f"{found[path]}:{line} imports a module by a name computed at run time"
                   for line in dynamic]
        for name, level, names, _line in imports:
            if level:
                if mod is None:
                    continue  # a file reference has no package to be relative to
                base = _package_of(mod, path).split(".")
                base = base[:len(base) - (level - 1)] if level > 1 else base
                name = ".".join([*base, name] if name else base)
            # `import a.b` follows a.b; `from a import n` follows a.n where n is a module,
            # and a itself for the names that are not (they are defined in a); the
            # packages a module sits in are not followed (their __init__ is not its source)
            subs = [f"{name}.{n}" for n in names if n != "*"]
            hits = [(c, h) for c in subs for sc in scopes for h in [sc.find(c)] if h is not None]
            candidates = [c for c, _ in hits]
            if not names or len(hits) < len(names):
                candidates.append(name)
            for cand in dict.fromkeys(candidates):
                if cand.split(".")[0] == "climb" and _is_api(cand):
                    continue
                for sc in scopes:
                    hit = sc.find(cand)
                    if hit is not None:
                        hit = hit.resolve()
                        if hit not in found and hit.suffix == ".py":
                            queue.append((hit, cand if sc.package else None, sc))
                        break
    first = [(found[source], source)]
    rest = sorted((label, p) for p, label in found.items() if p != source)
    return first + rest, unseen


def _fingerprint(files: list[tuple[str, Path]]) -> tuple[str, tuple[tuple[str, str], ...]]:
    sources = []
    for label, path in files:
        try:
            sources.append((label, hashlib.sha256(path.read_bytes()).hexdigest()))
        except OSError:
            sources.append((label, ""))
    if len(sources) == 1:  # one file: its own SHA-256, as before dependencies were followed
        return sources[0][1], tuple(sources)
    h = hashlib.sha256("".join(f"{label}\0{sha}\n" for label, sha in sources).encode())
    return h.hexdigest(), tuple(sources)


def _sha256_file(path: str | Path | None) -> tuple[str, str]:
    if not path:
        return "", ""
    try:
        return str(path), hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return str(path), ""
