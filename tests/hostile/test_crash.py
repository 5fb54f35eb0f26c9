"""Real recorder processes ended the hard way: SIGTERM / SIGINT (clean end) and SIGKILL.

These run `climb record` in a subprocess (physics: marked slow). The simulator runs about
15x faster than real time here, so "a few seconds of wall time" needs a long simulated
trial: ``--duration 300 --set stop_early=false``. Every wait polls for what the test needs
(simulated time in the .part file, messages handed to the recorder) instead of sleeping a
fixed time, so a loaded machine only makes the tests slower (issue 33 item 1).
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from climb.doctor import diagnose
from climb.trialfile import read_trial

pytestmark = pytest.mark.slow

PY = sys.executable
CLIMB = str(Path(PY).with_name("climb"))
LONG = ["record", "--strategy", "fa", "--y0", "-0.1425", "--seed", "0", "--duration", "300",
        "--set", "stop_early=false"]

#: Runs `climb record` in this interpreter after two test hooks: every message handed to
#: the recorder (record.recorder.TrialRecorder: `step` = eight messages for one obstacle, `write` = one)
#: appends "<monotonic s> <messages handed over>" to a side log (os.write: in the kernel
#: at once, so it survives SIGKILL), and the chunk size is 64 MiB so only the 1 s time
#: rule closes chunks. CLOCK_MONOTONIC is system-wide, so the test compares it with its own.
DRIVER = r"""
import os, sys, time
from climb.record import recorder
from climb.cli import main
side = os.open(sys.argv[1], os.O_WRONLY | os.O_CREAT | os.O_APPEND)
R = recorder.TrialRecorder
init0, step0, write0 = R.__init__, R.step, R.write
def init(self, path, **kw):
    kw.setdefault("chunk_size", 64 * 2**20)
    init0(self, path, **kw)
def step(self, *args):
    step0(self, *args)
    os.write(side, b"%.6f %d\n" % (time.monotonic(), self.message_count))
def write(self, *args):
    write0(self, *args)
    os.write(side, b"%.6f %d\n" % (time.monotonic(), self.message_count))
R.__init__, R.step, R.write = init, step, write
sys.exit(main(sys.argv[2:]))
"""


def _wait_for_part(folder: Path, proc: subprocess.Popen, timeout_s: float = 600) -> Path:
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        parts = list(folder.glob("*.mcap.part"))
        if parts and parts[0].stat().st_size > 1000:
            return parts[0]
        if proc.poll() is not None:
            raise AssertionError(f"recorder exited early: {proc.communicate()}")
        time.sleep(0.05)
    proc.kill()
    raise AssertionError("no .part file appeared")


def _wait_for_steps(part: Path, proc: subprocess.Popen, n_steps: int,
                    timeout_s: float = 600) -> None:
    """Poll until the .part file holds `n_steps` /robot/state messages (on disk: what a
    crash keeps from now on); the limit only bounds a broken run."""
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        if len(read_trial(part, topics={"/robot/state"}).topic("/robot/state")) >= n_steps:
            return
        if proc.poll() is not None:
            raise AssertionError(f"recorder exited early: {proc.communicate()}")
        time.sleep(0.2)
    proc.kill()
    raise AssertionError(f"{part} never reached {n_steps} steps")


def _side_log(side: Path) -> list[tuple[float, int]]:
    lines = side.read_text().splitlines() if side.exists() else []
    return [(float(t), int(n)) for t, n in (ln.split() for ln in lines if ln.count(" ") == 1)]


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_signal_ends_the_trial_cleanly_as_interrupted(tmp_path: Path, sig: int) -> None:
    proc = subprocess.Popen([CLIMB, *LONG, "--out", str(tmp_path)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    part = _wait_for_part(tmp_path, proc)
    _wait_for_steps(part, proc, 120)  # 2 s of simulated time at 60 Hz
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=300)
    assert "Traceback" not in err
    # the exit status convention: 128 + the signal (130 Ctrl-C, 143 SIGTERM; docs/development.md)
    assert proc.returncode == 128 + sig, err
    finished = list(tmp_path.glob("*.mcap"))
    assert len(finished) == 1 and not list(tmp_path.glob("*.part"))
    assert out.strip().splitlines()[-1] == str(finished[0])
    rec = read_trial(finished[0])
    assert rec.complete and rec.status == "ok"
    assert rec.metadata["trial"]["termination_reason"] == "interrupted"
    assert 1.0 < float(rec.metadata["trial"]["sim_duration_s"]) < 300
    assert diagnose(finished[0]).status == "ok"


@pytest.mark.parametrize("group", [False, True], ids=["recorder", "recorder+writer"])
def test_sigkill_loses_at_most_the_last_second(tmp_path: Path, group: bool) -> None:
    """Independent criterion: the side log says how many messages had been handed to the
    recorder one second (wall) before the kill; the recovered file must hold at least
    that many. Killed: the simulation process alone (its writer process then saves what
    it was sent), or the whole process group (simulation and writer at once)."""
    side = tmp_path / "side.log"
    out_dir = tmp_path / "runs"
    proc = subprocess.Popen([PY, "-c", DRIVER, str(side), *LONG, "--out", str(out_dir)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=group)
    part = _wait_for_part(out_dir, proc)
    # 2000 messages handed over, then 1.5 s more of wall time: the criterion below (what
    # was handed over 1 s before the kill) then counts at least those 2000, load or not
    t_end = time.monotonic() + 600
    while not (_side_log(side) and _side_log(side)[-1][1] >= 2000) and time.monotonic() < t_end:
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    t_2000 = next(t for t, n in _side_log(side) if n >= 2000)
    while time.monotonic() < t_2000 + 1.5:
        time.sleep(0.05)
    t_kill = time.monotonic()
    if group:
        os.killpg(proc.pid, signal.SIGKILL)
    else:
        proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=300)
    assert proc.returncode == -signal.SIGKILL
    assert not list(out_dir.glob("*.mcap")), "a killed recorder must not leave a finished name"
    stamps = _side_log(side)
    written_total = stamps[-1][1]
    must_keep = max((n for t, n in stamps if t <= t_kill - 1.0), default=0)
    assert must_keep > 1000, "the recorder should have been writing for seconds"

    d = diagnose(part)
    assert d.status == "incomplete", d.reason
    doctor = subprocess.run([CLIMB, "doctor", "--recover", str(part)], capture_output=True,
                            text=True, timeout=600)
    assert doctor.returncode == 1 and "Traceback" not in doctor.stderr
    m = re.search(r"^recovered  (\S+)  \((\d+) messages saved", doctor.stdout, re.M)
    assert m, doctor.stdout + doctor.stderr
    recovered, saved = Path(m.group(1)), int(m.group(2))
    print(f"\nkill test: written {written_total}, written >= 1 s before the kill {must_keep}, "
          f"recovered {saved} ({written_total - saved} lost)")
    # the side log is written after each hand-over, so a kill between the two leaves at most
    # one call's messages (the largest step seen) handed over but not logged
    per_call = max(b - a for (_, a), (_, b) in zip(stamps, stamps[1:]))
    assert must_keep <= saved <= written_total + per_call
    rec = read_trial(recovered)
    assert rec.status == "incomplete"
    steps = rec.topic("/robot/state").log_time_ns
    assert steps == sorted(steps) and len(steps) > 100
    period = steps[1] - steps[0]
    assert all(b - a == period for a, b in zip(steps, steps[1:])), "a gap in the recovered steps"

    ana = subprocess.run([CLIMB, "analyze", str(part), str(recovered), "--workers", "1"],
                         capture_output=True, text=True, timeout=600)
    assert "Traceback" not in ana.stdout + ana.stderr
    assert ana.returncode == 1
    for p in (part, recovered):
        line = next(ln for ln in ana.stderr.splitlines() if str(p) in ln)
        assert "incomplete" in line, line


def test_sigkill_of_plain_climb_record_is_recoverable(tmp_path: Path) -> None:
    """The real console command, default writer settings: killed mid-run, still readable."""
    proc = subprocess.Popen([CLIMB, *LONG, "--out", str(tmp_path)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    part = _wait_for_part(tmp_path, proc)
    _wait_for_steps(part, proc, 250)
    proc.kill()
    proc.communicate(timeout=300)
    rec = read_trial(part)
    assert rec.status == "incomplete" and "trial_config" in rec.metadata
    assert "robot.urdf" in rec.attachments
    n = len(rec.topic("/robot/state"))
    assert n > 200
    for topic in ("/tf", "/sphere/state", "/contacts", "/stability", "/command"):
        per_step = 2 if topic == "/tf" else 1  # whole chunks: every step has all its topics
        assert abs(len(rec.topic(topic)) - per_step * n) <= per_step, topic
