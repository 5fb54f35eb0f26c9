"""Success-rate heat maps over swept parameters: where does each half of Fig. 9 hold?

For every swept field F other than the index fields (strategy, y0, seed): one figure,
one panel per strategy, rows = the values of F, columns = the offsets y0, colour = the
fraction of trials that climbed, each cell annotated ``k/n`` and its 95 % Wilson interval.

Which trials a heat map of F uses: those whose *other* swept parameters are at the base
config's value (the one-at-a-time slice through the default). For a parameter whose base
value is not among its grid values the heat map of F averages over it instead (said in
the caption). A table beside each map gives the success rate per (strategy, value) over
all offsets. `heat_map_section` is the sweep report's section (a grid sweep's).
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from typing import Any

import polars as pl

from climb.analyze import paper_numbers as paper
from climb.analyze.context import ReportContext
from climb.analyze.document import Block, Figure, Paragraph, Section, Table
from climb.analyze.tables import (INDEX_FIELDS, STRATEGY, Y0, SweptDesign, fmt_rate, fmt_value,
                                  success_table)
from climb.config import field_value


def parameter_fields(experiment: SweptDesign) -> list[str]:
    """The swept fields that describe a modelling choice (not strategy, y0, seed)."""
    return [f for f in experiment.swept_fields if f not in INDEX_FIELDS]


def slice_for(trials: pl.DataFrame, experiment: SweptDesign, field: str) -> tuple[pl.DataFrame, list[str]]:
    """Trials for the heat map of `field`: the others at base; returns (rows, averaged)."""
    averaged: list[str] = []
    out = trials
    for other in parameter_fields(experiment):
        if other == field or other not in trials.columns:
            continue
        value = field_value(experiment.base, other)
        sub = out.filter(pl.col(other) == value)
        if sub.height == 0:
            averaged.append(other)
            continue
        out = sub
    return out, averaged


@dataclass(frozen=True)
class HeatMap:
    field: str
    table: pl.DataFrame
    """One row per (strategy, value, y0): n, k, rate, ci_low, ci_high."""
    overall: pl.DataFrame
    """One row per (strategy, value): over all offsets."""
    averaged: list[str]


def heat_maps(trials: pl.DataFrame, experiment: SweptDesign) -> list[HeatMap]:
    maps = []
    for field in parameter_fields(experiment):
        if field not in trials.columns:
            continue
        rows, averaged = slice_for(trials, experiment, field)
        if rows.height == 0:
            continue
        by = [STRATEGY, field] + ([Y0] if Y0 in rows.columns else [])
        maps.append(HeatMap(field, success_table(rows, by),
                            success_table(rows, [STRATEGY, field]), averaged))
    return maps


def heat_map_png(hm: HeatMap) -> bytes:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    t = hm.table
    strategies = sorted(t[STRATEGY].unique().to_list())
    values = sorted(t[hm.field].unique().to_list())
    ys = sorted(t[Y0].unique().to_list()) if Y0 in t.columns else [None]
    fig, axes = plt.subplots(1, len(strategies), squeeze=False, dpi=110,
                             figsize=(1.0 + 0.75 * len(ys) * len(strategies),
                                      1.4 + 0.45 * len(values)))
    image = None
    for ax, s in zip(axes[0], strategies):
        grid = np.full((len(values), len(ys)), np.nan)
        for r in t.filter(pl.col(STRATEGY) == s).iter_rows(named=True):
            i, j = values.index(r[hm.field]), ys.index(r.get(Y0))
            grid[i, j] = r["rate"]
            ax.text(j, i, f"{r['k']}/{r['n']}\n{100 * r['ci_low']:.0f}–{100 * r['ci_high']:.0f}%",
                    ha="center", va="center", fontsize=5.5,
                    color="white" if r["rate"] < 0.5 else "black")  # viridis: dark low, light high
        image = ax.imshow(grid, vmin=0, vmax=1, cmap="viridis", aspect="auto")
        ax.set_title(s, fontsize=9)
        ax.set_xticks(range(len(ys)), ["all" if y is None else f"{y:+.4f}" for y in ys],
                      rotation=60, fontsize=6)
        ax.set_yticks(range(len(values)), [fmt_value(v) for v in values], fontsize=7)
        ax.set_xlabel("y0 (m)", fontsize=7)
    axes[0][0].set_ylabel(hm.field, fontsize=7)
    if image is not None:
        fig.colorbar(image, ax=axes[0].tolist(), shrink=0.8, label="climbed (fraction)")
    fig.suptitle(f"success rate over {hm.field} x y0 (cells: climbed/trials, 95 % CI)",
                 fontsize=8)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def figure_name(field: str) -> str:
    return "heatmap_" + field.replace(".", "_")


def fig9_halves(maps: list[HeatMap]) -> list[dict[str, Any]]:
    """Per (parameter, value): at how many offsets each strategy climbed in the majority of
    its trials, and whether each half of the paper's Fig. 9 holds there (baseline at <= 3
    of 9 offsets; fa at all of them)."""
    out = []
    for hm in maps:
        if Y0 not in hm.table.columns:
            continue
        for value in hm.table[hm.field].unique(maintain_order=True).to_list():
            sub = hm.table.filter(pl.col(hm.field) == value)
            n_off = sub[Y0].n_unique()
            row: dict[str, Any] = {"field": hm.field, "value": value, "offsets": n_off}
            for strategy in ("baseline", "fa"):
                st = sub.filter(pl.col(STRATEGY) == strategy)
                row[strategy] = st.filter(pl.col("k") * 2 > pl.col("n")).height if st.height else None
            b, f = row["baseline"], row["fa"]
            # the paper: 3 of 9
            row["baseline_half"] = None if b is None else \
                b * paper.N_OFFSETS <= n_off * paper.OFFSETS_CLIMBED["baseline"]
            row["fa_half"] = None if f is None else f == n_off
            out.append(row)
    return out


def _halves_table(maps: list[HeatMap]) -> Table:
    def yes(v: bool | None) -> str:
        return "–" if v is None else ("yes" if v else "no")

    def cnt(k: int | None, offsets: int) -> str:
        return "–" if k is None else f"{k}/{offsets}"

    head = ["parameter = value", "baseline: offsets climbed", "fa: offsets climbed",
            "baseline half holds (climbed at <= 1/3 of offsets)", "fa half holds (all offsets)"]
    rows = [[f"{r['field']} = {fmt_value(r['value'])}", cnt(r["baseline"], r["offsets"]),
             cnt(r["fa"], r["offsets"]), yes(r["baseline_half"]), yes(r["fa_half"])]
            for r in fig9_halves(maps)]
    return Table.of(head, rows)


INTRO = ("Each map: rows = the parameter's values, columns = the initial offset y0, "
         "one panel per strategy; colour = fraction of trials that climbed over (analyze/'s "
         "classification), cells = climbed/trials and the 95 % Wilson interval. The other "
         "swept parameters are held at the base config's value. " + paper.FIG9_SENTENCE)
HALVES_INTRO = ("Where does each half of Fig. 9 hold? An offset counts as climbed when "
                "more than half of its trials climbed; the other parameters at the base value.")


def heat_map_blocks(maps: list[HeatMap]) -> list[Block]:
    """Every heat map (drawn once) with its overall table, after the Fig. 9 halves."""
    if not maps:
        return [Paragraph("No modelling parameter was swept (only strategy, offsets, seeds): "
                          "no heat map.")]
    blocks: list[Block] = [Paragraph(INTRO),
                           Section("Where each half of Fig. 9 holds",
                                   (Paragraph(HALVES_INTRO), _halves_table(maps)))]
    for hm in maps:
        head = ["strategy", hm.field, "climbed over all offsets (95 % CI)"]
        rows = [[r[STRATEGY], fmt_value(r[hm.field]), fmt_rate(r["k"], r["n"], r["ci_low"], r["ci_high"])]
                for r in hm.overall.iter_rows(named=True)]
        note = (f"Averaged over {', '.join(hm.averaged)} (base value not in its grid)."
                if hm.averaged else "")
        blocks.append(Section(hm.field, (*((Paragraph(note),) if note else ()),
                                         Figure(figure_name(hm.field), heat_map_png(hm), hm.field),
                                         Table.of(head, rows))))
    return blocks


def heat_map_section(trials: pl.DataFrame, ctx: ReportContext) -> Section | None:
    """The heat maps of a grid sweep (not `climb paper`, not a [random] experiment)."""
    d = ctx.design
    if d is None or d.paper or d.samples is not None:
        return None
    return Section("Success rate over the swept parameters (heat maps)",
                   tuple(heat_map_blocks(heat_maps(trials, d))))
