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

`pair_engines` pairs two engines' trials on the same world; every engines-on-the-same-
worlds comparison of the reports (this section, the benchmark's, the uncertainty
report's) is computed by it. `engine_section` is the sweep report's section.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import combinations
from typing import Any

import polars as pl

from climb.analyze import motions
from climb.analyze import paper_numbers as paper
from climb.analyze.context import ReportContext
from climb.analyze.document import Paragraph, Section, Table
from climb.analyze.pooling import engine_order
from climb.analyze.stats import PairedCounts
from climb.analyze.tables import (INDEX_FIELDS, STRATEGY, Y0, SweptDesign, fmt_rate, fmt_value,
                                  success_table, with_success)
from climb.config import field_value

ENGINE = "physics.engine"
WORLD = "world"
__all__ = ["ENGINE", "EngineAgreement", "EnginePairing", "engine_agreement", "engine_order",
           "engine_section", "engine_tables", "pair_engines", "parameter_slices"]


def _engines(trials: pl.DataFrame) -> list[str]:
    return engine_order(trials[ENGINE].unique().to_list())


def _swept(trials: pl.DataFrame, experiment: SweptDesign) -> list[str]:
    return [f for f in experiment.swept_fields if f not in INDEX_FIELDS and f != ENGINE and f in trials.columns]


def averaged_fields(trials: pl.DataFrame, experiment: SweptDesign) -> list[str]:
    """The swept fields whose base config value no trial has (e.g. ``scenario``, swept
    over named scenarios only): the slices average over them instead of holding them."""
    return [f for f in _swept(trials, experiment)
            if not trials.filter(pl.col(f) == field_value(experiment.base, f)).height]


def parameter_slices(trials: pl.DataFrame, experiment: SweptDesign) -> list[tuple[str, Any, pl.DataFrame]]:
    """(field, value, rows) for every one-at-a-time setting; the base config first as ("base", "").
    The other fields are held at the base config's value, except `averaged_fields`."""
    fields = _swept(trials, experiment)
    held = [f for f in fields if f not in averaged_fields(trials, experiment)]
    base = trials
    for f in held:
        base = base.filter(pl.col(f) == field_value(experiment.base, f))
    out: list[tuple[str, Any, pl.DataFrame]] = [("base config", "", base)]
    for f in fields:
        rows = trials
        for other in held:
            if other != f:
                rows = rows.filter(pl.col(other) == field_value(experiment.base, other))
        for v in sorted(rows[f].unique().to_list()):
            if v == field_value(experiment.base, f):
                continue
            out.append((f, v, rows.filter(pl.col(f) == v)))
    return out


@dataclass(frozen=True)
class EnginePairing:
    """The trials of engines `a` and `b` matched on the same world: (key, a climbed, b
    climbed) per pair, and the trials without a counterpart (or repeating a key)."""

    a: str
    b: str
    pairs: tuple[tuple[tuple[Any, ...], bool, bool], ...]
    unpaired: int

    @property
    def counts(self) -> PairedCounts:
        return PairedCounts.of((x, y) for _, x, y in self.pairs)


def pair_engines(trials: pl.DataFrame, a: str, b: str, on: Sequence[str], *,
                 required: Sequence[str] = (), include_stopped: bool = False,
                 engine_field: str = ENGINE) -> EnginePairing:
    """Pair the trials of engines `a` and `b` on the fields `on` (everything that makes a
    world the same: offset, seed, sampled world, ...; those not in the table are left
    out). A key seen twice in one engine keeps its first trial. Trials with a null in a
    `required` field are left out; stopped trials too unless `include_stopped`
    (analyze.tables.with_success)."""
    df = with_success(trials, include_stopped=include_stopped).filter(pl.col(engine_field).is_in([a, b]))
    for f in required:
        df = df.filter(pl.col(f).is_not_null())
    fields = [f for f in on if f in df.columns]
    seen: dict[str, dict[tuple[Any, ...], bool]] = {a: {}, b: {}}
    unpaired = 0
    cols = [df[f].to_list() for f in fields]
    for i, (e, ok) in enumerate(zip(df[engine_field].to_list(), df["success"].to_list())):
        key = tuple(c[i] for c in cols)
        if key in seen[e]:
            unpaired += 1
            continue
        seen[e][key] = bool(ok)
    unpaired += len(set(seen[a]) ^ set(seen[b]))
    pairs = tuple((k, seen[a][k], seen[b][k]) for k in seen[a] if k in seen[b])
    return EnginePairing(a, b, pairs, unpaired)


@dataclass(frozen=True)
class EngineAgreement:
    """Two engines on the same worlds (one setting and strategy): the paired 2x2 counts,
    agreement (share with the same outcome, Wilson) and A − B (Newcombe, paired)."""

    a: str
    b: str
    counts: PairedCounts
    unpaired: int
    """Trials of either engine without a counterpart (or repeating a world)."""

    @property
    def n(self) -> int:
        return self.counts.n

    def agreement_cell(self) -> str:
        c = self.counts
        if not c.n:
            return "–"
        lo, hi = c.agreement()
        return f"{c.same}/{c.n} ({100 * c.same / c.n:.0f} %, CI {100 * lo:.0f}–{100 * hi:.0f} %)"

    def difference_cell(self) -> str:
        if not self.counts.n:
            return "–"
        d, lo, hi = self.counts.difference()
        return f"{100 * d:+.0f} [{100 * lo:+.0f}, {100 * hi:+.0f}]"


def engine_agreement(rows: pl.DataFrame, a: str, b: str, pair_on: list[str]) -> EngineAgreement:
    """Engines `a` and `b` in `rows` paired on `pair_on` (`pair_engines`); see `EngineAgreement`."""
    p = pair_engines(rows, a, b, pair_on)
    return EngineAgreement(a, b, p.counts, p.unpaired)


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


def engine_tables(trials: pl.DataFrame, experiment: SweptDesign) -> list[Section]:
    """Every side-by-side table, each a section (title; intro, table)."""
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
             f"offsets and seeds pooled. Paper (Fig. 9): baseline {paper.OFFSETS_CLIMBED['baseline']} "
             f"of {paper.N_OFFSETS} offsets, strategy {paper.OFFSETS_CLIMBED['fa']} of {paper.N_OFFSETS}. "
             "Agreement: the share of paired worlds (same setting, strategy, offset and seed: "
             f"{', '.join(pair_on) or 'no other field'}) in which both engines give the same outcome; "
             "difference: the paired difference of climb rates with Newcombe's square-and-add interval.")
    averaged = averaged_fields(trials, experiment)
    if averaged:
        intro += (f" Averaged over {', '.join(averaged)} (its base config value is not among the "
                  "trials), here and in the base config tables below.")
    if unpaired_total:
        intro += (f" {unpaired_total} trials have no counterpart in the other engine (or repeat a "
                  "world) and are in the rates but not in the paired columns.")
    tables.append(_table("Success per setting, engines side by side", intro, header, rows))
    base = slices[0][2]
    # 2. per offset at base
    by_offset = _rate_cells(base, [STRATEGY, Y0], engines)
    header = ["strategy", "y0 (m)", *engines]
    rows = [[k[0], f"{k[1]:+.4f}", *(by_offset[k].get(e, "–") for e in engines)]
            for k in sorted(by_offset)]
    tables.append(_table("Per offset (base config)", "Climbed / trials per initial offset y0.", header, rows))
    # 3. time to climb
    base_rows = with_success(base)
    header = ["strategy", *(f"{e}: median (min–max) s, n" for e in engines)]
    rows = []
    for s in sorted(base_rows[STRATEGY].unique().to_list()):
        row = [s]
        for e in engines:
            t = base_rows.filter((pl.col(STRATEGY) == s) & (pl.col(ENGINE) == e) & pl.col("success"))["t_outcome_s"]
            t = t.drop_nulls()
            # t_outcome_s is a float column: its median, min and max are floats, never bytes
            row.append("–" if t.len() == 0 else
                       f"{t.median():.2f} ({t.min():.2f}–{t.max():.2f}), {t.len()}")  # type: ignore[str-bytes-safe]
        rows.append(row)
    tables.append(_table("Time to climb (base config)",
                   "analyze's t_outcome_s over the trials that climbed.", header, rows))
    # 4. failure modes
    nf = base_rows.filter(~pl.col("success")).with_columns(
        pl.coalesce(pl.col("failure_mode"), pl.col("outcome"), pl.lit("undecided")).alias("mode"))
    header = ["strategy", "failure mode", *engines]
    counts = nf.group_by([STRATEGY, "mode", ENGINE]).agg(pl.len().alias("n"))
    keys = sorted({(r[STRATEGY], r["mode"]) for r in counts.iter_rows(named=True)})
    lookup = {(r[STRATEGY], r["mode"], r[ENGINE]): r["n"] for r in counts.iter_rows(named=True)}
    rows = [[s, m, *(str(lookup.get((s, m, e), 0)) for e in engines)] for s, m in keys]
    tables.append(_table("Failure modes (base config)", "Trials that did not climb, by analyze's failure mode.",
                   header, rows))
    # 5. mechanisms
    header = ["engine", "strategy", "outcome", "n", "sphere load, final (N, median)", "sphere travel (m)",
              "robot travel (m)", "max tilt (deg)", "motion switches", "motion 1 / 2 / 3 share"]
    rows = []
    agg = (base_rows.with_columns(pl.col("outcome").fill_null("undecided"))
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
    tables.append(_table("Mechanisms (base config)",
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
            tables.append(_table("Motion mechanisms per engine (base config; analyze.motions)",
                           "What each commanded motion did, pooled over the trials of each engine "
                           "and strategy (95 % cluster-bootstrap intervals, the trial as unit); "
                           "columns as in analyze's motions.csv.", header, rows))
    return tables


def _table(title: str, intro: str, header: Sequence[str], rows: Sequence[Sequence[str]]) -> Section:
    return Section(title, (Paragraph(intro), Table.of(header, rows)))


def engine_section(trials: pl.DataFrame, ctx: ReportContext) -> Section | None:
    """The engines side by side: a grid sweep with ``physics.engine`` swept."""
    d = ctx.design
    if d is None or d.paper or d.samples is not None or ENGINE not in d.swept_fields \
            or ENGINE not in trials.columns:
        return None
    engines = ", ".join(sorted(set(trials.get_column(ENGINE).drop_nulls().to_list())))
    return Section(f"The engines side by side ({engines})", tuple(engine_tables(trials, d)))
