"""Issue 21 item 7: nothing hangs. A strategy whose step or constructor never returns is
stopped by the trial's time limit (file finished as `timeout` / one line, no file), a
loaded machine does not cut a trial short (the limit counts the process's CPU time), and
Ctrl-C / SIGTERM stop `climb record` while such a strategy runs.

No test here depends on how fast the machine is (issue 33 item 1): the clocks `WallLimit`
reads are replaced by a fake one where the test is about which clock counts, the wall-clock
backstop is moved out of the way where only the CPU-time limit may stop a trial, and every
wait polls for the condition it needs (a marker file the hanging step writes) with a
generous bound instead of sleeping a fixed time.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import pytest

from climb.config import TrialConfig
from climb.errors import StrategyError
from climb.record import limits
from climb.record.limits import BACKSTOP_FACTOR, TrialStop, WallLimit, interruptible
from climb.record.runner import run_trial
from climb.trialfile import read_trial

REPO = Path(__file__).resolve().parents[2]
CLIMB = [sys.executable, "-m", "climb.cli"]

HANGING = """
import os
from pathlib import Path
from climb.strategy import Command

def _mark():  # tells the test the step is about to hang (CLIMB_TEST_HANG_MARK: a path)
    mark = os.environ.get("CLIMB_TEST_HANG_MARK")
    if mark:
        Path(mark).write_text("hanging")

class HangsInStep:
    def __init__(self, config):
        self.n = 0

    def step(self, obs):
        self.n += 1
        if self.n > 3:
            _mark()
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


def test_a_step_that_never_returns_ends_the_trial_as_timeout(tmp_path, hanging, monkeypatch):
    # the backstop out of the way: only the CPU-time limit can stop this trial
    monkeypatch.setattr(limits, "BACKSTOP_FACTOR", 1000.0)
    cfg = TrialConfig().with_overrides({**FAST, "control.strategy": f"{hanging}:HangsInStep",
                                        "wall_limit_s": 2.0})
    cpu0 = time.process_time()
    path = run_trial(cfg, tmp_path / "runs")
    # SIGPROF counts CPU time by the kernel's tick accounting, a little apart from
    # process_time's clock (it fired at 7.86 s for an 8 s limit on a loaded machine): this
    # only checks that the trial ran into its limit, not how precisely the kernel counts
    assert time.process_time() - cpu0 >= 0.5 * 2.0
    rec = read_trial(path)
    meta = rec.metadata["trial"]
    assert rec.complete and meta["termination_reason"] == "timeout"
    assert meta["wall_limit_s"] == "2" and meta["recorder_outcome"] == "none"
    assert len(rec.topic("/command")) == 3  # the three steps before the hang


def test_a_constructor_that_never_returns_is_one_line_and_no_file(tmp_path, hanging):
    cfg = TrialConfig().with_overrides({**FAST, "control.strategy": f"{hanging}:HangsInInit",
                                        "wall_limit_s": 1.0})
    with pytest.raises(StrategyError, match="constructor did not return within the trial's "
                                            "time limit"):
        run_trial(cfg, tmp_path / "runs")
    assert not any((tmp_path / "runs").iterdir())


def test_a_step_that_waits_is_stopped_by_the_wall_clock_backstop(tmp_path, hanging):
    # 2 s of CPU time (setting up the trial takes about 0.25 s of it), so a 10 s backstop
    cfg = TrialConfig().with_overrides({**FAST, "control.strategy": f"{hanging}:SleepsInStep",
                                        "wall_limit_s": 2.0})
    t0 = time.monotonic()
    rec = read_trial(run_trial(cfg, tmp_path / "runs"))
    # a sleeping step burns no CPU time: only the backstop, BACKSTOP_FACTOR x the limit of
    # wall time, can have stopped it (no upper bound: a loaded machine only adds to it)
    assert time.monotonic() - t0 >= BACKSTOP_FACTOR * 2.0
    assert rec.metadata["trial"]["termination_reason"] == "timeout"
    assert len(rec.topic("/command")) == 3


class FakeClocks:
    """The two clocks `WallLimit` reads, set by the test: CPU time and wall time (s)."""

    def __init__(self) -> None:
        self.cpu_s = 100.0
        self.wall_s = 1000.0

    def as_time_module(self) -> SimpleNamespace:
        return SimpleNamespace(process_time=lambda: self.cpu_s, perf_counter=lambda: self.wall_s,
                               monotonic=time.monotonic)  # the watchdog's grace period


@pytest.fixture
def clocks(monkeypatch) -> FakeClocks:
    fake = FakeClocks()
    monkeypatch.setattr(limits, "time", fake.as_time_module())
    return fake


def test_the_limit_counts_cpu_time_not_the_time_others_take(clocks):
    """A loaded machine: wall time runs on (up to just short of the backstop) while the
    trial gets little CPU; the limit is reached when its CPU time is, not before."""
    with WallLimit(1.0) as lim:
        clocks.wall_s += 0.99 * BACKSTOP_FACTOR * 1.0
        clocks.cpu_s += 0.99
        assert not lim.expired()
        clocks.cpu_s += 0.01
        assert lim.expired()


def test_a_trial_that_gets_no_cpu_time_meets_the_backstop(clocks):
    with WallLimit(1.0) as lim:
        clocks.wall_s += BACKSTOP_FACTOR * 1.0 - 0.001
        assert not lim.expired()
        clocks.wall_s += 0.001
        assert lim.expired()


def test_the_limit_counts_from_entering_it(clocks):
    lim = WallLimit(1.0)
    clocks.cpu_s += 5.0  # CPU time spent before the trial (imports, an earlier trial)
    with lim:
        assert not lim.expired()
        clocks.cpu_s += 1.0
        assert lim.expired()


def test_the_kernel_timers_count_cpu_time_and_wall_time_and_stop_a_step():
    """Inside the block: a CPU-time timer (ITIMER_PROF) at the limit and a wall-clock one
    (ITIMER_REAL) at the backstop; their signal inside an `interruptible` stretch (a
    strategy's step) raises `TrialStop("timeout")`; both are disarmed on leaving."""
    before = {s: signal.getsignal(s) for s in (signal.SIGPROF, signal.SIGALRM)}
    with WallLimit(2.0):
        prof, _ = signal.getitimer(signal.ITIMER_PROF)
        real, _ = signal.getitimer(signal.ITIMER_REAL)
        # (the kernel rounds a timer up to its tick: a few ms)
        assert 1.0 < prof <= 2.0 + 0.05 and 2.0 < real <= BACKSTOP_FACTOR * 2.0 + 0.05
        for sig in (signal.SIGPROF, signal.SIGALRM):
            handler = signal.getsignal(sig)
            with pytest.raises(TrialStop) as stop:
                with interruptible():
                    handler(sig, None)  # what the kernel's timer does
            assert stop.value.reason == "timeout"
    assert signal.getitimer(signal.ITIMER_PROF) == (0.0, 0.0)
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
    assert {s: signal.getsignal(s) for s in before} == before
    assert limits.pending() is None


def test_a_real_wait_is_ended_by_the_backstop_not_by_the_cpu_limit():
    """The real clocks: a step asleep uses no CPU time, so the 0.2 s CPU limit never fires
    and the wall-clock backstop (1 s) raises out of the sleep."""
    t0 = time.monotonic()
    with WallLimit(0.2):
        with pytest.raises(TrialStop) as stop:
            with interruptible():
                time.sleep(600)
    assert stop.value.reason == "timeout"
    assert time.monotonic() - t0 >= BACKSTOP_FACTOR * 0.2 - 0.01  # never earlier, load or not


def test_the_limit_is_recorded_for_a_normal_trial(tmp_path):
    cfg = TrialConfig().with_overrides({**FAST, "duration_s": 0.2})
    meta = read_trial(run_trial(cfg, tmp_path)).metadata["trial"]
    assert meta["termination_reason"] == "duration" and meta["wall_limit_s"] == "20.4"


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signals_stop_climb_record_inside_a_hanging_step(tmp_path, hanging, sig, code):
    out, mark = tmp_path / "runs", tmp_path / "hanging.mark"
    # wall_limit_s: far beyond the test, so only the signal can end the trial
    cmd = [*CLIMB, "record", "--strategy", f"{hanging}:HangsInStep", "--out", str(out),
           "--duration", "5", "--set", "start.settle_s=0.1", "--set", "start.release_s=0.0",
           "--set", "wall_limit_s=3600"]
    env = dict(os.environ, PYTHONPATH=str(REPO), CLIMB_TEST_HANG_MARK=str(mark))
    proc = subprocess.Popen(cmd, env=env, text=True, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.monotonic() + 600  # only a bound for a broken run: it polls
        while not mark.exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert mark.exists(), f"the strategy never reached its endless step: {proc.poll()}"
        proc.send_signal(sig)  # inside the endless step now
        stdout, stderr = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=300)
    assert proc.returncode == code, stderr
    assert "Traceback" not in stderr and "termination: interrupted" in stderr
    path = Path(stdout.strip().splitlines()[-1])
    assert read_trial(path).complete
    assert read_trial(path).metadata["trial"]["termination_reason"] == "interrupted"


def test_no_watchdog_outlives_its_limit(clocks):
    """After a limit that expired, its watchdog has ended when the ``with`` block is left,
    so it cannot set a stale timeout into the next trial of the same process (a sweep
    worker's next trial had its constructor stopped at once on a loaded machine)."""
    from climb.record.limits import pending

    for _ in range(20):
        with WallLimit(1.0) as lim:
            clocks.cpu_s += 2.0  # expired: the watchdog sets the timeout at its next look
            lim.watchdog._done.wait(2 * limits.WATCH_S)
        assert not lim.watchdog._thread.is_alive()
        with WallLimit(1.0):
            assert pending() is None
