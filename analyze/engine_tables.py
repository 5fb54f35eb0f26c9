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
from typing import Any

import polars as pl

from climb.analyze import motions
from climb.analyze.tables import (INDEX_FIELDS, STRATEGY, Y0, SweptDesign, fmt_rate, fmt_value,
                                  html_table, markdown_table, success_table, with_success)
from climb.config import field_value

ENGINE = "physics.engine"


def _engines(trials: pl.DataFrame) -> list[str]:
    order = ["pybullet", "mujoco"]
    present = [e for e in trials[ENGINE].unique().to_list() if e is not None]
    return [e for e in order if e in present] + sorted(e for e in present if e not in order)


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
    # 1. success per setting
    header = ["setting", "strategy", *(f"{e}: climbed (95 % CI)" for e in engines)]
    rows = []
    for f, v, sub in slices:
        for key, cells in sorted(_rate_cells(sub, [STRATEGY], engines).items()):
            rows.append([f if f == "base config" else f"{f} = {fmt_value(v)}", key[0],
                         *(cells.get(e, "–") for e in engines)])
    tables.append(("Success per setting, engines side by side",
                   "Each swept parameter at each value, the others at the base config's value; all "
                   "offsets and seeds pooled. Paper (Fig. 9): baseline 3 of 9 offsets, strategy 9 of 9.",
                   header, rows))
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
