"""Type-check the climb namespace as Python imports it: `make lint` runs this.

pyproject.toml's [tool.setuptools.package-dir] installs record/ as climb.record, analyze/
as climb.analyze, and so on. mypy knows no such mapping (it finds `climb.record` only under a
folder climb/record/), so this builds a tree of symlinks, build/typecheck/climb/, in which
every package of package-dir sits where its dotted name says, and runs mypy on it
([tool.mypy] `mypy_path` and `files` name that tree). The tree is rebuilt from pyproject.toml
on every run: a package added to package-dir is checked without editing this file, and a new
module inside a linked folder needs nothing at all. mypy's messages name the real files
(record/runner.py, not build/typecheck/climb/record/runner.py).

    python tools/typecheck.py            # build the tree, run mypy with pyproject's options
    python tools/typecheck.py --tree     # only build the tree (editors: point mypy at it)
"""

from __future__ import annotations

import os
import shutil
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TREE = Path("build") / "typecheck"


def package_dirs(pyproject: Path = ROOT / "pyproject.toml") -> dict[str, str]:
    """{dotted package: folder relative to the repository}, from setuptools' package-dir
    (a package not listed there lives where its parent's folder puts it)."""
    with open(pyproject, "rb") as f:
        mapping = tomllib.load(f)["tool"]["setuptools"]["package-dir"]
    return {name: folder.rstrip("/") or "." for name, folder in mapping.items() if name}


def _natural(name: str, folder: str, dirs: dict[str, str]) -> bool:
    """Whether `name` already sits at `folder` inside its nearest mapped ancestor."""
    parts = name.split(".")
    for i in range(len(parts) - 1, 0, -1):
        parent = ".".join(parts[:i])
        if parent in dirs:
            rest = "/".join(parts[i:])
            return os.path.normpath(f"{dirs[parent]}/{rest}") == os.path.normpath(folder)
    return False


def build_tree(root: Path = ROOT, tree: Path = TREE) -> dict[Path, Path]:
    """Build root/tree from package-dir; returns {link in the tree: real folder or file},
    both relative to `root`. A folder that holds a package mapped elsewhere becomes a
    real directory of per-entry links (so the mapped package can sit beside them);
    every other package is one link to its folder."""
    mapped = package_dirs(root / "pyproject.toml")
    dirs = {n: f for n, f in mapped.items() if not _natural(n, f, mapped)}
    out = root / tree
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    links: dict[Path, Path] = {}
    # the packages whose folder must be split: those with a mapped package below them
    split = {".".join(n.split(".")[:i]) for n in dirs for i in range(1, n.count(".") + 1)}
    for name in sorted(dirs, key=lambda n: n.count(".")):
        where = tree / name.replace(".", "/")
        source = Path(dirs[name])
        if name in split:
            (root / where).mkdir(parents=True, exist_ok=True)
            taken = {n.rpartition(".")[2] for n in dirs if n.rpartition(".")[0] == name}
            for entry in sorted((root / source).iterdir()):
                if entry.name in taken or entry.name == "__pycache__":
                    continue
                links[where / entry.name] = source / entry.name
        else:
            links[where] = source
    for link, target in links.items():
        (root / link).parent.mkdir(parents=True, exist_ok=True)
        os.symlink(os.path.relpath(root / target, (root / link).parent), root / link)
    return links


def real_paths(text: str, links: dict[Path, Path]) -> str:
    """mypy's output with each path in the tree replaced by the real file's."""
    for link in sorted(links, key=lambda p: len(str(p)), reverse=True):
        text = text.replace(f"{link}/", f"{links[link]}/" if str(links[link]) != "." else "")
        text = text.replace(f"{link}:", f"{links[link]}:")
    return text


def main(argv: list[str]) -> int:
    os.chdir(ROOT)
    links = build_tree()
    if argv[:1] == ["--tree"]:
        return 0
    from mypy import api

    stdout, stderr, status = api.run(argv)
    sys.stdout.write(real_paths(stdout, links))
    sys.stderr.write(real_paths(stderr, links))
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
