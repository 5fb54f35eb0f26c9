"""The sweep runner with the local backend: every trial once, resume, failures, Ctrl-C,
kill -9 and resume. Uses the stand-in trial function (tests/sweep/sweep_fakes.py)."""

from __future__ import annotations

import io
import os
import signal
import subprocess
import sys
import time
from pathlib import Path


from climb.trialfile import read_trial
from climb.sweep.backends import LocalBackend
from climb.sweep.experiment import experiment_from_dict
from climb.sweep.runner import plan, run_sweep

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
FAKE = "tests.sweep.sweep_fakes:fake_trial"
CLIMB = [sys.executable, "-m", "climb.cli"]


def small_experiment(seeds=(0, 1, 2)):
    return experiment_from_dict({"name": "t", "grid": {
        "control.strategy": ["baseline", "fa"], "start.y0_m": [-0.1425, 0.0],
        "seed": list(seeds)}}, "test")


def files_in(runs: Path) -> list[str]:
    return sorted(p.name for p in runs.iterdir())


def test_every_trial_recorded_once_with_its_id(tmp_path):
    exp = small_experiment()
    err = io.StringIO()
    out = run_sweep(exp, tmp_path, LocalBackend(2), trial_fn=FAKE, progress_stream=err, tty=False)
    assert len(out.paths) == len(exp) == 12
    assert files_in(tmp_path) == sorted(c.file_stem + ".mcap" for c in exp.configs)
    for cfg, path in zip(exp.configs, out.paths):
        rec = read_trial(path)
        assert rec.complete and rec.metadata["trial"]["trial_id"] == cfg.trial_id
        assert path.name.endswith(f"_{cfg.trial_id}.mcap")
    assert sorted(r.trial_id for r in out.results) == sorted(exp.trial_ids)
    lines = err.getvalue().splitlines()
    # plain lines when not a TTY: one per finished trial, with counts and ETA
    assert sum("ETA" in ln for ln in lines) == 12
    assert "[12/12]" in err.getvalue()
    assert "climbed_over" in lines[-1] and "12/12 trials recorded" in lines[-1]


def test_on_result_sees_every_new_trial(tmp_path):
    exp = small_experiment(seeds=(0,))
    seen: list[str] = []
    out = run_sweep(exp, tmp_path, LocalBackend(1), trial_fn=FAKE, progress_stream=io.StringIO(),
                    on_result=lambda r: seen.append(r.trial_id))
    assert sorted(seen) == sorted(r.trial_id for r in out.results) == sorted(exp.trial_ids)
    seen.clear()
    run_sweep(exp, tmp_path, LocalBackend(1), trial_fn=FAKE, progress_stream=io.StringIO(),
              on_result=lambda r: seen.append(r.trial_id))
    assert seen == []   # all done already


def test_second_run_skips_finished_and_redoes_partial(tmp_path):
    exp = small_experiment(seeds=(0,))
    run_sweep(exp, tmp_path, LocalBackend(2), trial_fn=FAKE, progress_stream=io.StringIO())
    victim, gone = exp.configs[0], exp.configs[1]
    final = tmp_path / (victim.file_stem + ".mcap")
    final.rename(final.with_name(final.name + ".part"))  # as if killed while writing
    (tmp_path / (gone.file_stem + ".mcap")).unlink()
    done, partial, todo = plan(exp.configs, tmp_path)
    assert [c.trial_id for c in partial] == [victim.trial_id]
    assert [c.trial_id for c in todo] == [gone.trial_id]
    out = run_sweep(exp, tmp_path, LocalBackend(2), trial_fn=FAKE, progress_stream=io.StringIO())
    assert out.skipped == 2 and out.redone == 1
    assert sorted(r.trial_id for r in out.results) == sorted([victim.trial_id, gone.trial_id])
    assert files_in(tmp_path) == sorted(c.file_stem + ".mcap" for c in exp.configs)


def test_interrupted_finished_file_is_redone(tmp_path, monkeypatch):
    exp = small_experiment(seeds=(0,))
    monkeypatch.setenv("CLIMB_FAKE_REASON", "interrupted")  # as `climb record` on Ctrl-C
    run_sweep(exp, tmp_path, LocalBackend(2), trial_fn=FAKE, progress_stream=io.StringIO())
    done, partial, todo = plan(exp.configs, tmp_path)
    assert not done and len(partial) == 4 and not todo
    monkeypatch.delenv("CLIMB_FAKE_REASON")
    out = run_sweep(exp, tmp_path, LocalBackend(2), trial_fn=FAKE, progress_stream=io.StringIO())
    assert out.redone == 4 and len(out.results) == 4
    assert len(plan(exp.configs, tmp_path)[0]) == 4


def test_damaged_finished_file_is_kept_aside_and_redone(tmp_path):
    exp = small_experiment(seeds=(0,))
    run_sweep(exp, tmp_path, LocalBackend(1), trial_fn=FAKE, progress_stream=io.StringIO())
    path = tmp_path / (exp.configs[2].file_stem + ".mcap")
    path.write_bytes(path.read_bytes()[:300])
    out = run_sweep(exp, tmp_path, LocalBackend(1), trial_fn=FAKE, progress_stream=io.StringIO())
    assert [r.trial_id for r in out.results] == [exp.configs[2].trial_id]
    assert (tmp_path / (path.name + ".invalid")).exists()
    assert read_trial(path).complete


def test_a_failing_trial_is_reported_and_the_rest_run(tmp_path):
    exp = small_experiment(seeds=(0, 13))
    err = io.StringIO()
    out = run_sweep(exp, tmp_path, LocalBackend(2), trial_fn=FAKE, progress_stream=err, tty=False)
    assert len(out.failed) == 4 and len(out.paths) == 4
    assert all("RuntimeError: seed 13 is unlucky" in r.error for r in out.failed)
    assert "4 failed" in err.getvalue()
    assert not any(n.endswith(".part") for n in files_in(tmp_path))


def test_tty_progress_rewrites_one_line(tmp_path):
    err = io.StringIO()
    run_sweep(small_experiment(seeds=(0,)), tmp_path, LocalBackend(2), trial_fn=FAKE,
              progress_stream=err, tty=True)
    text = err.getvalue()
    assert text.count("\r\x1b[K") >= 4
    last_bar, summary = text.split("\r\x1b[K")[-1].splitlines()[:2]
    assert last_bar.startswith("[4/4] running 0 failed 0")
    assert summary.startswith("sweep finished")


def _cli_env(hold_after: int | None = None) -> dict:
    """The fake trial's settings: with `hold_after`, trials that start once that many are
    finished hold mid-write until the sweep stops them (tests/sweep/sweep_fakes.py)."""
    env = dict(os.environ, PYTHONPATH=str(REPO))
    env.pop("CLIMB_FAKE_HOLD_AFTER", None)
    if hold_after is not None:
        env["CLIMB_FAKE_HOLD_AFTER"] = str(hold_after)
    return env


def _write_exp(tmp_path: Path) -> Path:
    exp = tmp_path / "exp.toml"
    exp.write_text('name = "kill"\n[grid]\n"start.y0_m" = [-0.1, 0.0]\nseed = [0, 1, 2, 3, 4]\n')
    return exp


def _wait_for_finished(runs: Path, n: int, timeout_s: float = 600) -> None:
    """Poll until `n` trials are finished and one more is held mid-write (a .part); the
    limit only bounds a broken run (issue 33 item 1: no test depends on the machine's speed)."""
    def ready() -> bool:
        names = [p.name for p in runs.iterdir()] if runs.exists() else []
        return (sum(n.endswith(".mcap") for n in names) >= n
                and any(n.endswith(".mcap.part") for n in names))

    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        if ready():
            return
        time.sleep(0.05)
    raise AssertionError(f"fewer than {n} trials finished in {timeout_s} s")


def _resume_and_check(exp_file: Path, out: Path) -> str:
    res = subprocess.run([*CLIMB, "sweep", str(exp_file), "--out", str(out), "--workers", "2",
                          "--no-analyze", "--trial-fn", FAKE],
                         env=_cli_env(), capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    names = files_in(out / "runs")
    assert len(names) == 10 and all(n.endswith(".mcap") for n in names), names
    assert len({n.rsplit("_", 1)[1] for n in names}) == 10  # ten distinct trial ids
    for p in (out / "runs").iterdir():
        assert read_trial(p).complete
    return res.stderr


def test_ctrl_c_stops_cleanly_and_the_rerun_completes(tmp_path):
    exp_file, out = _write_exp(tmp_path), tmp_path / "out"
    # SIGINT at its default in the child, as in a terminal: a shell starts background jobs
    # (e.g. `make test &`) with SIGINT ignored, and Python then installs no Ctrl-C handler
    proc = subprocess.Popen([*CLIMB, "sweep", str(exp_file), "--out", str(out), "--workers", "2",
                             "--no-analyze", "--trial-fn", FAKE], env=_cli_env(hold_after=2),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        _wait_for_finished(out / "runs", 2)
        proc.send_signal(signal.SIGINT)
        _, stderr = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, stderr
    assert "sweep interrupted" in stderr and "run the same command again to resume" in stderr
    assert "Traceback" not in stderr
    finished_before = {p.name for p in (out / "runs").iterdir() if p.suffix == ".mcap"}
    # two, or three when a worker started its trial just before the second one finished
    assert 2 <= len(finished_before) <= 3
    stderr2 = _resume_and_check(exp_file, out)
    assert f"{len(finished_before)} already done" in stderr2


def test_kill_9_part_way_then_resume_loses_and_duplicates_nothing(tmp_path):
    exp_file, out = _write_exp(tmp_path), tmp_path / "out"
    proc = subprocess.Popen([*CLIMB, "sweep", str(exp_file), "--out", str(out), "--workers", "2",
                             "--no-analyze", "--trial-fn", FAKE], env=_cli_env(hold_after=3),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        _wait_for_finished(out / "runs", 3)  # ... and the next trials mid-write: .part files
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its workers, nothing else
        proc.wait(timeout=300)
    leftovers = files_in(out / "runs")
    assert any(n.endswith(".part") for n in leftovers), leftovers
    stderr = _resume_and_check(exp_file, out)
    assert "partial to redo" in stderr


def test_workers_run_single_threaded_libraries(tmp_path, monkeypatch):
    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    monkeypatch.delenv("POLARS_MAX_THREADS", raising=False)
    exp = small_experiment(seeds=(0,))
    out = run_sweep(exp, tmp_path, LocalBackend(2), trial_fn="tests.sweep.sweep_fakes:env_trial",
                    progress_stream=io.StringIO())
    errors = {r.error for r in out.failed}
    assert len(errors) == 1 and len(out.failed) == 4
    assert errors.pop().startswith("RuntimeError: env OPENBLAS_NUM_THREADS=1,POLARS_MAX_THREADS=1 at ")
    assert "OPENBLAS_NUM_THREADS" not in os.environ  # the sweep's own process is unchanged


def _live_group_members(pgid: int) -> list[int]:
    """Processes of group `pgid` that are alive (zombies waiting for a reaper excluded)."""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
        except OSError:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        if int(fields[2]) == pgid and fields[0] != "Z":
            out.append(int(d.name))
    return out


def _wait_group_gone(pgid: int, timeout_s: float = 300) -> list[int]:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        left = _live_group_members(pgid)
        if not left:
            return []
        time.sleep(0.05)
    return _live_group_members(pgid)


def test_kill_9_of_the_sweep_alone_takes_its_workers_with_it(tmp_path):
    """Issue 21 item 2: SIGKILL to the sweep process only (not its group): no worker keeps
    recording as an orphan, and the rerun of the same command completes."""
    exp_file, out = _write_exp(tmp_path), tmp_path / "out"
    proc = subprocess.Popen([*CLIMB, "sweep", str(exp_file), "--out", str(out), "--workers", "2",
                             "--no-analyze", "--trial-fn", FAKE], env=_cli_env(hold_after=2),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        _wait_for_finished(out / "runs", 2)  # the workers hold their trials: only the
        os.kill(proc.pid, signal.SIGKILL)    # sweep's death can end them
        proc.wait(timeout=300)
        left = _wait_group_gone(proc.pid)
        assert not left, f"orphaned workers still running: {left}"
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    _resume_and_check(exp_file, out)


def test_sigterm_stops_the_sweep_as_ctrl_c_does(tmp_path):
    exp_file, out = _write_exp(tmp_path), tmp_path / "out"
    proc = subprocess.Popen([*CLIMB, "sweep", str(exp_file), "--out", str(out), "--workers", "2",
                             "--no-analyze", "--trial-fn", FAKE], env=_cli_env(hold_after=2),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        _wait_for_finished(out / "runs", 2)
        proc.send_signal(signal.SIGTERM)
        _, stderr = proc.communicate(timeout=300)
        assert not _wait_group_gone(proc.pid)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    assert proc.returncode == 143, stderr
    assert "sweep interrupted" in stderr and "run the same command again to resume" in stderr
    assert "Traceback" not in stderr
    _resume_and_check(exp_file, out)
