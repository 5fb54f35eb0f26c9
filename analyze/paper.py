"""This reproduction against the paper's results (Fig. 9, Fig. 11; the paper's numbers:
`analyze.paper_numbers`).

- `covers_paper_grid(trials)`: the paper's Fig. 9 grid was run (baseline and fa at all
  nine offsets, one sphere on level ground); only then do the paper-only parts apply.
- `fig9_counts(trials)`: per strategy, at how many offsets the robot climbed over. An
  offset counts as climbed when the majority of its trials (2 of 3) climbed; the columns
  also give "all trials climbed", the trial-level success rate with its 95 % Wilson
  interval and the trials carried back (analyze's ``carried_back``: the sphere ended
  behind only because the robot rode it backward; not climbed). The paper: baseline
  climbed at 3 of 9 offsets (slid at 6), fa at 9 of 9.
- `fig11_rows(trials, paths)`: the fa trials at y0 = -0.1425 against the paper's time
  line (P2 enters D2 near 4.5 s, Motion 2 starts; S < 0 and Motion 3 near 5.2 s).
- `agreement_rows(trials, fig11_rows)`: the verdict table (item, paper, ours, verdict).
- the sections: `agreement_section` (every report whose trials test a finding) and
  `paper_section` (`climb paper`: the Fig. 9 and Fig. 11 tables).

Outcomes are analyze/'s classification (column ``outcome``), never the recorder's.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import polars as pl

from climb.analyze import paper_numbers as paper
from climb.analyze.context import ReportContext
from climb.analyze.document import Block, Paragraph, Section, Table
from climb.analyze.paper_numbers import FIG11_STRATEGY, FIG11_Y0_M, PAPER_Y0_M
from climb.analyze.stats import median, wilson_interval
from climb.analyze.tables import (SEED, STRATEGY, Y0, counts_table, fmt_rate, success_table,
                                  with_success)
from climb.trialfile import read_trial

#: How far (s) our Fig. 11 times may be from the paper's and still "agree".
TIMING_TOLERANCE_S = 1.0
#: At most this many Fig. 11 trials are drawn in a report.
MAX_FIG11 = 3
#: A D2 entry at the first sample (t = 0): P2 starts in D2 (the sphere is placed there).
STARTS_IN_D2_S = 1e-9


# ------------------------------------------------------------ which trials test what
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
    Only then do the paper-only parts (Fig. 9 against the paper, the agreement table's
    Fig. 9 rows, the paper panel) appear."""
    return all(paper_offsets_run(trials, s) == paper.N_OFFSETS for s in paper.STRATEGIES)


# --------------------------------------------------------------------------- Fig. 9
def per_offset(trials: pl.DataFrame) -> pl.DataFrame:
    """One row per (strategy, y0): n, k, rate, CI."""
    return success_table(trials, [STRATEGY, Y0])


def fig9_counts(trials: pl.DataFrame) -> pl.DataFrame:
    """Per strategy: offsets, offsets_majority (climbed in > half the trials),
    offsets_all, paper_offsets, trials n / k with rate and CI, carried_back (trials)."""
    off = per_offset(trials)
    by_off = (off.group_by(STRATEGY, maintain_order=True)
              .agg(pl.len().alias("offsets"),
                   (pl.col("k") * 2 > pl.col("n")).sum().cast(pl.Int64).alias("offsets_majority"),
                   (pl.col("k") == pl.col("n")).sum().cast(pl.Int64).alias("offsets_all")))
    tri = success_table(trials, [STRATEGY])
    carried = trials.group_by(STRATEGY).agg(
        (pl.col("outcome") == "carried_back").sum().cast(pl.Int64).alias("carried_back"))
    out = by_off.join(tri, on=STRATEGY).join(carried, on=STRATEGY).sort(STRATEGY)
    return out.with_columns(pl.col(STRATEGY).replace_strict(
        paper.OFFSETS_CLIMBED, default=None, return_dtype=pl.Int64).alias("paper_offsets"))


def counts_lines(trials: pl.DataFrame) -> list[str]:
    """The counts table as aligned plain-text lines (what `climb paper` prints)."""
    c = fig9_counts(trials)
    header = ("strategy", "offsets climbed (>=2 of 3)", "all 3 climbed", "paper",
              "trials climbed [95 % CI]", "carried back")
    rows = []
    for r in c.iter_rows(named=True):
        theirs = f"{r['paper_offsets']}/{paper.N_OFFSETS}" if r["paper_offsets"] is not None else "-"
        rows.append((r[STRATEGY], f"{r['offsets_majority']}/{r['offsets']}",
                     f"{r['offsets_all']}/{r['offsets']}", theirs,
                     fmt_rate(r["k"], r["n"], r["ci_low"], r["ci_high"]),
                     f"{r['carried_back']}/{r['n']}"))
    widths = [max(len(h), *(len(row[i]) for row in rows)) for i, h in enumerate(header)]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths)
    return [fmt.format(*header), fmt.format(*("-" * w for w in widths))] + \
        [fmt.format(*row) for row in rows]


def _offset_rows(trials: pl.DataFrame) -> tuple[list[str], list[list[str]]]:
    off = per_offset(trials)
    strategies = sorted(off[STRATEGY].unique().to_list())
    header = (["y0 (m)"] + [f"{s}: climbed" for s in strategies]
              + [f"{s}: carried back" for s in strategies] + ["paper"])
    rows = []
    for y0 in sorted(off[Y0].unique().to_list()):
        row = [f"{y0:+.4f}"]
        for s in strategies:
            r = off.filter((pl.col(STRATEGY) == s) & (pl.col(Y0) == y0))
            row.append(fmt_rate(r["k"][0], r["n"][0], r["ci_low"][0], r["ci_high"][0])
                       if r.height else "–")
        for s in strategies:
            sub = trials.filter((pl.col(STRATEGY) == s) & (pl.col(Y0) == y0))
            k = sub.filter(pl.col("outcome") == "carried_back").height
            row.append(f"{k}/{sub.height}" if sub.height else "–")
        row.append("fa climbed; baseline: figure only")
        rows.append(row)
    return header, rows


# -------------------------------------------------------------------------- Fig. 11
def motion_start_times(path: Path) -> dict[int, float | None]:
    """First time (s) each motion 1, 2, 3 was commanded (topic /command)."""
    td = read_trial(path, topics={"/command"}).topic("/command")
    first: dict[int, float | None] = {1: None, 2: None, 3: None}
    for t_ns, raw in zip(td.log_time_ns, td.data):
        m = json.loads(raw).get("motion")
        if m in first and first[m] is None:
            first[m] = t_ns / 1e9
    return first


def fig11_rows(trials: pl.DataFrame, paths: dict[str, Path]) -> list[dict[str, Any]]:
    """For each fa trial at y0 = -0.1425: the paper's Fig. 11 events, ours."""
    sel = with_success(trials).filter((pl.col(STRATEGY) == FIG11_STRATEGY)
                                      & ((pl.col(Y0) - FIG11_Y0_M).abs() < 1e-9)).sort(SEED)
    rows = []
    for r in sel.iter_rows(named=True):
        path = paths.get(r["trial_id"])
        motions = motion_start_times(path) if path else {2: None, 3: None}
        rows.append({"seed": r[SEED], "outcome": r.get("outcome"),
                     "t_enter_d2_s": r.get("t_enter_d2_s"), "t_motion2_s": motions[2],
                     "t_s_negative_s": r.get("t_s_negative_s"), "t_motion3_s": motions[3],
                     "t_outcome_s": r.get("t_outcome_s")})
    return rows


def starts_in_d2(t_s: float | None) -> bool:
    """A D2 entry time at the first sample: P2 was in D2 from the start."""
    return t_s is not None and t_s <= STARTS_IN_D2_S


def _t(v: float | None, d2: bool = False) -> str:
    if v is None:
        return "never"
    return f"{v:.2f}" + (" (P2 starts in D2)" if d2 and starts_in_d2(v) else "")


def _fig11_table(rows: list[dict[str, Any]]) -> Table:
    header = ["trial", "P2 enters D2 (s)", "Motion 2 starts (s)", "S < 0 (s)",
              "Motion 3 starts (s)", "outcome"]
    body = [["paper (Fig. 11)", f"≈ {paper.T_D2_S}", f"≈ {paper.T_D2_S}",
             f"≈ {paper.T_S_NEGATIVE_S}", f"≈ {paper.T_S_NEGATIVE_S}", "climbed"]]
    for r in rows:
        body.append([f"seed {r['seed']}", _t(r["t_enter_d2_s"], d2=True), _t(r["t_motion2_s"]),
                     _t(r["t_s_negative_s"]), _t(r["t_motion3_s"]),
                     f"{r['outcome'] or 'undecided'}"
                     + (f" at {r['t_outcome_s']:.2f} s" if r.get("t_outcome_s") is not None else "")])
    return Table.of(header, body)


# -------------------------------------------------------------------------- section
TIME_LIMITS_S = (5.0, 10.0, 15.0, 20.0)


def climbed_within(trials: pl.DataFrame, limits_s: tuple[float, ...] = TIME_LIMITS_S) -> pl.DataFrame:
    """Per strategy and time limit T: trials that climbed at t_outcome_s <= T (the paper does
    not give its trial length, and a robot that rides the sphere may still climb later)."""
    rows = []
    for strategy in sorted(trials[STRATEGY].unique().to_list()):
        sub = trials.filter(pl.col(STRATEGY) == strategy)
        n = sub.height
        for limit in limits_s:
            k = sub.filter((pl.col("outcome") == "climbed") & (pl.col("t_outcome_s") <= limit)).height
            lo, hi = wilson_interval(k, n)
            rows.append({STRATEGY: strategy, "limit_s": limit, "k": k, "n": n, "ci_low": lo, "ci_high": hi})
    return pl.DataFrame(rows)


def _within_table(trials: pl.DataFrame) -> Table:
    w = climbed_within(trials)
    head = ["strategy"] + [f"climbed within {t:g} s" for t in TIME_LIMITS_S]
    rows = []
    for strategy in w[STRATEGY].unique(maintain_order=True).to_list():
        sub = w.filter(pl.col(STRATEGY) == strategy).sort("limit_s")
        rows.append([strategy] + [fmt_rate(r["k"], r["n"], r["ci_low"], r["ci_high"])
                                  for r in sub.iter_rows(named=True)])
    return Table.of(head, rows)


def _fig9_table(trials: pl.DataFrame) -> Table:
    c = fig9_counts(trials)
    head9 = ["strategy", "offsets climbed (≥ 2 of 3)", "all 3 climbed", "paper",
             "trials climbed (95 % CI)", "trials carried back"]
    rows9 = [[r[STRATEGY], f"{r['offsets_majority']}/{r['offsets']}",
              f"{r['offsets_all']}/{r['offsets']}",
              f"{r['paper_offsets']}/{paper.N_OFFSETS}" if r["paper_offsets"] is not None else "–",
              fmt_rate(r["k"], r["n"], r["ci_low"], r["ci_high"]),
              f"{r['carried_back']}/{r['n']}"] for r in c.iter_rows(named=True)]
    return Table.of(head9, rows9)


PAPER_INTRO = ("Outcomes are analyze/'s own classification of the recorded poses. An offset "
               "counts as climbed when at least 2 of its 3 seeded trials climbed. A trial "
               "carried back (the sphere ended behind the robot only because the robot rode it "
               "backward) did not climb. The paper's "
               "text gives per-offset results only for the strategy (climbed at all nine); "
               "which six offsets failed without it is drawn only in its Fig. 9.")
WITHIN_INTRO = ("The paper does not say how long its trials ran. Trials that climbed within "
                "a time limit T (t_outcome_s <= T), with 95 % Wilson intervals: a robot "
                "riding the sphere may still tip onto a crawler and climb later.")
FIG11_INTRO = ("The paper's Fig. 10/11 trial (y0 = -0.1425 m, with the strategy) against "
               "our three seeds: first times of each event after t = 0.")


def _paper_tables(trials: pl.DataFrame) -> list[Block]:
    paths = {r["trial_id"]: Path(r["file"]) for r in trials.select("trial_id", "file").to_dicts()
             if r["trial_id"] is not None}
    ho, ro = _offset_rows(trials)
    return [Section("Fig. 9: climbed over, per strategy", (Paragraph(PAPER_INTRO), _fig9_table(trials))),
            Section("Per offset", (Table.of(ho, ro),)),
            Section("Climbed within a time limit", (Paragraph(WITHIN_INTRO), _within_table(trials))),
            Section("Fig. 11: y0 = -0.1425 m with the strategy",
                    (Paragraph(FIG11_INTRO), _fig11_table(fig11_rows(trials, paths))))]


def paper_section(trials: pl.DataFrame, ctx: ReportContext) -> Section | None:
    """`climb paper`'s own section: the Fig. 9 and Fig. 11 tables (the report's one Fig. 9,
    with the paper's outcome beside ours, comes just before it). Per group of trials when
    a field splits them (analyze.pooling)."""
    if ctx.design is None or not ctx.design.paper:
        return None
    groups = ctx.pooling.groups(trials)
    if len(groups) == 1:
        blocks = _paper_tables(trials)
    else:
        blocks = [Section(label, tuple(_paper_tables(sub))) for label, sub in groups]
    return Section("Comparison with the paper (Fig. 9, Fig. 11)", tuple(blocks))


# -------------------------------------------------------------------------- agreement
def _offset_failed(counts: pl.DataFrame, strategy: str) -> dict[float, bool]:
    """Offset -> True when most of its decided trials did not climb."""
    sub = counts.filter((pl.col("strategy") == strategy) & (pl.col("n_analysed") > 0))
    return {round(float(r["y0_m"]), 6): r["climbed"] * 2 < r["n_analysed"]
            for r in sub.iter_rows(named=True) if r["y0_m"] is not None}


def agreement_rows(trials: pl.DataFrame, fig11_rows: Sequence[dict[str, Any]] = (),
                   tolerance_s: float = TIMING_TOLERANCE_S) -> list[dict[str, str]]:
    """Rows (item, paper, ours, verdict) of where this reproduction agrees with the paper.

    Unlike `fig9_counts`, an offset's majority is taken over its decided trials only.

    fig11_rows: trial rows (dicts) of the Fig. 11 trial(s); timings use their medians.
    verdict: "agrees" | "disagrees" | "no data".
    """
    counts = counts_table(trials)
    out: list[dict[str, str]] = []
    grid = {round(v, 6) for v in PAPER_Y0_M}
    n_off = paper.N_OFFSETS
    fa = _offset_failed(counts, "fa")
    if fa:
        covered = sorted(o for o in fa if o in grid)
        ok = [o for o in covered if not fa[o]]
        sub = trials.filter((pl.col("strategy") == "fa") & pl.col("outcome").is_not_null())
        k = int((sub.get_column("outcome") == "climbed").sum())
        lo, hi = wilson_interval(k, sub.height)
        ours = (f"climbed (majority) at {len(ok)} of {len(covered)} paper offsets tested; "
                f"{k}/{sub.height} trials climbed (95 % CI {lo:.2f}-{hi:.2f})")
        verdict = "agrees" if len(covered) == n_off and len(ok) == n_off and k == sub.height else \
            ("disagrees" if len(ok) < len(covered) or k < sub.height else "no data")
        if len(covered) < n_off and verdict != "disagrees":
            verdict = "no data"
            ours += " (not all nine offsets tested)"
    else:
        ours, verdict = "no fa trials with an outcome", "no data"
    out.append({"item": "Fig. 9, with the strategy",
                "paper": f"climbed at all {n_off} offsets, {paper.TRIALS_PER_OFFSET}/"
                         f"{paper.TRIALS_PER_OFFSET} trials each", "ours": ours,
                "verdict": verdict})
    base = _offset_failed(counts, "baseline")
    if base:
        covered = sorted(o for o in base if o in grid)
        failed = [o for o in covered if base[o]]
        slid = n_off - paper.OFFSETS_CLIMBED["baseline"]
        ours = (f"did not climb (majority) at {len(failed)} of {len(covered)} paper offsets tested"
                + (f": {', '.join(f'{o:+.4f}' for o in failed)}" if failed else ""))
        if len(covered) == n_off:
            verdict = "agrees" if len(failed) == slid else "disagrees"
        else:
            verdict = "no data"
            ours += " (not all nine offsets tested)"
    else:
        ours, verdict = "no baseline trials with an outcome", "no data"
    out.append({"item": "Fig. 9, without the strategy (baseline)",
                "paper": f"slid at {n_off - paper.OFFSETS_CLIMBED['baseline']} of {n_off} offsets "
                         "(which six: not in the text)", "ours": ours,
                "verdict": verdict})
    failures = trials.filter((pl.col("strategy") == "baseline")
                             & pl.col("outcome").is_in(["carried_back", "slid", "tipped"]))
    if failures.height:
        reached = int(failures.get_column("t_enter_d1_d2_s").is_not_null().sum())
        out.append({"item": "Fig. 9, baseline failures",
                    "paper": "the sphere never reached the climbable region (D1 ∩ D2)",
                    "ours": f"P2 reached D1 ∩ D2 in {reached} of {failures.height} failed "
                            "baseline trial(s)",
                    "verdict": "agrees" if reached == 0 else "disagrees"})
    out.extend(_fig11_agreement(fig11_rows, tolerance_s))
    return out


def d2_time(row: dict[str, Any]) -> float | None:
    """The D2 entry to compare with the paper's 4.5 s: the one that led to S < 0, else the first."""
    t = row.get("t_d2_before_s_negative_s")
    return t if t is not None else row.get("t_enter_d2_s")


def _fig11_agreement(rows: Sequence[dict[str, Any]], tol: float) -> list[dict[str, str]]:
    label = f"Fig. 11 ({FIG11_STRATEGY}, y0 = {FIG11_Y0_M})"
    if not rows:
        return [{"item": label, "paper": f"D2 entry ~{paper.T_D2_S} s, S < 0 ~{paper.T_S_NEGATIVE_S} s, "
                                         "then climbs over",
                 "ours": "no such trial in this set", "verdict": "no data"}]
    n = len(rows)
    t_d2 = median([d2_time(r) for r in rows])
    t_first = median([r.get("t_enter_d2_s") for r in rows])
    t_neg = median([r.get("t_s_negative_s") for r in rows])
    climbed = sum(1 for r in rows if r.get("outcome") == "climbed")

    def timing(t: float | None, ref: float) -> tuple[str, str]:
        if t is None:
            return "never", "disagrees"
        return f"{t:.2f} s", "agrees" if abs(t - ref) <= tol else "disagrees"

    s1, v1 = timing(t_d2, paper.T_D2_S)
    s2, v2 = timing(t_neg, paper.T_S_NEGATIVE_S)
    first = "" if t_first is None else f" (first time in D2: {t_first:.2f} s)"
    at_start = sum(1 for r in rows if starts_in_d2(r.get("t_enter_d2_s")))
    # an entry at the first sample is no entry: the sphere starts in D2
    starts = f"; P2 starts in D2 in {at_start} of {n} trial(s): no entry to time" if at_start else ""
    order_ok = t_d2 is not None and t_neg is not None and t_d2 <= t_neg
    return [
        {"item": f"{label}: P2 enters D2", "paper": f"near t = {paper.T_D2_S} s (then Motion 2)",
         "ours": f"{s1}{first}, median of {n} trial(s){starts}", "verdict": v1},
        {"item": f"{label}: S < 0", "paper": f"near t = {paper.T_S_NEGATIVE_S} s (then Motion 3)",
         "ours": f"{s2}, median of {n} trial(s)", "verdict": v2},
        {"item": f"{label}: order and result",
         "paper": "D2 entry, then S < 0, then climbs over",
         "ours": f"D2 before S < 0: {'yes' if order_ok else 'no'}; climbed {climbed}/{n}",
         "verdict": "agrees" if order_ok and climbed == n else "disagrees"},
    ]


def select_fig11(trials: pl.DataFrame) -> pl.DataFrame:
    """The Fig. 11 trials of a set: fa at y0 = -0.1425 in the paper's world (one sphere,
    level ground), readable, at most `MAX_FIG11`."""
    if trials.height == 0:
        return trials
    sel = paper_world(trials).filter((pl.col("strategy") == FIG11_STRATEGY)
                                     & ((pl.col("y0_m") - FIG11_Y0_M).abs() < 1e-6)
                                     & pl.col("status").is_in(["ok", "incomplete", "corrupt"]))
    return sel.sort("seed", "file", nulls_last=True).head(MAX_FIG11)


# -------------------------------------------------------------------------- per report
def applicable_agreement(rows: Sequence[dict[str, Any]], *, paper_grid: bool,
                         fig11: bool) -> list[dict[str, Any]]:
    """The agreement rows that apply to these trials: the Fig. 9 rows only when the
    paper's grid was run, the Fig. 11 rows only when the Fig. 11 trial is in the set."""
    return [r for r in rows
            if (r["item"].startswith("Fig. 9") and paper_grid)
            or (r["item"].startswith("Fig. 11") and fig11)]


@dataclass(frozen=True)
class GroupAgreement:
    """The agreement rows of one group of trials (all trials, or one engine's, ...)."""

    label: str
    """"" for all trials, else the group (``physics.engine = mujoco``)."""
    trials: int
    rows: tuple[dict[str, str], ...]


def agreement(ctx: ReportContext) -> list[GroupAgreement]:
    """The agreement with the paper, per group of the trials (analyze.pooling: a field
    that varies splits them, the engine first); computed once per report."""
    def make() -> list[GroupAgreement]:
        out = []
        for label, sub in ctx.pooling.groups(ctx.trials):
            fig11 = select_fig11(sub).to_dicts() if ctx.fig11_files is None else []
            rows = applicable_agreement(agreement_rows(sub, fig11), paper_grid=covers_paper_grid(sub),
                                        fig11=bool(fig11))
            out.append(GroupAgreement(label, sub.height, tuple(rows)))
        return out
    return ctx.once("paper.agreement", make)


def agreement_section(trials: pl.DataFrame, ctx: ReportContext) -> Section | None:
    """"Agreement with the paper": only when the trials test one of its findings."""
    groups = [g for g in agreement(ctx) if g.rows]
    if not groups:
        return None
    split = any(g.label for g in groups)
    header = (["trials"] if split else []) + ["item", "paper", "ours", "verdict"]
    rows = [([g.label] if split else []) + [r["item"], r["paper"], r["ours"], r["verdict"]]
            for g in groups for r in g.rows]
    styles = [r["verdict"] for g in groups for r in g.rows]
    return Section("Agreement with the paper", (Table.of(header, rows, styles),))


def fig11_selection(ctx: ReportContext) -> pl.DataFrame:
    """The trials to draw Fig. 11 for: `ctx.fig11_files`, else `select_fig11` of each group
    of trials taken in turn (one per engine first), at most `MAX_FIG11`."""
    view = ctx.trials
    if ctx.fig11_files is not None:
        return view.filter(pl.col("file").is_in(list(ctx.fig11_files)))
    groups = [select_fig11(sub) for _, sub in ctx.pooling.groups(view)]
    if len(groups) == 1:
        return groups[0]
    picked: list[pl.DataFrame] = []
    for i in range(MAX_FIG11):
        picked += [g.slice(i, 1) for g in groups if g.height > i]
    return pl.concat(picked[:MAX_FIG11], how="diagonal_relaxed") if picked else view.head(0)
