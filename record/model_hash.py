"""What code made a recording: a hash of climb's model code (``model_sha256`` metadata).

A resumed sweep keeps a finished trial only if it was made by the same strategy source
(``strategy_sha256``) and the same model code (`model_sha256`): the code that decides what
a trial's messages say (record/ but its CLI, the geometry, stability and strategy API, the
config, the message schemas). The hash is over each module's syntax tree without
docstrings, so an edited comment or docstring does not make old results stale, while any
change of code does. `model_sha256` is computed once per process (about 0.3 s: parsing
and dumping 27 modules) and kept on disk (`cache_path`), keyed by the files' sizes, times
and inodes and the Python version, so the next process (every sweep worker, every
`climb record`) reads it in about a millisecond; any write to a model file changes its
times, so the key, and the hash is computed again. A cache that cannot be read or
written is ignored.
"""

from __future__ import annotations

import ast
import hashlib
import json
import os
import sys
from functools import lru_cache
from pathlib import Path
from typing import cast

_RECORD = Path(__file__).resolve().parent


def _package_dir(name: str) -> Path:
    import importlib

    return Path(cast(str, importlib.import_module(name).__file__)).resolve().parent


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


#: Environment variable: the folder of the on-disk cache (default $XDG_CACHE_HOME/climb or
#: ~/.cache/climb); empty: no cache.
CACHE_ENV = "CLIMB_CACHE_DIR"
_CACHE_KEEP = 8  # entries kept (several worktrees or versions on one machine)


def cache_path() -> Path | None:
    """The cache file of `model_sha256`, or None when switched off (`CACHE_ENV` empty)."""
    folder = os.environ.get(CACHE_ENV)
    if folder is None:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        folder = os.path.join(base, "climb")
    return Path(folder) / "model_sha256.json" if folder else None


def _stat_key(files: list[Path]) -> str:
    """What identifies these files' contents without reading them: path, size, mtime,
    ctime (set by every write, not settable by hand) and inode each, and the Python
    version (`ast.dump` may differ between versions)."""
    h = hashlib.sha256(sys.version.encode())
    for path in files:
        st = path.stat()
        h.update(f"{path}\0{st.st_size}\0{st.st_mtime_ns}\0{st.st_ctime_ns}\0{st.st_ino}\n".encode())
    return h.hexdigest()


def compute_model_sha256(files: list[Path] | None = None) -> str:
    """SHA-256 (hex) over `model_files`' code (names relative to the package, then code)."""
    h = hashlib.sha256()
    for path in files if files is not None else model_files():
        h.update(f"{path.parent.name}/{path.name}".encode() + b"\0")
        h.update(code_digest(path.read_text(encoding="utf-8")) + b"\0")
    return h.hexdigest()


@lru_cache(maxsize=1)
def model_sha256() -> str:
    """`compute_model_sha256`, once per process and from the on-disk cache if it holds the
    same files' key (module docstring)."""
    files = model_files()
    cache = cache_path()
    try:
        key = _stat_key(files)
    except OSError:
        return compute_model_sha256(files)
    entries: dict[str, str] = {}
    if cache is not None:
        try:
            entries = json.loads(cache.read_text())
            if not isinstance(entries, dict):
                entries = {}
            hit = entries.get(key)
            if isinstance(hit, str) and len(hit) == 64:
                return hit
        except (OSError, ValueError):
            entries = {}
    digest = compute_model_sha256(files)
    if cache is not None and _stat_key(files) == key:  # unchanged while hashed
        entries = {k: v for k, v in entries.items() if k != key}
        kept = dict(list(entries.items())[-(_CACHE_KEEP - 1):])
        kept[key] = digest
        try:
            cache.parent.mkdir(parents=True, exist_ok=True)
            tmp = cache.with_name(f"{cache.name}.{os.getpid()}.tmp")
            tmp.write_text(json.dumps(kept))
            os.replace(tmp, cache)
        except OSError:
            pass
    return digest
