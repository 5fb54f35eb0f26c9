"""The paper's experiment and the comparison with its results (Fig. 9, Fig. 11).

- `paper_experiment()`: 9 offsets (`climb.config.PAPER_Y0_M`) x seeds 0, 1, 2 x
  {baseline, fa} = 54 trials on the default config (= data/experiments/paper.toml).
- `fig9_counts(trials)`: per strategy, at how many offsets the robot climbed over. An
  offset counts as climbed when the majority of its trials (2 of 3) climbed; the columns
  also give "all trials climbed", the trial-level success rate with its 95 % Wilson
  interval and the trials carried back (analyze's ``carried_back``: the sphere ended
  behind only because the robot rode it backward; not climbed). The paper: baseline
  climbed at 3 of 9 offsets (slid at 6), fa at 9 of 9.
- `fig11_rows(trials, paths)`: the fa trials at y0 = -0.1425 against the paper's time
  line (P2 enters D2 near 4.5 s, Motion 2 starts; S < 0 and Motion 3 near 5.2 s).
- `paper_section(...)`: both as one report section (markdown, HTML, a figure).

Outcomes are analyze/'s classification (column ``outcome``), never the recorder's.
"""

from __future__ import annotations

import io
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import polars as pl

from climb.config import PAPER_Y0_M
from climb.trialfile import read_trial
from climb.sweep.experiment import Experiment, experiment_from_dict
from climb.sweep.tables import (SEED, STRATEGY, Y0, fmt_rate, html_table, markdown_table,
                          success_table, with_success)

PAPER_GRID: dict[str, list[Any]] = {
    "control.strategy": ["baseline", "fa"],
    "start.y0_m": list(PAPER_Y0_M),
    "seed": [0, 1, 2],
}

#: Offsets (of 9) at which the paper's robot climbed over (Fig. 9).
PAPER_OFFSETS_CLIMBED = {"baseline": 3, "fa": 9}
#: The paper's Fig. 11 time line at y0 = -0.1425 with the strategy (s, approximate).
PAPER_FIG11 = {"t_enter_d2_s": 4.5, "t_motion2_s": 4.5, "t_s_negative_s": 5.2, "t_motion3_s": 5.2}
FIG11_Y0_M = -0.1425


def paper_experiment(base_overrides: dict[str, Any] | None = None) -> Experiment:
    """The paper's 54 trials (optionally on a modified base config)."""
    return experiment_from_dict(
        {"name": "paper",
         "description": "The paper's Fig. 9 grid: 9 offsets x 3 seeded trials x "
                        "{baseline, fa}, default config.",
         "grid": PAPER_GRID}, "climb paper", base_overrides)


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
    sel = with_success(trials).filter((pl.col(STRATEGY) == "fa")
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
def fig9_figure_png(trials: pl.DataFrame) -> bytes:
    """Climbed trials per offset, both strategies, with the paper's fa result marked."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    off = per_offset(trials)
    fig, ax = plt.subplots(figsize=(7.5, 3.2), dpi=110)
    strategies = sorted(off[STRATEGY].unique().to_list())
    width = 0.8 / max(1, len(strategies))
    ys = sorted(off[Y0].unique().to_list())
    for i, s in enumerate(strategies):
        sub = off.filter(pl.col(STRATEGY) == s).sort(Y0)
        xs = [ys.index(v) + (i - (len(strategies) - 1) / 2) * width for v in sub[Y0]]
        rate = sub["rate"].to_numpy()
        err = [rate - sub["ci_low"].to_numpy(), sub["ci_high"].to_numpy() - rate]
        ax.bar(xs, rate, width=width, label=s, yerr=err, capsize=2)
    ax.set_xticks(range(len(ys)), [f"{v:+.4f}" for v in ys], rotation=45, fontsize=7)
    ax.set_xlabel("initial sphere offset y0 (m)")
    ax.set_ylabel("climbed (fraction, 95 % CI)")
    ax.set_ylim(0, 1.3)
    ax.set_yticks([0, 0.25, 0.5, 0.75, 1.0])
    ax.set_title("Fig. 9 reproduced: paper = fa climbed at all 9, baseline at 3 of 9",
                 fontsize=9)
    ax.legend(fontsize=8, ncol=len(strategies), loc="upper center")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()


@dataclass(frozen=True)
class PaperComparison:
    markdown: str
    html: str
    figures: dict[str, bytes]
    counts: list[str]


TIME_LIMITS_S = (5.0, 10.0, 15.0, 20.0)


def climbed_within(trials: pl.DataFrame, limits_s: tuple[float, ...] = TIME_LIMITS_S) -> pl.DataFrame:
    """Per strategy and time limit T: trials that climbed at t_outcome_s <= T (the paper does
    not give its trial length, and a robot that rides the sphere may still climb later)."""
    from climb.analyze.stats import wilson_interval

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


def paper_comparison(trials: pl.DataFrame, paths: dict[str, Path]) -> PaperComparison:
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
    return PaperComparison(md, html, {"paper_fig9": fig9_figure_png(trials)}, counts)
