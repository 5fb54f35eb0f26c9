"""Issue 21 item 5: a trial the recorder stopped (interrupted, timeout, failed) has no
outcome: its own status, counted apart in every table, in no success rate."""

from __future__ import annotations

import polars as pl
import pytest

from climb.analyze.batch import analyze_paths

from climb.config import TrialConfig
from climb.record.runner import run_trial
from climb.analyze.tables import counts_table, success_table, with_success

FAST = {"start.settle_s": 0.1, "start.release_s": 0.0, "control.strategy": "baseline"}


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("stopped")
    calls = {"n": 0}

    def stop_after_a_few():
        calls["n"] += 1
        return calls["n"] > 20

    run_trial(TrialConfig().with_overrides({**FAST, "duration_s": 300.0}), out,
              should_stop=stop_after_a_few)
    run_trial(TrialConfig().with_overrides({**FAST, "duration_s": 0.5, "seed": 1}), out)
    return out


def test_an_interrupted_trial_has_its_own_status_and_no_outcome(folder):
    df = analyze_paths(sorted(folder.glob("*.mcap")))
    stopped = df.filter(pl.col("recorder_termination_reason") == "interrupted").to_dicts()
    assert len(stopped) == 1
    row = stopped[0]
    assert row["status"] == "interrupted" and row["outcome"] is None
    assert row["failure_mode"] is None and "no outcome" in row["error"]
    normal = df.filter(pl.col("recorder_termination_reason") == "duration").to_dicts()[0]
    assert normal["status"] == "ok" and normal["outcome"] is not None


def test_stopped_trials_are_counted_apart_and_left_out_of_rates(folder):
    df = analyze_paths(sorted(folder.glob("*.mcap")))
    totals = counts_table(df).group_by("strategy").agg(pl.col("stopped").sum(),
                                                       pl.col("not_ok").sum(),
                                                       pl.col("undecided").sum(),
                                                       pl.col("n_analysed").sum()).to_dicts()[0]
    assert totals["stopped"] == 1 and totals["not_ok"] == 0 and totals["undecided"] == 0
    assert totals["n_analysed"] == 1
    t = success_table(df, ["control.strategy"]).to_dicts()[0]
    assert t["n"] == 1 and t["stopped"] == 1
    assert with_success(df).height == 1 and with_success(df, include_stopped=True).height == 2


def test_a_group_of_only_stopped_trials_has_no_rate():
    df = pl.DataFrame({"control.strategy": ["a", "a", "b"], "status": ["timeout", "ok", "failed"],
                       "outcome": [None, "climbed", None]})
    rows = {r["control.strategy"]: r for r in success_table(df, ["control.strategy"]).to_dicts()}
    assert rows["a"]["n"] == 1 and rows["a"]["rate"] == 1.0 and rows["a"]["stopped"] == 1
    assert rows["b"]["n"] == 0 and rows["b"]["rate"] is None and rows["b"]["stopped"] == 1
