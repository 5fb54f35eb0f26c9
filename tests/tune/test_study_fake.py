"""The study loop without physics (tests/tune/tune_fakes.py writes synthetic recordings
whose outcome is a known function of the parameters): values are the climb rates analyze
finds, the pruner stops candidates that are worse after the first stage, CMA-ES runs,
a failing candidate is recorded as failed, and the report is written."""

from __future__ import annotations

import io

import pytest

from climb.sweep.backends import LocalBackend
from climb.tune.spec import tuning_from_dict
from climb.tune.study import run_study
from tests.tune.tune_fakes import fake_climbs

FAKE = "tests.tune.tune_fakes:fake_tune_trial"
Y0 = [-0.08, -0.04, 0.0, 0.04, 0.08, 0.02]


def doc(**study):
    return {"name": "fake", "family": "family",
            "study": {"trials": 6, "startup_trials": 2, **study},
            "pruning": {"stages": [2, 4], "startup_trials": 2},
            "params": {"steer_inner": {"uniform": [-0.8, 1.0]}},
            "base": {"duration_s": 7.5, "control": {"rate_hz": 10.0}},
            "random": {"samples": 6, "seed": 3, "start.y0_m": {"choice": Y0}}}


class InProcess(LocalBackend):
    """The pool's interface, but each trial in this process (fast, and the fake imports)."""

    def run(self, jobs, out_dir, trial_fn):
        from climb.sweep.jobs import run_job

        for j in jobs:
            yield run_job(j.cfg_json, str(out_dir), trial_fn)


@pytest.mark.slow  # 10-13 s each on the shared machine (SQLite commits, analyze)
@pytest.mark.parametrize("sampler", ["tpe", "cmaes"])
def test_values_are_climb_rates_and_bad_candidates_are_pruned(tmp_path, sampler):
    from optuna.trial import TrialState

    from climb.tune.report import write_report

    spec = tuning_from_dict(doc(sampler=sampler), str(tmp_path / "fake.toml"))
    exp = spec.experiment(spec.family)
    y0 = [c.start.y0_m for c in sorted(exp.configs, key=lambda c: exp.worlds[c.trial_id])]
    res = run_study(spec, tmp_path / "out", InProcess(1), progress_stream=io.StringIO(),
                    tty=False, trial_fn=FAKE)
    trials = res.study.trials
    assert len(trials) == 6 and res.new == 6
    assert trials[0].params == {"steer_inner": 0.5}                # the family's defaults first
    for t in trials:
        inner = t.params["steer_inner"]
        if t.state == TrialState.COMPLETE:
            k = sum(fake_climbs(inner, y) for y in y0)
            assert (t.user_attrs["score"]["climbed"], t.user_attrs["score"]["n"]) == (k, 6)
            assert k / 6 <= t.value < (k + 1) / 6
        else:
            assert t.state == TrialState.PRUNED
            step = max(t.intermediate_values)
            assert step in (2, 4)
            assert t.intermediate_values[step] == sum(fake_climbs(inner, y) for y in y0[:step]) / step
    report = write_report(spec, tmp_path / "out", res.study)
    assert "## The best candidate" in report.read_text()


def test_a_failing_candidate_is_recorded_as_failed(tmp_path):
    from optuna.trial import TrialState

    d = doc(trials=2, startup_trials=0)
    d["params"] = {"steer_inner": {"uniform": [-1.0, -0.95]}}
    spec = tuning_from_dict(d, str(tmp_path / "fake.toml"))
    res = run_study(spec, tmp_path / "out", InProcess(1), progress_stream=io.StringIO(),
                    tty=False, trial_fn=FAKE)
    assert [t.state for t in res.study.trials] == [TrialState.FAIL] * 2
    assert "breaks the fake" in res.failed[0]
    assert "breaks the fake" in res.study.trials[0].user_attrs["error"]


def test_the_defaults_then_the_files_candidates_are_queued_first(tmp_path):
    from optuna.trial import TrialState

    from climb.tune.study import open_study

    d = doc()
    d["candidates"] = [{"steer_inner": -0.8}, {"steer_inner": 0.25}]
    spec = tuning_from_dict(d, str(tmp_path / "fake.toml"))
    study = open_study(spec, tmp_path / "out", resume=False, budget=6)
    waiting = study.get_trials(states=(TrialState.WAITING,))
    assert [t.system_attrs["fixed_params"] for t in waiting] == [{"steer_inner": 0.5}, {"steer_inner": -0.8},
                                                                 {"steer_inner": 0.25}]


def _queued(study):
    from optuna.trial import TrialState

    return [t.system_attrs["fixed_params"] for t in study.get_trials(states=(TrialState.WAITING,))]


def test_a_tiny_budget_keeps_a_place_for_the_sampler(tmp_path):
    """Issue 33 item 5: budget 3 with the defaults and two [[candidates]]: the defaults,
    the first candidate and one sampled candidate; a resume with a larger budget queues
    the rest."""
    from climb.tune.study import open_study

    d = doc()
    d["candidates"] = [{"steer_inner": -0.8}, {"steer_inner": 0.25}]
    spec = tuning_from_dict(d, str(tmp_path / "fake.toml"))
    study = open_study(spec, tmp_path / "out", resume=False, budget=3)
    assert _queued(study) == [{"steer_inner": 0.5}, {"steer_inner": -0.8}]
    study.tell(study.ask(), 0.1)  # the two queued ones ...
    study.tell(study.ask(), 0.2)
    sampled = study.ask()         # ... then the sampler's
    assert "note" not in sampled.user_attrs
    study.tell(sampled, 0.3)
    again = open_study(spec, tmp_path / "out", resume=True, budget=5)
    assert _queued(again) == [{"steer_inner": 0.25}]
    one = open_study(spec, tmp_path / "one", resume=False, budget=1)
    assert _queued(one) == [{"steer_inner": 0.5}]  # a budget of one: the defaults


def test_the_report_counts_the_budget(tmp_path):
    """Budget 3: three candidates in the study, all evaluated, none left waiting."""
    from climb.tune.report import write_report

    d = doc(trials=3, startup_trials=1)
    d["candidates"] = [{"steer_inner": -0.8}, {"steer_inner": 0.25}]
    d["pruning"] = {"pruner": "none"}
    d["random"]["samples"] = 2
    spec = tuning_from_dict(d, str(tmp_path / "fake.toml"))
    res = run_study(spec, tmp_path / "out", InProcess(1), progress_stream=io.StringIO(),
                    tty=False, trial_fn=FAKE)
    assert len(res.study.trials) == 3 and res.new == 3
    assert [t.user_attrs.get("note") for t in res.study.trials] == [
        "the family's defaults", "[[candidates]] #1 of the tuning file", None]
    report = write_report(spec, tmp_path / "out", res.study).read_text()
    assert "Candidates: 3 (3 complete)." in report


def test_a_full_disk_stops_the_study_in_one_line_and_a_resume_goes_on(tmp_path, monkeypatch):
    """The study's SQLite file cannot be written (optuna wraps sqlite's "database or disk is
    full"), or a candidate failed because the disk is full: one TuneError line that says
    what to do, no traceback, and the study keeps what it had (a resume continues)."""
    import sqlite3

    import optuna
    from optuna.trial import TrialState

    from climb.errors import TuneError
    from climb.tune import study as study_mod

    d = doc(trials=2, startup_trials=0)
    spec = tuning_from_dict(d, str(tmp_path / "fake.toml"))
    real_tell = optuna.Study.tell

    def full_tell(self, *a, **k):
        try:
            raise sqlite3.OperationalError("database or disk is full")
        except sqlite3.OperationalError as exc:
            raise optuna.exceptions.StorageInternalError("An exception is raised during the commit.") from exc

    monkeypatch.setattr(optuna.Study, "tell", full_tell)
    with pytest.raises(TuneError) as err:
        run_study(spec, tmp_path / "out", InProcess(1), progress_stream=io.StringIO(),
                  tty=False, trial_fn=FAKE)
    line = str(err.value)
    assert "\n" not in line and "study.db: the study could not be written" in line
    assert "database or disk is full" in line and "--resume" in line
    monkeypatch.setattr(optuna.Study, "tell", real_tell)
    res = run_study(spec, tmp_path / "out", InProcess(1), progress_stream=io.StringIO(),
                    tty=False, trial_fn=FAKE, resume=True)
    assert [t.state for t in res.study.trials] == [TrialState.COMPLETE] * 2

    # a candidate whose trials failed while the disk is full stops the study (it is kept
    # running, not told as failed: the next candidates would fail the same way)
    d["params"] = {"steer_inner": {"uniform": [-1.0, -0.95]}}     # the fake's failing range
    d["name"] = "fake2"
    spec2 = tuning_from_dict(d, str(tmp_path / "fake2.toml"))
    monkeypatch.setattr(study_mod, "disk_is_full", lambda folder: True)
    with pytest.raises(TuneError, match=r"candidate #0: .*breaks the fake.*--resume"):
        run_study(spec2, tmp_path / "out2", InProcess(1), progress_stream=io.StringIO(),
                  tty=False, trial_fn=FAKE)
    states = [t.state for t in optuna.load_study(study_name="fake2",
                                                 storage=f"sqlite:///{tmp_path / 'out2' / 'study.db'}").trials]
    assert states == [TrialState.RUNNING]
