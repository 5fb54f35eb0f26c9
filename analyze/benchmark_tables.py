"""The benchmark section of a sweep report: strategies compared on the same random worlds.

An experiment with a ``[random]`` table runs every sampled world with every strategy (a
paired design; `Experiment.worlds` says which world a trial belongs to, the trials
table's ``world`` column). Success = analyze's outcome ``climbed`` (`analyze.tables`).

The section gives, for the strategies of the experiment:

- per strategy: successes k/n with the 95 % Wilson interval;
- per pair (A, B), on the worlds both ran: the paired 2x2 counts (both climbed, only A,
  only B, neither), the difference of success rates A - B with Newcombe's (1998)
  square-and-add interval for paired proportions (`paired_difference_ci`), and the exact
  (binomial) McNemar test on the discordant worlds (`mcnemar_exact`);
- per strategy A (with three or more): A against "any of the others", the per-world best
  of all the other strategies (`versus_any_of_the_others`), with the same statistics;
- time to climb: the median ``t_outcome_s`` of the climbed trials per strategy, and per
  pair the median of the paired differences on the worlds both climbed;
- failure modes: per strategy, how the failures ended (analyze's outcome / failure mode);
- success binned by each sampled factor (quantile bins), one panel per factor, a line per
  strategy with its Wilson band: where each strategy wins.

A benchmark whose [grid] also lists fields other than the strategy (e.g.
``physics.engine``): a trial's *pairing key* is its world plus every such grid field
(`pair_fields`), so strategies pair only within the same world *and* the same engine;
the tables are given for every combination of the grid fields other than strategy, offset
and seed (`group_fields`: one table per engine), and, when the engine is such a field,
the engines' agreement per strategy on the same worlds. A trial that cannot be paired
(no world, or a second trial with the same key) is counted and named in the section,
never dropped silently.

The statistics are `analyze.stats`'s (`PairedCounts`); `benchmark_section` is the
sweep report's section of a [random] experiment.
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import combinations
from typing import Any

import polars as pl

from climb.analyze.context import ReportContext
from climb.analyze.document import Block, Figure, Paragraph, Section, Table
from climb.analyze.stats import PairedCounts, median, wilson_interval
from climb.analyze.tables import INDEX_FIELDS, STRATEGY, fmt_rate, fmt_value, with_success

WORLD = "world"
T_OUTCOME = "t_outcome_s"
N_BINS = 5
ANY = "any of "
"""`versus_any_of_the_others`' B: "any of " and the strategies it is the per-world best of."""


# ---------------------------------------------------------------- tables
@dataclass(frozen=True)
class PairResult:
    """Strategies A and B on the same worlds: the paired counts and their statistics."""

    a: str
    b: str
    counts: PairedCounts
    median_dt_s: float | None
    """Median of t_climb(A) - t_climb(B) over worlds both climbed (None if none)."""
    n_both_timed: int
    others: tuple[str, ...] = ()
    """For `versus_any_of_the_others`: the strategies B is the per-world best of."""

    @classmethod
    def of(cls, a: str, b: str, pairs: list[tuple[bool, bool]], dts: list[float],
           others: tuple[str, ...] = ()) -> "PairResult":
        return cls(a, b, PairedCounts.of(pairs), median(dts), len(dts), others)

    @property
    def both(self) -> int:
        return self.counts.both

    @property
    def only_a(self) -> int:
        return self.counts.only_a

    @property
    def only_b(self) -> int:
        return self.counts.only_b

    @property
    def neither(self) -> int:
        return self.counts.neither

    @property
    def n(self) -> int:
        return self.counts.n

    @property
    def diff(self) -> float:
        return self.counts.difference()[0]

    @property
    def ci_low(self) -> float:
        return self.counts.difference()[1]

    @property
    def ci_high(self) -> float:
        return self.counts.difference()[2]

    @property
    def p_mcnemar(self) -> float:
        return self.counts.mcnemar()


def strategies_in(trials: pl.DataFrame) -> list[str]:
    return list(dict.fromkeys(trials[STRATEGY].to_list()))


PairKey = tuple[Any, ...]


def success_by_world(trials: pl.DataFrame, pair_fields: Sequence[str] = ()
                     ) -> tuple[dict[str, dict[PairKey, tuple[bool, float | None]]], int, int]:
    """(strategy -> pairing key -> (climbed, t_outcome_s), trials without a world, trials
    whose key repeats). The key is (world, *pair_fields values); a repeated key keeps the
    first trial (the report says how many were not used)."""
    df = with_success(trials)
    fields = [f for f in pair_fields if f in df.columns]
    out: dict[str, dict[PairKey, tuple[bool, float | None]]] = {}
    t = df[T_OUTCOME].to_list() if T_OUTCOME in df.columns else [None] * df.height
    extra = [df[f].to_list() for f in fields]
    no_world = repeated = 0
    for i, (s, w, ok, tt) in enumerate(zip(df[STRATEGY].to_list(), df[WORLD].to_list(),
                                            df["success"].to_list(), t)):
        if w is None:
            no_world += 1
            continue
        key = (int(w), *(col[i] for col in extra))
        if key in out.setdefault(s, {}):
            repeated += 1
            continue
        out[s][key] = (bool(ok), tt)
    return out, no_world, repeated


def pair_results(trials: pl.DataFrame, strategies: list[str] | None = None,
                 pair_fields: Sequence[str] = ()) -> list[PairResult]:
    """Every pair of strategies on the pairing keys both ran (see module docstring)."""
    by, _, _ = success_by_world(trials, pair_fields)
    names = strategies or list(by)
    out = []
    for a, b in combinations(names, 2):
        worlds = sorted(set(by.get(a, {})) & set(by.get(b, {})), key=repr)
        pairs, dts = [], []
        for w in worlds:
            (sa, ta), (sb, tb) = by[a][w], by[b][w]
            pairs.append((sa, sb))
            if sa and sb and ta is not None and tb is not None:
                dts.append(ta - tb)
        out.append(PairResult.of(a, b, pairs, dts))
    return out


def versus_any_of_the_others(trials: pl.DataFrame, strategies: list[str] | None = None,
                             pair_fields: Sequence[str] = ()) -> list[PairResult]:
    """Each strategy A against the per-world best of all the others ("any of them": B
    climbs a world when at least one other strategy does, its time the fastest of those),
    on the pairing keys every strategy ran; none with fewer than three strategies."""
    by, _, _ = success_by_world(trials, pair_fields)
    names = strategies or list(by)
    if len(names) < 3:
        return []
    keys = sorted(set.intersection(*(set(by.get(s, {})) for s in names)), key=repr)
    out = []
    for a in names:
        others = [s for s in names if s != a]
        pairs, dts = [], []
        for k in keys:
            sa, ta = by[a][k]
            climbed = [by[o][k][1] for o in others if by[o][k][0]]
            sb = bool(climbed)
            pairs.append((sa, sb))
            times = [t for t in climbed if t is not None]
            if sa and sb and ta is not None and len(times) == len(climbed):
                dts.append(ta - min(times))
        out.append(PairResult.of(a, ANY + ", ".join(others), pairs, dts, tuple(others)))
    return out


def per_strategy(trials: pl.DataFrame) -> list[dict[str, Any]]:
    """Per strategy: n, k, rate, Wilson interval, median time to climb, failure counts."""
    df = with_success(trials)
    rows = []
    for s in strategies_in(df):
        sub = df.filter(pl.col(STRATEGY) == s)
        n, k = sub.height, int(sub["success"].sum())
        lo, hi = wilson_interval(k, n)
        times = sub.filter(pl.col("success"))[T_OUTCOME].to_list() if T_OUTCOME in sub.columns else []
        fails = sub.filter(~pl.col("success"))
        modes: dict[str, int] = {}
        for o, fm in zip(fails["outcome"].to_list(),
                         fails["failure_mode"].to_list() if "failure_mode" in fails.columns
                         else [None] * fails.height):
            key = (f"slid: {fm}" if o == "slid" and fm else (o or "undecided"))
            modes[key] = modes.get(key, 0) + 1
        rows.append({"strategy": s, "n": n, "k": k, "ci_low": lo, "ci_high": hi,
                     "median_t_climb_s": median(times), "failure_modes": modes})
    return rows


def binned_success(trials: pl.DataFrame, field: str, n_bins: int = N_BINS) -> pl.DataFrame:
    """Success per (strategy, quantile bin of `field`): bin, low, high, n, k, Wilson.
    A field with at most `n_bins` distinct values is binned by value."""
    df = with_success(trials).filter(pl.col(field).is_not_null())
    values = sorted(set(df[field].to_list()))
    if not values:
        return pl.DataFrame()
    if len(values) <= n_bins or not isinstance(values[0], (int, float)):
        edges = None
        df = df.with_columns(pl.col(field).map_elements(values.index, return_dtype=pl.Int64).alias("bin"))
        labels = {i: (v, v) for i, v in enumerate(values)}
    else:
        xs = sorted(df[field].to_list())
        edges = [xs[min(len(xs) - 1, round(i * (len(xs) - 1) / n_bins))] for i in range(n_bins + 1)]

        def which(v: float) -> int:
            for i in range(n_bins - 1):
                if v < edges[i + 1]:
                    return i
            return n_bins - 1

        df = df.with_columns(pl.col(field).map_elements(which, return_dtype=pl.Int64).alias("bin"))
        labels = {i: (edges[i], edges[i + 1]) for i in range(n_bins)}
    g = (df.group_by([STRATEGY, "bin"]).agg(pl.len().alias("n"),
                                            pl.col("success").sum().cast(pl.Int64).alias("k"))
         .sort([STRATEGY, "bin"]))
    cis = [wilson_interval(int(k), int(n)) for k, n in zip(g["k"], g["n"])]
    return g.with_columns(
        pl.Series("low", [labels[b][0] for b in g["bin"]]),
        pl.Series("high", [labels[b][1] for b in g["bin"]]),
        (pl.col("k") / pl.col("n")).alias("rate"),
        pl.Series("ci_low", [c[0] for c in cis], dtype=pl.Float64),
        pl.Series("ci_high", [c[1] for c in cis], dtype=pl.Float64))


MARKERS = ("o", "s", "^", "D", "v", "P")


def binned_figure(trials: pl.DataFrame, fields: list[str]) -> bytes:
    """PNG: one panel per sampled factor, success rate per quantile bin, a line per
    strategy in its colour (`climb.palette`) with its 95 % Wilson band. The strategies'
    points are spread a little along x (and each has its own marker), so that equal rates
    do not hide one line behind another; the legend sits below the panels."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from climb.palette import strategy_colours

    strategies = strategies_in(trials)
    colours = strategy_colours(strategies)
    cols = min(3, max(1, len(fields)))
    rows = math.ceil(len(fields) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.8 * cols, 2.9 * rows + 0.6), squeeze=False)
    for ax in axes.flat[len(fields):]:
        ax.axis("off")
    handles: dict[str, Any] = {}
    for ax, field in zip(axes.flat, fields):
        t = binned_success(trials, field)
        for j, s in enumerate(strategies):
            sub = t.filter(pl.col(STRATEGY) == s)
            if sub.height == 0:
                continue
            numeric = isinstance(sub["low"][0], (int, float))
            x = [(lo + hi) / 2 if numeric else i
                 for i, (lo, hi) in enumerate(zip(sub["low"], sub["high"]))]
            span = (max(x) - min(x)) / max(1, len(x) - 1) if len(x) > 1 else 1.0
            dodge = (j - (len(strategies) - 1) / 2) * 0.12 * span
            xs = [v + dodge for v in x]
            c = colours[s]
            (line,) = ax.plot(xs, sub["rate"].to_list(), marker=MARKERS[j % len(MARKERS)], ms=4,
                              lw=1.3, color=c)
            ax.fill_between(xs, sub["ci_low"].to_list(), sub["ci_high"].to_list(), color=c,
                            alpha=0.12, lw=0)
            handles[label(s)] = line
        ax.set_title(field, fontsize=9)
        ax.set_ylim(-0.05, 1.05)
        ax.tick_params(labelsize=8)
        ax.grid(alpha=0.3)
    for r in range(rows):
        axes[r][0].set_ylabel("success rate", fontsize=8)
    fig.suptitle("Success by sampled factor (quantile bins, 95 % Wilson bands)", fontsize=10)
    fig.legend(list(handles.values()), list(handles), loc="upper center",
               bbox_to_anchor=(0.5, 0.0), ncol=min(4, max(1, len(handles))), fontsize=8,
               frameon=False)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def label(strategy: str) -> str:
    from climb.strategies.registry import strategy_label

    return strategy_label(strategy)


def _pct(x: float) -> str:
    return f"{100 * x:+.1f}"


def _p(p: float) -> str:
    return f"{p:.2g}" if p >= 1e-4 else f"{p:.1e}"


def _strategy_and_pair_tables(trials: pl.DataFrame, pair_fields: Sequence[str]
                              ) -> tuple[Table, Table, list[str]]:
    strat_rows = per_strategy(trials)
    names = [r["strategy"] for r in strat_rows]
    pairs = pair_results(trials, names, pair_fields) + versus_any_of_the_others(trials, names, pair_fields)
    lines: list[str] = []
    h1 = ["strategy", "climbed (95 % Wilson)", "median time to climb (s)", "failures"]
    r1 = []
    for r in strat_rows:
        modes = ", ".join(f"{k} {v}" for k, v in sorted(r["failure_modes"].items(),
                                                         key=lambda kv: -kv[1])) or "–"
        t = r["median_t_climb_s"]
        r1.append([label(r["strategy"]), fmt_rate(r["k"], r["n"], r["ci_low"], r["ci_high"]),
                   "–" if t is None else f"{t:.2f}", modes])
        lines.append(f"  {label(r['strategy'])}: climbed {fmt_rate(r['k'], r['n'], r['ci_low'], r['ci_high'])}, "
                     f"median time to climb {'–' if t is None else f'{t:.2f} s'}")
    h2 = ["A vs B", "worlds", "both / only A / only B / neither", "A − B (points, 95 % CI)",
          "McNemar exact p", "median t_A − t_B (s), both climbed"]
    r2 = []
    for p in pairs:
        dt = "–" if p.median_dt_s is None else f"{p.median_dt_s:+.2f} (n = {p.n_both_timed})"
        b_label = ANY + ", ".join(map(label, p.others)) if p.others else label(p.b)
        r2.append([f"{label(p.a)} vs {b_label}", str(p.n), p.counts.cells(),
                   f"{_pct(p.diff)} [{_pct(p.ci_low)}, {_pct(p.ci_high)}]", _p(p.p_mcnemar), dt])
        lines.append(f"  {label(p.a)} - {b_label}: {_pct(p.diff)} points "
                     f"[{_pct(p.ci_low)}, {_pct(p.ci_high)}], McNemar p = {_p(p.p_mcnemar)}")
    return Table.of(h1, r1), Table.of(h2, r2), lines


def engine_agreement_rows(trials: pl.DataFrame, engine_field: str = "physics.engine",
                          pair_fields: Sequence[str] = ()) -> list[list[str]]:
    """Per strategy and pair of engines, on the worlds both engines ran (paired on the
    world and `pair_fields`, `analyze.engine_tables.pair_engines`): worlds, both / only A /
    only B / neither, the share with the same outcome (Wilson) and A − B (Newcombe)."""
    from climb.analyze.engine_tables import pair_engines
    from climb.analyze.pooling import engine_order

    engines = engine_order(trials[engine_field].drop_nulls().unique().to_list())
    on = [WORLD, *(f for f in pair_fields if f != engine_field)]
    rows = []
    for s in strategies_in(trials):
        sub = trials.filter(pl.col(STRATEGY) == s)
        for a, b in combinations(engines, 2):
            c = pair_engines(sub, a, b, on, required=(WORLD,), engine_field=engine_field).counts
            n, same = c.n, c.same
            lo, hi = c.agreement()
            est, dlo, dhi = c.difference()
            rows.append([label(s), f"{a} vs {b}", str(n), c.cells(),
                         "–" if not n else f"{same}/{n} ({100 * same / n:.0f} %, CI {100 * lo:.0f}–{100 * hi:.0f} %)",
                         f"{_pct(est)} [{_pct(dlo)}, {_pct(dhi)}]"])
    return rows


def _combos(trials: pl.DataFrame, group_fields: Sequence[str]) -> list[dict[str, Any]]:
    if not group_fields:
        return [{}]
    return trials.select(list(group_fields)).unique(maintain_order=True).to_dicts()


ENGINE_HEADER = ["strategy", "engines A vs B", "worlds", "both / only A / only B / neither",
                 "same outcome (95 % Wilson)", "A − B (points, 95 % Newcombe)"]


def benchmark_blocks(trials: pl.DataFrame, sampled_fields: Sequence[str], n_worlds: int,
                     group_fields: Sequence[str] = (), pair_fields: Sequence[str] | None = None
                     ) -> tuple[list[Block], list[str]]:
    """(blocks, summary lines) of the benchmark.

    group_fields: grid fields other than strategy, offset and seed (e.g. physics.engine):
    one pair of tables per combination of their values. pair_fields: the fields that,
    with the world, make a pairing key (default: `group_fields`)."""
    group_fields = [f for f in group_fields if f in trials.columns]
    pair_fields = list(group_fields) if pair_fields is None else [f for f in pair_fields if f in trials.columns]
    blocks: list[Block] = []
    lines: list[str] = []
    _, no_world, repeated = success_by_world(trials, pair_fields)
    combos = _combos(trials, group_fields)
    runs = (f"{n_worlds} sampled worlds" if len(combos) == 1 else
            f"{n_worlds} sampled worlds × {len(combos)} combinations of "
            f"{', '.join(group_fields)} (one table each)")
    per_s = trials.group_by(STRATEGY).agg(pl.len().alias("n"))["n"].to_list()
    intro = (f"{runs}; every world run with every strategy (paired within the same "
             f"{' and '.join(['world', *pair_fields])}); {max(per_s, default=0)} trials per strategy. "
             f"Success = analyze's outcome `climbed`. Paired intervals: Newcombe's square-and-add "
             f"method for paired proportions; p: exact McNemar test on the discordant worlds.")
    if no_world or repeated:
        intro += (f" Not paired (counted in the success tables, not in the paired ones): "
                  f"{no_world} trials without a world index, {repeated} trials repeating a "
                  f"pairing key already taken.")
    blocks.append(Paragraph(intro))
    for combo in combos:
        sub = trials
        for f, v in combo.items():
            sub = sub.filter(pl.col(f) == v) if v is not None else sub.filter(pl.col(f).is_null())
        t1, t2, sub_lines = _strategy_and_pair_tables(sub, pair_fields)
        if combo:
            title = ", ".join(f"{f} = {fmt_value(v)}" for f, v in combo.items())
            blocks.append(Section(title, (t1, t2)))
            lines.append(f" {title}:")
        else:
            blocks += [t1, t2]
        lines += sub_lines
    if "physics.engine" in group_fields:
        rows = engine_agreement_rows(trials, "physics.engine", pair_fields)
        blocks.append(Section("The engines on the same worlds", (Table.of(ENGINE_HEADER, rows),)))
        lines += [f"  {r[0]}, {r[1]}: same outcome {r[4]}, A - B {r[5]}" for r in rows]
    fields = [f for f in sampled_fields if f in trials.columns]
    if fields:
        blocks.append(Figure("benchmark-binned", binned_figure(trials, fields), "success by sampled factor"))
    return blocks, lines


def benchmark(ctx: ReportContext) -> tuple[list[Block], list[str]] | None:
    """The benchmark's blocks and summary lines, once per report; None unless the
    experiment has [random] worlds and is not an uncertainty experiment."""
    d = ctx.design
    if d is None or d.samples is None or d.uncertainty:
        return None
    grid = d.grid_fields
    n_worlds = d.samples or 0
    if d.stop is not None and WORLD in ctx.trials.columns:  # a [stop] design: the worlds it ran
        n_worlds = ctx.trials[WORLD].drop_nulls().n_unique()
    return ctx.once("benchmark", lambda: benchmark_blocks(
        ctx.trials, d.sampled_fields, n_worlds,
        group_fields=[f for f in grid if f not in INDEX_FIELDS],
        pair_fields=[f for f in grid if f != STRATEGY]))


def benchmark_section(trials: pl.DataFrame, ctx: ReportContext) -> Section | None:
    """The sweep report's section of a randomized benchmark."""
    made = benchmark(ctx)
    return None if made is None else Section("Benchmark: strategies on the same random worlds",
                                             tuple(made[0]))
