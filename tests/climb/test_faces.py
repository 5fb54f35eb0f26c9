"""Each package's __init__.py: __all__ names what it hands on (climb.lazy), and importing a
light module of a package loads none of its heavy neighbours."""

import importlib
import subprocess
import sys

import pytest


@pytest.mark.parametrize("package", ["climb.record", "climb.analyze", "climb.replay", "climb.sweep",
                                     "climb.ros2"])
def test_each_package_face_names_what_it_hands_on(package):
    mod = importlib.import_module(package)
    assert set(mod.__all__) == set(mod._HOME)
    for name in mod.__all__:
        assert getattr(mod, name).__name__ == name


def test_importing_a_light_module_loads_no_engine_matplotlib_or_rerun():
    code = ("import sys, climb.record.sense, climb.analyze.stats, climb.sweep.experiment; "
            "print(sorted(m for m in ('pybullet', 'mujoco', 'matplotlib', 'rerun') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
