"""Episode semantics: terminated at an end condition with `climb analyze`'s outcome (with
or without a recording) and at a heuristic end rule, truncated at duration_s, an abandoned episode recorded as
interrupted, the agent's recordings named ``agent``, a taken trial refused."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from climb.analyze.metrics import analyze_file
from climb.env import RecordTrial, StrategyPolicy
from climb.errors import RecordError
from climb.trialfile import read_trial
from tests.env.conftest import make, run_episode

CLIMBS = {"start.y0_m": -0.1425, "duration_s": 12.0, "physics.engine": "mujoco"}  # robust climbs (seed 0)


@pytest.mark.slow
def test_a_climb_terminates_with_the_outcome_analyze_gives(tmp_path):
    policy = StrategyPolicy("robust")
    env = RecordTrial(make(CLIMBS), tmp_path, policy=policy)
    try:
        info, n, rewards = run_episode(env, policy, seed=0)
    finally:
        env.close()
    assert info["termination_reason"] == "climbed_over" and info["t_s"] < CLIMBS["duration_s"]
    row = analyze_file(info["recording"])
    assert (info["outcome"], info["failure_mode"], info["t_outcome_s"]) == \
        (row["outcome"], row["failure_mode"], row["t_outcome_s"]) == ("climbed", None, row["t_outcome_s"])
    assert rewards[-1] > 5.0 and sum(rewards) > 10.0  # the climb's bonus and the sphere's progress
    # the same episode without recording: the same outcome, from memory
    plain = make(CLIMBS)
    try:
        info2, n2, rewards2 = run_episode(plain, StrategyPolicy("robust"), seed=0)
    finally:
        plain.close()
    assert "recording" not in info2 and n2 == n and rewards2 == rewards
    assert {k: info2[k] for k in ("outcome", "failure_mode", "t_outcome_s", "status")} == \
        {k: info[k] for k in ("outcome", "failure_mode", "t_outcome_s", "status")}


def test_truncated_at_duration_and_terminated_flags():
    env = make({"duration_s": 0.5, "stop_early": False})
    try:
        obs, info = env.reset(seed=1)
        period = 1.0 / env.unwrapped.trial_config.control.rate_hz
        steps = 0
        while True:
            obs, r, term, trunc, info = env.step(np.zeros(2))
            steps += 1
            if term or trunc:
                break
        assert trunc and not term and info["termination_reason"] == "duration"
        assert steps == round(0.5 / period) and abs(info["t_s"] - 0.5) < 1e-6
        assert info["outcome"] is not None and info["status"] == "ok"
    finally:
        env.close()


RIDES = {"start.y0_m": -0.05, "duration_s": 10.0, "physics.engine": "mujoco"}  # baseline's drive rides (seed 0)


@pytest.mark.slow
def test_the_heuristic_end_rules_terminate_as_in_climb_record():
    """stop_rules (riding_steady by default) ends the episode as it ends `climb record`'s
    trial: terminated, its name the reason; with stop_rules = "" it runs to duration_s."""
    infos = {}
    for rules in ("riding_steady", ""):
        env = make({**RIDES, "stop_rules": rules})
        try:
            infos[rules] = run_episode(env)[0]  # both tracks forward: the baseline's command
        finally:
            env.close()
    ridden, full = infos["riding_steady"], infos[""]
    assert ridden["termination_reason"] == "riding_steady" and ridden["t_s"] < RIDES["duration_s"]
    assert full["termination_reason"] == "duration" and abs(full["t_s"] - RIDES["duration_s"]) < 1e-6
    assert ridden["outcome"] == full["outcome"] == "slid" and ridden["failure_mode"] == "riding_sphere"

def test_agent_recordings_and_abandoned_episodes(tmp_path):
    env = RecordTrial(make({"duration_s": 0.6}), tmp_path)
    try:
        env.reset(seed=5)
        for _ in range(5):
            env.step(np.zeros(2))
        env.reset(seed=6)  # the first episode abandoned: finished as interrupted
        info, _, _ = run_episode(env, seed=7)  # seed 6 left before its first step: no file
        env.reset(seed=8)
        env.step(np.zeros(2))
    finally:
        env.close()  # seed 8 abandoned after one step: interrupted
    files = sorted(p.name for p in tmp_path.glob("*.mcap"))
    assert len(files) == 3 and all(f.startswith("agent_pybullet_") for f in files)
    assert not list(tmp_path.glob("*.part"))
    rows = {int(r["seed"]): r for r in (analyze_file(p) for p in tmp_path.glob("*.mcap"))}
    assert rows[5]["status"] == "interrupted" and rows[5]["outcome"] is None
    assert sorted(rows) == [5, 7, 8] and rows[8]["status"] == "interrupted"
    assert rows[7]["status"] == "ok" and rows[7]["outcome"] == info["outcome"]
    meta = read_trial(info["recording"]).metadata["trial"]
    assert meta["strategy"] == "agent" and meta["strategy_reference"] == "climb.env.policy:Agent"
    cmd = read_trial(info["recording"]).topic("/command").decoded()
    assert {(c["motion"], c["reason"], c["strategy"]) for c in cmd} == {(0, "agent", "agent")}
    # the same trial again into the same folder is refused, as climb record refuses it
    again = RecordTrial(make({"duration_s": 0.6}), tmp_path)
    try:
        with pytest.raises(RecordError, match="already there"):
            again.reset(seed=7)
    finally:
        again.close()


def test_climb_record_cannot_run_the_agent(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "climb.cli", "record", "--strategy", "agent",
                           "--duration", "0.2", "--out", str(tmp_path)], capture_output=True, text=True)
    assert proc.returncode == 2, proc.stderr
    errors = [line for line in proc.stderr.splitlines() if "error" in line]
    assert len(errors) == 1 and errors[0].startswith("climb record: error: strategy 'agent'")
    assert "cannot be run by climb record" in errors[0] and "Traceback" not in proc.stderr
    assert not list(tmp_path.glob("*"))
