"""Issue 33 item 3: the engine is in the file names of new recordings, the trial ids are
unchanged, and recordings named as before (without the engine) keep working everywhere a
name is matched: sweep resume and stale detection, analyze, doctor, replay, ROS 2 export,
`climb record`'s refusal to record a trial twice, benchmarks/same_messages.py."""

from __future__ import annotations

import io
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from climb.config import TrialConfig
from climb.sweep.backends import LocalBackend
from climb.sweep.experiment import experiment_from_dict
from climb.sweep.runner import run_sweep
from climb.trialnames import trial_id_of

REPO = Path(__file__).resolve().parents[2]
FAKE = "tests.sweep.sweep_fakes:fake_trial"
SAMPLE = REPO / "data/samples/fa_pybullet_y-0.1425_s1_c3cb9fd32d1f.mcap"
#: The sample's name before issue 33 (the name the ROS 2 sample bag still has).
SAMPLE_LEGACY = "fa_y-0.1425_s1_c3cb9fd32d1f.mcap"


@pytest.mark.parametrize("engine", ["pybullet", "mujoco", "ode"])
def test_the_engine_is_in_the_name_and_the_trial_id_is_unchanged(engine):
    cfg = TrialConfig().with_overrides({"control.strategy": "fa", "start.y0_m": -0.0425,
                                        "physics.engine": engine})
    assert cfg.file_stem == f"fa_{engine}_y-0.0425_s0_{cfg.trial_id}"
    assert cfg.legacy_file_stem == f"fa_y-0.0425_s0_{cfg.trial_id}"
    # the id of the default engine's trial is the one it had at 16d7abf (the paper grid's)
    if engine == "pybullet":
        assert cfg.trial_id == "c848de6f36d3"


def test_trial_id_of_reads_both_names_and_every_suffix():
    tid = "c3cb9fd32d1f"
    for name in (f"fa_pybullet_y-0.1425_s1_{tid}.mcap", f"fa_y-0.1425_s1_{tid}.mcap",
                 f"my.Mine_ode_y+0.0000_s3_{tid}.mcap.part", f"fa_y-0.1425_s1_{tid}.mcap.stale",
                 f"fa_y-0.1425_s1_{tid}.recovered.mcap", f"runs/fa_mujoco_y-0.1_s0_{tid}.mcap"):
        assert trial_id_of(name) == tid, name
    for name in ("b.mcap", "a_b.mcap", f"{tid}.mcap", "fa_y-0.1_s0_C3CB9FD32D1F.mcap"):
        assert trial_id_of(name) is None, name


def _experiment():
    return experiment_from_dict({"name": "t", "grid": {
        "control.strategy": ["baseline", "fa"], "start.y0_m": [-0.1425, 0.0]}}, "test")


def _to_legacy_names(exp, runs: Path) -> None:
    for c in exp.configs:
        (runs / f"{c.file_stem}.mcap").rename(runs / f"{c.legacy_file_stem}.mcap")


def test_a_folder_with_the_old_names_resumes_without_re_recording(tmp_path):
    exp, runs = _experiment(), tmp_path / "runs"
    run_sweep(exp, runs, LocalBackend(1), trial_fn=FAKE, progress_stream=io.StringIO())
    _to_legacy_names(exp, runs)
    err = io.StringIO()
    out = run_sweep(exp, runs, LocalBackend(1), trial_fn=FAKE, progress_stream=err)
    assert out.skipped == 4 and not out.results, err.getvalue()
    assert sorted(p.name for p in out.paths) == sorted(f"{c.legacy_file_stem}.mcap"
                                                        for c in exp.configs)
    assert sorted(p.name for p in runs.iterdir()) == sorted(p.name for p in out.paths)


def test_an_old_part_file_is_redone_under_the_new_name(tmp_path):
    exp, runs = _experiment(), tmp_path / "runs"
    run_sweep(exp, runs, LocalBackend(1), trial_fn=FAKE, progress_stream=io.StringIO())
    _to_legacy_names(exp, runs)
    first = exp.configs[0]
    old = runs / f"{first.legacy_file_stem}.mcap"
    old.rename(old.with_name(old.name + ".part"))  # a crash before issue 33
    err = io.StringIO()
    out = run_sweep(exp, runs, LocalBackend(1), trial_fn=FAKE, progress_stream=err)
    assert out.skipped == 3 and out.redone == 1 and len(out.results) == 1, err.getvalue()
    names = {p.name for p in runs.iterdir()}
    assert f"{first.file_stem}.mcap" in names and not any(n.endswith(".part") for n in names)
    assert len(out.paths) == 4


def test_old_stale_recordings_are_put_aside_and_re_recorded(tmp_path, monkeypatch):
    import climb.record.model_hash as model_hash

    monkeypatch.setenv("CLIMB_FAKE_PROVENANCE", "1")
    exp, runs = _experiment(), tmp_path / "runs"
    run_sweep(exp, runs, LocalBackend(1), trial_fn=FAKE, progress_stream=io.StringIO())
    _to_legacy_names(exp, runs)
    monkeypatch.setattr(model_hash, "model_sha256", lambda: "0" * 64)
    err = io.StringIO()
    out = run_sweep(exp, runs, LocalBackend(1), trial_fn=FAKE, progress_stream=err)
    assert "4 finished trials are stale" in err.getvalue() and len(out.results) == 4
    names = {p.name for p in runs.iterdir()}
    assert names == ({f"{c.legacy_file_stem}.mcap.stale" for c in exp.configs}
                     | {f"{c.file_stem}.mcap" for c in exp.configs})


def _climb(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "climb.cli", *args], capture_output=True,
                          text=True, timeout=600, cwd=cwd)


@pytest.fixture
def legacy_sample(tmp_path) -> Path:
    path = tmp_path / "old" / SAMPLE_LEGACY
    path.parent.mkdir()
    shutil.copy(SAMPLE, path)
    return path


def test_analyze_doctor_replay_and_export_read_an_old_name(tmp_path, legacy_sample):
    from climb.analyze.batch import analyze_paths

    row = analyze_paths([legacy_sample], workers=1).row(0, named=True)
    new = analyze_paths([SAMPLE], workers=1).row(0, named=True)
    assert row["status"] == "ok" and row["outcome"] == new["outcome"]
    assert row["trial_id"] == new["trial_id"] == "c3cb9fd32d1f"
    doctor = _climb("doctor", str(legacy_sample))
    assert doctor.returncode == 0 and doctor.stdout.startswith(f"ok  {legacy_sample}")
    replay = _climb("replay", str(legacy_sample), "--save", str(tmp_path / "old.rrd"))
    assert replay.returncode == 0 and (tmp_path / "old.rrd").stat().st_size > 0, replay.stderr
    export = _climb("export", str(legacy_sample), "--ros2", str(tmp_path / "bag"))
    assert export.returncode == 0, export.stderr


def test_climb_record_refuses_a_trial_that_is_there_under_its_old_name(tmp_path):
    cfg = TrialConfig().with_overrides({"start.y0_m": -0.1425, "seed": 1, "control.strategy": "fa"})
    old = tmp_path / "runs" / f"{cfg.legacy_file_stem}.mcap"
    old.parent.mkdir()
    shutil.copy(SAMPLE, old)
    res = _climb("record", "--strategy", "fa", "--y0", "-0.1425", "--seed", "1", "--out",
                 str(tmp_path / "runs"))
    assert res.returncode == 2 and "already there; it is kept" in res.stderr
    assert str(old) in res.stderr and [p.name for p in old.parent.iterdir()] == [old.name]


def test_same_messages_matches_old_and_new_names_by_trial_id(tmp_path, legacy_sample):
    new = tmp_path / "new"
    new.mkdir()
    shutil.copy(SAMPLE, new / SAMPLE.name)
    tool = [sys.executable, str(REPO / "benchmarks/same_messages.py")]
    same = subprocess.run([*tool, str(legacy_sample.parent), str(new)], capture_output=True,
                          text=True, timeout=600)
    assert same.returncode == 0, same.stdout
    assert same.stdout.startswith("same_messages: 1 files,") and "0 file(s) differ" in same.stdout
    shutil.copy(REPO / "data/samples/baseline_pybullet_y-0.1425_s0_08f899ab2311.mcap",
                legacy_sample.parent / "baseline_y-0.1425_s0_08f899ab2311.mcap")
    one_side = subprocess.run([*tool, str(legacy_sample.parent), str(new)],
                              capture_output=True, text=True, timeout=600)
    assert one_side.returncode == 1
    assert "baseline_y-0.1425_s0_08f899ab2311.mcap: only in" in one_side.stdout
