"""The verdict under the model's uncertainty: strategies over a prior of sampled models.

Input: the trials table of an uncertainty experiment (data/experiments/uncertainty.toml):
every sampled model (the ``world`` column, one draw of the parameters the paper does not
give) run with every strategy at the paper's nine offsets. Success = analyze's outcome
``climbed`` (an undecided trial counts as not climbed). The trials of one model share its
physics, so they are *clustered*: the nine offsets of a model are not nine independent
draws from the prior. Everything below treats the model as the unit.

A *model* is one sampled draw (``world``) in one combination of the [grid] fields other
than strategy, offset and seed (e.g. each engine, when ``physics.engine`` is listed in
[grid] rather than sampled); the *cluster* of every interval is the draw: the models of
one draw share its parameters.

Per strategy:

- **climb rate over the prior**: the share of its trials that climbed, pooled over the
  sampled models (with the same offsets in every model, the mean over models of each
  model's rate: the prior-averaged climb rate at the paper's offsets). 95 % interval:
  *cluster-robust Wilson* (`cluster_rate_ci`): Wilson's score interval with the effective
  sample size n_eff = p(1 - p) / V, V the cluster-robust (CR1, between-model) variance of
  the pooled rate, n_eff clipped to [models, trials] (between "each model is one
  observation" and "each trial is independent"; no spread between models at p = 0 or 1
  gives n_eff = models). It stays in [0, 1] and is not degenerate when every model climbs;
  a simulation test checks its coverage (tests/analyze/test_uncertainty.py);
- **difference to the baseline** (points, same models): Newcombe's square-and-add
  combination of the two cluster-robust intervals with the correlation of the two
  strategies' model rates across models (`paired_cluster_difference_ci`; the MOVER of Zou
  & Donner 2008, as Newcombe's method 10 for paired proportions), widened to at least the
  cluster-robust t interval of the paired difference (t with draws - 1 degrees of
  freedom): with few draws the estimated correlation alone would make it too narrow;
- **the paper's claim** in a model: the strategy climbs at more of the offsets than the
  baseline in that model (an offset counts as climbed when most of its trials there
  climbed; compared on the offsets both ran). The share of models in which it holds, with
  the Wilson interval (the models are independent draws from the prior). Beside it: the
  share in which the strategy climbs at every offset, and in which the model reproduces
  the paper's Fig. 9 (strategy at every offset, baseline at most three of nine).

The tables are pure functions of the trials DataFrame; `uncertainty_blocks` lays them out,
`uncertainty_section` is the sweep report's section.
Nothing is dropped silently: trials without a model index are counted and named.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from collections.abc import Mapping
from typing import Any, Sequence

import numpy as np
import polars as pl

from climb.analyze import paper_numbers as paper
from climb.analyze.context import ReportContext
from climb.analyze.document import Block, Bullets, Paragraph, Section, Table
from climb.analyze.stats import Z_95, wilson_interval, wilson_score
from climb.analyze.tables import INDEX_FIELDS, OUTCOME, STRATEGY, Y0
from climb.analyze.tables import SUCCESS as CLIMBED

WORLD = "world"
ENGINE = "physics.engine"
BASELINE = "baseline"
#: Paper, Fig. 9: without the strategy the robot climbed at 3 of the 9 offsets.
PAPER_BASELINE_OFFSETS = paper.OFFSETS_CLIMBED["baseline"]


# ---------------------------------------------------------------- pure statistics
@dataclass(frozen=True)
class RateCI:
    """A pooled rate over clusters with its 95 % interval (fractions)."""

    k: int
    n: int
    clusters: int
    rate: float
    low: float
    high: float
    n_eff: float
    """The effective sample size the interval used (clusters <= n_eff <= n)."""


def cluster_rate_ci(k: Sequence[float] | np.ndarray, n: Sequence[float] | np.ndarray,
                    z: float = Z_95) -> RateCI:
    """Pooled rate sum(k) / sum(n) over clusters (k_i successes of n_i trials in cluster i)
    and its cluster-robust Wilson interval (module docstring). Clusters with n_i = 0 are
    ignored; no trials -> rate 0, interval (0, 1)."""
    ka = np.asarray(k, dtype=float)
    na = np.asarray(n, dtype=float)
    if ka.shape != na.shape:
        raise ValueError("cluster_rate_ci: k and n must have the same length")
    if np.any(ka < 0) or np.any(ka > na):
        raise ValueError("cluster_rate_ci: need 0 <= k_i <= n_i")
    keep = na > 0
    ka, na = ka[keep], na[keep]
    m, total_n, total_k = len(na), float(na.sum()), float(ka.sum())
    if m == 0:
        return RateCI(0, 0, 0, 0.0, 0.0, 1.0, 0.0)
    p = total_k / total_n
    if m == 1:
        n_eff = 1.0  # one model: nothing is known about the spread between models
    else:
        v = m / (m - 1) * float(np.sum((ka - p * na) ** 2)) / total_n ** 2
        if v > 0:
            n_eff = p * (1 - p) / v
        else:  # no spread between models: at p = 0 or 1 one observation per model
            n_eff = float(m) if p in (0.0, 1.0) else total_n
        n_eff = min(max(n_eff, float(m)), total_n)
    lo, hi = wilson_score(p, n_eff, z)
    return RateCI(int(round(total_k)), int(round(total_n)), m, p, lo, hi, n_eff)


@dataclass(frozen=True)
class DifferenceCI:
    """Difference of two pooled rates on the same clusters, A - B, with its interval."""

    diff: float
    low: float
    high: float
    clusters: int
    correlation: float
    """Correlation of the two strategies' cluster rates across clusters (0 if undefined)."""


def paired_cluster_difference_ci(k_a: Sequence[float], k_b: Sequence[float],
                                 n_a: Sequence[float], n_b: Sequence[float],
                                 z: float = Z_95) -> DifferenceCI:
    """rate_A - rate_B over the same clusters (cluster i: k_a[i] of n_a[i] for A, k_b[i] of
    n_b[i] for B), with the square-and-add interval of the two cluster-robust Wilson
    intervals and their between-cluster correlation (module docstring)."""
    arrays = [np.asarray(x, dtype=float) for x in (k_a, k_b, n_a, n_b)]
    if len({a.shape for a in arrays}) != 1:
        raise ValueError("paired_cluster_difference_ci: all four inputs must have the same length")
    ka, kb, na, nb = arrays
    keep = (na > 0) & (nb > 0)
    ka, kb, na, nb = ka[keep], kb[keep], na[keep], nb[keep]
    if not len(na):
        return DifferenceCI(0.0, -1.0, 1.0, 0, 0.0)
    a, b = cluster_rate_ci(ka, na, z), cluster_rate_ci(kb, nb, z)
    r = 0.0
    if len(na) > 1:
        ra, rb = ka / na, kb / nb
        if ra.std() > 0 and rb.std() > 0:
            r = float(np.corrcoef(ra, rb)[0, 1])
    d = a.rate - b.rate
    da, db = a.rate - a.low, b.high - b.rate
    low = d - math.sqrt(max(0.0, da * da + db * db - 2 * r * da * db))
    ua, lb = a.high - a.rate, b.rate - b.low
    high = d + math.sqrt(max(0.0, ua * ua + lb * lb - 2 * r * ua * lb))
    m = len(na)
    if m > 1:  # and at least the small-sample cluster-robust t interval: few clusters make
        # the correlation r, and so the square-and-add width, unreliable
        total = float(na.sum())
        if np.allclose(na, nb):
            e = (ka - kb) - d * na
            v = m / (m - 1) * float(np.sum(e ** 2)) / total ** 2
            half = t_quantile_975(m - 1) * math.sqrt(v)
            low, high = min(low, d - half), max(high, d + half)
    return DifferenceCI(d, max(-1.0, low), min(1.0, high), len(na), r)


#: Two-sided 95 % quantiles of Student's t for 1-30 degrees of freedom.
_T975 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179,
         2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
         2.060, 2.056, 2.052, 2.048, 2.045, 2.042)


def t_quantile_975(df: int) -> float:
    """Student's t 97.5 % quantile (df >= 1; beyond 30 the normal 1.96 within 0.08)."""
    return _T975[df - 1] if df <= len(_T975) else Z_95 + 2.4 / df


# ---------------------------------------------------------------- tables
def _success(trials: pl.DataFrame) -> pl.DataFrame:
    from climb.errors import AnalyzeError

    for col in (STRATEGY, Y0, OUTCOME):
        if col not in trials.columns:
            raise AnalyzeError(f"trials table has no {col!r} column (an uncertainty report needs "
                               f"{STRATEGY}, {Y0}, {OUTCOME} and the model index {WORLD!r})")
    return trials.with_columns((pl.col(OUTCOME).fill_null("") == CLIMBED).alias("success"))


def model_key_columns(trials: pl.DataFrame, extra: Sequence[str] = ()) -> list[str]:
    """The columns that identify one sampled model: ``world`` plus any `extra` grid fields
    (a grid field other than strategy, offset and seed makes a different model)."""
    if WORLD not in trials.columns:
        from climb.errors import AnalyzeError

        raise AnalyzeError(f"trials table has no {WORLD!r} column: the uncertainty report pairs "
                           f"trials by sampled model (sweep/ adds it for a [random] experiment)")
    return [WORLD, *(c for c in extra if c in trials.columns and c != WORLD)]


def offset_table(trials: pl.DataFrame, keys: Sequence[str]) -> pl.DataFrame:
    """One row per (model, strategy, offset): n trials, k climbed, ``climbed`` (most of them
    climbed: k > n / 2)."""
    df = _success(trials).filter(pl.all_horizontal(pl.col(c).is_not_null() for c in keys))
    return (df.group_by([*keys, STRATEGY, Y0])
            .agg(pl.len().alias("n"), pl.col("success").sum().cast(pl.Int64).alias("k"))
            .with_columns((2 * pl.col("k") > pl.col("n")).alias("climbed"))
            .sort([*keys, STRATEGY, Y0]))


def model_table(trials: pl.DataFrame, keys: Sequence[str]) -> pl.DataFrame:
    """One row per (model, strategy): trials n, climbed k, offsets run and offsets climbed."""
    return (offset_table(trials, keys).group_by([*keys, STRATEGY])
            .agg(pl.col("n").sum().alias("n"), pl.col("k").sum().alias("k"),
                 pl.len().alias("offsets"), pl.col("climbed").sum().cast(pl.Int64).alias("offsets_climbed"))
            .sort([*keys, STRATEGY]))


def strategies_in(trials: pl.DataFrame, baseline: str = BASELINE) -> list[str]:
    """The strategies of the table, the baseline first, the others in order of appearance."""
    names = list(dict.fromkeys(trials[STRATEGY].drop_nulls().to_list()))
    return ([baseline] if baseline in names else []) + [s for s in names if s != baseline]


@dataclass(frozen=True)
class Claim:
    """Per model: does the strategy climb at more offsets than the baseline?"""

    models: int
    """Models in which both ran at least one common offset."""
    holds: int
    low: float
    high: float
    all_offsets: int
    """Models in which the strategy climbed at every offset of the model's grid."""
    fig9: int
    """Models reproducing Fig. 9: strategy at every offset, baseline at <= 3 of the offsets."""
    incomplete: int
    """Models in which the two strategies ran different sets of offsets."""


@dataclass(frozen=True)
class StrategyVerdict:
    strategy: str
    models: int
    """Models the strategy ran (a draw in each combination of the other grid fields)."""
    rate: RateCI
    """Pooled over the models; `rate.clusters` = the sampled draws."""
    vs_baseline: DifferenceCI | None
    claim: Claim | None


def _claim(offsets: pl.DataFrame, keys: Sequence[str], strategy: str, baseline: str) -> Claim:
    mine = offsets.filter(pl.col(STRATEGY) == strategy).select([*keys, Y0, pl.col("climbed").alias("s")])
    base = offsets.filter(pl.col(STRATEGY) == baseline).select([*keys, Y0, pl.col("climbed").alias("b")])
    both = mine.join(base, on=[*keys, Y0], how="full", coalesce=True)
    per = (both.group_by(list(keys))
           .agg(pl.col("s").is_not_null().sum().alias("n_s"), pl.col("b").is_not_null().sum().alias("n_b"),
                (pl.col("s").is_not_null() & pl.col("b").is_not_null()).sum().alias("n_common"),
                (pl.col("s").fill_null(False) & pl.col("b").is_not_null()).sum().alias("s_common"),
                (pl.col("b").fill_null(False) & pl.col("s").is_not_null()).sum().alias("b_common"),
                pl.col("s").fill_null(False).sum().alias("s_all"),
                pl.col("b").fill_null(False).sum().alias("b_all"), pl.len().alias("grid")))
    per = per.filter(pl.col("n_common") > 0)
    m = per.height
    holds = int((per["s_common"] > per["b_common"]).sum()) if m else 0
    # the interval: over the sampled draws (WORLD); with one model per draw this is
    # Wilson's interval on the models, with several (the engines of a [grid]) it is the
    # cluster-robust Wilson interval with the draw as the cluster
    by_draw = (per.with_columns((pl.col("s_common") > pl.col("b_common")).cast(pl.Int64).alias("h"))
               .group_by(WORLD).agg(pl.col("h").sum(), pl.len().alias("m")))
    if m and by_draw.height < m:
        ci = cluster_rate_ci(by_draw["h"].to_list(), by_draw["m"].to_list())
        lo, hi = ci.low, ci.high
    else:
        lo, hi = wilson_interval(holds, m)
    all_off = per.filter((pl.col("s_all") == pl.col("grid")) & (pl.col("n_s") == pl.col("grid")))
    fig9 = all_off.filter(pl.col("b_all") <= PAPER_BASELINE_OFFSETS)
    incomplete = int(((per["n_s"] != per["grid"]) | (per["n_b"] != per["grid"])).sum()) if m else 0
    return Claim(m, holds, lo, hi, all_off.height, fig9.height, incomplete)


def verdicts(trials: pl.DataFrame, keys: Sequence[str] | None = None,
             baseline: str = BASELINE) -> list[StrategyVerdict]:
    """Per strategy (baseline first): climb rate over the models with its cluster-robust
    interval, and for every other strategy its difference to the baseline and the claim."""
    keys = list(keys) if keys is not None else model_key_columns(trials)
    offsets = offset_table(trials, keys)
    models = model_table(trials, keys)
    out: list[StrategyVerdict] = []
    # the cluster is the sampled draw (WORLD): all its models (e.g. its engines, when the
    # engine is a [grid] field) share the draw's parameters
    draws = (models.group_by([WORLD, STRATEGY]).agg(pl.col("n").sum(), pl.col("k").sum())
             .sort([WORLD, STRATEGY]))
    by_s = {s: draws.filter(pl.col(STRATEGY) == s) for s in strategies_in(trials, baseline)}
    for s, rows in by_s.items():
        rate = cluster_rate_ci(rows["k"].to_list(), rows["n"].to_list())
        diff = claim = None
        if s != baseline and baseline in by_s:
            j = rows.join(by_s[baseline], on=[WORLD], suffix="_b")
            diff = paired_cluster_difference_ci(j["k"].to_list(), j["k_b"].to_list(),
                                                j["n"].to_list(), j["n_b"].to_list())
            claim = _claim(offsets, keys, s, baseline)
        n_models = models.filter(pl.col(STRATEGY) == s).height
        out.append(StrategyVerdict(s, n_models, rate, diff, claim))
    return out


def per_model_rows(trials: pl.DataFrame, keys: Sequence[str], sampled: Sequence[str],
                   baseline: str = BASELINE) -> tuple[list[str], list[dict[str, Any]]]:
    """(strategies, rows): one row per model with its sampled values and, per strategy, the
    offsets climbed out of the offsets run."""
    models = model_table(trials, keys)
    strategies = strategies_in(trials, baseline)
    sampled = [f for f in sampled if f in trials.columns and f not in keys]
    values = (trials.filter(pl.all_horizontal(pl.col(c).is_not_null() for c in keys))
              .group_by(list(keys)).agg(*(pl.col(f).first() for f in sampled)) if sampled
              else models.select(list(keys)).unique())
    cells = {(tuple(r[c] for c in keys), r[STRATEGY]): (r["offsets_climbed"], r["offsets"])
             for r in models.iter_rows(named=True)}
    rows = []
    for r in values.sort(list(keys)).iter_rows(named=True):
        key = tuple(r[c] for c in keys)
        rows.append({**{c: r[c] for c in keys}, **{f: r[f] for f in sampled},
                     **{s: cells.get((key, s)) for s in strategies}})
    return strategies, rows


def _bins(values: list[Any], n_bins: int) -> tuple[list[int], list[str]]:
    """Bin index per value and bin labels: by value for a choice (or few distinct values),
    else equal-count bins over the sorted values."""
    distinct = sorted(set(values), key=lambda v: (str(type(v)), v))
    numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in distinct)
    if not numeric or len(distinct) <= n_bins + 1:
        return [distinct.index(v) for v in values], [_fmt_value(v) for v in distinct]
    order = sorted(values)
    edges = [order[min(len(order) - 1, (i * len(order)) // n_bins)] for i in range(n_bins)] + [order[-1]]

    def which(v: float) -> int:
        for i in range(n_bins - 1, -1, -1):
            if v >= edges[i]:
                return i
        return 0

    labels = [f"{_fmt_value(edges[i])}–{_fmt_value(edges[i + 1])}" for i in range(n_bins)]
    return [which(v) for v in values], labels


def _fmt_value(v: Any) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def by_sampled_field(trials: pl.DataFrame, keys: Sequence[str], field: str,
                     baseline: str = BASELINE, n_bins: int = 3) -> list[dict[str, Any]]:
    """Per value (a choice) or equal-count bin (a number, `n_bins` bins over the models) of
    one sampled field: models, and per strategy climbed k / n trials and, for the
    non-baseline strategies, the models in which the claim holds. An engine's own field
    (``pybullet.*``, ``mujoco.*``, ...) counts only the models of that engine: the others
    draw it but never read it."""
    engine = field.split(".", 1)[0]
    if "." in field and ENGINE in trials.columns and engine in set(trials[ENGINE].drop_nulls().to_list()):
        trials = trials.filter(pl.col(ENGINE) == engine)
    strategies, rows = per_model_rows(trials, keys, [field], baseline)
    rows = [r for r in rows if r.get(field) is not None]
    if not rows:
        return []
    idx, labels = _bins([r[field] for r in rows], n_bins)
    models = model_table(trials, keys)
    kn = {(tuple(r[c] for c in keys), r[STRATEGY]): (r["k"], r["n"]) for r in models.iter_rows(named=True)}
    out = []
    for b, label in enumerate(labels):
        group = [r for r, i in zip(rows, idx) if i == b]
        if not group:
            continue
        entry: dict[str, Any] = {"field": field, "value": label, "models": len(group)}
        for s in strategies:
            found = [kn.get((tuple(r[c] for c in keys), s)) for r in group]
            ks = [x for x in found if x is not None]
            entry[s] = (sum(x[0] for x in ks), sum(x[1] for x in ks))
            if s != baseline and baseline in strategies:
                pairs = [(r[s], r[baseline]) for r in group if r.get(s) and r.get(baseline)]
                entry[f"{s}:claim"] = (sum(1 for a, b_ in pairs if a[0] > b_[0]), len(pairs))
        out.append(entry)
    return out


@dataclass(frozen=True)
class EnginePair:
    """Two engines on the same draws, offsets and seeds (one strategy): agreement (share of
    paired trials with the same outcome) and the difference of climb rates, both with
    intervals clustered by draw."""

    strategy: str
    a: str
    b: str
    agreement: RateCI
    difference: DifferenceCI


def engine_pairs(trials: pl.DataFrame, engine_field: str = "physics.engine",
                 baseline: str = BASELINE) -> list[EnginePair]:
    """Per strategy and pair of engines: the trials paired on (draw, offset, seed)
    (`analyze.engine_tables.pair_engines`; a stopped trial counts as not climbed here)."""
    from itertools import combinations

    from climb.analyze.engine_tables import pair_engines

    df = _success(trials).filter(pl.col(WORLD).is_not_null())
    on = [c for c in (WORLD, Y0, "seed") if c in df.columns]
    engines = list(dict.fromkeys(df[engine_field].drop_nulls().to_list()))
    out = []
    for s in strategies_in(df, baseline):
        sub = df.filter(pl.col(STRATEGY) == s)
        for a, b in combinations(engines, 2):
            p = pair_engines(sub, a, b, on, required=on, include_stopped=True, engine_field=engine_field)
            per: dict[Any, list[int]] = {}
            for key, sa, sb in p.pairs:
                n_same_ka_kb = per.setdefault(key[0], [0, 0, 0, 0])
                n_same_ka_kb[0] += 1
                n_same_ka_kb[1] += sa == sb
                n_same_ka_kb[2] += sa
                n_same_ka_kb[3] += sb
            draws = [per[w] for w in sorted(per)]
            n = [d[0] for d in draws]
            out.append(EnginePair(s, a, b, cluster_rate_ci([d[1] for d in draws], n),
                                  paired_cluster_difference_ci([d[2] for d in draws],
                                                               [d[3] for d in draws], n, n)))
    return out


# ---------------------------------------------------------------- rendering
def _pct(x: float) -> str:
    return f"{100 * x:.0f} %"


def _pts(x: float) -> str:
    return f"{100 * x:+.0f}"


def _label(strategy: str) -> str:
    try:
        from climb.strategies.registry import strategy_label
    except ImportError:  # pragma: no cover
        return strategy
    return strategy_label(strategy)


def _models(v: StrategyVerdict) -> str:
    if v.models == v.rate.clusters:
        return f"{v.models} models"
    return f"{v.models} models from {v.rate.clusters} sampled draws"


def headline_lines(vs: list[StrategyVerdict], baseline: str = BASELINE) -> list[str]:
    """One sentence per strategy, the report's lead."""
    lines = []
    for v in vs:
        r = v.rate
        s = (f"{_label(v.strategy)}: climbs in {_pct(r.rate)} of trials over the prior "
             f"(95 % CI {_pct(r.low)}–{_pct(r.high)}; {r.k}/{r.n} trials, {_models(v)})")
        if v.claim is not None and v.vs_baseline is not None:
            c, d = v.claim, v.vs_baseline
            s += (f"; {_pts(d.diff)} points vs {_label(baseline)} [{_pts(d.low)}, {_pts(d.high)}]; "
                  f"the paper's claim (more offsets than {_label(baseline)}) holds in {c.holds} of "
                  f"{c.models} models ({_pct(c.holds / c.models) if c.models else '–'}, "
                  f"95 % CI {_pct(c.low)}–{_pct(c.high)})")
        lines.append(s)
    return lines


METHOD = ("A model: one sampled draw of the parameters (in each combination of the other "
          "[grid] fields, if any). Trials are clustered by draw (the same physics for all "
          "offsets of a model, the same parameters for the models of a draw). Climb rate: "
          "pooled over the models, 95 % cluster-robust Wilson interval (Wilson's score "
          "interval on the effective sample size from the between-draw variance, between the "
          "number of draws and of trials). Difference to the baseline: square-and-add "
          "(Newcombe) combination of the two intervals with the correlation of the draws' "
          "rates. Claim: the strategy climbs at more offsets than the baseline in that model "
          "(an offset counts when most of its trials there climbed); share of models, with "
          "Wilson's interval over the draws (cluster-robust when a draw holds several models). "
          f"Fig. 9: the strategy at every offset and the baseline at most {PAPER_BASELINE_OFFSETS}.")


def uncertainty_blocks(trials: pl.DataFrame, sampled_fields: Sequence[str], *,
                       extra_keys: Sequence[str] = (), prior: Mapping[str, str] | None = None,
                       baseline: str = BASELINE) -> tuple[list[Block], list[StrategyVerdict]]:
    """(blocks, verdicts) of the uncertainty report: the verdict first (climb rate
    over the prior, difference to the baseline, share of models in which the paper's claim
    holds), then each model's offsets climbed, then the verdict per sampled field."""
    keys = model_key_columns(trials, extra_keys)
    dropped = trials.filter(pl.any_horizontal(pl.col(c).is_null() for c in keys)).height
    vs = verdicts(trials, keys, baseline)
    lead = headline_lines(vs, baseline)
    blocks: list[Block] = [
        Paragraph("The verdict over the prior (each line: one strategy over every sampled model "
                  "and the paper's offsets):", style="strong"),
        Bullets(tuple(lead))]
    method = METHOD + (f" {dropped} trials carry no model index and are left out of these tables."
                       if dropped else "")
    blocks.append(Paragraph(method))
    h1 = ["strategy", "models", "climbed, trials", "climb rate over the prior (95 % CI)",
          f"vs {_label(baseline)}, points (95 % CI)", "claim holds in (models, 95 % CI)",
          "climbs at every offset (models)", "reproduces Fig. 9 (models)"]
    r1 = []
    for v in vs:
        r, d, c = v.rate, v.vs_baseline, v.claim
        r1.append([_label(v.strategy), str(v.models), f"{r.k}/{r.n}",
                   f"{_pct(r.rate)} ({_pct(r.low)}–{_pct(r.high)})",
                   "–" if d is None else f"{_pts(d.diff)} ({_pts(d.low)} to {_pts(d.high)})",
                   "–" if c is None or not c.models else
                   f"{c.holds}/{c.models} = {_pct(c.holds / c.models)} ({_pct(c.low)}–{_pct(c.high)})",
                   "–" if c is None else f"{c.all_offsets}/{c.models}",
                   "–" if c is None else f"{c.fig9}/{c.models}"])
    blocks.append(Table.of(h1, r1))
    incomplete = [f"{_label(v.strategy)}: {v.claim.incomplete}" for v in vs
                  if v.claim is not None and v.claim.incomplete]
    if incomplete:
        blocks.append(Paragraph("Models in which a strategy and the baseline ran different offsets "
                                "(compared on the offsets both ran): " + ", ".join(incomplete) + "."))
    if prior:
        blocks.append(Paragraph("The prior: " + "; ".join(f"`{f}` {d}" for f, d in prior.items()) + "."))
    if "physics.engine" in keys:  # the engines on the same draws
        h = ["strategy", "engines A vs B", "paired trials", "same outcome (95 % CI)",
             "A − B, points (95 % CI)"]
        rows_e = [[_label(e.strategy), f"{e.a} vs {e.b}", str(e.agreement.n),
                   f"{e.agreement.k}/{e.agreement.n} = {_pct(e.agreement.rate)} "
                   f"({_pct(e.agreement.low)}–{_pct(e.agreement.high)})",
                   f"{_pts(e.difference.diff)} ({_pts(e.difference.low)} to {_pts(e.difference.high)})"]
                  for e in engine_pairs(trials)]
        note = ("Each draw's trials in one engine paired with the same draw, offset and seed in the "
                "other; intervals clustered by draw (cluster-robust Wilson; square-and-add).")
        blocks.append(Section("The engines on the same draws", (Paragraph(note), Table.of(h, rows_e))))
    # each model
    strategies, rows = per_model_rows(trials, keys, sampled_fields, baseline)
    shown = [f for f in sampled_fields if f in trials.columns and f not in keys]
    h2 = [*keys, *shown, *(f"{_label(s)}: offsets climbed" for s in strategies)]
    r2 = [[*(_fmt_value(r[c]) for c in keys), *(_fmt_value(r[f]) for f in shown),
           *("–" if r[s] is None else f"{r[s][0]}/{r[s][1]}" for s in strategies)] for r in rows]
    blocks.append(Section("Each sampled model: offsets climbed per strategy", (Table.of(h2, r2),)))
    # per sampled field
    others = [s for s in strategies if s != baseline]
    h3 = ["sampled field", "value / bin", "models",
          *(f"{_label(s)}: climbed" for s in strategies),
          *(f"{_label(s)}: claim holds" for s in others if baseline in strategies)]
    r3 = []
    for f in [*(k for k in keys if k != WORLD), *shown]:
        for e in by_sampled_field(trials, keys, f, baseline):
            cells = [f, e["value"], str(e["models"])]
            for s in strategies:
                k, n = e[s]
                cells.append(f"{k}/{n} ({_pct(k / n)})" if n else "–")
            for s in others:
                if f"{s}:claim" in e:
                    h, m = e[f"{s}:claim"]
                    cells.append(f"{h}/{m}")
            r3.append(cells)
    if r3:
        blocks.append(Section("The verdict per sampled field (values, or three equal-count bins "
                              "of the models)", (Table.of(h3, r3),)))
    return blocks, vs


def uncertainty(ctx: ReportContext) -> tuple[list[Block], list[StrategyVerdict]] | None:
    """The uncertainty report's blocks and verdicts, once per report; None unless the
    experiment is an uncertainty experiment."""
    d = ctx.design
    if d is None or not d.uncertainty:
        return None
    extra = list(dict.fromkeys(f for g in d.grids for f in g if f not in INDEX_FIELDS))
    return ctx.once("uncertainty", lambda: uncertainty_blocks(
        ctx.trials, d.sampled_fields, extra_keys=extra, prior=d.prior))


def uncertainty_section(trials: pl.DataFrame, ctx: ReportContext) -> Section | None:
    """The sweep report's section of an uncertainty experiment."""
    made = uncertainty(ctx)
    return None if made is None else Section("The verdict under the model's uncertainty",
                                             tuple(made[0]))
