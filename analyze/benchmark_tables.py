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
- time to climb: the median ``t_outcome_s`` of the climbed trials per strategy, and per
  pair the median of the paired differences on the worlds both climbed;
- failure modes: per strategy, how the failures ended (analyze's outcome / failure mode);
- success binned by each sampled factor (quantile bins), one panel per factor, a line per
  strategy with its Wilson band: where each strategy wins.

The statistics are `analyze.stats`'s pure functions on counts.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass
from itertools import combinations
from typing import Any

import polars as pl

from climb.analyze.stats import mcnemar_exact, median, paired_difference_ci, wilson_interval
from climb.analyze.tables import STRATEGY, fmt_rate, html_table, markdown_table, with_success

WORLD = "world"
T_OUTCOME = "t_outcome_s"
N_BINS = 5


# ---------------------------------------------------------------- tables
@dataclass(frozen=True)
class PairResult:
    a: str
    b: str
    both: int
    only_a: int
    only_b: int
    neither: int
    diff: float
    ci_low: float
    ci_high: float
    p_mcnemar: float
    median_dt_s: float | None
    """Median of t_climb(A) - t_climb(B) over worlds both climbed (None if none)."""
    n_both_timed: int

    @property
    def n(self) -> int:
        return self.both + self.only_a + self.only_b + self.neither


def strategies_in(trials: pl.DataFrame) -> list[str]:
    return list(dict.fromkeys(trials[STRATEGY].to_list()))


def success_by_world(trials: pl.DataFrame) -> dict[str, dict[int, tuple[bool, float | None]]]:
    """strategy -> world -> (climbed, t_outcome_s)."""
    df = with_success(trials)
    out: dict[str, dict[int, tuple[bool, float | None]]] = {}
    t = df[T_OUTCOME].to_list() if T_OUTCOME in df.columns else [None] * df.height
    for s, w, ok, tt in zip(df[STRATEGY].to_list(), df[WORLD].to_list(), df["success"].to_list(), t):
        if w is None:
            continue
        out.setdefault(s, {})[int(w)] = (bool(ok), tt)
    return out


def pair_results(trials: pl.DataFrame, strategies: list[str] | None = None) -> list[PairResult]:
    """Every pair of strategies on the worlds both ran (see module docstring)."""
    by = success_by_world(trials)
    names = strategies or list(by)
    out = []
    for a, b in combinations(names, 2):
        worlds = sorted(set(by.get(a, {})) & set(by.get(b, {})))
        cnt = {"both": 0, "only_a": 0, "only_b": 0, "neither": 0}
        dts = []
        for w in worlds:
            (sa, ta), (sb, tb) = by[a][w], by[b][w]
            key = "both" if sa and sb else "only_a" if sa else "only_b" if sb else "neither"
            cnt[key] += 1
            if sa and sb and ta is not None and tb is not None:
                dts.append(ta - tb)
        est, lo, hi = paired_difference_ci(**cnt)
        out.append(PairResult(a, b, **cnt, diff=est, ci_low=lo, ci_high=hi,
                              p_mcnemar=mcnemar_exact(cnt["only_a"], cnt["only_b"]),
                              median_dt_s=median(dts), n_both_timed=len(dts)))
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


def binned_figure(trials: pl.DataFrame, fields: list[str]) -> bytes:
    """PNG: one panel per sampled factor, success rate per quantile bin, a line per
    strategy with its 95 % Wilson band."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    strategies = strategies_in(trials)
    cols = min(4, max(1, len(fields)))
    rows = math.ceil(len(fields) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.4 * cols, 2.8 * rows), squeeze=False)
    for ax in axes.flat[len(fields):]:
        ax.axis("off")
    for ax, field in zip(axes.flat, fields):
        t = binned_success(trials, field)
        for s in strategies:
            sub = t.filter(pl.col(STRATEGY) == s)
            if sub.height == 0:
                continue
            x = [(lo + hi) / 2 if isinstance(lo, (int, float)) else i
                 for i, (lo, hi) in enumerate(zip(sub["low"], sub["high"]))]
            ax.plot(x, sub["rate"].to_list(), marker="o", label=label(s))
            ax.fill_between(x, sub["ci_low"].to_list(), sub["ci_high"].to_list(), alpha=0.15)
        ax.set_title(field, fontsize=9)
        ax.set_ylim(0, 1)
        ax.tick_params(labelsize=8)
        ax.grid(alpha=0.3)
    axes.flat[0].set_ylabel("success rate")
    axes.flat[0].legend(fontsize=7, loc="lower left")
    fig.suptitle("Success by sampled factor (quantile bins, 95 % Wilson bands)", fontsize=10)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    return buf.getvalue()


def label(strategy: str) -> str:
    from climb.strategy import strategy_label

    return strategy_label(strategy)


def _pct(x: float) -> str:
    return f"{100 * x:+.1f}"


def _p(p: float) -> str:
    return f"{p:.2g}" if p >= 1e-4 else f"{p:.1e}"


def benchmark_section(trials: pl.DataFrame, sampled_fields: list[str], n_worlds: int,
                      header: str = "") -> tuple[str, str, dict[str, bytes], list[str]]:
    """(markdown, html with <!--fig:NAME-->, figures, summary lines) of the benchmark."""
    strat_rows = per_strategy(trials)
    pairs = pair_results(trials, [r["strategy"] for r in strat_rows])
    md: list[str] = [header, ""] if header else []
    html: list[str] = [f"<p>{header}</p>"] if header else []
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
        r2.append([f"{label(p.a)} vs {label(p.b)}", str(p.n),
                   f"{p.both} / {p.only_a} / {p.only_b} / {p.neither}",
                   f"{_pct(p.diff)} [{_pct(p.ci_low)}, {_pct(p.ci_high)}]", _p(p.p_mcnemar), dt])
        lines.append(f"  {label(p.a)} - {label(p.b)}: {_pct(p.diff)} points "
                     f"[{_pct(p.ci_low)}, {_pct(p.ci_high)}], McNemar p = {_p(p.p_mcnemar)}")
    intro = (f"{n_worlds} sampled worlds, each run with every strategy (paired). Success = "
             f"analyze's outcome `climbed`. Paired intervals: Newcombe's square-and-add method "
             f"for paired proportions; p: exact McNemar test on the discordant worlds.")
    md += [intro, "", markdown_table(h1, r1), "", markdown_table(h2, r2), ""]
    html += [f"<p>{intro}</p>", html_table(h1, r1), html_table(h2, r2)]
    figures: dict[str, bytes] = {}
    fields = [f for f in sampled_fields if f in trials.columns]
    if fields:
        figures["benchmark-binned"] = binned_figure(trials, fields)
        md += ["![success by sampled factor](figures/benchmark-binned.png)", ""]
        html += ["<!--fig:benchmark-binned-->"]
    return "\n".join(md), "".join(html), figures, lines
