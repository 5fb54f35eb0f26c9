"""Bad input to the environment: one-line errors at make time (the same as --set), clear
errors for bad actions and call orders, and close() that releases the engine."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from climb.config import TrialConfig
from climb.env import EnvError
from climb.errors import ConfigError, StrategyError, SweepError
from tests.conftest import ENGINES
from tests.env.conftest import make


def _set_message(overrides: dict) -> str:
    with pytest.raises(ConfigError) as exc:
        TrialConfig().with_overrides(overrides, source="--set")
    return str(exc.value)


@pytest.mark.parametrize("overrides", [{"start.yy_m": -0.1}, {"start.y0_m": "abc"},
                                       {"physics.engine": "bulet"}, {"duration_s": -1.0}])
def test_bad_config_fails_at_make_with_the_set_message(overrides):
    with pytest.raises(ConfigError) as exc:
        make(overrides)
    msg = str(exc.value)
    assert "\n" not in msg
    assert msg == _set_message(overrides).replace("--set: ", "config: ", 1)


def test_misspelt_field_gets_did_you_mean():
    with pytest.raises(ConfigError, match=r"did you mean start\.y0_m\?"):
        make({"start.y0m": -0.1})


def test_bad_world_and_strategy_are_one_line_errors(tmp_path):
    with pytest.raises(SweepError, match="no such config file"):
        make(world=tmp_path / "missing.toml")
    with pytest.raises(SweepError, match=r"\[random\]"):
        make(world={"samples": 3, "seed": 1, "sphere.radius_m": {"uniform": [0.07, 0.04]}})
    for samples in (None, 0, True, "3"):  # climb sweep's line: the world count is needed
        table = {"seed": 1, "sphere.radius_m": {"uniform": [0.04, 0.07]}}
        with pytest.raises(SweepError, match="samples = .*give the number of worlds"):
            make(world=table if samples is None else {**table, "samples": samples})
    with pytest.raises((ConfigError, StrategyError), match="not a registered strategy"):
        make({"control.strategy": "robustt"})


def test_bad_actions_and_call_orders_raise_clear_errors():
    env = make({"duration_s": 0.5})
    try:
        with pytest.raises(EnvError, match="call reset"):
            env.unwrapped.step(np.zeros(2))
        env.reset(seed=0)
        w = env.action_space.high[0]
        for bad, what in (([1.0, 2.0, 3.0], "shape"), (np.zeros((2, 1)), "shape"), ([w * 1.01, 0.0], "outside"),
                          ([np.nan, 0.0], "outside"), ("fast", "expected")):
            with pytest.raises(EnvError, match=what):
                env.step(bad)
        with pytest.raises(EnvError, match="options"):
            env.reset(options={"world": 3})
        with pytest.raises(EnvError, match="seed"):
            env.unwrapped.episode_config(-1)
        _, _, term, trunc, _ = env.step([w, -w])  # the box's corners are inside
        while not (term or trunc):
            _, _, term, trunc, _ = env.step([w, w])
        with pytest.raises(EnvError, match="call reset"):  # the episode is over
            env.unwrapped.step(np.zeros(2))
    finally:
        env.close()


def _pybullet_clients() -> int:
    import pybullet as p

    return sum(p.getConnectionInfo(i)["isConnected"] for i in range(64))


@pytest.mark.parametrize("engine", ENGINES)
def test_close_releases_the_engine(engine):
    before = _pybullet_clients() if engine == "pybullet" else 0
    for _ in range(2):
        env = make({"physics.engine": engine, "duration_s": 0.3})
        for seed in range(3):  # each reset builds a world and closes the last one
            env.reset(seed=seed)
            env.step(np.zeros(2))
        world = env.unwrapped._world
        env.close()
        env.close()  # idempotent
        assert env.unwrapped._world is None
        if engine == "pybullet":
            assert world.client is None
        elif engine == "mujoco":
            assert world.data is None
        else:
            assert world.world is None
    if engine == "pybullet":  # at most the one idle client pybullet_world keeps for the next world
        assert _pybullet_clients() <= max(before, 1)


@pytest.mark.filterwarnings("ignore:.*render_mode")
def test_render_mode_is_refused():
    with pytest.raises(EnvError, match="render"):
        gym.make("climb/CrossSphere-v0", render_mode="human")
