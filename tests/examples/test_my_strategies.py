"""The example strategy file: its decisions, and a sweep that runs it from an experiment
file (process pool) without touching the package."""

from __future__ import annotations

import importlib.util
import shutil
from pathlib import Path

from climb.config import TrialConfig
from climb.geometry import RobotFrame
from climb.strategy import Observation
from climb.trialfile import read_trial

REPO = Path(__file__).resolve().parents[2]
EXAMPLE = REPO / "examples" / "my_strategies.py"


def _module():
    spec = importlib.util.spec_from_file_location("example_strategies", EXAMPLE)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def obs(s=0.3, in_d2=False):
    return Observation(t_s=0.0, frame=RobotFrame((0, 0, 0), (0, 0, 0, 1)), com=(0, 0, 0.05),
                       p1=(-0.2, 0.15, 0), p2=None if s is None else (0.1, -0.1, 0), p3=(-0.2, -0.15, 0),
                       p1_robot=(-0.2, 0.15), p2_robot=None if s is None else (0.1, -0.1),
                       p3_robot=(-0.2, -0.15), p_robot=(0, 0), s_rad=s, theta_rad=(), in_d2=in_d2,
                       in_d1=False, tilt_rad=0.0, sphere_robot=(0.1, -0.1, -0.05),
                       sphere_contact=s is not None)


def test_cautious_decisions():
    c = _module().Cautious(TrialConfig())
    assert (c.step(obs(s=None)).motion, c.step(obs(s=None)).c_left_rad_s) == (0, 3.0)
    assert c.step(obs(s=-0.1)).motion == 3
    m1 = c.step(obs(s=0.2, in_d2=False))
    assert (m1.motion, m1.c_left_rad_s, m1.c_right_rad_s) == (1, -1.5, 0.0)
    m2 = c.step(obs(s=0.2, in_d2=True))
    assert (m2.motion, m2.c_left_rad_s, m2.c_right_rad_s) == (2, 0.0, 1.5)


def test_sweep_with_a_file_strategy_relative_to_the_experiment_file(tmp_path):
    from climb.sweep.backends import LocalBackend
    from climb.sweep.experiment import load_experiment
    from climb.sweep.runner import run_sweep

    exp_dir = tmp_path / "exp"
    exp_dir.mkdir()
    shutil.copy(EXAMPLE, exp_dir / "my_strategies.py")
    (exp_dir / "e.toml").write_text(
        'name = "mine"\n[base]\nduration_s = 0.3\n[grid]\n'
        '"control.strategy" = ["baseline", "my_strategies.py:Cautious"]\n')
    exp = load_experiment(exp_dir / "e.toml")
    ref = f"{(exp_dir / 'my_strategies.py').resolve()}:Cautious"
    assert [c.control.strategy for c in exp.configs] == ["baseline", ref]
    outcome = run_sweep(exp, tmp_path / "runs", LocalBackend(2))
    assert not outcome.failed and len(outcome.paths) == 2
    metas = [read_trial(p, topics=set()).trial_meta for p in outcome.paths]
    assert {m["strategy"] for m in metas} == {"baseline", ref}
