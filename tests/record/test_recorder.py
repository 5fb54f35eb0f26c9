"""climb.record.recorder: the writer process writes what the simulation hands over, exactly as
the inline writer does; it is reused across trials; its failures are one-line errors."""

from __future__ import annotations

import os
import signal
from pathlib import Path

import pytest

from climb.errors import TrialFileError
from climb.trialfile import read_trial
from climb.strategy import Command
from climb.record.episode import StepRecord
from climb.record.recorder import TrialRecorder
from climb.record.sense import RawContact, observe

Q = (0.01, -0.02, 0.1, 0.9947)
CONTACTS = [RawContact("robot", "left_belt", "ground", "base", (-0.2, 0.1, 0.0), (0, 0, 1), -1e-4, 30.0, 1.5,
                       (1, 0, 0), -0.5, (0, 1, 0)),
            RawContact("robot", "right_belt", "sphere", "base", (0.2, -0.12, 0.1), (0, 0, -1), 0.0, 8.0, 0.0,
                       (1, 0, 0), 0.0, (0, 1, 0)),
            RawContact("robot", "right_belt", "ground", "base", (-0.2, -0.1, 0.0), (0, 0, 1), 0.0, 20.0, 0.0,
                       (1, 0, 0), 0.0, (0, 1, 0))]


def _trial(path: Path, writer: str, steps: int = 50) -> Path:
    rec = TrialRecorder(path, writer=writer)
    rec.add_metadata("trial_config", {"trial_id": "t", "seed": 0})
    rec.add_attachment("robot.urdf", "application/xml", b"<robot/>")
    for k in range(steps):
        t_ns = k * 16_666_667
        obs = observe(t_ns * 1e-9, CONTACTS, (0.0, 0.0, 0.0475 + k * 1e-4), Q, (0.2, -0.12, 0.05),
                      com_height_m=0.0475, length_m=0.47, width_m=0.33, region_b_m=0.0825)
        cmd = Command(k % 4, 3.0, -3.0 * (k % 2), f"step {k}")
        # the earlier physics steps' ground contacts (sense.contact_window), from the second step
        window = [(t_ns - 12_500_000, CONTACTS[::2]), (t_ns - 4_166_667, CONTACTS[:1])] if k else []
        rec.step(StepRecord(t_ns, obs.frame.origin, Q, (0.1, 0, 0), (0, 0, 0.2),
                            [("sphere", "sphere", (0.1, 0.1, 0.1), (0.2, -0.12, 0.05), (0, 0, 0, 1),
                              (0, 0, 0), (0, 0, 0))], CONTACTS, window, obs, cmd, "fa", 0.0))
        if k == 10:
            rec.write("/events", t_ns, {"timestamp": {"sec": 0, "nsec": t_ns}, "level": 2,
                                        "message": "ten", "name": "test", "file": "", "line": 0})
    assert rec.message_count == 8 * steps + 1 + (steps - 1)
    rec.add_metadata("trial", {"termination_reason": "duration"})
    return rec.close()


def test_process_and_inline_write_the_same_messages(tmp_path: Path) -> None:
    a = read_trial(_trial(tmp_path / "p.mcap", "process"))
    b = read_trial(_trial(tmp_path / "i.mcap", "inline"))
    assert a.complete and b.complete
    assert set(a.topics) == set(b.topics) >= {"/tf", "/contacts", "/contacts/window", "/stability",
                                              "/command", "/events"}
    for t in a.topics:
        assert a.topics[t].data == b.topics[t].data, t
        assert a.topics[t].log_time_ns == b.topics[t].log_time_ns, t
    assert a.metadata == b.metadata and a.attachments == b.attachments
    assert len(a.topic("/tf")) == 100 and not list(tmp_path.glob("*.part"))
    assert len(a.topic("/contacts/window")) == 49


def test_the_writer_process_serves_the_next_trial(tmp_path: Path) -> None:
    first = TrialRecorder(tmp_path / "a.mcap", writer="process")
    pid = first._child.proc.pid
    first.close()
    second = TrialRecorder(tmp_path / "b.mcap", writer="process")
    assert second._child.proc.pid == pid
    second.close()
    assert read_trial(tmp_path / "b.mcap").complete


def test_a_dead_writer_process_is_a_one_line_error(tmp_path: Path) -> None:
    rec = TrialRecorder(tmp_path / "c.mcap", writer="process")
    os.kill(rec._child.proc.pid, signal.SIGKILL)
    rec._child.proc.wait()
    with pytest.raises(TrialFileError) as err:
        for k in range(100):
            rec.write("/events", k, {"timestamp": {"sec": 0, "nsec": k}, "level": 2, "message": "x",
                                     "name": "t", "file": "", "line": 0})
            rec.flush()
        rec.close()
    assert "writer process" in str(err.value) and "\n" not in str(err.value)
    assert not (tmp_path / "c.mcap").exists()  # never a finished name for an unfinished file


def test_unknown_writer_mode_is_refused_before_any_file(tmp_path: Path) -> None:
    with pytest.raises(TrialFileError, match="expected one of process, inline"):
        TrialRecorder(tmp_path / "d.mcap", writer="thread")
    assert not list(tmp_path.iterdir())
