"""Which fields vary between the analysed trials, and which of them split the report's
tables: a report never pools trials that differ without saying so.

Compared are the trials' recorded resolved configs (every config field is a column of
the trials table, `analyze.metrics.CONFIG_COLUMNS`), besides the fields that index a
trial (strategy, offset, seed). The engine splits the tables whenever it varies; then
every other varying field in the config's order, while each has at most
`MAX_SPLIT_VALUES` values, was not drawn at random and the groups stay at most
`MAX_GROUPS`. A field whose value is fixed within every group (the slope of a scenario
when the scenario splits) is not pooled; every other varying field is, and the
report's verdict line names it (`Pooling.sentence`).

Pure polars on the trials DataFrame.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, cast

import polars as pl

ENGINE = "physics.engine"
#: The fields that index a trial (each table has its own column or rows for them).
INDEX_FIELDS = ("control.strategy", "start.y0_m", "seed")
MAX_SPLIT_VALUES = 6
MAX_GROUPS = 6


def config_columns(trials: pl.DataFrame) -> list[str]:
    """The config fields among the trials' columns, the engine first."""
    from climb.analyze.metrics import CONFIG_COLUMNS

    cols = [c for c in CONFIG_COLUMNS if c in trials.columns and c not in INDEX_FIELDS]
    return sorted(cols, key=lambda c: c != ENGINE)


def engine_order(present: Sequence[str | None]) -> list[str]:
    """The registry's order (`climb.engines.ENGINES`: pybullet, mujoco, ode), then any
    other engine alphabetically."""
    from climb.engines import ENGINES

    order = list(ENGINES)
    names = [e for e in present if e is not None]
    return [e for e in order if e in names] + sorted(e for e in set(names) if e not in order)


def _values(trials: pl.DataFrame, field: str) -> list[Any]:
    col = trials.get_column(field)
    if field == ENGINE:  # a recording from before physics.engine existed: pybullet
        return engine_order(col.fill_null("pybullet").unique().to_list())
    return sorted(col.drop_nulls().unique().to_list(), key=lambda v: (str(type(v)), v))


def varying_fields(trials: pl.DataFrame) -> dict[str, list[Any]]:
    """field -> its distinct recorded values, for every config field with more than one."""
    out: dict[str, list[Any]] = {}
    for f in config_columns(trials):
        vals = _values(trials, f)
        if len(vals) > 1:
            out[f] = vals
    return out


@dataclass(frozen=True)
class Pooling:
    """How the tables treat the fields that vary: `split` (a column of their own, one
    group per combination, the engine first) or `pooled` (field, number of values)."""

    split: tuple[str, ...] = ()
    pooled: tuple[tuple[str, int], ...] = ()
    values: tuple[tuple[str, tuple[Any, ...]], ...] = ()
    """Each split field's values."""

    def groups(self, trials: pl.DataFrame) -> list[tuple[str, pl.DataFrame]]:
        """(label, trials) per combination of the split fields' values, in order; one
        ("", trials) when nothing splits."""
        if not self.split:
            return [("", trials)]
        from itertools import product

        view = with_split_columns(trials, self.split)
        out = []
        # a file without a config (not a trial, unreadable) has nulls: a group of its own
        values = [(*vals, *((None,) if view.get_column(f).null_count() else ()))
                  for f, vals in self.values]
        for combo in product(*values):
            key = dict(zip(self.split, combo))
            sub = view
            for f, v in key.items():
                sub = sub.filter(pl.col(f).is_null() if v is None else pl.col(f) == v)
            if sub.height:
                out.append((group_label(key), sub))
        return out

    def sentence(self) -> str:
        """What the tables split and pool ("" when nothing varies)."""
        parts = []
        if self.split:
            parts.append("tables split by " + "; ".join(
                f"{f} ({', '.join(_fmt(v) for v in vals)})" for f, vals in self.values))
        if self.pooled:
            parts.append("they pool over " + ", ".join(f"{f} ({n} values)" for f, n in self.pooled))
        return "; ".join(parts)


def _fmt(v: Any) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def group_label(key: dict[str, Any]) -> str:
    """``physics.engine = mujoco, scenario = log-30deg``."""
    return ", ".join(f"{f} = {'(not recorded)' if v is None else _fmt(v)}" for f, v in key.items())


def with_split_columns(trials: pl.DataFrame, split: Sequence[str]) -> pl.DataFrame:
    """The engine column with an old recording's null as pybullet (its engine)."""
    if ENGINE in split and ENGINE in trials.columns:
        return trials.with_columns(pl.col(ENGINE).fill_null("pybullet"))
    return trials


def pooling(trials: pl.DataFrame, sampled: Sequence[str] = ()) -> Pooling:
    """Which varying fields split the tables and which are pooled (module docstring).
    sampled: fields drawn at random (a [random] experiment): never split."""
    varying = varying_fields(trials)
    view = with_split_columns(trials, [ENGINE])
    split: list[str] = []
    for f, vals in varying.items():
        if f != ENGINE and (f in sampled or len(vals) > MAX_SPLIT_VALUES):
            continue
        n = view.select([*split, f]).unique().height
        if f == ENGINE or n <= MAX_GROUPS:
            split.append(f)
    pooled = []
    for f, vals in varying.items():
        if f in split:
            continue
        within = (view.filter(pl.col(f).is_not_null()).group_by(split).agg(pl.col(f).n_unique())
                  if split else view.select(pl.col(f).drop_nulls().n_unique()))
        if within.height and int(cast(int, within.get_column(f).max() or 0)) > 1:
            pooled.append((f, len(vals)))
    return Pooling(tuple(split), tuple(pooled), tuple((f, tuple(varying[f])) for f in split))


def sort_split(df: pl.DataFrame, by: Sequence[str]) -> pl.DataFrame:
    """`df` sorted by the columns `by` (nulls last), the engine in `engine_order`."""
    by = [c for c in by if c in df.columns]
    if ENGINE not in by or df.height == 0:
        return df.sort(by, nulls_last=True) if by else df
    rank = (pl.when(pl.col(ENGINE) == "pybullet").then(0).when(pl.col(ENGINE) == "mujoco").then(1)
            .otherwise(2).alias("__engine_rank"))
    keys = [k for c in by for k in (("__engine_rank", c) if c == ENGINE else (c,))]
    return df.with_columns(rank).sort(keys, nulls_last=True).drop("__engine_rank")
