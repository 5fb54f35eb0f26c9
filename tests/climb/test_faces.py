"""Each package's __init__.py: __all__ names what it hands on (climb.lazy), the type
checker sees the same names, and importing a light module of a package loads none of its
heavy neighbours."""

import ast
import importlib
import subprocess
import sys

import pytest


LAZY = ["climb.record", "climb.analyze", "climb.replay", "climb.sweep", "climb.ros2", "climb.strategies"]


@pytest.mark.parametrize("package", LAZY)
def test_each_package_face_names_what_it_hands_on(package):
    mod = importlib.import_module(package)
    assert set(mod.__all__) == set(mod._HOME)
    for name in mod.__all__:
        value = getattr(mod, name)
        assert getattr(value, "__name__", name) == name
        assert importlib.import_module(mod._HOME[name]).__dict__[name] is value


@pytest.mark.parametrize("package", LAZY)
def test_the_type_checker_sees_the_names_the_package_hands_on(package):
    """The `if TYPE_CHECKING:` imports of a lazy package are its _HOME table, name by name
    (mypy reads those instead of `__getattr__`, which would accept any name)."""
    mod = importlib.import_module(package)
    tree = ast.parse(open(mod.__file__).read())
    (block,) = [n for n in tree.body if isinstance(n, ast.If) and ast.unparse(n.test) == "TYPE_CHECKING"]
    seen = {a.name: node.module for node in block.body if isinstance(node, ast.ImportFrom) for a in node.names}
    assert seen == mod._HOME
    assert "lazy_exports" in ast.unparse(block.orelse)


def test_importing_a_light_module_loads_no_engine_matplotlib_or_rerun():
    code = ("import sys, climb.record.sense, climb.analyze.stats, climb.sweep.experiment; "
            "print(sorted(m for m in ('pybullet', 'mujoco', 'matplotlib', 'rerun') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
