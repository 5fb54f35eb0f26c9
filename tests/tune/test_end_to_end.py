"""`climb tune` for real on a tiny budget (pybullet, 2 worlds of 2 s, one worker): the study
is one SQLite file, every candidate's recordings are kept, an interrupted candidate is
continued (same number, its finished trials kept), a resume adds candidates instead of
starting over, and the report is written."""

from __future__ import annotations

import io

import pytest

from climb.cli import main
from climb.sweep.backends import LocalBackend

TINY = """\
name = "tiny"
family = "family"
[study]
trials = 2
startup_trials = 1
[pruning]
stages = [1]
startup_trials = 1
[params]
steer_inner = { uniform = [-1.0, 1.0] }
recoveries = { int = [0, 2] }
use_sphere_centre = false
[base]
duration_s = 2.0
[random]
samples = 2
seed = 1
"start.y0_m" = { uniform = [-0.1, 0.1] }
"""


class InterruptAfter(LocalBackend):
    """The process pool, with a Ctrl-C after `n` trials."""

    def __init__(self, n: int) -> None:
        super().__init__(1)
        self.n = n

    def run(self, jobs, out_dir, trial_fn):
        for result in super().run(jobs, out_dir, trial_fn):
            yield result
            self.n -= 1
            if self.n == 0:
                raise KeyboardInterrupt


@pytest.mark.slow
def test_tune_runs_resumes_and_reports(tmp_path, capsys):
    import optuna
    from optuna.trial import TrialState

    from climb.tune.spec import load_tuning
    from climb.tune.study import run_study

    f = tmp_path / "tiny.toml"
    f.write_text(TINY)
    out = tmp_path / "out"
    assert main(["tune", str(f), "--out", str(out), "--workers", "1"]) == 0
    db = out / "study.db"
    assert db.is_file() and (out / "report.md").is_file()
    study = optuna.load_study(study_name="tiny", storage=f"sqlite:///{db}")
    assert [t.state for t in study.trials] == [TrialState.COMPLETE] * 2
    assert study.trials[0].params == {"steer_inner": 0.5, "recoveries": 0}   # the defaults first
    first = {p: p.stat().st_mtime_ns for p in out.glob("candidates/*/runs/*.mcap")}
    assert len(first) == 4                                   # 2 candidates x 2 worlds, kept
    assert {p.parent.parent.name for p in first} == {"0000", "0001"}

    # Ctrl-C during candidate 2: it stays running in the study, its first trial on disk.
    spec = load_tuning(f)
    with pytest.raises(KeyboardInterrupt):
        run_study(spec, out, InterruptAfter(1), budget=3, resume=True,
                  progress_stream=io.StringIO(), tty=False)
    study = optuna.load_study(study_name="tiny", storage=f"sqlite:///{db}")
    assert [t.state for t in study.trials][-1] == TrialState.RUNNING
    done_before = {p: p.stat().st_mtime_ns for p in out.glob("candidates/0002/runs/*.mcap")}
    assert len(done_before) == 1

    capsys.readouterr()
    assert main(["tune", str(f), "--out", str(out), "--workers", "1", "--resume"]) == 0
    err = capsys.readouterr().err
    assert "continuing #2" in err and "[3/3 candidates]" in err
    study = optuna.load_study(study_name="tiny", storage=f"sqlite:///{db}")
    assert [t.number for t in study.trials] == [0, 1, 2]    # continued, not started over
    assert all(t.state == TrialState.COMPLETE for t in study.trials)
    now = {p: p.stat().st_mtime_ns for p in out.glob("candidates/*/runs/*.mcap")}
    assert len(now) == 6
    assert all(now[p] == m for p, m in {**first, **done_before}.items())   # none re-recorded
    report = (out / "report.md").read_text()
    assert "## The best candidate" in report and "Candidates: 3 (3 complete)" in report
    assert "optuna-dashboard sqlite:///" in report and (out / "figures" / "history.png").is_file()
    assert "riding_sphere" in report or "climbed" in report
