"""Tables of a trials DataFrame (one row per trial, analyze/ columns) and their rendering.

- success rates: a trial succeeded when analyze classified it ``climbed`` (column
  `OUTCOME`; the recorder's own opinion is never used); every rate carries its 95 %
  Wilson interval (`ci_low`, `ci_high`, fractions): `success_table`, `fmt_rate`; a trial
  the recorder stopped (status interrupted / timeout / failed), or whose simulation
  diverged (status diverged: poses no physical world allows), has no outcome and is in
  no rate, counted in its own column (``stopped``);
- outcome counts per strategy (and offset), split by any fields (analyze.pooling):
  `counts_table`, `strategy_totals`, `failure_modes_table`;
- cells: `fmt_rate`, `fmt_cell`, `fmt_value`, `cells` (dict rows -> string rows); the
  renderers are `analyze.render`'s.

Pure polars, no files.
"""

from __future__ import annotations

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
def stopped_mask(df: pl.DataFrame) -> pl.Expr:
    """Rows of trials the recorder stopped (status interrupted / timeout / failed) or
    whose simulation diverged (status diverged): no outcome; analyze/metrics.py
    STOPPED_STATUSES."""
    from climb.analyze.metrics import STOPPED_STATUSES

    if "status" not in df.columns:
        return pl.lit(False)
    return pl.col("status").is_in(list(STOPPED_STATUSES)).fill_null(False)


def with_success(df: pl.DataFrame, *, include_stopped: bool = False) -> pl.DataFrame:
    """Add boolean `success` (analyze's outcome == climbed; undecided counts as not).
    Trials the recorder stopped (`stopped_mask`) are left out unless `include_stopped`:
    they have no outcome, so they count neither as successes nor as failures."""
    if OUTCOME not in df.columns:
        raise AnalyzeError(f"trials table has no {OUTCOME!r} column (analyze/ classifies "
                           f"outcomes); columns: {', '.join(df.columns[:12])}...")
    if not include_stopped:
        df = df.filter(~stopped_mask(df))
    return df.with_columns((pl.col(OUTCOME).fill_null("") == SUCCESS).alias("success"))


def success_table(df: pl.DataFrame, by: list[str]) -> pl.DataFrame:
    """One row per group of `by`: n, k (successes), rate, ci_low, ci_high, stopped (trials
    the recorder stopped, not in n); sorted by `by`."""
    flagged = df.with_columns(stopped_mask(df).alias("_stopped"))
    stopped = flagged.group_by(by).agg(pl.col("_stopped").sum().cast(pl.Int64).alias("stopped"))
    g = (with_success(df).group_by(by, maintain_order=True)
         .agg(pl.len().alias("n"), pl.col("success").sum().cast(pl.Int64).alias("k"))
         .join(stopped, on=by, how="full", coalesce=True, nulls_equal=True)
         .with_columns(pl.col("n").fill_null(0), pl.col("k").fill_null(0))
         .sort(by))
    cis = [wilson_interval(int(k), int(n)) for k, n in zip(g["k"], g["n"])]
    return g.with_columns(
        pl.when(pl.col("n") > 0).then(pl.col("k") / pl.col("n")).otherwise(None).alias("rate"),
        pl.Series("ci_low", [c[0] for c in cis], dtype=pl.Float64),
        pl.Series("ci_high", [c[1] for c in cis], dtype=pl.Float64),
    )


def fmt_rate(k: int, n: int, lo: float, hi: float) -> str:
    """``2/3 (67 %, CI 21–94 %)``."""
    if n == 0:
        return "–"
    return f"{k}/{n} ({100 * k / n:.0f} %, CI {100 * lo:.0f}–{100 * hi:.0f} %)"


def with_strategy_labels(df: pl.DataFrame) -> pl.DataFrame:
    """The strategy columns (``strategy``, ``control.strategy``) as their short display
    names (`climb.strategy.strategy_label`: ``/a/b/my.py:Cls`` -> ``my.Cls``), so that a
    report names each strategy one way. For display only: trials.parquet keeps the full
    reference."""
    from climb.strategies.registry import strategy_label

    cols = [c for c in ("strategy", STRATEGY) if c in df.columns and df.schema[c] == pl.String]
    return df.with_columns([pl.col(c).map_elements(strategy_label, return_dtype=pl.String)
                            for c in cols]) if cols else df


# ----------------------------------------------------------------- outcome counts
def counts_table(trials: pl.DataFrame, split: Sequence[str] = ()) -> pl.DataFrame:
    """Outcome counts per (strategy, *split, y0_m), with the climbed rate and its 95 %
    Wilson CI. split: fields that split the rows (analyze.pooling), e.g. the engine.

    Columns: strategy, the split fields, y0_m, n_files, n_analysed (an outcome was decided), climbed,
    carried_back, slid, tipped, undecided (no outcome decided in a trial that ran its
    course), stopped (interrupted, timeout, failed or diverged: no outcome, not in the rate), not_ok
    (another status than ok or stopped), rate, ci_low, ci_high.
    """
    return _outcome_counts(trials, ["strategy", *split, "y0_m"])


def _outcome_counts(trials: pl.DataFrame, by: list[str]) -> pl.DataFrame:
    from climb.analyze.metrics import NOT_TRIALS
    from climb.analyze.pooling import sort_split, with_split_columns

    trials = trials.filter(~pl.col("status").is_in(list(NOT_TRIALS)))  # no trial: no count
    trials = with_split_columns(trials, by)
    g = (trials.group_by(*by)
         .agg(pl.len().alias("n_files"),
              pl.col("outcome").is_not_null().sum().alias("n_analysed"),
              (pl.col("outcome") == "climbed").sum().alias("climbed"),
              (pl.col("outcome") == "carried_back").sum().alias("carried_back"),
              (pl.col("outcome") == "slid").sum().alias("slid"),
              (pl.col("outcome") == "tipped").sum().alias("tipped"),
              (pl.col("outcome").is_null() & ~_stopped()).sum().alias("undecided"),
              _stopped().sum().alias("stopped"),
              (~pl.col("status").is_in(["ok", *_stopped_statuses()])).sum().alias("not_ok")))
    return _with_rates(sort_split(g, by))


def _stopped_statuses() -> list[str]:
    from climb.analyze.metrics import STOPPED_STATUSES

    return list(STOPPED_STATUSES)


def _stopped() -> pl.Expr:
    """Trials the recorder stopped before they ran their course (no outcome, counted apart)."""
    return pl.col("status").is_in(_stopped_statuses())


def _with_rates(g: pl.DataFrame) -> pl.DataFrame:
    ks = g.get_column("climbed").fill_null(0).to_list()
    ns = g.get_column("n_analysed").fill_null(0).to_list()
    cis = [wilson_interval(int(k), int(n)) for k, n in zip(ks, ns)]
    return g.with_columns(
        pl.Series("rate", [k / n if n else None for k, n in zip(ks, ns)], dtype=pl.Float64),
        pl.Series("ci_low", [c[0] for c in cis], dtype=pl.Float64),
        pl.Series("ci_high", [c[1] for c in cis], dtype=pl.Float64))


def strategy_totals(trials: pl.DataFrame, split: Sequence[str] = ()) -> pl.DataFrame:
    """Counts per strategy (and split field) over all offsets (the columns of
    `counts_table`, no y0_m)."""
    return _outcome_counts(trials, ["strategy", *split])


def failure_modes_table(trials: pl.DataFrame, split: Sequence[str] = ()) -> pl.DataFrame:
    """How the slid trials failed, per strategy (and split field)."""
    from climb.analyze.pooling import sort_split, with_split_columns

    by = ["strategy", *split, "failure_mode"]
    return sort_split(with_split_columns(trials, split).filter(pl.col("outcome") == "slid")
                      .group_by(by).agg(pl.len().alias("n")), by)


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
