"""Which trials test the paper's grid, offsets binned, the verdict sentence."""

from __future__ import annotations

import polars as pl

from climb.analyze.offsets import offset_bins, with_offset_bins
from climb.analyze.paper import covers_paper_grid, paper_offsets_run
from climb.analyze.verdict import verdict_sentence
from climb.config import PAPER_Y0_M


def _trials(strategies, offsets, **cols) -> pl.DataFrame:
    rows = [{"strategy": s, "y0_m": y, "n_obstacles": 1, "ground.slope_deg": 0.0, **cols}
            for s in strategies for y in offsets]
    return pl.DataFrame(rows)


def test_the_paper_grid_is_recognised_and_nothing_less():
    assert covers_paper_grid(_trials(["baseline", "fa"], PAPER_Y0_M))
    assert not covers_paper_grid(_trials(["baseline", "fa"], PAPER_Y0_M[:8]))
    assert not covers_paper_grid(_trials(["fa", "mine.py:X"], PAPER_Y0_M))
    assert not covers_paper_grid(_trials(["baseline", "fa"], PAPER_Y0_M).with_columns(
        pl.lit(10.0).alias("ground.slope_deg")))  # a slope is not the paper's world
    assert paper_offsets_run(_trials(["fa"], [-0.1425, -0.05]), "fa") == 1


def test_sampled_offsets_are_binned_and_a_grid_is_not():
    assert offset_bins(list(PAPER_Y0_M)) is None
    sampled = [-0.15 + 0.01 * i for i in range(30)]
    bins = offset_bins(sampled)
    assert bins is not None and len(bins) == 6
    df, binned = with_offset_bins(_trials(["fa"], sampled))
    assert binned and df.get_column("y0_m").n_unique() == 6
    assert df.get_column("y0_m").null_count() == 0


def test_verdict_says_reproduces_only_where_it_does():
    rows = [{"item": "A", "verdict": "agrees"}, {"item": "B", "verdict": "disagrees"},
            {"item": "C", "verdict": "no data"}]
    s = verdict_sentence(rows)
    assert s.startswith("this run reproduces 1 of the 2 paper findings it tests (A)")
    assert "disagrees on the other 1" in s and "B" not in s
    assert "reproduces none" in verdict_sentence(rows[1:])
    assert "all 1" in verdict_sentence(rows[:1])
    assert "tests none" in verdict_sentence(rows[2:])
