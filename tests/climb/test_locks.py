"""Issue 21 item 1: one writer per trial file, one sweep per folder (OS file locks), and a
rename that never replaces a finished file."""

from __future__ import annotations

import io
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from climb.config import TrialConfig
from climb.errors import ClimbError, TrialFileError
from climb.locks import FolderLock, LockHeld, PartLock, part_is_live, rename_no_replace
from climb.trialfile import TrialWriter, read_trial

REPO = Path(__file__).resolve().parents[2]
CLIMB = [sys.executable, "-m", "climb.cli"]


def _hold_lock_in_child(part: Path) -> subprocess.Popen:
    code = ("import sys, time; from climb.locks import PartLock; l = PartLock(sys.argv[1]); "
            "print('locked', flush=True); time.sleep(3600)")  # until the test kills it
    proc = subprocess.Popen([sys.executable, "-c", code, str(part)], stdout=subprocess.PIPE,
                            text=True, start_new_session=True)
    assert proc.stdout.readline().strip() == "locked"
    return proc


def test_second_writer_of_a_trial_refuses_in_one_line(tmp_path):
    path = tmp_path / "t.mcap"
    with TrialWriter(path) as first:
        first.write("/command", 0, {"timestamp": {"sec": 0, "nsec": 0}, "strategy": "x",
                                    "motion": 1, "c_left_rad_s": 0.0, "c_right_rad_s": 0.0,
                                    "reason": "r"})
        with pytest.raises(LockHeld) as info:
            TrialWriter(path)
        assert "\n" not in str(info.value) and "another climb process" in str(info.value)
    assert read_trial(path).complete  # the first writer's file is whole


def test_a_lock_dies_with_its_process(tmp_path):
    part = tmp_path / "t.mcap.part"
    proc = _hold_lock_in_child(part)
    try:
        assert part_is_live(part)
        with pytest.raises(LockHeld):
            PartLock(part)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=60)
    assert not part_is_live(part)
    PartLock(part).release()  # free again: nothing stale is left


def test_rename_never_replaces_a_finished_file(tmp_path):
    src, dst = tmp_path / "a.part", tmp_path / "a.mcap"
    src.write_bytes(b"new")
    dst.write_bytes(b"finished by someone else")
    with pytest.raises(TrialFileError, match="already exists"):
        rename_no_replace(src, dst)
    assert dst.read_bytes() == b"finished by someone else" and src.exists()
    dst.unlink()
    rename_no_replace(src, dst)
    assert dst.read_bytes() == b"new" and not src.exists()


def test_two_sweeps_into_one_folder_second_refuses(tmp_path):
    from climb.sweep.backends import LocalBackend
    from climb.sweep.runner import run_sweep
    from tests.sweep.test_runner import FAKE, small_experiment

    with FolderLock(tmp_path):
        with pytest.raises(LockHeld, match="another climb sweep"):
            run_sweep(small_experiment(seeds=(0,)), tmp_path, LocalBackend(1), trial_fn=FAKE,
                      progress_stream=io.StringIO())
    assert not any(p.suffix == ".mcap" for p in tmp_path.iterdir())
    out = run_sweep(small_experiment(seeds=(0,)), tmp_path, LocalBackend(1), trial_fn=FAKE,
                    progress_stream=io.StringIO())
    assert len(out.paths) == 4
    assert not (tmp_path / ".climb-sweep.lock").exists()  # removed on release


def test_a_sweep_keeps_a_part_a_live_process_holds(tmp_path):
    from climb.sweep.backends import LocalBackend
    from climb.sweep.runner import run_sweep
    from tests.sweep.test_runner import FAKE, small_experiment

    exp = small_experiment(seeds=(0,))
    busy = exp.configs[0]
    part = tmp_path / (busy.file_stem + ".mcap.part")
    proc = _hold_lock_in_child(part)
    try:
        err = io.StringIO()
        out = run_sweep(exp, tmp_path, LocalBackend(1), trial_fn=FAKE, progress_stream=err)
        assert part.exists()  # not deleted under the live writer
        assert busy.trial_id not in {r.trial_id for r in out.results} and len(out.results) == 3
        assert "1 trials are being recorded by another process now" in err.getvalue()
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=60)


def test_record_onto_an_existing_trial_refuses_and_keeps_it(tmp_path):
    from climb.record.runner import run_trial

    cfg = TrialConfig().with_overrides({"duration_s": 0.1, "start.settle_s": 0.1,
                                        "start.release_s": 0.0})
    path = run_trial(cfg, tmp_path).path
    before = path.read_bytes()
    with pytest.raises(ClimbError, match="already there; it is kept"):
        run_trial(cfg, tmp_path)
    assert path.read_bytes() == before


def test_two_concurrent_climb_records_leave_one_good_file(tmp_path):
    """The issue's reproduction: two identical `climb record` started together."""
    out = tmp_path / "runs"
    cmd = [*CLIMB, "record", "--strategy", "baseline", "--y0", "0", "--duration", "1",
           "--set", "stop_early=false", "--out", str(out)]
    env = dict(os.environ, PYTHONPATH=str(REPO))
    procs = [subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True, start_new_session=True) for _ in range(2)]
    try:
        results = [p.communicate(timeout=600) for p in procs]
    finally:
        for p in procs:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(timeout=60)
    codes = sorted(p.returncode for p in procs)
    assert codes == [0, 2], results
    loser = results[[p.returncode for p in procs].index(2)][1]
    errors = [ln for ln in loser.splitlines() if "error" in ln]
    assert "Traceback" not in loser and len(errors) == 1, loser
    assert errors[0].startswith("climb record: error: ") and ("locked" in errors[0]
                                                               or "already there" in errors[0])
    files = [p for p in out.iterdir() if p.suffix == ".mcap"]
    assert len(files) == 1 and read_trial(files[0]).complete
    assert not list(out.glob("*.part"))


def test_a_second_climb_sweep_refuses_before_writing_anything(tmp_path, capsys):
    from climb.cli import main

    exp = tmp_path / "e.toml"
    exp.write_text('name = "x"\n[grid]\nseed = [0]\n')
    out = tmp_path / "out"
    with FolderLock(out / "runs"):  # as a sweep running into that folder
        code = main(["sweep", str(exp), "--out", str(out), "--no-analyze", "--trial-fn",
                     "tests.sweep.sweep_fakes:fake_trial"])
    err = capsys.readouterr().err
    assert code == 2 and "another climb sweep (pid" in err and "Traceback" not in err
    assert not (out / "sweep.json").exists()  # the running sweep's manifest is its own
