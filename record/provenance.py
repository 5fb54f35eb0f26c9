"""What code made a recording: a hash of climb's model code (``model_sha256`` metadata).

A resumed sweep keeps a finished trial only if it was made by the same strategy source
(``strategy_sha256``) and the same model code (`model_sha256`): the code that decides what
a trial's messages say (record/ but its CLI, the geometry, stability and strategy API, the
config, the message schemas). The hash is over each module's syntax tree without
docstrings, so an edited comment or docstring does not make old results stale, while any
change of code does. `model_sha256` is computed once per process (about 0.1 s).
"""

from __future__ import annotations

import ast
import hashlib
from functools import lru_cache
from pathlib import Path

_RECORD = Path(__file__).resolve().parent


def _package_dir(name: str) -> Path:
    import importlib

    return Path(importlib.import_module(name).__file__).resolve().parent


#: Modules outside record/ whose code decides what a recording holds.
OTHER_MODULES = ("geometry.py", "stability.py", "strategy.py")
#: record/ modules that do not (the command line).
NOT_MODEL = ("cli.py",)


def model_files() -> list[Path]:
    """The source files `model_sha256` hashes, in a fixed order."""
    climb_dir = _package_dir("climb")
    files = sorted(p for p in _RECORD.glob("*.py") if p.name not in NOT_MODEL)
    files += [climb_dir / name for name in OTHER_MODULES]
    files += sorted(_package_dir("climb.config").glob("*.py"))
    files += [_package_dir("climb.schemas") / "messages.py"]
    return [p for p in files if p.is_file()]


def code_digest(source: str) -> bytes:
    """The module's syntax tree without docstrings (ast.dump), as bytes."""
    tree = ast.parse(source)
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                    and isinstance(body[0].value.value, str):
                node.body = body[1:] or [ast.Pass()]
        # attribute docstrings (a string statement after an assignment) are text too
        if hasattr(node, "body") and isinstance(node.body, list):
            node.body = [s for s in node.body
                         if not (isinstance(s, ast.Expr) and isinstance(s.value, ast.Constant)
                                 and isinstance(s.value.value, str))] or [ast.Pass()]
    return ast.dump(tree, include_attributes=False).encode()


@lru_cache(maxsize=1)
def model_sha256() -> str:
    """SHA-256 (hex) over `model_files`' code (names relative to the package, then code)."""
    h = hashlib.sha256()
    for path in model_files():
        h.update(f"{path.parent.name}/{path.name}".encode() + b"\0")
        h.update(code_digest(path.read_text(encoding="utf-8")) + b"\0")
    return h.hexdigest()
