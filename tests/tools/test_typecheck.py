"""tools/typecheck.py, which `make lint` runs: mypy sees every package of the climb
namespace where setuptools' package-dir puts it, so a wrong cross-package import fails."""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("typecheck", ROOT / "tools" / "typecheck.py")
typecheck = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(typecheck)


def test_make_lint_type_checks_through_the_tree():
    lint = re.search(r"^lint:.*?\n((?:\t.*\n)+)", (ROOT / "Makefile").read_text(), re.M).group(1)
    assert "tools/typecheck.py" in lint and "-m mypy" not in lint


def test_a_wrong_import_or_call_in_every_package_fails_lint(tmp_path):
    """One probe module: for every package of package-dir a name it does not have, a call
    with a keyword the function does not take, one with an argument of the wrong type, and
    one correct import (no error)."""
    packages = sorted(typecheck.package_dirs())
    bad = [f"from {p} import no_such_name_{i}" for i, p in enumerate(packages)]
    bad.append("from climb.analyze import stats\nstats.wilson_interval(3, 4, no_such_keyword=1)")
    bad.append('wilson_interval("3", 4)')
    probe = tmp_path / "lint_probe.py"
    probe.write_text("from climb.analyze.stats import wilson_interval\n" + "\n".join(bad) + "\n")
    out = subprocess.run([sys.executable, "tools/typecheck.py", str(probe)], cwd=ROOT,
                         capture_output=True, text=True)
    assert out.returncode == 1, out.stdout + out.stderr
    errors = {int(m.group(1)): m.group(2) for m in re.finditer(r"lint_probe\.py:(\d+): error: (.*)", out.stdout)}
    for i, p in enumerate(packages):
        assert f'Module "{p}" has no attribute "no_such_name_{i}"' in errors.get(i + 2, ""), out.stdout
    assert 'Unexpected keyword argument "no_such_keyword"' in errors.get(len(packages) + 3, ""), out.stdout
    assert 'incompatible type "str"; expected "int"' in errors.get(len(packages) + 4, ""), out.stdout
    assert 1 not in errors and len(errors) == len(packages) + 2, out.stdout


def test_a_package_added_to_package_dir_is_in_the_tree(tmp_path):
    (tmp_path / "pyproject.toml").write_text(
        '[tool.setuptools.package-dir]\n"climb" = "climb"\n"climb.record" = "record"\n'
        '"climb.calibrate" = "calibrate"\n"climb.config" = "climb/config"\n')
    for d in ("climb/config", "record", "calibrate"):
        (tmp_path / d).mkdir(parents=True)
        (tmp_path / d / "__init__.py").write_text("")
    (tmp_path / "climb" / "__init__.py").write_text("")
    (tmp_path / "climb" / "errors.py").write_text("")
    (tmp_path / "calibrate" / "fit.py").write_text("")
    typecheck.build_tree(tmp_path, Path("tree"))
    tree = tmp_path / "tree" / "climb"
    assert sorted(os.listdir(tree)) == ["__init__.py", "calibrate", "config", "errors.py", "record"]
    assert (tree / "calibrate" / "fit.py").resolve() == (tmp_path / "calibrate" / "fit.py").resolve()
    assert (tree / "config").resolve() == (tmp_path / "climb" / "config").resolve()
    # a module added later needs no new tree (the folder is linked, not its files)
    (tmp_path / "calibrate" / "later.py").write_text("")
    assert (tree / "calibrate" / "later.py").exists()
