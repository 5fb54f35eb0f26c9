"""Sampled offsets binned for the report's tables and Fig. 9: a grid's offsets each have
their row, drawn ones (more than `MAX_DISTINCT_OFFSETS`, or a [random] y0) fall into
`OFFSET_BINS` equal-width ranges.

Pure functions of the trials DataFrame (`analyze.batch.analyze_paths`' columns).
"""

from __future__ import annotations

from typing import Sequence

import polars as pl

#: An offset column with more distinct values than this is binned (a sampled field).
MAX_DISTINCT_OFFSETS = 12
OFFSET_BINS = 6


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
