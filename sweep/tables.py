"""Success-rate tables from a trials DataFrame (one row per trial, analyze/ columns).

Pure polars: a trial succeeded when analyze classified it ``climbed`` (column
`OUTCOME`); the recorder's own opinion is never used. A trial the recorder stopped
(status interrupted / timeout / failed) has no outcome and is in no rate: it is counted
in its own column (`success_table`'s ``stopped``). Every rate carries its 95 %
Wilson interval (`ci_low`, `ci_high`, fractions).
"""

from __future__ import annotations

import polars as pl

from climb.sweep.stats import wilson_interval

OUTCOME = "outcome"
SUCCESS = "climbed"
STRATEGY = "control.strategy"
Y0 = "start.y0_m"
SEED = "seed"


def stopped_mask(df: pl.DataFrame) -> pl.Expr:
    """Rows of trials the recorder stopped (status interrupted / timeout / failed: no
    outcome; analyze/metrics.py STOPPED_STATUSES)."""
    from climb.analyze.metrics import STOPPED_STATUSES

    if "status" not in df.columns:
        return pl.lit(False)
    return pl.col("status").is_in(list(STOPPED_STATUSES)).fill_null(False)


def with_success(df: pl.DataFrame, *, include_stopped: bool = False) -> pl.DataFrame:
    """Add boolean `success` (analyze's outcome == climbed; undecided counts as not).
    Trials the recorder stopped (`stopped_mask`) are left out unless `include_stopped`:
    they have no outcome, so they count neither as successes nor as failures."""
    if OUTCOME not in df.columns:
        from climb.errors import SweepError
        raise SweepError(f"trials table has no {OUTCOME!r} column (analyze/ classifies "
                         f"outcomes); columns: {', '.join(df.columns[:12])}...")
    if not include_stopped:
        df = df.filter(~stopped_mask(df))
    return df.with_columns((pl.col(OUTCOME).fill_null("") == SUCCESS).alias("success"))


def success_table(df: pl.DataFrame, by: list[str]) -> pl.DataFrame:
    """One row per group of `by`: n, k (successes), rate, ci_low, ci_high, stopped (trials
    the recorder stopped, not in n); sorted by `by`."""
    flagged = df.with_columns(stopped_mask(df).alias("_stopped"))
    stopped = (flagged.group_by(by).agg(pl.col("_stopped").sum().cast(pl.Int64).alias("stopped")))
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


def markdown_table(header: list[str], rows: list[list[str]]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(out)


def html_table(header: list[str], rows: list[list[str]]) -> str:
    from html import escape

    head = "".join(f"<th>{escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{escape(c)}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"
