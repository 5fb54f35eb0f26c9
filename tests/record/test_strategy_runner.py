"""User strategies in real (short) trials: metadata names the source, bad strategies leave
no finished-looking file."""

from __future__ import annotations

import hashlib
import subprocess
import sys
from pathlib import Path

import pytest

from climb.config import TrialConfig
from climb.errors import StrategyError
from climb.trialfile import read_trial
from climb.record.runner import run_trial

REPO = Path(__file__).resolve().parents[2]
EXAMPLE = REPO / "examples" / "my_strategies.py"

FAST_AFTER = """
from climb.strategy import Command
class FastAfter:
    def __init__(self, config):
        self.v = config.control.omega_rad_s
        self.n = 0
    def step(self, obs):
        self.n += 1
        return Command(1, self.v if self.n < 5 else 2 * self.v, 0.0, "go")
"""


def _cfg(strategy: str, **ov) -> TrialConfig:
    return TrialConfig().with_overrides({"control.strategy": strategy, "duration_s": 0.5, **ov})


def test_file_strategy_records_reference_and_sha256(tmp_path):
    path = run_trial(_cfg(f"{EXAMPLE}:Cautious"), tmp_path).path
    meta = read_trial(path, topics=set()).trial_meta
    assert meta["strategy_reference"] == f"{EXAMPLE}:Cautious"
    assert meta["strategy_sha256"] == hashlib.sha256(EXAMPLE.read_bytes()).hexdigest()
    assert meta["termination_reason"] == "duration"
    assert path.name.startswith("my_strategies.Cautious_pybullet_y")


def test_builtin_records_its_module_source(tmp_path):
    meta = read_trial(run_trial(_cfg("baseline"), tmp_path).path, topics=set()).trial_meta
    assert meta["strategy_reference"] == "climb.strategies.builtin:Baseline"
    assert len(meta["strategy_sha256"]) == 64


def test_command_over_the_limit_stops_the_trial_and_keeps_a_part_file(tmp_path):
    f = tmp_path / "fast.py"
    f.write_text(FAST_AFTER)
    cfg = _cfg(f"{f}:FastAfter")
    out = tmp_path / "runs"
    with pytest.raises(StrategyError, match=r"at t = 0.067 s: Command.c_left_rad_s = 6.0 exceeds"):
        run_trial(cfg, out)
    assert not (out / f"{cfg.file_stem}.mcap").exists()
    part = out / f"{cfg.file_stem}.mcap.part"
    rec = read_trial(part)
    assert rec.trial_meta["termination_reason"] == "error"
    assert "exceeds the configured limit" in rec.trial_meta["error"]
    assert len(rec.topic("/command")) == 4  # the four good steps, not the bad one
    doctor = subprocess.run([sys.executable, "-m", "climb.cli", "doctor", str(part)],
                            capture_output=True, text=True, timeout=300)
    assert doctor.returncode == 1
    assert doctor.stdout.startswith("incomplete") and "stopped on an error" in doctor.stdout


def test_missing_class_fails_before_anything_is_written(tmp_path):
    out = tmp_path / "runs"
    with pytest.raises(StrategyError, match="defines no Absent"):
        run_trial(_cfg(f"{EXAMPLE}:Absent"), out)
    assert not out.exists() or not any(out.iterdir())


def _climb(*args, cwd):
    return subprocess.run([sys.executable, "-m", "climb.cli", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=600)


def test_climb_record_with_a_relative_file_reference(tmp_path):
    (tmp_path / "mine.py").write_text(EXAMPLE.read_text())
    res = _climb("record", "--strategy", "mine.py:Cautious", "--duration", "0.3", "--out", "runs",
                 cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    path = Path(tmp_path / res.stdout.splitlines()[-1])
    meta = read_trial(path, topics=set()).trial_meta
    assert meta["strategy"] == f"{(tmp_path / 'mine.py').resolve()}:Cautious"


@pytest.mark.parametrize("strategy, needle", [
    ("mine.py:NotAStrategy", "class NotAStrategy has no step(obs) method"),
    ("absent.py:X", "no such file"),
    ("reckless", "not a registered strategy"),
])
def test_climb_record_bad_strategy_is_one_line(tmp_path, strategy, needle):
    (tmp_path / "mine.py").write_text(EXAMPLE.read_text())
    res = _climb("record", "--strategy", strategy, "--out", "runs", cwd=tmp_path)
    assert res.returncode == 2  # nothing was done
    err = [ln for ln in res.stderr.splitlines() if "pybullet build time" not in ln]
    assert len(err) == 1 and needle in err[0] and "Traceback" not in res.stderr
    assert not (tmp_path / "runs").exists()


def test_climb_record_exits_1_when_the_strategy_fails_mid_trial(tmp_path):
    """Issue 33 item 7: the trial ran and failed (its .part is kept): 1, not 2."""
    (tmp_path / "fast.py").write_text(FAST_AFTER)
    res = _climb("record", "--strategy", "fast.py:FastAfter", "--duration", "0.5", "--out", "runs",
                 cwd=tmp_path)
    assert res.returncode == 1, res.stderr
    parts = list((tmp_path / "runs").glob("*.mcap.part"))
    assert len(parts) == 1 and not list((tmp_path / "runs").glob("*.mcap"))
    err = [ln for ln in res.stderr.splitlines() if ln.startswith("climb record: error: ")]
    assert len(err) == 1 and "exceeds the configured limit" in err[0]
    assert f"kept as runs/{parts[0].name}" in err[0] and "Traceback" not in res.stderr


def test_climb_record_exits_2_when_the_strategy_fails_before_t0(tmp_path):
    (tmp_path / "bad.py").write_text("class Bad:\n    def __init__(self, config):\n"
                                     "        raise ValueError('no')\n"
                                     "    def step(self, obs):\n        pass\n")
    res = _climb("record", "--strategy", "bad.py:Bad", "--out", "runs", cwd=tmp_path)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert not (tmp_path / "runs").exists() or not any((tmp_path / "runs").iterdir())


def test_a_misspelt_class_gets_the_closest_names(tmp_path):
    """Issue 33 item 8: a typo in the class part of FILE.py:Class, as in a registered name."""
    with pytest.raises(StrategyError, match=r"defines no Cautios; did you mean Cautious\?"):
        run_trial(_cfg(f"{EXAMPLE}:Cautios"), tmp_path)
    with pytest.raises(StrategyError, match=r"defines no baseline; did you mean Baseline\?"):
        run_trial(_cfg("climb.strategies.builtin:baseline"), tmp_path)
