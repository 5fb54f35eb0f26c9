"""Shared helpers of the climb.env tests: short real episodes in every engine."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import climb.env as cenv


def make(config: dict | None = None, **kwargs) -> gym.Env:
    return gym.make(cenv.ENV_ID, config=config, **kwargs)


def run_episode(env: gym.Env, policy=None, seed: int = 0) -> tuple[dict, int, list[float]]:
    """Reset with `seed` and step to the end with `policy.act` (default: both tracks
    forward); returns the last info, the number of steps and the rewards."""
    obs, info = env.reset(seed=seed)
    rewards, n = [], 0
    while True:
        action = policy.act(obs, info) if policy is not None else np.asarray(env.action_space.high)
        obs, r, term, trunc, info = env.step(action)
        rewards.append(r)
        n += 1
        if term or trunc:
            return info, n, rewards
