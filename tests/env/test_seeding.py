"""reset(seed=s) is `climb record --seed s`; with world=, world s of `climb sweep`'s draw."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from climb.config import TrialConfig
from climb.record.scene import draw_perturbation
from climb.sweep.experiment import load_experiment
from tests.env.conftest import make

REPO = Path(__file__).resolve().parents[2]
BENCHMARK = REPO / "data" / "experiments" / "benchmark.toml"

LIMITED = """
name = "limited"
[base]
duration_s = 1.0
start.yaw_jitter_deg = 10.0
[random]
samples = 5
seed = 11
"sphere.radius_m" = { uniform = [0.04, 0.07] }
"physics.friction_model" = { choice = ["pyramid", "cone"], engines = ["pybullet", "mujoco"] }
[grid]
"physics.engine" = ["pybullet", "mujoco", "ode"]
"control.strategy" = ["fa", "robust"]
"""


def test_seed_is_climb_records_seed():
    env = make({"start.y0_m": -0.08, "start.yaw_jitter_deg": 8.0})
    starts = []
    try:
        for seed in (0, 1, 12345):
            obs, info = env.reset(seed=seed)
            want = TrialConfig().with_overrides({"start.y0_m": -0.08, "start.yaw_jitter_deg": 8.0, "seed": seed,
                                                 "control.strategy": "agent"}, source="--set")
            assert info["config"] == want and info["trial_id"] == want.trial_id and info["seed"] == seed
            assert info["world"] is None
            starts.append(obs)
        # the start perturbation is the seed's (draw_perturbation of that config): the same
        # seed starts the same way, another elsewhere (tests/env/test_parity.py: the whole trial)
        again, _ = env.reset(seed=1)
        assert np.array_equal(again, starts[1]) and not np.array_equal(starts[0], starts[1])
        assert draw_perturbation(want).dyaw_rad != 0.0
    finally:
        env.close()


def test_unseeded_resets_follow_the_env_generator():
    env = make({"duration_s": 0.3})
    try:
        env.reset(seed=42)
        seeds_a = [env.reset()[1]["seed"] for _ in range(3)]
        env.reset(seed=42)
        seeds_b = [env.reset()[1]["seed"] for _ in range(3)]
        assert seeds_a == seeds_b and len(set(seeds_a)) == 3
    finally:
        env.close()


@pytest.mark.parametrize("engine,strategy", [("mujoco", "robust"), ("pybullet", "fa")])
def test_world_is_climb_sweeps_world(engine, strategy):
    exp = load_experiment(BENCHMARK, samples=4)
    env = make({"physics.engine": engine, "control.strategy": strategy}, world=BENCHMARK)
    try:
        for cfg in exp.configs:
            if cfg.physics.engine == engine and cfg.control.strategy == strategy:
                i = exp.worlds[cfg.trial_id]
                assert env.unwrapped.episode_config(i) == cfg
        _, info = env.reset(seed=2)
        assert info["world"] == 2 and exp.worlds[info["trial_id"]] == 2
        env.reset()  # unseeded: one of the file's 400 worlds
        assert 0 <= env.unwrapped.trial_config.seed
    finally:
        env.close()


def test_engine_limited_draws_follow_the_engine(tmp_path):
    path = tmp_path / "limited.toml"
    path.write_text(LIMITED)
    exp = load_experiment(path)
    for engine in ("pybullet", "mujoco", "ode"):
        env = make({"physics.engine": engine, "control.strategy": "robust"}, world=path)
        try:
            got = {env.unwrapped.episode_config(i).trial_id for i in range(5)}
        finally:
            env.close()
        want = {c.trial_id for c in exp.configs if c.physics.engine == engine and c.control.strategy == "robust"}
        assert got == want
    # a [random] table given as a dict: the same worlds on the default base
    table = {"samples": 5, "seed": 11, "sphere.radius_m": {"uniform": [0.04, 0.07]}}
    env = make({"duration_s": 1.0}, world=table)
    try:
        radii = [env.unwrapped.episode_config(i).sphere.radius_m for i in range(5)]
    finally:
        env.close()
    draws = [np.random.default_rng([11, i]).uniform(0.04, 0.07) for i in range(5)]
    assert radii == [round(float(d), 6) for d in draws]
