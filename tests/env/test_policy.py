"""Strategies as policies, policies as strategies: StrategyPolicy's errors and labels, the
observation vector (pure), and the learned policy of examples/ running alike in the
environment and in `climb record`."""

from __future__ import annotations

import math
import pickle
from pathlib import Path

import numpy as np
import pytest

from climb.config import TrialConfig
from climb.env import CommandAction, RecordTrial, StrategyPolicy
from climb.env.observation import NAMES, SIZE, ObservationVector
from climb.errors import StrategyError
from climb.geometry import RobotFrame, ground_quat, quat_mul, quat_rotate
from climb.record.runner import run_trial
from climb.strategy import Command, Observation
from climb.trialfile import read_trial
from tests.env.conftest import make, run_episode

REPO = Path(__file__).resolve().parents[2]
LINEAR = f"{REPO / 'examples' / 'linear_policy.py'}:LinearPolicy"


def _obs(t, origin=(0.0, 0.0, 0.0), q=(0.0, 0.0, 0.0, 1.0), p2=None, s=None):
    return Observation(t_s=t, frame=RobotFrame(origin, q), com=(0.0, 0.0, 0.05), p1=None, p2=None, p3=None,
                       p1_robot=(-0.2, 0.15), p2_robot=p2, p3_robot=None, p_robot=(0.0, 0.0), s_rad=s,
                       theta_rad=(), in_d2=False, in_d1=False, tilt_rad=0.0, sphere_robot=(0.1, -0.05, 0.05),
                       sphere_contact=p2 is not None, obstacle_loads_n=(("sphere", 12.5),),
                       left_on_ground=True, right_on_ground=False)


def test_observation_vector_fields():
    vec = ObservationVector()
    x0 = dict(zip(NAMES, vec(_obs(0.0))))
    assert len(x0) == SIZE and x0["vx_m_s"] == 0.0 and x0["yaw_rate_rad_s"] == 0.0
    assert (x0["has_p1"], x0["has_p2"], x0["has_p3"], x0["has_p"], x0["has_s"]) == (1, 0, 0, 1, 0)
    assert x0["p2_x_m"] == 0.0 and x0["s_rad"] == 0.0 and x0["obstacle_load_n"] == 12.5
    yaw = 0.1
    q = (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
    x1 = dict(zip(NAMES, vec(_obs(0.5, origin=(0.05, -0.01, 0.0), q=q, p2=(0.1, -0.1), s=0.2))))
    assert x1["vx_m_s"] == pytest.approx(0.1) and x1["vy_m_s"] == pytest.approx(-0.02)
    assert x1["yaw_rad"] == pytest.approx(yaw) and x1["yaw_rate_rad_s"] == pytest.approx(0.2)
    assert (x1["has_p2"], x1["p2_y_m"], x1["s_rad"]) == (1.0, pytest.approx(-0.1), pytest.approx(0.2))


def test_observation_vector_is_in_the_ground_frame_on_a_slope():
    slope = 12.0
    g = ground_quat(slope)
    origin = quat_rotate(g, (0.3, 0.1, 0.0))  # a point of the ground plane, in the world
    x = dict(zip(NAMES, ObservationVector(slope)(_obs(0.0, origin=origin, q=quat_mul(g, (0.0, 0.0, 0.0, 1.0))))))
    assert (x["x_m"], x["y_m"], x["z_m"]) == (pytest.approx(0.3), pytest.approx(0.1), pytest.approx(0.0, abs=1e-7))
    assert x["pitch_rad"] == pytest.approx(0.0, abs=1e-6)


def test_strategy_policy_errors_and_labels():
    with pytest.raises(StrategyError, match="not a registered strategy"):
        StrategyPolicy("robuts")
    pol = StrategyPolicy("baseline")
    with pytest.raises(StrategyError, match="before an episode"):
        pol.act(np.zeros(SIZE), {"observation": _obs(0.0)})
    a = pol.act(np.zeros(SIZE), {"observation": _obs(0.0), "config": TrialConfig()})
    assert isinstance(a, CommandAction) and a.dtype == np.float64 and a.shape == (2,)
    assert a.command == Command(0, 3.0, 3.0, "baseline: both tracks forward")
    plain = pickle.loads(pickle.dumps(a))  # through a pipe (async vector env): a plain array
    assert type(plain) is np.ndarray and plain.tolist() == [3.0, 3.0]


@pytest.mark.slow
def test_the_learned_policy_runs_alike_in_the_env_and_in_climb_record(tmp_path):
    """examples/linear_policy.py's LinearPolicy (a VectorStrategy) in `climb record` and
    the same weights through the environment's observation vector: the same trial."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("linear_policy_example", REPO / "examples" / "linear_policy.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    overrides = {"physics.engine": "mujoco", "duration_s": 2.0, "start.y0_m": 0.07}

    class Agent:  # the policy as the training loop runs it: on the observation vector
        def act(self, obs, info):
            return np.array(mod.commands(mod.WEIGHTS["params"], obs, 3.0))

    env = RecordTrial(make(overrides), tmp_path / "env", strategy=LINEAR)
    try:
        info, _, _ = run_episode(env, Agent(), seed=4)
    finally:
        env.close()
    cfg = TrialConfig().with_overrides({**overrides, "control.strategy": LINEAR, "seed": 4})
    rec = run_trial(cfg, tmp_path / "record")
    a, b = read_trial(info["recording"]), read_trial(rec.path)
    assert info["recording"].name == rec.path.name
    assert a.topic("/tf").data == b.topic("/tf").data and len(a.topic("/tf")) > 100
    # what differs: the label (the env's plain actions are "agent"'s; the strategy's its REASON)
    ca, cb = a.topic("/command").decoded(), b.topic("/command").decoded()
    assert [(c["c_left_rad_s"], c["c_right_rad_s"]) for c in ca[:-1]] == \
        [(c["c_left_rad_s"], c["c_right_rad_s"]) for c in cb[:-1]]
