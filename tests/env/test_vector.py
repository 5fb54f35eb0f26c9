"""Vector environments: gymnasium.make_vec with num_envs=2, sync and async, runs across
episode ends (autoreset) and closes cleanly; async workers run after analysis in the parent."""

from __future__ import annotations

import multiprocessing

import gymnasium as gym
import numpy as np
import pytest

import climb.env as cenv
from tests.env.conftest import make, run_episode

#: Seconds a vector step may take before the test calls the workers stuck: a bound only a
#: broken run reaches (a step is a control period of physics, milliseconds).
STUCK_S = 300


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_make_vec_runs_and_closes(mode):
    if mode == "async":  # the parent has classified an episode before the workers fork
        env = make({"duration_s": 0.2})
        try:
            assert run_episode(env)[0]["outcome"] is not None
        finally:
            env.close()
    vec = gym.make_vec(cenv.ENV_ID, num_envs=2, vectorization_mode=mode, config={"duration_s": 0.25})
    try:
        obs, info = vec.reset(seed=[3, 4])
        assert obs.shape == (2, 37) and list(info["seed"]) == [3, 4]
        w = np.tile(vec.single_action_space.high, (2, 1))
        ends = 0
        for _ in range(40):  # 15 steps an episode: several ends and autoresets
            if mode == "async":
                vec.step_async(w)
                obs, r, term, trunc, info = vec.step_wait(timeout=STUCK_S)
            else:
                obs, r, term, trunc, info = vec.step(w)
            assert obs.shape == (2, 37) and r.shape == (2,)
            if (term | trunc).any():
                ends += int((term | trunc).sum())
                done = term | trunc
                assert all(o in ("climbed", "carried_back", "slid", "tipped")
                           for o in info["outcome"][done])
        assert ends >= 4
    finally:
        vec.close()
    if mode == "async":
        assert not [p for p in multiprocessing.active_children() if p.is_alive()]
