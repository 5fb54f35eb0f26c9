"""The strategy API: names, references, loading, and the one-line errors for bad strategies."""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import pytest

from climb.config import ControlConfig, TrialConfig
from climb.errors import ConfigError, StrategyError
from climb.strategy import (BUILTIN, Command, check_command, is_reference, load_strategy,
                            resolve_reference, strategy_label)

REPO = Path(__file__).resolve().parents[2]
EXAMPLE = REPO / "examples" / "my_strategies.py"

GOOD = """
from climb.strategy import Command
class Mine:
    def __init__(self, config):
        self.v = config.control.omega_rad_s
    def step(self, obs):
        return Command(3, self.v, self.v, "go")
"""


@pytest.mark.parametrize("name", list(BUILTIN))
def test_builtins_load_through_the_same_loader_and_take_the_config(name):
    loaded = load_strategy(name)
    assert loaded.reference == BUILTIN[name]
    assert len(loaded.source_sha256) == 64
    obj = loaded.build(TrialConfig())
    assert callable(obj.step)


def test_file_reference_loads_and_records_the_sha256_of_its_source(tmp_path):
    f = tmp_path / "mine.py"
    f.write_text(GOOD)
    loaded = load_strategy(f"{f}:Mine")
    assert loaded.cls.__name__ == "Mine"
    assert loaded.source_sha256 == hashlib.sha256(f.read_bytes()).hexdigest()
    cmd = loaded.build(TrialConfig()).step(None)
    assert cmd == Command(3, 3.0, 3.0, "go")


def test_editing_the_file_loads_the_new_source(tmp_path):
    f = tmp_path / "mine.py"
    f.write_text(GOOD)
    first = load_strategy(f"{f}:Mine")
    f.write_text(GOOD.replace('"go"', '"went"'))
    second = load_strategy(f"{f}:Mine")
    assert first.source_sha256 != second.source_sha256
    assert second.build(TrialConfig()).step(None).reason == "went"


def test_module_reference(tmp_path, monkeypatch):
    pkg = tmp_path / "mypkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "strategies.py").write_text(GOOD)
    monkeypatch.syspath_prepend(str(tmp_path))
    loaded = load_strategy("mypkg.strategies:Mine")
    assert loaded.source_path.endswith("strategies.py") and len(loaded.source_sha256) == 64


def test_entry_point_names_are_registered(monkeypatch):
    import importlib.metadata as md

    ep = md.EntryPoint(name="cautious", value="climb.strategies.builtin:Baseline", group="climb.strategies")
    monkeypatch.setattr(md, "entry_points", lambda group=None: [ep] if group == "climb.strategies" else [])
    assert ControlConfig(strategy="cautious").strategy == "cautious"
    assert load_strategy("cautious").reference == "climb.strategies.builtin:Baseline"
    with pytest.raises(ConfigError, match="not a registered strategy"):
        ControlConfig(strategy="reckless")


@pytest.mark.parametrize("ref, needle", [
    ("{dir}/absent.py:Mine", "no such file"),
    ("{dir}/mine.py:Absent", "defines no Absent"),
    ("{dir}/mine.py:NoStep", "has no step(obs) method"),
    ("{dir}/mine.py:CONST", "is not a class"),
    ("{dir}/broken.py:X", "importing broken.py raised SyntaxError"),
    ("no_such_module_xyz:Mine", "cannot import module no_such_module_xyz"),
])
def test_bad_references_give_one_line_naming_the_strategy(tmp_path, ref, needle):
    (tmp_path / "mine.py").write_text(GOOD + "\nclass NoStep:\n    pass\nCONST = 3\n")
    (tmp_path / "broken.py").write_text("def (:\n")
    ref = ref.format(dir=tmp_path)
    with pytest.raises(StrategyError) as err:
        load_strategy(ref)
    msg = str(err.value)
    assert needle in msg and f"strategy {ref!r}" in msg and "\n" not in msg


def test_constructor_failure_is_one_line(tmp_path):
    f = tmp_path / "mine.py"
    f.write_text("class Bad:\n    def __init__(self, config):\n        raise ValueError('no')\n"
                 "    def step(self, obs):\n        pass\n")
    with pytest.raises(StrategyError, match=r"Bad\(config\) raised ValueError: no at mine.py:3"):
        load_strategy(f"{f}:Bad").build(TrialConfig())


def test_config_accepts_references_and_names_only():
    assert ControlConfig(strategy="x.py:Mine").strategy == "x.py:Mine"  # loaded at run time
    for bad in ("", "nonsense", ":Mine", "x.py:"):
        with pytest.raises(ConfigError, match="control.strategy"):
            ControlConfig(strategy=bad)


def test_resolve_and_label(tmp_path):
    assert resolve_reference("fa") == "fa"
    assert resolve_reference("pkg.mod:C") == "pkg.mod:C"
    assert resolve_reference("sub/m.py:C", tmp_path) == f"{(tmp_path / 'sub' / 'm.py').resolve()}:C"
    assert is_reference("a.py:C") and not is_reference("fa")
    assert strategy_label("/a/b/my.py:Cautious") == "my.Cautious"
    assert strategy_label("pkg.mod:C") == "pkg.mod.C" and strategy_label("fa") == "fa"
    cfg = TrialConfig().with_overrides({"control.strategy": "/a/b/my.py:Cautious"})
    assert cfg.file_stem.startswith("my.Cautious_pybullet_y") and "/" not in cfg.file_stem


@pytest.mark.parametrize("cmd, needle", [
    (Command(1, math.nan, 0.0, "x"), "c_left_rad_s = nan: must be a finite number"),
    (Command(1, 0.0, math.inf, "x"), "c_right_rad_s = inf: must be a finite number"),
    (Command(1, 3.5, 0.0, "x"), "exceeds the configured limit |c| <= control.omega_rad_s = 3.0"),
    (Command(1, 0.0, -3.01, "x"), "exceeds the configured limit"),
    (Command(1.0, 0.0, 0.0, "x"), "Command.motion = 1.0: must be an int"),
    (Command(1, 0.0, 0.0, None), "Command.reason = None: must be a str"),
    ((1, 0.0, 0.0, "x"), "step returned tuple"),
    (None, "step returned NoneType"),
])
def test_bad_commands(cmd, needle):
    with pytest.raises(StrategyError) as err:
        check_command(cmd, "mine", 1.25, 3.0)
    assert needle in str(err.value) and "strategy 'mine' at t = 1.250 s" in str(err.value)


def test_good_commands_pass_and_are_normalised():
    assert check_command(Command(2, -3.0, 3, "ok"), "m", 0.0, 3.0) == Command(2, -3.0, 3.0, "ok")
    assert check_command(Command(0, 3.0 * (1 + 1e-12), 0.0, "ok"), "m", 0.0, 3.0).motion == 0

