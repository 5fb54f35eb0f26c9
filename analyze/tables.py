"""Tables of a trials DataFrame (one row per trial, analyze/ columns) and their rendering.

- success rates: a trial succeeded when analyze classified it ``climbed`` (column
  `OUTCOME`; the recorder's own opinion is never used); every rate carries its 95 %
  Wilson interval (`ci_low`, `ci_high`, fractions): `success_table`, `fmt_rate`;
- outcome counts per strategy (and offset): `counts_table`, `strategy_totals`,
  `failure_modes_table`;
- rendering, one of each: `markdown_table` and `html_table` (header + rows of strings;
  `cells` turns dict rows into string rows).

Pure polars, no files.
"""

from __future__ import annotations

import html as html_mod
import math
from collections.abc import Mapping, Sequence
from typing import Any, Protocol

import polars as pl

from climb.analyze.stats import wilson_interval
from climb.config import TrialConfig
from climb.errors import AnalyzeError

OUTCOME = "outcome"
SUCCESS = "climbed"
STRATEGY = "control.strategy"
Y0 = "start.y0_m"
SEED = "seed"
#: Fields that index a trial rather than describe a modelling choice: the heat maps put
#: y0 on one axis and draw one panel per strategy; seeds are the repetitions.
INDEX_FIELDS = (STRATEGY, Y0, SEED)


class SweptDesign(Protocol):
    """What the sweep sections read of an experiment (`climb.sweep.experiment.Experiment`
    has it): the base config, the grid tables (field path -> values listed) and every
    swept field path."""

    @property
    def base(self) -> TrialConfig: ...

    @property
    def grids(self) -> Sequence[Mapping[str, Sequence[Any]]]: ...

    @property
    def swept_fields(self) -> list[str]: ...


# ----------------------------------------------------------------- success rates
def with_success(df: pl.DataFrame) -> pl.DataFrame:
    """Add boolean `success` (analyze's outcome == climbed; undecided counts as not)."""
    if OUTCOME not in df.columns:
        raise AnalyzeError(f"trials table has no {OUTCOME!r} column (analyze/ classifies "
                           f"outcomes); columns: {', '.join(df.columns[:12])}...")
    return df.with_columns((pl.col(OUTCOME).fill_null("") == SUCCESS).alias("success"))


def success_table(df: pl.DataFrame, by: list[str]) -> pl.DataFrame:
    """One row per group of `by`: n, k (successes), rate, ci_low, ci_high; sorted by `by`."""
    g = (with_success(df).group_by(by, maintain_order=True)
         .agg(pl.len().alias("n"), pl.col("success").sum().cast(pl.Int64).alias("k"))
         .sort(by))
    cis = [wilson_interval(int(k), int(n)) for k, n in zip(g["k"], g["n"])]
    return g.with_columns(
        (pl.col("k") / pl.col("n")).alias("rate"),
        pl.Series("ci_low", [c[0] for c in cis], dtype=pl.Float64),
        pl.Series("ci_high", [c[1] for c in cis], dtype=pl.Float64),
    )


def fmt_rate(k: int, n: int, lo: float, hi: float) -> str:
    """``2/3 (67 %, CI 21–94 %)``."""
    if n == 0:
        return "–"
    return f"{k}/{n} ({100 * k / n:.0f} %, CI {100 * lo:.0f}–{100 * hi:.0f} %)"


# ----------------------------------------------------------------- outcome counts
def counts_table(trials: pl.DataFrame) -> pl.DataFrame:
    """Outcome counts per (strategy, y0_m), with the climbed rate and its 95 % Wilson CI.

    Columns: strategy, y0_m, n_files, n_analysed (an outcome was decided), climbed,
    carried_back, slid, tipped, undecided (no outcome), not_ok (status != ok), rate,
    ci_low, ci_high.
    """
    return _outcome_counts(trials, ["strategy", "y0_m"])


def _outcome_counts(trials: pl.DataFrame, by: list[str]) -> pl.DataFrame:
    g = (trials.group_by(*by)
         .agg(pl.len().alias("n_files"),
              pl.col("outcome").is_not_null().sum().alias("n_analysed"),
              (pl.col("outcome") == "climbed").sum().alias("climbed"),
              (pl.col("outcome") == "carried_back").sum().alias("carried_back"),
              (pl.col("outcome") == "slid").sum().alias("slid"),
              (pl.col("outcome") == "tipped").sum().alias("tipped"),
              pl.col("outcome").is_null().sum().alias("undecided"),
              (pl.col("status") != "ok").sum().alias("not_ok"))
         .sort(*by, nulls_last=True))
    return _with_rates(g)


def _with_rates(g: pl.DataFrame) -> pl.DataFrame:
    ks = g.get_column("climbed").fill_null(0).to_list()
    ns = g.get_column("n_analysed").fill_null(0).to_list()
    cis = [wilson_interval(int(k), int(n)) for k, n in zip(ks, ns)]
    return g.with_columns(
        pl.Series("rate", [k / n if n else None for k, n in zip(ks, ns)], dtype=pl.Float64),
        pl.Series("ci_low", [c[0] for c in cis], dtype=pl.Float64),
        pl.Series("ci_high", [c[1] for c in cis], dtype=pl.Float64))


def strategy_totals(trials: pl.DataFrame) -> pl.DataFrame:
    """Counts per strategy over all offsets (same columns as `counts_table`, no y0_m)."""
    return _outcome_counts(trials, ["strategy"])


def failure_modes_table(trials: pl.DataFrame) -> pl.DataFrame:
    """How the slid trials failed, per strategy."""
    return (trials.filter(pl.col("outcome") == "slid")
            .group_by("strategy", "failure_mode").agg(pl.len().alias("n"))
            .sort("strategy", "failure_mode", nulls_last=True))


# ----------------------------------------------------------------- rendering
def fmt_cell(v: Any) -> str:
    """A table cell: "" for None/NaN, floats to 4 significant digits, else str()."""
    if v is None:
        return ""
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.4g}"
    return str(v)


def fmt_value(v: Any) -> str:
    """A swept value as a label: floats with %g (0.0375), else str()."""
    return f"{v:g}" if isinstance(v, float) else str(v)


def cells(rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> list[list[str]]:
    """Dict rows -> string rows, in `columns` order (missing keys: "")."""
    return [[fmt_cell(r.get(c)) for c in columns] for r in rows]


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A markdown table; "|" in a cell is escaped and a newline becomes a space."""
    def cell(v: str) -> str:
        return v.replace("|", "\\|").replace("\n", " ")
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(cell(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def html_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """An HTML table; every header and cell is escaped."""
    esc = html_mod.escape
    head = "".join(f"<th>{esc(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{esc(c)}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"
