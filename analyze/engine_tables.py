"""Engines side by side: the sweep report's section when ``physics.engine`` is swept.

Pure polars over the trials table (analyze/ columns). Every table has one column per
engine, so each row reads "pybullet vs MuJoCo" for the same setting:

1. success per one-at-a-time setting (each swept parameter at each value, the other
   parameters at the base config's value) and strategy, with 95 % Wilson intervals;
2. success per offset y0 at the base config;
3. time to climb (median and range of analyze's ``t_outcome_s`` over the climbed trials);
4. failure modes (analyze's ``failure_mode`` of the trials that did not climb);
5. mechanisms, per engine, strategy and outcome at the base config: median load on the
   sphere in the final window, sphere and robot travel, maximum tilt, motion switches and
   the share of time in each motion;
6. the motion mechanisms (analyze.motions, the table of ``motions.csv``) per engine at the
   base config: what each commanded motion did to P2, the yaw, the pivot, the load.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import combinations
from typing import Any

import polars as pl

from climb.analyze import motions
from climb.analyze.tables import (INDEX_FIELDS, STRATEGY, Y0, SweptDesign, fmt_rate, fmt_value,
                                  html_table, markdown_table, success_table, with_success)
from climb.analyze.stats import paired_cell, paired_difference_ci, wilson_interval
from climb.config import field_value

ENGINE = "physics.engine"
WORLD = "world"


def engine_order(present: list[str]) -> list[str]:
    """pybullet, mujoco, then any other engine alphabetically."""
    order = ["pybullet", "mujoco"]
    present = [e for e in present if e is not None]
    return [e for e in order if e in present] + sorted(e for e in present if e not in order)


def _engines(trials: pl.DataFrame) -> list[str]:
    return engine_order(trials[ENGINE].unique().to_list())


def parameter_slices(trials: pl.DataFrame, experiment: SweptDesign) -> list[tuple[str, Any, pl.DataFrame]]:
    """(field, value, rows) for every one-at-a-time setting; the base config first as ("base", "")."""
    fields = [f for f in experiment.swept_fields if f not in INDEX_FIELDS and f != ENGINE and f in trials.columns]
    base = trials
    for f in fields:
        base = base.filter(pl.col(f) == field_value(experiment.base, f))
    out: list[tuple[str, Any, pl.DataFrame]] = [("base config", "", base)]
    for f in fields:
        rows = trials
        for other in fields:
            if other != f:
                rows = rows.filter(pl.col(other) == field_value(experiment.base, other))
        for v in sorted(rows[f].unique().to_list()):
            if v == field_value(experiment.base, f):
                continue
            out.append((f, v, rows.filter(pl.col(f) == v)))
    return out


@dataclass(frozen=True)
class EngineAgreement:
    """Two engines on the same worlds (one setting and strategy): the paired 2x2 counts,
    agreement (share with the same outcome, Wilson) and A − B (Newcombe, paired)."""

    a: str
    b: str
    both: int
    only_a: int
    only_b: int
    neither: int
    unpaired: int
    """Trials of either engine without a counterpart (or repeating a world)."""

    @property
    def n(self) -> int:
        return self.both + self.only_a + self.only_b + self.neither

    @property
    def agreement(self) -> tuple[float | None, float, float]:
        same = self.both + self.neither
        lo, hi = wilson_interval(same, self.n)
        return (same / self.n if self.n else None), lo, hi

    @property
    def difference(self) -> tuple[float, float, float]:
        return paired_difference_ci(self.both, self.only_a, self.only_b, self.neither)

    def agreement_cell(self) -> str:
        if not self.n:
            return "–"
        same = self.both + self.neither
        _, lo, hi = self.agreement
        return f"{same}/{self.n} ({100 * same / self.n:.0f} %, CI {100 * lo:.0f}–{100 * hi:.0f} %)"

    def difference_cell(self) -> str:
        if not self.n:
            return "–"
        d, lo, hi = self.difference
        return f"{100 * d:+.0f} [{100 * lo:+.0f}, {100 * hi:+.0f}]"


def engine_agreement(rows: pl.DataFrame, a: str, b: str, pair_on: list[str]) -> EngineAgreement:
    """Pair the trials of engines `a` and `b` in `rows` on the fields `pair_on` (everything
    that makes a world the same: offset, seed, sampled world, ...); see `EngineAgreement`."""
    df = with_success(rows).filter(pl.col(ENGINE).is_in([a, b]))
    fields = [f for f in pair_on if f in df.columns]
    outcome: dict[str, dict[tuple, bool]] = {a: {}, b: {}}
    unpaired = 0
    cols = [df[f].to_list() for f in fields]
    for i, (e, ok) in enumerate(zip(df[ENGINE].to_list(), df["success"].to_list())):
        key = tuple(c[i] for c in cols)
        if key in outcome[e]:
            unpaired += 1
            continue
        outcome[e][key] = bool(ok)
    keys = set(outcome[a]) & set(outcome[b])
    unpaired += len(set(outcome[a]) ^ set(outcome[b]))
    cnt = {"both": 0, "only_a": 0, "only_b": 0, "neither": 0}
    for k in keys:
        cnt[paired_cell(outcome[a][k], outcome[b][k])] += 1
    return EngineAgreement(a, b, **cnt, unpaired=unpaired)


def _rate_cells(rows: pl.DataFrame, by: list[str], engines: list[str]) -> dict[tuple, dict[str, str]]:
    t = success_table(rows, by + [ENGINE])
    cells: dict[tuple, dict[str, str]] = {}
    for r in t.iter_rows(named=True):
        key = tuple(r[b] for b in by)
        cells.setdefault(key, {})[r[ENGINE]] = fmt_rate(r["k"], r["n"], r["ci_low"], r["ci_high"])
    return cells


def _fmt(v: float | None, digits: int = 2) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    return f"{v:.{digits}f}"


def engine_tables(trials: pl.DataFrame, experiment: SweptDesign) -> list[tuple[str, str, list[str], list[list[str]]]]:
    """(title, intro, header, rows) of every side-by-side table."""
    engines = _engines(trials)
    slices = parameter_slices(trials, experiment)
    tables = []
    # 1. success per setting, with the engines' paired agreement and difference
    pairs = list(combinations(engines, 2))
    pair_on = [f for f in experiment.swept_fields if f != ENGINE and f in trials.columns]
    if WORLD in trials.columns:
        pair_on.append(WORLD)
    header = ["setting", "strategy", *(f"{e}: climbed (95 % CI)" for e in engines)]
    for a, b in pairs:
        header += [f"{a} = {b}: same outcome (paired worlds)",
                   f"{a} − {b}: points (95 % Newcombe)"]
    rows = []
    unpaired_total = 0
    for f, v, sub in slices:
        for key, cells in sorted(_rate_cells(sub, [STRATEGY], engines).items()):
            row = [f if f == "base config" else f"{f} = {fmt_value(v)}", key[0],
                   *(cells.get(e, "–") for e in engines)]
            for a, b in pairs:
                ea = engine_agreement(sub.filter(pl.col(STRATEGY) == key[0]), a, b, pair_on)
                unpaired_total += ea.unpaired
                row += [ea.agreement_cell(), ea.difference_cell()]
            rows.append(row)
    intro = ("Each swept parameter at each value, the others at the base config's value; all "
             "offsets and seeds pooled. Paper (Fig. 9): baseline 3 of 9 offsets, strategy 9 of 9. "
             "Agreement: the share of paired worlds (same setting, strategy, offset and seed: "
             f"{', '.join(pair_on) or 'no other field'}) in which both engines give the same outcome; "
             "difference: the paired difference of climb rates with Newcombe's square-and-add interval.")
    if unpaired_total:
        intro += (f" {unpaired_total} trials have no counterpart in the other engine (or repeat a "
                  "world) and are in the rates but not in the paired columns.")
    tables.append(("Success per setting, engines side by side", intro, header, rows))
    base = slices[0][2]
    # 2. per offset at base
    by_offset = _rate_cells(base, [STRATEGY, Y0], engines)
    header = ["strategy", "y0 (m)", *engines]
    rows = [[k[0], f"{k[1]:+.4f}", *(by_offset[k].get(e, "–") for e in engines)]
            for k in sorted(by_offset)]
    tables.append(("Per offset (base config)", "Climbed / trials per initial offset y0.", header, rows))
    # 3. time to climb
    b = with_success(base)
    header = ["strategy", *(f"{e}: median (min–max) s, n" for e in engines)]
    rows = []
    for s in sorted(b[STRATEGY].unique().to_list()):
        row = [s]
        for e in engines:
            t = b.filter((pl.col(STRATEGY) == s) & (pl.col(ENGINE) == e) & pl.col("success"))["t_outcome_s"]
            t = t.drop_nulls()
            row.append("–" if t.len() == 0 else f"{t.median():.2f} ({t.min():.2f}–{t.max():.2f}), {t.len()}")
        rows.append(row)
    tables.append(("Time to climb (base config)",
                   "analyze's t_outcome_s over the trials that climbed.", header, rows))
    # 4. failure modes
    nf = b.filter(~pl.col("success")).with_columns(
        pl.coalesce(pl.col("failure_mode"), pl.col("outcome"), pl.lit("undecided")).alias("mode"))
    header = ["strategy", "failure mode", *engines]
    counts = nf.group_by([STRATEGY, "mode", ENGINE]).agg(pl.len().alias("n"))
    keys = sorted({(r[STRATEGY], r["mode"]) for r in counts.iter_rows(named=True)})
    lookup = {(r[STRATEGY], r["mode"], r[ENGINE]): r["n"] for r in counts.iter_rows(named=True)}
    rows = [[s, m, *(str(lookup.get((s, m, e), 0)) for e in engines)] for s, m in keys]
    tables.append(("Failure modes (base config)", "Trials that did not climb, by analyze's failure mode.",
                   header, rows))
    # 5. mechanisms
    header = ["engine", "strategy", "outcome", "n", "sphere load, final (N, median)", "sphere travel (m)",
              "robot travel (m)", "max tilt (deg)", "motion switches", "motion 1 / 2 / 3 share"]
    rows = []
    agg = (b.with_columns(pl.col("outcome").fill_null("undecided"))
           .group_by([ENGINE, STRATEGY, "outcome"])
           .agg(pl.len().alias("n"), pl.col("final_sphere_load_n").median().alias("load"),
                pl.col("sphere_travel_m").median().alias("st"), pl.col("robot_travel_m").median().alias("rt"),
                (pl.col("max_tilt_rad").median() * 180 / math.pi).alias("tilt"),
                pl.col("motion_switches").median().alias("sw"),
                pl.col("share_motion_1").mean().alias("m1"), pl.col("share_motion_2").mean().alias("m2"),
                pl.col("share_motion_3").mean().alias("m3"))
           .sort([ENGINE, STRATEGY, "outcome"]))
    for r in agg.iter_rows(named=True):
        rows.append([r[ENGINE], r[STRATEGY], r["outcome"], str(r["n"]), _fmt(r["load"], 1), _fmt(r["st"]),
                     _fmt(r["rt"]), _fmt(r["tilt"], 1), _fmt(r["sw"], 0),
                     f"{_fmt(r['m1'])} / {_fmt(r['m2'])} / {_fmt(r['m3'])}"])
    tables.append(("Mechanisms (base config)",
                   "Medians per engine, strategy and outcome (motion shares: means). Load on the "
                   "sphere: analyze's median robot–sphere normal force over the final window (the "
                   "robot weighs 191.6 N); travel: XY displacement first to last sample.", header, rows))
    # 6. motions per engine (analyze.motions), base config
    if "m1_n_steps" in base.columns:
        table = motions.motions_table(base, by=(ENGINE, "strategy"))
        if table.height:
            cols = list(motions.SUMMARY_COLUMNS)
            srows = motions.summary_rows(table.drop(ENGINE))
            engines_col = table[ENGINE].to_list()
            header = ["engine", *cols]
            rows = [[e, *("" if r.get(c) is None else str(r.get(c)) for c in cols)]
                    for e, r in zip(engines_col, srows)]
            tables.append(("Motion mechanisms per engine (base config; analyze.motions)",
                           "What each commanded motion did, pooled over the trials of each engine "
                           "and strategy (95 % cluster-bootstrap intervals, the trial as unit); "
                           "columns as in analyze's motions.csv.", header, rows))
    return tables


def engine_comparison(trials: pl.DataFrame, experiment: SweptDesign) -> tuple[str, str]:
    """(markdown, html) of the side-by-side section."""
    from html import escape

    md: list[str] = []
    html: list[str] = []
    for title, intro, header, rows in engine_tables(trials, experiment):
        md += [f"### {title}", intro, markdown_table(header, rows)]
        html += [f"<h3>{escape(title)}</h3>", f"<p>{escape(intro)}</p>", html_table(header, rows)]
    return "\n\n".join(md), "".join(html)
