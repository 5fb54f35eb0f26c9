"""The comparison with the paper (analyze/paper.py) on synthetic trial tables."""

from __future__ import annotations

import polars as pl

from climb.analyze.paper import climbed_within, counts_lines, fig9_counts
from climb.config import PAPER_Y0_M
from climb.sweep.experiment import paper_experiment


def paper_like_trials(baseline_climbs_at: set[float]) -> pl.DataFrame:
    rows = []
    for c in paper_experiment().configs:
        s, y0 = c.control.strategy, c.start.y0_m
        climbed = s == "fa" or y0 in baseline_climbs_at
        if s == "fa" and y0 == PAPER_Y0_M[0] and c.seed == 2:
            climbed = False  # one failure: offset still counts (2 of 3)
        rows.append({"trial_id": c.trial_id, "control.strategy": s, "start.y0_m": y0,
                     "seed": c.seed, "outcome": "climbed" if climbed else "slid"})
    return pl.DataFrame(rows)


def test_fig9_counts_against_the_paper():
    trials = paper_like_trials({-0.1425, -0.1225, -0.1025})
    c = fig9_counts(trials).sort("control.strategy")
    assert c["offsets_majority"].to_list() == [3, 9]
    assert c["offsets_all"].to_list() == [3, 8]
    assert c["paper_offsets"].to_list() == [3, 9]
    assert c["k"].to_list() == [9, 26] and c["n"].to_list() == [27, 27]
    text = "\n".join(counts_lines(trials))
    assert "baseline" in text and "3/9" in text and "26/27" in text and "CI" in text
    assert c["carried_back"].to_list() == [0, 0]


def test_fig9_counts_carried_back_trials_are_not_climbs():
    trials = paper_like_trials(set(PAPER_Y0_M)).with_columns(
        pl.when((pl.col("control.strategy") == "baseline") & (pl.col("seed") > 0))
        .then(pl.lit("carried_back")).otherwise(pl.col("outcome")).alias("outcome"))
    c = fig9_counts(trials).sort("control.strategy")
    assert c["k"].to_list() == [9, 26] and c["carried_back"].to_list() == [18, 0]
    assert c["offsets_majority"].to_list() == [0, 9]
    assert "carried back" in counts_lines(trials)[0] and "18/27" in "\n".join(counts_lines(trials))


def test_climbed_within_counts_only_climbs_before_the_limit():
    trials = pl.DataFrame({"control.strategy": ["fa", "fa", "fa", "baseline"],
                           "outcome": ["climbed", "climbed", "slid", "climbed"],
                           "t_outcome_s": [4.0, 12.0, 3.0, 20.0]})
    w = climbed_within(trials, (5.0, 20.0))
    got = {(r["control.strategy"], r["limit_s"]): (r["k"], r["n"]) for r in w.iter_rows(named=True)}
    assert got == {("fa", 5.0): (1, 3), ("fa", 20.0): (2, 3), ("baseline", 5.0): (0, 1), ("baseline", 20.0): (1, 1)}
