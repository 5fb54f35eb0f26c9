"""climb/CrossSphere-v0 keeps Gymnasium's API: the env checker in every engine, the
registration (with and without importing climb.env first), the spaces."""

from __future__ import annotations

import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import climb.env as cenv
from climb.env import observation as ov
from tests.conftest import ENGINES
from tests.env.conftest import make


@pytest.mark.parametrize("engine", ENGINES)
def test_env_checker_passes_in_every_engine(engine):
    env = make({"physics.engine": engine, "duration_s": 0.5})
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check_env(env.unwrapped)  # raises on any failure
    finally:
        env.close()
    # its only remarks: the action box is in rad/s, not [-1, 1]; positions and forces are unbounded
    known = ("symmetric and normalized space", "minimum value is -infinity", "maximum value is infinity")
    assert [str(w.message) for w in caught if not any(k in str(w.message) for k in known)] == []


def test_spaces_are_the_documented_ones():
    env = make({"control.omega_rad_s": 2.5})
    try:
        a, o = env.action_space, env.observation_space
        assert a.shape == (2,) and a.dtype == np.float64
        assert a.low.tolist() == [-2.5, -2.5] and a.high.tolist() == [2.5, 2.5]
        assert o.shape == (ov.SIZE,) == (37,) and o.dtype == np.float32
        assert len(ov.NAMES) == len(set(ov.NAMES)) == ov.SIZE
        assert all(name in ov.__doc__ for name in ov.NAMES)  # every field documented, with its unit
        obs, info = env.reset(seed=0)
        assert obs in o and info["observation"].t_s == 0.0
        assert dict(zip(ov.NAMES, obs))["t_s"] == 0.0
    finally:
        env.close()


def test_registered_by_import_and_by_module_prefix():
    assert cenv.ENV_ID in gym.registry
    code = ("import gymnasium as gym; e = gym.make('climb.env:climb/CrossSphere-v0', "
            "config={'duration_s': 0.2}); print(type(e.unwrapped).__name__); e.close()")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "CrossSphereEnv"
