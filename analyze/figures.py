"""Figures as PNG bytes, drawn from DataFrames (pure: no files read or written here).

- `fig9_png(counts)`: the paper's Fig. 9 — climbed vs not per initial offset, per
  strategy, with 95 % Wilson intervals, beside the paper's own reported result.
- `fig9_rates_png(per_offset)`: the same as bars, one per (strategy, offset), for the
  paper comparison that leads `climb paper`'s report.
- `fig11_png(series, ...)`: the paper's Fig. 11 for one trial — x_P2, y_P2 (robot frame)
  with the D2 bound y = -W/2 + b, S with its zero line, motion phases shaded, entry
  times marked.
"""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import polars as pl  # noqa: E402

from climb.analyze.tables import STRATEGY, Y0  # noqa: E402
from climb.config import PAPER_Y0_M  # noqa: E402

STRATEGY_STYLE = {"baseline": ("tab:red", "o", "without strategy (baseline)"),
                  "fa": ("tab:blue", "s", "with strategy (fa, Fig. 7)"),
                  "fa_dwell": ("tab:green", "^", "fa_dwell (ours)")}
MOTION_COLORS = {0: "#dddddd", 1: "#fde0a0", 2: "#b9e3b0", 3: "#b7cff0"}
PAPER_T_D2_S = 4.5
PAPER_T_S_NEG_S = 5.2


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def fig9_png(counts: pl.DataFrame) -> bytes:
    """`counts`: one row per (strategy, y0_m) with columns n_analysed, climbed, rate,
    ci_low, ci_high (see `analyze.tables.counts_table`)."""
    fig, (ax, axp) = plt.subplots(1, 2, figsize=(11, 3.8), sharey=True,
                                  gridspec_kw={"width_ratios": [3, 2]})
    strategies = [s for s in counts.get_column("strategy").unique().sort().to_list() if s is not None]
    seen = [round(v, 6) for v in counts.get_column("y0_m").drop_nulls().to_list()]
    offsets = sorted({round(v, 6) for v in PAPER_Y0_M} | set(seen))
    pos = {v: i for i, v in enumerate(offsets)}  # categorical axis: offsets 2.5 mm apart stay legible
    width = 0.2
    for j, strat in enumerate(strategies):
        color, marker, label = STRATEGY_STYLE.get(strat, ("tab:gray", "d", str(strat)))
        sub = counts.filter((pl.col("strategy") == strat) & (pl.col("n_analysed") > 0)).sort("y0_m")
        if sub.height == 0:
            continue
        x = (np.array([pos[round(v, 6)] for v in sub.get_column("y0_m").to_list()], dtype=float)
             + (j - (len(strategies) - 1) / 2) * width)
        r = sub.get_column("rate").to_numpy()
        lo = sub.get_column("ci_low").to_numpy()
        hi = sub.get_column("ci_high").to_numpy()
        ax.errorbar(x, r, yerr=[r - lo, hi - r], fmt=marker, color=color, capsize=3,
                    label=f"{label}", ms=6)
        for xi, ri, k, n in zip(x, r, sub.get_column("climbed").to_list(),
                                sub.get_column("n_analysed").to_list()):
            ax.annotate(f"{k}/{n}", (xi, ri), textcoords="offset points", xytext=(0, 7),
                        ha="center", fontsize=7, color=color)
    ax.set_title("this reproduction: share of trials climbed (95 % Wilson CI)")
    ax.set_xlabel("initial sphere offset y0 (m, robot frame)")
    ax.set_ylabel("climbed")
    ax.set_ylim(-0.08, 1.15)
    ax.set_xticks(range(len(offsets)))
    ax.set_xticklabels([f"{v:.4f}" for v in offsets], rotation=45, fontsize=8)
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8, loc="lower left")
    # the paper's result, as far as its text carries it
    xs = np.arange(len(PAPER_Y0_M), dtype=float)
    axp.plot(xs, np.ones_like(xs), "s", color=STRATEGY_STYLE["fa"][0], label="with strategy: 3/3 climbed at every offset")
    axp.axhspan(-0.05, 0.05, xmin=0.02, xmax=0.98, color=STRATEGY_STYLE["baseline"][0], alpha=0.15)
    axp.text(xs.mean(), 0.12, "without strategy: slid at 6 of 9 offsets\n(which six: only in the "
             "figure, not in the text)", ha="center", fontsize=8, color=STRATEGY_STYLE["baseline"][0])
    axp.set_title("paper (Fig. 9, as its text reports it)")
    axp.set_xticks(xs)
    axp.set_xticklabels([f"{v:.4f}" for v in PAPER_Y0_M], rotation=45, fontsize=8)
    axp.set_xlabel("initial sphere offset y0 (m)")
    axp.grid(alpha=0.3)
    axp.legend(fontsize=8, loc="center left")
    return _png(fig)


def fig9_rates_png(per_offset: pl.DataFrame) -> bytes:
    """Climbed trials per offset, both strategies, with the paper's fa result in the title.

    `per_offset`: one row per (control.strategy, start.y0_m) with rate, ci_low, ci_high
    (`analyze.paper.per_offset`)."""
    off = per_offset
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


def _shade_motions(ax, t: np.ndarray, motion: np.ndarray) -> None:
    if not len(t):
        return
    start = 0
    for i in range(1, len(t) + 1):
        if i == len(t) or motion[i] != motion[start]:
            end_t = t[i] if i < len(t) else t[-1]
            m = int(motion[start]) if motion[start] >= 0 else -1
            ax.axvspan(t[start], end_t, color=MOTION_COLORS.get(m, "white"), alpha=0.6, lw=0)
            start = i


def fig11_png(series: pl.DataFrame, *, title: str, width_m: float, b_m: float,
              times: dict[str, float | None]) -> bytes:
    """`series`: `analyze.metrics.trial_series` (t_s, p2_x_m, p2_y_m, s_rad, motion).
    times: label -> t (s) to mark (e.g. {"P2 enters D2": 4.4, "S < 0": 5.1})."""
    t = series.get_column("t_s").to_numpy()
    x = series.get_column("p2_x_m").cast(pl.Float64).to_numpy()
    y = series.get_column("p2_y_m").cast(pl.Float64).to_numpy()
    s = series.get_column("s_rad").cast(pl.Float64).to_numpy()
    motion = series.get_column("motion").fill_null(-1).to_numpy()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 5.6), sharex=True)
    for ax in (a1, a2):
        _shade_motions(ax, t, motion)
        for label, tv in times.items():
            if tv is not None:
                ax.axvline(tv, color="k", ls="--", lw=1)
        for tv in (PAPER_T_D2_S, PAPER_T_S_NEG_S):
            ax.axvline(tv, color="tab:purple", ls=":", lw=1)
        ax.grid(alpha=0.3)
    a1.plot(t, x, color="tab:blue", label="x_P2")
    a1.plot(t, y, color="tab:orange", label="y_P2")
    bound = -width_m / 2 + b_m
    a1.axhline(bound, color="tab:red", lw=1.2, label=f"D2 bound y = -W/2 + b = {bound:.4f} m")
    a1.set_ylabel("P2, robot frame (m)")
    a1.legend(fontsize=8, loc="upper right")
    a2.plot(t, np.degrees(s), color="tab:green", label="S (Force-Angle)")
    a2.axhline(0.0, color="k", lw=1)
    a2.set_ylabel("S (deg)")
    a2.set_xlabel("t (s)")
    ymax = a1.get_ylim()[1]
    for label, tv in times.items():
        if tv is not None:
            a1.annotate(label, (tv, ymax), rotation=90, va="top", ha="right", fontsize=7)
    handles = [plt.Rectangle((0, 0), 1, 1, color=c, alpha=0.6) for c in MOTION_COLORS.values()]
    handles.append(plt.Line2D([0], [0], color="tab:purple", ls=":"))
    a2.legend(handles + a2.get_legend_handles_labels()[0][:0],
              ["no case (0)", "Motion 1", "Motion 2", "Motion 3", "paper: 4.5 s / 5.2 s"],
              fontsize=7, loc="lower left", ncol=5)
    a1.set_title(title, fontsize=9)
    return _png(fig)
