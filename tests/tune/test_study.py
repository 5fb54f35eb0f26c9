"""The study's pure parts (tune/study.py): the objective, the candidate files, the progress
line, the sampler and pruner choices; no physics."""

from __future__ import annotations

import importlib.util

import pytest

from climb.tune.spec import tuning_from_dict
from climb.tune.study import (Score, TuneState, candidate_source, default_params_in_space,
                              format_tune_line, make_pruner, make_sampler, score_rows)

DOC = {"name": "t", "family": "family", "study": {"trials": 3},
       "pruning": {"stages": [1]},
       "params": {"steer_inner": {"uniform": [-1.0, 1.0]}, "recoveries": {"int": [1, 2]}},
       "base": {"duration_s": 2.0},
       "random": {"samples": 2, "seed": 1, "start.y0_m": {"uniform": [-0.1, 0.1]}}}


def spec(**changes):
    doc = {**DOC, **changes}
    return tuning_from_dict(doc, "t.toml")


def test_more_climbs_always_win_and_ties_go_to_the_faster():
    assert Score(6, 10, 19.9).value(20.0) > Score(5, 10, 0.1).value(20.0)
    assert Score(5, 10, 3.0).value(20.0) > Score(5, 10, 6.0).value(20.0)
    assert Score(5, 10, 3.0).value(20.0, "none") == Score(5, 10, 6.0).value(20.0, "none") == 0.5
    assert Score(0, 10).value(20.0) == 0.0
    assert Score(5, 10, 0.0).value(20.0) == pytest.approx(0.5 + 1 / 20)


def test_score_rows_counts_only_climbed_as_success():
    rows = [{"outcome": "climbed", "t_outcome_s": 4.0}, {"outcome": "slid"},
            {"outcome": None, "status": "timeout"}, {"outcome": "climbed", "t_outcome_s": 6.0}]
    s = score_rows(rows)
    assert (s.climbed, s.n, s.mean_t_climb_s, s.rate) == (2, 4, 5.0, 0.5)


def test_a_candidate_file_is_the_family_with_its_parameters(tmp_path):
    from climb.config import TrialConfig
    from climb.strategies.family import ClimbFamily

    sp = spec()
    params = {**sp.defaults(), "steer_inner": -0.25, "recoveries": 2}
    path = tmp_path / "strategy.py"
    path.write_text(candidate_source(sp, 7, params))
    mod_spec = importlib.util.spec_from_file_location("cand7", path)
    mod = importlib.util.module_from_spec(mod_spec)
    mod_spec.loader.exec_module(mod)
    s = mod.Candidate(TrialConfig())
    assert isinstance(s, ClimbFamily) and s.p.steer_inner == -0.25 and s.p.recoveries == 2
    assert "Candidate 0007" in path.read_text()


def test_the_defaults_are_the_first_candidate_only_inside_the_space():
    assert default_params_in_space(spec(params={"steer_inner": {"uniform": [-1.0, 1.0]}})) == \
        {"steer_inner": 0.5}
    assert default_params_in_space(spec()) is None          # recoveries default 0 not in [1, 2]


def test_progress_line():
    st = TuneState(budget=200, finished=12, at_start=2, pruned=3, best="#7 climbed 41/60 (68.3 %)",
                   current=12, stage=2, stages=3, stage_done=23, stage_total=54, started_s=0.0)
    line = format_tune_line(st, now_s=600.0)
    assert line == ("[12/200 candidates] pruned 3 failed 0 | best #7 climbed 41/60 (68.3 %) | "
                    "#12 stage 2/3 23/54 trials | 10m00s, ETA 3h08m")
    assert format_tune_line(TuneState(budget=5, started_s=0.0), 1.0).endswith("ETA ?")


def test_samplers_and_pruners():
    import optuna

    assert isinstance(make_sampler(spec()), optuna.samplers.TPESampler)
    assert isinstance(make_sampler(spec(study={"sampler": "cmaes"})), optuna.samplers.CmaEsSampler)
    assert isinstance(make_pruner(spec()), optuna.pruners.MedianPruner)
    assert isinstance(make_pruner(spec(pruning={"stages": [1], "pruner": "percentile"})),
                      optuna.pruners.PercentilePruner)
    assert isinstance(make_pruner(spec(pruning={"stages": []})), optuna.pruners.NopPruner)


def test_importances_find_the_parameter_the_value_depends_on():
    import optuna

    from climb.tune.report import importances

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(direction="maximize", sampler=optuna.samplers.RandomSampler(seed=1))
    study.optimize(lambda t: t.suggest_float("a", 0, 1) + 0 * t.suggest_float("b", 0, 1)
                   + 0 * t.suggest_int("c", 0, 3), n_trials=24)
    imp, why = importances(study)
    assert why == "" and imp is not None
    assert max(imp, key=imp.__getitem__) == "a" and imp["a"] > 0.5


def test_a_param_spec_contains_its_range_and_its_choices_by_type():
    from climb.tune.spec import ParamSpec

    assert ParamSpec("x", "uniform", (0.0, 1.0)).contains(1.0)
    assert not ParamSpec("x", "uniform", (0.0, 1.0)).contains(1.5)
    assert ParamSpec("b", "choice", (True, False)).contains(False)
    assert not ParamSpec("b", "choice", (True, False)).contains(1)   # 1 == True, but not a bool
