"""Success tables and their rendering (analyze/tables.py)."""

from __future__ import annotations

import polars as pl
import pytest

from climb.analyze.tables import html_table, markdown_table, success_table


def test_success_table_counts_and_intervals():
    df = pl.DataFrame({"g": ["a", "a", "a", "b"], "outcome": ["climbed", "slid", None, "climbed"]})
    t = success_table(df, ["g"])
    assert t["n"].to_list() == [3, 1] and t["k"].to_list() == [1, 1]
    assert t["rate"].to_list() == pytest.approx([1 / 3, 1.0])
    assert all(lo <= r <= hi for lo, r, hi in zip(t["ci_low"], t["rate"], t["ci_high"]))


def test_markdown_and_html_tables_escape_their_cells():
    md = markdown_table(["a", "b"], [["x|y", "two\nlines"]])
    assert md.splitlines() == ["| a | b |", "|---|---|", "| x\\|y | two lines |"]
    html = html_table(["<h>"], [["<td>&"]])
    assert html == "<table><thead><tr><th>&lt;h&gt;</th></tr></thead><tbody><tr><td>&lt;td&gt;&amp;</td></tr></tbody></table>"


def test_a_sampled_offset_is_binned_not_listed_value_by_value():
    from climb.analyze.tables import binned_counts_table

    ys = [round(-0.165 + 0.33 * i / 59, 6) for i in range(60)]
    t = pl.DataFrame({"strategy": ["A"] * 60 + ["B"] * 60, "y0_m": ys + ys,
                      "outcome": ["climbed" if y < 0 else "slid" for y in ys] * 2,
                      "status": ["ok"] * 120})
    b = binned_counts_table(t, n_bins=6)
    assert b.height == 12 and b["n_files"].to_list() == [10] * 12
    a = b.filter(pl.col("strategy") == "A").sort("y0_m")
    assert a["climbed"].to_list() == [10, 10, 10, 0, 0, 0]
    assert a["y0_bin"][0] == "-0.1650 to -0.1091" and a["y0_m"].is_sorted()
    # few distinct offsets (the paper grid): one row per offset, as counts_table
    grid = pl.DataFrame({"strategy": ["A"] * 4, "y0_m": [-0.1, -0.1, 0.0, 0.0],
                         "outcome": ["climbed", "slid", "slid", "slid"], "status": ["ok"] * 4})
    g = binned_counts_table(grid)
    assert g.height == 2 and g["y0_bin"].to_list() == ["-0.1000", "+0.0000"]
