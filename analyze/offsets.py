"""What of a report applies to which trials: whether the paper's grid was run (the
paper-only sections need it), the Fig. 11 trial, sampled offsets binned for tables and
figures, and the one-sentence verdict that opens a paper comparison.

Pure functions of the trials DataFrame (`analyze.batch.analyze_paths`' columns).
"""

from __future__ import annotations

from typing import Any, Sequence

import polars as pl

from climb.config import PAPER_Y0_M

#: The paper's two methods: without the strategy (baseline) and with it (fa, Fig. 7).
PAPER_STRATEGIES = ("baseline", "fa")
#: An offset column with more distinct values than this is binned (a sampled field).
MAX_DISTINCT_OFFSETS = 12
OFFSET_BINS = 6


def paper_world(trials: pl.DataFrame) -> pl.DataFrame:
    """The trials in the paper's world: one sphere on level ground."""
    out = trials
    if "n_obstacles" in out.columns:
        out = out.filter(pl.col("n_obstacles").fill_null(1) <= 1)
    if "ground.slope_deg" in out.columns:
        out = out.filter(pl.col("ground.slope_deg").fill_null(0.0) == 0.0)
    return out


def paper_offsets_run(trials: pl.DataFrame, strategy: str) -> int:
    """How many of the paper's nine offsets have a `strategy` trial in the paper's world."""
    if trials.height == 0 or "y0_m" not in trials.columns:
        return 0
    sub = paper_world(trials).filter(pl.col("strategy") == strategy)
    seen = {round(float(v), 6) for v in sub.get_column("y0_m").drop_nulls().to_list()}
    return len(seen & {round(v, 6) for v in PAPER_Y0_M})


def covers_paper_grid(trials: pl.DataFrame) -> bool:
    """The paper's Fig. 9 grid was run: baseline and fa at all nine offsets, paper world.
    Only then do the report's paper-only sections (Fig. 9 against the paper, the
    agreement table's Fig. 9 rows, the paper panel) appear."""
    return all(paper_offsets_run(trials, s) == len(PAPER_Y0_M) for s in PAPER_STRATEGIES)


def offset_bins(values: Sequence[float], max_distinct: int = MAX_DISTINCT_OFFSETS,
                n_bins: int = OFFSET_BINS) -> list[tuple[float, float]] | None:
    """Equal-width bins (low, high) over the values' range when there are more than
    `max_distinct` distinct values (sampled offsets); None when each value is its own
    row (a grid)."""
    distinct = sorted({round(float(v), 6) for v in values if v is not None})
    if len(distinct) <= max_distinct:
        return None
    lo, hi = distinct[0], distinct[-1]
    step = (hi - lo) / n_bins
    return [(lo + i * step, lo + (i + 1) * step) for i in range(n_bins)]


def bin_label(low: float, high: float) -> str:
    return f"[{low:+.3f}, {high:+.3f}]"


def with_offset_bins(trials: pl.DataFrame, column: str = "y0_m",
                     force: bool = False) -> tuple[pl.DataFrame, bool]:
    """(`trials` with `column` replaced by its bin's label when the values are sampled
    (more than `MAX_DISTINCT_OFFSETS` distinct, or `force`: the experiment drew them),
    whether it was binned). The last bin is closed on both ends."""
    if column not in trials.columns:
        return trials, False
    values = trials.get_column(column).to_list()
    bins = offset_bins(values, max_distinct=1 if force else MAX_DISTINCT_OFFSETS)
    if bins is None:
        return trials, False
    edges = [b[1] for b in bins[:-1]]
    labels = [bin_label(*b) for b in bins]

    def which(v: float | None) -> str | None:
        if v is None:
            return None
        i = sum(1 for e in edges if v >= e)
        return labels[i]

    return trials.with_columns(pl.col(column).map_elements(which, return_dtype=pl.String)
                               .alias(column)), True


def verdict_sentence(rows: Sequence[dict[str, Any]]) -> str:
    """One sentence from the agreement table's rows (item, paper, ours, verdict): how many
    of the paper's findings this run reproduces, and which it does not."""
    judged = [r for r in rows if r.get("verdict") in ("agrees", "disagrees")]
    if not judged:
        return "Verdict: these trials do not test any of the paper's findings."
    agree = [r["item"] for r in judged if r["verdict"] == "agrees"]
    disagree = [r["item"] for r in judged if r["verdict"] == "disagrees"]
    n = len(judged)
    if not disagree:
        return f"Verdict: this run reproduces all {n} of the paper's findings it tests."
    if not agree:
        return (f"Verdict: this run reproduces none of the {n} paper findings it tests "
                f"(the table says where it disagrees).")
    return (f"Verdict: this run reproduces {len(agree)} of the {n} paper findings it tests "
            f"({'; '.join(agree)}) and disagrees on the other {len(disagree)} (table below).")
