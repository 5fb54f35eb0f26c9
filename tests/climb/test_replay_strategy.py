"""The playback strategy ``replay:FILE.mcap`` (climb/strategies/replay.py): the reference
syntax, its one-line errors, the zero-order hold, and a replay that reproduces its run."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from climb.config import TrialConfig
from climb.errors import ConfigError, StrategyError
from climb.strategies.registry import REPLAY, check_name, is_reference, is_replay, lookup, resolve_reference, strategy_label
from climb.strategy import load_strategy
from climb.testing.scenarios import scenario, write_trial
from climb.trialfile import TrialWriter, read_trial

REPO = Path(__file__).resolve().parents[2]
SAMPLE = REPO / "data" / "samples" / "fa_pybullet_y-0.1425_s1_c3cb9fd32d1f.mcap"


def _commands(path: Path, rows: list[tuple[int, float, float, int]]) -> Path:
    w = TrialWriter(path)
    for t_ns, left, right, motion in rows:
        w.write("/command", t_ns, {"timestamp": {"sec": t_ns // 10**9, "nsec": t_ns % 10**9}, "strategy": "x",
                                   "motion": motion, "c_left_rad_s": left, "c_right_rad_s": right, "reason": "r"})
    return w.close()


def test_the_reference_syntax(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    name = "replay:runs/a.mcap"
    assert is_replay(name) and is_reference(name) and not is_replay("fa")
    assert resolve_reference(name) == f"replay:{(tmp_path / 'runs' / 'a.mcap').resolve()}"
    assert resolve_reference(name, tmp_path / "exp") == f"replay:{(tmp_path / 'exp' / 'runs' / 'a.mcap').resolve()}"
    assert strategy_label("replay:/x/y/fa_pybullet_y-0.1425_s1_abc.mcap") == "replay.fa_pybullet_y-0.1425_s1_abc"
    assert lookup(name) == REPLAY
    check_name(name)  # syntax only: nothing is read
    with pytest.raises(StrategyError, match="name the recording to replay"):
        check_name("replay:")
    cfg = TrialConfig().with_overrides({"control.strategy": resolve_reference(name)})
    assert cfg.file_stem.startswith("replay.a_pybullet_")


@pytest.mark.parametrize("make, needle", [
    (lambda d: d / "missing.mcap", "no such file"),
    (lambda d: d, "is not a file"),
    (lambda d: (d / "text.mcap").write_text("not mcap") and d / "text.mcap", "cannot read"),
])
def test_a_bad_file_is_one_line_when_loaded(tmp_path, make, needle):
    path = make(tmp_path)
    with pytest.raises(StrategyError) as err:
        load_strategy(f"replay:{path}")
    assert needle in str(err.value) and "\n" not in str(err.value)


def test_a_recording_without_commands_is_refused(tmp_path):
    path = write_trial(tmp_path / "quiet.mcap", scenario("climbed"), omit_topics=["/command"])
    with pytest.raises(StrategyError, match="no /command messages to replay"):
        load_strategy(f"replay:{path}")


def test_commands_that_are_not_numbers_are_refused(tmp_path):
    w = TrialWriter(tmp_path / "bad.mcap")
    w.write("/command", 0, {"timestamp": {"sec": 0, "nsec": 0}, "strategy": "x", "motion": 0,
                            "c_left_rad_s": None, "c_right_rad_s": 1.0, "reason": ""})
    path = w.close()
    with pytest.raises(StrategyError, match="holds no c_left_rad_s / c_right_rad_s numbers"):
        load_strategy(f"replay:{path}")


def test_zero_order_hold_at_the_recorded_steps(tmp_path):
    path = _commands(tmp_path / "c.mcap", [(0, 1.0, 2.0, 1), (100_000_000, -1.0, 0.5, 2), (200_000_000, 3.0, 3.0, 3)])
    loaded = load_strategy(f"replay:{path}")
    s = loaded.build(TrialConfig().with_overrides({"control.strategy": f"replay:{path}"}))

    class Obs:
        def __init__(self, t):
            self.t_s = t

    got = [(c.motion, c.c_left_rad_s, c.c_right_rad_s) for c in (s.step(Obs(t)) for t in (0.0, 0.05, 0.1, 0.15, 0.2, 5.0))]
    assert got == [(1, 1.0, 2.0), (1, 1.0, 2.0), (2, -1.0, 0.5), (2, -1.0, 0.5), (3, 3.0, 3.0), (3, 3.0, 3.0)]
    assert s.step(Obs(0.1)).reason == "replay: r"


def test_commands_beyond_the_configured_limit_stop_the_build(tmp_path):
    path = _commands(tmp_path / "fast.mcap", [(0, 5.0, 5.0, 3)])
    loaded = load_strategy(f"replay:{path}")
    with pytest.raises(StrategyError, match="more than control.omega_rad_s = 3"):
        loaded.build(TrialConfig().with_overrides({"control.strategy": f"replay:{path}"}))


def test_the_fingerprint_covers_the_replayed_file(tmp_path):
    a = _commands(tmp_path / "a.mcap", [(0, 1.0, 1.0, 0)])
    before = load_strategy(f"replay:{a}")
    labels = [label for label, _ in before.sources]
    assert labels == ["climb/strategies/replay.py", "replay data a.mcap"]
    a.unlink()
    _commands(a, [(0, 2.0, 1.0, 0)])
    assert load_strategy(f"replay:{a}").source_sha256 != before.source_sha256


def test_an_unknown_config_strategy_still_says_what_exists():
    with pytest.raises(ConfigError):
        TrialConfig().with_overrides({"control.strategy": "replayy"})


@pytest.mark.slow
def test_replaying_a_recording_in_its_own_model_reproduces_it(tmp_path):
    """The sample (fa, pybullet) replayed open loop with the same config and seed: every
    pose and contact message is the recording's, byte for byte (the playback changes only
    the /command strategy name and reasons)."""
    from climb.record.runner import run_trial

    rec = read_trial(SAMPLE)
    cfg = TrialConfig.from_dict(json.loads(rec.trial_meta["config"])).with_overrides(
        {"control.strategy": f"replay:{SAMPLE}", "duration_s": 3.0})
    out = read_trial(run_trial(cfg, tmp_path))
    n = len(out.topic("/robot/state"))
    assert n == 181
    for topic in ("/tf", "/robot/state", "/sphere/state", "/contacts", "/stability"):
        k = n * (2 if topic == "/tf" else 1)
        assert out.topic(topic).data == rec.topic(topic).data[:k], topic
    a = [json.loads(m) for m in out.topic("/command").data]
    b = [json.loads(m) for m in rec.topic("/command").data[:n]]
    assert [(m["motion"], m["c_left_rad_s"], m["c_right_rad_s"]) for m in a] == \
        [(m["motion"], m["c_left_rad_s"], m["c_right_rad_s"]) for m in b]
