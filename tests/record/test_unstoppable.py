"""Issue 34 item 7: a strategy whose ``step`` loops inside ``try: ... except BaseException:
pass`` cannot refuse to stop. The time limit and signals do not depend on its cooperation:
the watchdog (record/limits.py) ends the trial without it after `GRACE_S`, finishing the
recording (``timeout`` / ``interrupted``, an ``abandoned`` note); a second signal ends it
at once; in a sweep the pool restarts the worker and the other trials run. A timed-out
`climb record` exits 1 (16d7abf: only SIGKILL stopped it, and a timeout exited 0).

No timing is asserted: each subprocess only has a generous safety timeout."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from climb.trialfile import read_trial

pytestmark = pytest.mark.slow  # real physics in subprocesses

STUBBORN = '''
from pathlib import Path

from climb.strategy import Command


class Stubborn:
    def __init__(self, config):
        self.v = config.control.omega_rad_s

    def step(self, obs):
        if obs.t_s < 0.1:
            return Command(3, self.v, self.v, "forward")
        Path(__file__).with_name("stuck").touch()
        while True:  # refuses to stop: every exception is swallowed
            try:
                while True:
                    pass
            except BaseException:
                pass


class Hung:
    """Never returns, but does not swallow the stop (the cooperative case)."""

    def __init__(self, config):
        self.v = config.control.omega_rad_s

    def step(self, obs):
        if obs.t_s < 0.1:
            return Command(3, self.v, self.v, "forward")
        while True:
            pass
'''

#: Generous: a loaded 2-core machine runs these several times slower (CLIMB_TEST_SAFETY_S
#: overrides it, e.g. to check quickly that an old climb fails them).
SAFETY_S = float(os.environ.get("CLIMB_TEST_SAFETY_S", "240"))


def _wait(proc: subprocess.Popen) -> tuple[str, str]:
    """communicate() within SAFETY_S; a process still running then is killed (never left)."""
    try:
        return proc.communicate(timeout=SAFETY_S)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        raise


def _write(tmp_path: Path) -> Path:
    src = tmp_path / "stubborn.py"
    src.write_text(STUBBORN)
    return src


def _record(tmp_path: Path, cls: str, *extra: str) -> subprocess.Popen:
    src = _write(tmp_path)
    return subprocess.Popen(
        [sys.executable, "-m", "climb.cli", "record", "--strategy", f"{src}:{cls}",
         "--duration", "5", "--out", str(tmp_path / "runs"), *extra],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _finished(tmp_path: Path) -> Path:
    files = list((tmp_path / "runs").glob("*.mcap"))
    assert len(files) == 1 and not list((tmp_path / "runs").glob("*.part")), \
        list((tmp_path / "runs").iterdir())
    return files[0]


def test_the_time_limit_ends_a_strategy_that_swallows_every_stop(tmp_path: Path) -> None:
    proc = _record(tmp_path, "Stubborn", "--set", "wall_limit_s=2")
    out, err = _wait(proc)
    assert proc.returncode == 1, err
    path = _finished(tmp_path)
    meta = read_trial(path, topics=set()).metadata["trial"]
    assert meta["termination_reason"] == "timeout" and "did not return" in meta["abandoned"]
    assert out.strip().splitlines()[-1] == str(path)  # the last stdout line is its path
    assert "the trial was ended without it" in err and "Traceback" not in err
    assert read_trial(path).status == "ok"  # a whole file, named


@pytest.mark.parametrize("sig, code, twice", [(signal.SIGTERM, 143, True),
                                              (signal.SIGTERM, 143, False),
                                              (signal.SIGINT, 130, False)])
def test_signals_end_it_too(tmp_path: Path, sig: int, code: int, twice: bool) -> None:
    proc = _record(tmp_path, "Stubborn", "--set", "wall_limit_s=600")
    stuck = tmp_path / "stuck"
    t0 = time.monotonic()
    while not stuck.exists():
        if proc.poll() is not None or time.monotonic() - t0 > SAFETY_S:
            proc.kill()
            raise AssertionError(proc.communicate())
        time.sleep(0.05)
    proc.send_signal(sig)
    if twice:
        time.sleep(0.5)
        proc.send_signal(sig)
    out, err = _wait(proc)
    assert proc.returncode == code, err
    meta = read_trial(_finished(tmp_path), topics=set()).metadata["trial"]
    assert meta["termination_reason"] == "interrupted" and "abandoned" in meta


def test_a_cooperative_timeout_exits_1(tmp_path: Path) -> None:
    proc = _record(tmp_path, "Hung", "--set", "wall_limit_s=2")
    out, err = _wait(proc)
    assert proc.returncode == 1, err
    meta = read_trial(_finished(tmp_path), topics=set()).metadata["trial"]
    assert meta["termination_reason"] == "timeout" and "abandoned" not in meta
    assert "reached its time limit" in err


def test_a_sweep_goes_on_past_it(tmp_path: Path) -> None:
    src = _write(tmp_path)
    exp = tmp_path / "exp.toml"
    exp.write_text(f'name = "stubborn"\n[base]\nduration_s = 1.0\nwall_limit_s = 2.0\n'
                   f'[grid]\n"control.strategy" = ["{src}:Stubborn", "baseline"]\n')
    proc = subprocess.Popen([sys.executable, "-m", "climb.cli", "sweep", str(exp), "--out",
                             str(tmp_path / "out"), "--workers", "1", "--no-analyze"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        _, err = _wait(proc)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # the sweep's workers too, if it was killed
        except ProcessLookupError:
            pass
    assert "Traceback" not in err and proc.returncode == 0, err
    runs = tmp_path / "out" / "runs"
    reasons = {p.name.split("_")[0]: read_trial(p, topics=set()).metadata["trial"]["termination_reason"]
               for p in runs.glob("*.mcap")}
    assert reasons["stubborn.Stubborn"] == "timeout" and reasons["baseline"] != "timeout"
    assert not list(runs.glob("*.part"))
