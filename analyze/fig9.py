"""The report's one Fig. 9: share of trials climbed per initial offset, one panel per
strategy (the paper's layout: without the strategy above, with it below), in each
strategy's colour (`climb.palette`); with the paper's outcome drawn beside ours when the
paper's grid was run, and legends outside the data.

Pure: a counts DataFrame in, PNG bytes out.
"""

from __future__ import annotations

import io
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import polars as pl  # noqa: E402

from climb.analyze.paper_numbers import N_OFFSETS, PAPER_Y0_M  # noqa: E402
from climb.analyze.paper_numbers import OFFSETS_CLIMBED as PAPER_OFFSETS_CLIMBED  # noqa: E402
from climb.analyze.paper_numbers import PER_OFFSET_CLIMBED as PAPER_PER_OFFSET_CLIMBED  # noqa: E402
from climb.palette import PAPER_COLOUR, strategy_colours  # noqa: E402

PAPER_LABELS = {"baseline": "without the strategy (baseline)", "fa": "with the strategy (fa, Fig. 7)"}
#: Panel order: the paper's two methods first, as in its figure.
ORDER = ("baseline", "fa")


def _order(strategies: list[str]) -> list[str]:
    return sorted(strategies, key=lambda s: (ORDER.index(s) if s in ORDER else len(ORDER), s))


def fig9_png(counts: pl.DataFrame, *, paper: bool) -> bytes:
    """`counts`: one row per (strategy, y0_m) with n_analysed, climbed, rate, ci_low,
    ci_high (`analyze.report.counts_table`); y0_m a number, or a bin's label (string) for
    sampled offsets. `paper`: the paper's grid was run, so draw its outcome beside ours
    (only against numeric offsets: a set whose offsets were binned, e.g. sampled worlds
    pooled with the paper's grid, is drawn without the paper's bars)."""
    counts = counts.filter(pl.col("strategy").is_not_null() & pl.col("y0_m").is_not_null())
    if counts.height == 0:
        fig, ax = plt.subplots(figsize=(6, 1.5))
        ax.axis("off")
        ax.text(0.5, 0.5, "Fig. 9: no trial with a strategy and an offset in this set",
                ha="center", va="center", fontsize=9)
        return _png(fig)
    strategies = _order(counts.get_column("strategy").unique().to_list())
    colours = strategy_colours(strategies)
    numeric = counts.schema["y0_m"] != pl.String
    paper = paper and numeric
    keys = sorted(counts.get_column("y0_m").unique().to_list(),
                  key=lambda v: float(v) if numeric else float(v.strip("[").split(",")[0]))
    if paper and numeric:
        keys = sorted({round(float(k), 6) for k in keys} | {round(v, 6) for v in PAPER_Y0_M})
    pos = {round(float(k), 6) if numeric else k: i for i, k in enumerate(keys)}
    n = max(1, len(strategies))
    side = paper and any(s in PAPER_OFFSETS_CLIMBED for s in strategies)
    fig, axes = plt.subplots(n, 2 if side else 1, figsize=(10 if side else 8.5, 1.2 + 1.9 * n),
                             squeeze=False, sharex="col",
                             gridspec_kw={"width_ratios": [5, 1]} if side else None)
    width = 0.38 if paper else 0.7
    handles: dict[str, Any] = {}
    for row, strat in enumerate(strategies):
        ax = axes[row][0]
        colour = colours[strat]
        sub = counts.filter((pl.col("strategy") == strat) & (pl.col("n_analysed") > 0))
        xs = np.array([pos[round(float(v), 6) if numeric else v] for v in sub.get_column("y0_m")],
                      dtype=float)
        shift = -width / 2 if paper else 0.0
        rate = sub.get_column("rate").to_numpy()
        err = [rate - sub.get_column("ci_low").to_numpy(), sub.get_column("ci_high").to_numpy() - rate]
        bars = ax.bar(xs + shift, rate, width=width, color=colour, yerr=err, capsize=2,
                      ecolor="#444444", error_kw={"lw": 0.8})
        handles[f"{strat}: this run (95 % Wilson CI)"] = bars
        for x, r, k, m in zip(xs + shift, rate, sub.get_column("climbed"), sub.get_column("n_analysed")):
            ax.text(x, 1.04, f"{k}/{m}", ha="center", va="bottom", fontsize=6.5, color=colour)
        if paper and strat in PAPER_PER_OFFSET_CLIMBED:
            px = np.array([pos[round(v, 6)] for v in PAPER_Y0_M], dtype=float) + width / 2
            pb = ax.bar(px, np.full(len(px), PAPER_PER_OFFSET_CLIMBED[strat]), width=width,
                        color="white", edgecolor=PAPER_COLOUR, hatch="///", lw=0.8)
            handles["paper: climbed at this offset (its text)"] = pb
        title = PAPER_LABELS.get(strat, strat) if paper else strat
        if paper and strat in PAPER_OFFSETS_CLIMBED and strat not in PAPER_PER_OFFSET_CLIMBED:
            title += (f"  —  paper: climbed at {PAPER_OFFSETS_CLIMBED[strat]} of {N_OFFSETS} offsets "
                      "(right); which ones, only its figure shows")
        ax.set_title(title, fontsize=8.5, loc="left", color=colour)
        ax.set_ylim(0, 1.2)
        ax.set_yticks([0, 0.5, 1.0])
        ax.set_ylabel("climbed", fontsize=8)
        ax.grid(axis="y", alpha=0.3)
        if side:
            sa = axes[row][1]
            if strat in PAPER_OFFSETS_CLIMBED:
                ours_offsets = int(((sub.get_column("climbed") * 2) > sub.get_column("n_analysed")).sum())
                total = N_OFFSETS
                sa.bar([0], [ours_offsets], color=colour, width=0.6)
                sa.bar([1], [PAPER_OFFSETS_CLIMBED[strat]], color="white", edgecolor=PAPER_COLOUR,
                       hatch="///", width=0.6)
                for x, v in ((0, ours_offsets), (1, PAPER_OFFSETS_CLIMBED[strat])):
                    sa.text(x, v + 0.3, f"{v}/{total}", ha="center", fontsize=7)
                sa.set_xticks([0, 1], ["this run", "paper"], fontsize=7)
                sa.set_ylim(0, total + 2)
                sa.set_yticks([0, 3, 6, 9])
                sa.tick_params(labelsize=7)
                sa.set_title("offsets climbed\n(≥ 2 of 3 trials)", fontsize=7.5)
            else:
                sa.axis("off")
    bottom = axes[-1][0]
    labels = [f"{float(k):+.4f}" for k in keys] if numeric else list(keys)
    bottom.set_xticks(range(len(keys)), labels, rotation=45 if len(keys) > 5 else 0, fontsize=7,
                      ha="right" if len(keys) > 5 else "center")
    bottom.set_xlabel("initial sphere offset y0 (m, robot frame)"
                      + ("" if numeric else ", binned (sampled values)"), fontsize=8)
    fig.suptitle("Fig. 9: share of trials that climbed over, per initial offset"
                 + (" — this run beside the paper" if paper else ""), fontsize=10)
    fig.legend(list(handles.values()), list(handles), loc="upper center",
               bbox_to_anchor=(0.5, 0.0), ncol=min(3, len(handles)), fontsize=7.5, frameon=False)
    fig.tight_layout()
    return _png(fig)


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()
