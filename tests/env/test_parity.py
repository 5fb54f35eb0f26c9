"""The environment is climb itself: `robust` driven through it with RecordTrial writes the
same messages as `climb record --strategy robust` (run_trial) of the same config and seed,
in every engine; the episode's outcome is `climb analyze`'s; the recording reads as any."""

from __future__ import annotations

from pathlib import Path

import pytest

from climb.analyze.metrics import analyze_file
from climb.config import TrialConfig
from climb.doctor import diagnose
from climb.env import RecordTrial, StrategyPolicy
from climb.record.runner import run_trial
from climb.trialfile import read_trial
from tests.conftest import ENGINES
from tests.env.conftest import make, run_episode

CONFIG = {"duration_s": 2.5, "start.y0_m": -0.05}
SEED = 3


def same_messages(a: Path, b: Path) -> list[str]:
    """Differences between two recordings: every topic's log times and payload bytes."""
    ra, rb = read_trial(a), read_trial(b)
    out = []
    for topic in sorted(set(ra.topics) | set(rb.topics)):
        ta, tb = ra.topic(topic), rb.topic(topic)
        if ta.log_time_ns != tb.log_time_ns or ta.data != tb.data:
            out.append(f"{topic}: {len(ta)} vs {len(tb)} messages, first difference "
                       f"{next((i for i, (x, y) in enumerate(zip(ta.data, tb.data)) if x != y), None)}")
    return out


@pytest.fixture(scope="module", params=ENGINES)
def pair(request, tmp_path_factory):
    """(env recording, its last info, climb record's recording) of one trial per engine."""
    engine = request.param
    tmp = tmp_path_factory.mktemp(f"parity_{engine}")
    policy = StrategyPolicy("robust")
    env = RecordTrial(make({**CONFIG, "physics.engine": engine}), tmp / "env", policy=policy)
    try:
        info, _, _ = run_episode(env, policy, seed=SEED)
    finally:
        env.close()
    cfg = TrialConfig().with_overrides({**CONFIG, "physics.engine": engine, "control.strategy": "robust",
                                        "seed": SEED})
    rec = run_trial(cfg, tmp / "record")
    return info["recording"], info, rec.path


@pytest.mark.slow
def test_robust_through_the_env_writes_what_climb_record_writes(pair):
    env_path, _, rec_path = pair
    assert env_path.name == rec_path.name  # the same trial id, strategy, engine, offset, seed
    a, b = read_trial(env_path), read_trial(rec_path)
    assert len(a.topic("/tf")) > 100 and a.topic("/tf").data == b.topic("/tf").data  # the parity
    assert same_messages(env_path, rec_path) == []  # and every other topic too
    ma, mb = a.metadata["trial"], b.metadata["trial"]
    for key in ("config", "trial_id", "strategy", "strategy_reference", "termination_reason", "start_pose",
                "recorder_outcome", "motion_switches", "sim_duration_s"):
        assert ma[key] == mb[key], key
    assert a.attachments == b.attachments


@pytest.mark.slow
def test_last_info_holds_climb_analyzes_outcome(pair):
    env_path, info, rec_path = pair
    row = analyze_file(env_path)
    assert row["status"] == "ok" and info["status"] == "ok"
    for key in ("outcome", "failure_mode", "t_outcome_s"):
        assert info[key] == row[key] == analyze_file(rec_path)[key], key


@pytest.mark.slow
def test_the_recording_reads_as_any_other(pair, tmp_path):
    from climb.cli import main
    from climb.replay.load import load_replay

    env_path, _, _ = pair
    assert diagnose(env_path).status == "ok"
    data = load_replay(env_path)
    assert data is not None
    assert main(["doctor", str(env_path)]) == 0
    assert main(["analyze", str(env_path), "--out", str(tmp_path / "report")]) == 0
