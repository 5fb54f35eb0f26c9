"""The paper's results and this reproduction's comparison with them (Fig. 9, Fig. 11).

- `fig9_counts(trials)`: per strategy, at how many offsets the robot climbed over. An
  offset counts as climbed when the majority of its trials (2 of 3) climbed; the columns
  also give "all trials climbed", the trial-level success rate with its 95 % Wilson
  interval and the trials carried back (analyze's ``carried_back``: the sphere ended
  behind only because the robot rode it backward; not climbed). The paper: baseline
  climbed at 3 of 9 offsets (slid at 6), fa at 9 of 9.
- `fig11_rows(trials, paths)`: the fa trials at y0 = -0.1425 against the paper's time
  line (P2 enters D2 near 4.5 s, Motion 2 starts; S < 0 and Motion 3 near 5.2 s).
- `paper_section(trials, paths)`: both as one report section (markdown, HTML, a figure),
  which `climb paper` puts first in its report.
- `agreement_rows(trials, fig11_rows)`: the verdict table (item, paper, ours, verdict) of
  every report (`analyze.report.write_report`, "Agreement with the paper").

Outcomes are analyze/'s classification (column ``outcome``), never the recorder's.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import polars as pl

from climb.analyze.figures import PAPER_T_D2_S, PAPER_T_S_NEG_S, fig9_rates_png
from climb.analyze.stats import median, wilson_interval
from climb.analyze.tables import (SEED, STRATEGY, Y0, counts_table, fmt_rate, html_table,
                                  markdown_table, success_table, with_success)
from climb.config import PAPER_Y0_M
from climb.trialfile import read_trial

#: Offsets (of 9) at which the paper's robot climbed over (Fig. 9).
PAPER_OFFSETS_CLIMBED = {"baseline": 3, "fa": 9}
#: The paper's Fig. 11 time line at y0 = -0.1425 with the strategy (s, approximate).
PAPER_FIG11 = {"t_enter_d2_s": PAPER_T_D2_S, "t_motion2_s": PAPER_T_D2_S,
               "t_s_negative_s": PAPER_T_S_NEG_S, "t_motion3_s": PAPER_T_S_NEG_S}
FIG11_Y0_M = -0.1425
FIG11_STRATEGY = "fa"
#: How far (s) our Fig. 11 times may be from the paper's and still "agree".
TIMING_TOLERANCE_S = 1.0
#: At most this many Fig. 11 trials are drawn in a report.
MAX_FIG11 = 3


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
        PAPER_OFFSETS_CLIMBED, default=None, return_dtype=pl.Int64).alias("paper_offsets"))


def counts_lines(trials: pl.DataFrame) -> list[str]:
    """The counts table as aligned plain-text lines (what `climb paper` prints)."""
    c = fig9_counts(trials)
    header = ("strategy", "offsets climbed (>=2 of 3)", "all 3 climbed", "paper",
              "trials climbed [95 % CI]", "carried back")
    rows = []
    for r in c.iter_rows(named=True):
        paper = f"{r['paper_offsets']}/9" if r["paper_offsets"] is not None else "-"
        rows.append((r[STRATEGY], f"{r['offsets_majority']}/{r['offsets']}",
                     f"{r['offsets_all']}/{r['offsets']}", paper,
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


def _t(v: float | None) -> str:
    return "never" if v is None else f"{v:.2f}"


def _fig11_table(rows: list[dict[str, Any]]) -> tuple[list[str], list[list[str]]]:
    header = ["trial", "P2 enters D2 (s)", "Motion 2 starts (s)", "S < 0 (s)",
              "Motion 3 starts (s)", "outcome"]
    body = [["paper (Fig. 11)", "≈ 4.5", "≈ 4.5", "≈ 5.2", "≈ 5.2", "climbed"]]
    for r in rows:
        body.append([f"seed {r['seed']}", _t(r["t_enter_d2_s"]), _t(r["t_motion2_s"]),
                     _t(r["t_s_negative_s"]), _t(r["t_motion3_s"]),
                     f"{r['outcome'] or 'undecided'}"
                     + (f" at {r['t_outcome_s']:.2f} s" if r.get("t_outcome_s") is not None else "")])
    return header, body


# -------------------------------------------------------------------------- section
@dataclass(frozen=True)
class PaperSection:
    """The paper comparison as a report section; `counts`: what `climb paper` prints."""

    markdown: str
    html: str
    figures: dict[str, bytes]
    counts: list[str]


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


def _within_table(trials: pl.DataFrame) -> tuple[list[str], list[list[str]]]:
    w = climbed_within(trials)
    head = ["strategy"] + [f"climbed within {t:g} s" for t in TIME_LIMITS_S]
    rows = []
    for strategy in w[STRATEGY].unique(maintain_order=True).to_list():
        sub = w.filter(pl.col(STRATEGY) == strategy).sort("limit_s")
        rows.append([strategy] + [fmt_rate(r["k"], r["n"], r["ci_low"], r["ci_high"])
                                  for r in sub.iter_rows(named=True)])
    return head, rows


def paper_section(trials: pl.DataFrame, paths: dict[str, Path]) -> PaperSection:
    """Markdown/HTML of the Fig. 9 and Fig. 11 comparison, plus the Fig. 9 figure."""
    counts = counts_lines(trials)
    c = fig9_counts(trials)
    head9 = ["strategy", "offsets climbed (≥ 2 of 3)", "all 3 climbed", "paper",
             "trials climbed (95 % CI)", "trials carried back"]
    rows9 = [[r[STRATEGY], f"{r['offsets_majority']}/{r['offsets']}",
              f"{r['offsets_all']}/{r['offsets']}",
              f"{r['paper_offsets']}/9" if r["paper_offsets"] is not None else "–",
              fmt_rate(r["k"], r["n"], r["ci_low"], r["ci_high"]),
              f"{r['carried_back']}/{r['n']}"] for r in c.iter_rows(named=True)]
    ho, ro = _offset_rows(trials)
    h11, r11 = _fig11_table(fig11_rows(trials, paths))
    hw, rw = _within_table(trials)
    within_intro = ("The paper does not say how long its trials ran. Trials that climbed within "
                    "a time limit T (t_outcome_s <= T), with 95 % Wilson intervals: a robot "
                    "riding the sphere may still tip onto a crawler and climb later.")
    intro = ("Outcomes are analyze/'s own classification of the recorded poses. An offset "
             "counts as climbed when at least 2 of its 3 seeded trials climbed. A trial "
             "carried back (the sphere ended behind the robot only because the robot rode it "
             "backward) did not climb. The paper's "
             "text gives per-offset results only for the strategy (climbed at all nine); "
             "which six offsets failed without it is drawn only in its Fig. 9.")
    fig11_intro = ("The paper's Fig. 10/11 trial (y0 = -0.1425 m, with the strategy) against "
                   "our three seeds: first times of each event after t = 0.")
    md = "\n\n".join([
        "### Fig. 9: climbed over, per strategy", intro, markdown_table(head9, rows9),
        "![Fig. 9 per offset](figures/paper_fig9.png)",
        "### Per offset", markdown_table(ho, ro),
        "### Climbed within a time limit", within_intro, markdown_table(hw, rw),
        "### Fig. 11: y0 = -0.1425 m with the strategy", fig11_intro, markdown_table(h11, r11)])
    html = "".join([
        "<h3>Fig. 9: climbed over, per strategy</h3>", f"<p>{intro}</p>", html_table(head9, rows9),
        "<!--fig:paper_fig9-->",
        "<h3>Per offset</h3>", html_table(ho, ro),
        "<h3>Climbed within a time limit</h3>", f"<p>{within_intro}</p>", html_table(hw, rw),
        "<h3>Fig. 11: y0 = -0.1425 m with the strategy</h3>", f"<p>{fig11_intro}</p>",
        html_table(h11, r11)])
    return PaperSection(md, html, {"paper_fig9": fig9_rates_png(per_offset(trials))}, counts)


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
    paper = {round(v, 6) for v in PAPER_Y0_M}
    fa = _offset_failed(counts, "fa")
    if fa:
        covered = sorted(o for o in fa if o in paper)
        ok = [o for o in covered if not fa[o]]
        sub = trials.filter((pl.col("strategy") == "fa") & pl.col("outcome").is_not_null())
        k = int((sub.get_column("outcome") == "climbed").sum())
        lo, hi = wilson_interval(k, sub.height)
        ours = (f"climbed (majority) at {len(ok)} of {len(covered)} paper offsets tested; "
                f"{k}/{sub.height} trials climbed (95 % CI {lo:.2f}-{hi:.2f})")
        verdict = "agrees" if len(covered) == 9 and len(ok) == 9 and k == sub.height else \
            ("disagrees" if len(ok) < len(covered) or k < sub.height else "no data")
        if len(covered) < 9 and verdict != "disagrees":
            verdict = "no data"
            ours += " (not all nine offsets tested)"
    else:
        ours, verdict = "no fa trials with an outcome", "no data"
    out.append({"item": "Fig. 9, with the strategy",
                "paper": "climbed at all 9 offsets, 3/3 trials each", "ours": ours,
                "verdict": verdict})
    base = _offset_failed(counts, "baseline")
    if base:
        covered = sorted(o for o in base if o in paper)
        failed = [o for o in covered if base[o]]
        ours = (f"did not climb (majority) at {len(failed)} of {len(covered)} paper offsets tested"
                + (f": {', '.join(f'{o:+.4f}' for o in failed)}" if failed else ""))
        if len(covered) == 9:
            verdict = "agrees" if len(failed) == 6 else "disagrees"
        else:
            verdict = "no data"
            ours += " (not all nine offsets tested)"
    else:
        ours, verdict = "no baseline trials with an outcome", "no data"
    out.append({"item": "Fig. 9, without the strategy (baseline)",
                "paper": "slid at 6 of 9 offsets (which six: not in the text)", "ours": ours,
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
        return [{"item": label, "paper": "D2 entry ~4.5 s, S < 0 ~5.2 s, then climbs over",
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

    s1, v1 = timing(t_d2, PAPER_T_D2_S)
    s2, v2 = timing(t_neg, PAPER_T_S_NEG_S)
    first = "" if t_first is None else f" (first time in D2: {t_first:.2f} s)"
    order_ok = t_d2 is not None and t_neg is not None and t_d2 <= t_neg
    return [
        {"item": f"{label}: P2 enters D2", "paper": "near t = 4.5 s (then Motion 2)",
         "ours": f"{s1}{first}, median of {n} trial(s)", "verdict": v1},
        {"item": f"{label}: S < 0", "paper": "near t = 5.2 s (then Motion 3)",
         "ours": f"{s2}, median of {n} trial(s)", "verdict": v2},
        {"item": f"{label}: order and result",
         "paper": "D2 entry, then S < 0, then climbs over",
         "ours": f"D2 before S < 0: {'yes' if order_ok else 'no'}; climbed {climbed}/{n}",
         "verdict": "agrees" if order_ok and climbed == n else "disagrees"},
    ]


def select_fig11(trials: pl.DataFrame) -> pl.DataFrame:
    """The Fig. 11 trials of a set: fa at y0 = -0.1425, readable, at most `MAX_FIG11`."""
    if trials.height == 0:
        return trials
    sel = trials.filter((pl.col("strategy") == FIG11_STRATEGY)
                        & ((pl.col("y0_m") - FIG11_Y0_M).abs() < 1e-6)
                        & pl.col("status").is_in(["ok", "incomplete", "corrupt"]))
    return sel.sort("seed", "file", nulls_last=True).head(MAX_FIG11)
