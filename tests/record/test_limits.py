"""Issue 21 item 7: nothing hangs. A strategy whose step or constructor never returns is
stopped by the trial's time limit (file finished as `timeout` / one line, no file), a
loaded machine does not cut a trial short (the limit counts the process's CPU time), and
Ctrl-C / SIGTERM stop `climb record` while such a strategy runs."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from climb.config import TrialConfig
from climb.errors import StrategyError
from climb.record.runner import run_trial
from climb.trialfile import read_trial

REPO = Path(__file__).resolve().parents[2]
CLIMB = [sys.executable, "-m", "climb.cli"]

HANGING = """
from climb.strategy import Command

class HangsInStep:
    def __init__(self, config):
        self.n = 0

    def step(self, obs):
        self.n += 1
        if self.n > 3:
            while True:
                pass
        return Command(3, 1.0, 1.0, "forward")

class SleepsInStep:
    def __init__(self, config):
        self.n = 0

    def step(self, obs):
        import time
        self.n += 1
        if self.n > 3:
            time.sleep(1000)  # waits: no CPU time, so only the wall-clock backstop stops it
        return Command(3, 1.0, 1.0, "forward")

class HangsInInit:
    def __init__(self, config):
        while True:
            pass

    def step(self, obs):
        return Command(3, 1.0, 1.0, "forward")
"""

FAST = {"start.settle_s": 0.1, "start.release_s": 0.0, "duration_s": 5.0}


@pytest.fixture
def hanging(tmp_path):
    src = tmp_path / "hang.py"
    src.write_text(HANGING)
    return src


def test_a_step_that_never_returns_ends_the_trial_as_timeout(tmp_path, hanging):
    cfg = TrialConfig().with_overrides({**FAST, "control.strategy": f"{hanging}:HangsInStep",
                                        "wall_limit_s": 8.0})  # room for a loaded machine
    t0, cpu0 = time.monotonic(), time.process_time()
    path = run_trial(cfg, tmp_path / "runs").path
    # the limit is CPU time of the process (all its threads: it may run ahead of wall time)
    assert time.process_time() - cpu0 >= 8.0 - 0.05 and time.monotonic() - t0 < 30
    rec = read_trial(path)
    meta = rec.metadata["trial"]
    assert rec.complete and meta["termination_reason"] == "timeout"
    assert meta["wall_limit_s"] == "8" and meta["recorder_outcome"] == "none"
    assert len(rec.topic("/command")) == 3  # the three steps before the hang


def test_a_constructor_that_never_returns_is_one_line_and_no_file(tmp_path, hanging):
    cfg = TrialConfig().with_overrides({**FAST, "control.strategy": f"{hanging}:HangsInInit",
                                        "wall_limit_s": 1.0})
    with pytest.raises(StrategyError, match="constructor did not return within the trial's "
                                            "time limit"):
        run_trial(cfg, tmp_path / "runs")
    assert not any((tmp_path / "runs").iterdir())


def test_a_step_that_waits_is_stopped_by_the_wall_clock_backstop(tmp_path, hanging):
    from climb.record.limits import BACKSTOP_FACTOR

    cfg = TrialConfig().with_overrides({**FAST, "control.strategy": f"{hanging}:SleepsInStep",
                                        "wall_limit_s": 1.0})
    t0 = time.monotonic()
    meta = read_trial(run_trial(cfg, tmp_path / "runs").path).metadata["trial"]
    assert BACKSTOP_FACTOR * 1.0 <= time.monotonic() - t0 < BACKSTOP_FACTOR * 1.0 + 20
    assert meta["termination_reason"] == "timeout"


def test_the_limit_counts_cpu_time_not_the_time_others_take():
    """A process that gets a fifth of a core (here: sleeping 80 % of the time) is not past a
    1 s limit after 1.5 s of wall time; one that computes is."""
    from climb.record.limits import WallLimit

    with WallLimit(1.0) as lim:
        t0 = time.perf_counter()
        while time.perf_counter() - t0 < 1.5:
            time.sleep(0.008)
            busy = time.perf_counter()
            while time.perf_counter() - busy < 0.002:
                pass
        assert not lim.expired()
    with WallLimit(0.3) as lim:
        t0 = time.process_time()
        while time.process_time() - t0 < 0.35:
            pass
        assert lim.expired()


def test_the_limit_is_recorded_for_a_normal_trial(tmp_path):
    cfg = TrialConfig().with_overrides({**FAST, "duration_s": 0.2})
    meta = read_trial(run_trial(cfg, tmp_path).path).metadata["trial"]
    assert meta["termination_reason"] == "duration" and meta["wall_limit_s"] == "20.4"


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signals_stop_climb_record_inside_a_hanging_step(tmp_path, hanging, sig, code):
    out = tmp_path / "runs"
    cmd = [*CLIMB, "record", "--strategy", f"{hanging}:HangsInStep", "--out", str(out),
           "--duration", "5", "--set", "start.settle_s=0.1", "--set", "start.release_s=0.0"]
    proc = subprocess.Popen(cmd, env=dict(os.environ, PYTHONPATH=str(REPO)), text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        def started():  # the recording has begun (the lock's empty .part exists earlier)
            return any(p.stat().st_size > 0 for p in out.glob("*.part"))

        while not started() and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(1.0)  # inside the endless step now
        proc.send_signal(sig)
        stdout, stderr = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)
    assert proc.returncode == code, stderr
    assert "Traceback" not in stderr and "termination: interrupted" in stderr
    path = Path(stdout.strip().splitlines()[-1])
    assert read_trial(path).complete
    assert read_trial(path).metadata["trial"]["termination_reason"] == "interrupted"
