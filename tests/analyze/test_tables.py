"""Success tables and their rendering (analyze/tables.py)."""

from __future__ import annotations

import polars as pl
import pytest

from climb.analyze.render import html_table, markdown_table
from climb.analyze.tables import success_table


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


