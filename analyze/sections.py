"""The sections of every report: outcome counts, Fig. 9, Fig. 11, what each motion does,
where S is undefined, the recorder's disagreements and the files not analysed.

Each is a function ``(trials, context) -> Section | None`` (None: it does not apply to
these trials); `analyze.report.SECTIONS` puts them in order. A field that varies between
the trials (the engine first) splits every table and figure (analyze.pooling: a column
of its own, a figure per group).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import polars as pl

from climb.analyze import figures, motions
from climb.analyze.context import ReportContext
from climb.analyze.document import Block, Bullets, Figure, Paragraph, Section, Table
from climb.analyze.fig9 import fig9_png
from climb.analyze.metrics import trial_series
from climb.analyze.offsets import with_offset_bins
from climb.analyze.paper import covers_paper_grid, d2_time, fig11_selection
from climb.analyze.pooling import sort_split, with_split_columns
from climb.analyze.tables import cells, counts_table, failure_modes_table, strategy_totals
from climb.trialfile import read_trial

RATE_COLUMN = "climbed rate (95 % CI)"
COUNT_COLUMNS = ("strategy", "y0_m", "n_files", "climbed", "carried_back", "slid", "tipped", "undecided",
                 "stopped", "not_ok", RATE_COLUMN)
OUTCOMES_NOTE = ("Outcomes are climb analyze's classification of the recorded poses "
                 "(analyze/classify.py). carried_back: the sphere ended behind the robot only "
                 "because the robot rode it backward, ending more than carried_back_m (0.1 m) "
                 "behind its start: not a "
                 "climb. Undecided: a recording that ended early without a decision. Stopped: "
                 "the recorder stopped the trial (interrupted, timeout or failed) or its trajectory diverged: no outcome, "
                 "in no rate.")
MOTIONS_NOTE = ("Per strategy and commanded motion (0 = S undefined, Fig. 7 has no branch: both "
                "tracks forward): control steps; the mean rate of the sphere contact P2 in the "
                "robot frame over consecutive steps with P2 (motion of the earlier step, pairs "
                "faster than 1 m/s skipped), 95 % cluster-bootstrap interval over trials; whether "
                "that is Fig. 6's direction; the mean yaw rate (Motion 1's ideal pivot about the "
                "right crawler: v r / (W/2) = 0.68 rad/s at the defaults); the instantaneous centre "
                "of rotation (robot frame, weighted median); how often it lies nearer P2 (the "
                "sphere) than P3; the mean share of the robot's weight on the sphere.")
UNDEFINED_NOTE = ("Of the control steps with a sphere contact, the share whose Force-Angle S is "
                  "undefined (pooled over trials; smallest and largest trial). Of the steps with S "
                  "defined (mean over trials): a line support (P1 = P3: the robot on one ground "
                  "point and the sphere), and a counter-clockwise P1 -> P2 -> P3 seen from above "
                  "(support_hull: P2 inside the ground contacts' hull; crawler_mean: the sphere "
                  "contact behind the ground points).")
UNDEFINED_COLUMNS = ("strategy", "n_trials", "sphere_contact_steps", "s_undefined_share",
                     "min_trial_share", "max_trial_share", "line_support_share", "ccw_share")
FIG9_NOTE_PAPER = ("Each panel: the share of this run's trials that climbed over at each "
                   "initial offset (95 % Wilson interval, trials climbed / run above each bar), "
                   "hatched: the paper's outcome where its text gives one; right: offsets "
                   "climbed (at least 2 of 3 trials), this run and the paper.")
FIG9_NOTE = ("The share of trials that climbed over at each initial offset, per strategy "
             "(95 % Wilson interval, trials climbed / run above each bar).")
FIG9_NAME = "fig9_climbed_per_offset"


def with_split(columns: Sequence[str], split: Sequence[str]) -> list[str]:
    """`columns` with the split fields right after "strategy"."""
    out = list(columns)
    at = out.index("strategy") + 1 if "strategy" in out else 0
    return out[:at] + [c for c in split if c not in out] + out[at:]


def ci_rows(df: pl.DataFrame) -> list[dict[str, Any]]:
    """Counts rows with the climbed rate and its interval as one cell."""
    rows = df.to_dicts()
    for r in rows:
        r[RATE_COLUMN] = ("" if r.get("rate") is None else
                          f"{r['rate']:.2f} ({r['ci_low']:.2f}-{r['ci_high']:.2f})")
    return rows


def dict_table(rows: Sequence[dict[str, Any]], columns: Sequence[str]) -> Table:
    return Table.of(columns, cells(rows, columns))


def _sorted_bins(counts: pl.DataFrame, split: Sequence[str] = ()) -> pl.DataFrame:
    """Binned offsets ("[-0.150, -0.100]") in numeric order."""
    if counts.height == 0 or counts.schema.get("y0_m") != pl.String:
        return counts
    key = pl.col("y0_m").str.strip_chars("[").str.split(",").list.first().cast(pl.Float64)
    return sort_split(counts.with_columns(key.alias("__k")), ("strategy", *split, "__k")).drop("__k")


def binned(ctx: ReportContext) -> tuple[pl.DataFrame, bool]:
    """(the trials with sampled offsets binned, whether they were), once per report."""
    return ctx.once("sections.binned", lambda: with_offset_bins(
        ctx.trials, force="start.y0_m" in ctx.sampled_fields))


def offset_counts(trials: pl.DataFrame, split: Sequence[str]) -> pl.DataFrame:
    """Outcome counts per (strategy, split fields, offset), binned offsets in order."""
    return _sorted_bins(counts_table(trials, split=split), split)


def summary_table(ctx: ReportContext) -> Table:
    """The per-offset counts (what `climb analyze` prints)."""
    split = ctx.pooling.split
    return dict_table(ci_rows(offset_counts(binned(ctx)[0], split)), with_split(COUNT_COLUMNS, split))


def paper_grid(ctx: ReportContext) -> bool:
    """Every group of trials ran the paper's Fig. 9 grid (analyze.paper.covers_paper_grid)."""
    return ctx.once("sections.paper_grid", lambda: all(
        covers_paper_grid(sub) for _, sub in ctx.pooling.groups(ctx.trials)))


# ------------------------------------------------------------------ outcome counts
def outcomes_section(trials: pl.DataFrame, ctx: ReportContext) -> Section | None:
    split = ctx.pooling.split
    cols = [c for c in with_split(COUNT_COLUMNS, split) if c != "y0_m"]
    return Section("Outcomes per strategy", (
        Paragraph(OUTCOMES_NOTE), dict_table(ci_rows(strategy_totals(trials, split=split)), cols)))


def offsets_section(trials: pl.DataFrame, ctx: ReportContext) -> Section | None:
    title = ("Outcomes per strategy and initial offset"
             + (" (offsets sampled: binned into equal-width ranges)" if binned(ctx)[1] else ""))
    return Section(title, (summary_table(ctx),))


def failure_modes_section(trials: pl.DataFrame, ctx: ReportContext) -> Section | None:
    split = ctx.pooling.split
    fm = failure_modes_table(trials, split=split).to_dicts()
    if not fm:
        return None
    return Section("How the slid trials failed",
                   (dict_table(fm, with_split(["strategy", "failure_mode", "n"], split)),))


# ------------------------------------------------------------------ Fig. 9
def _fig9(ctx: ReportContext) -> Section:
    paper = paper_grid(ctx)
    view, _ = binned(ctx)
    groups = ctx.pooling.groups(view)
    blocks: list[Block] = [Paragraph(FIG9_NOTE_PAPER if paper else FIG9_NOTE)]
    if len(groups) == 1:
        blocks.append(Figure(FIG9_NAME, fig9_png(offset_counts(view, ()), paper=paper), "Fig. 9"))
    else:
        raw = ctx.pooling.groups(ctx.trials)  # the same groups, offsets as numbers
        for i, ((label, sub), (_, numbers)) in enumerate(zip(groups, raw)):
            png = fig9_png(offset_counts(sub, ()), paper=covers_paper_grid(numbers))
            blocks.append(Section(label, (Figure(f"{FIG9_NAME}_{i + 1}", png, f"Fig. 9, {label}"),)))
    return Section("Fig. 9: climbed per offset" + (", this run beside the paper" if paper else ""),
                   tuple(blocks))


def fig9_paper_section(trials: pl.DataFrame, ctx: ReportContext) -> Section | None:
    """Fig. 9 beside the paper's, up front: only when the paper's grid was run."""
    return _fig9(ctx) if paper_grid(ctx) else None


def fig9_section(trials: pl.DataFrame, ctx: ReportContext) -> Section | None:
    """Fig. 9 of any other set of trials, after the counts."""
    return None if paper_grid(ctx) else _fig9(ctx)


# ------------------------------------------------------------------ Fig. 11
def fig11_section(trials: pl.DataFrame, ctx: ReportContext) -> Section | None:
    """P2 and S over time for the Fig. 11 trial(s) (analyze.paper.fig11_selection)."""
    rows = fig11_selection(ctx).to_dicts()
    if not rows:
        return None
    split = ctx.pooling.split
    blocks: list[Block] = []
    notes: list[str] = []
    for i, row in enumerate(rows):
        try:
            rec = (ctx.read_recording(row["file"]) if ctx.read_recording is not None
                   else read_trial(row["file"], topics={"/stability", "/command"}))
            series = trial_series(rec)
        except Exception as exc:  # noqa: BLE001 - a bad file must not stop the report
            notes.append(f"{row['file']}: no Fig. 11 ({' '.join(str(exc).split())[:150]})")
            continue
        width = row.get("robot.width_m") or 0.33
        b = row.get("control.region_b_m") or 0.0825
        times = {"P2 in D2": d2_time(row),
                 "P2 in D1∩D2": row.get("t_enter_d1_d2_s"), "S < 0": row.get("t_s_negative_s"),
                 f"{row.get('outcome') or 'no outcome'}": row.get("t_outcome_s")}
        name = f"fig11_trial{i + 1}"
        title = (f"{Path(row['file']).name}: strategy {row.get('strategy')}, y0 = {row.get('y0_m')}, "
                 f"seed {row.get('seed')}, outcome {row.get('outcome')}"
                 + "".join(f", {f} {row.get(f) or 'pybullet'}" if f == "physics.engine"
                           else f", {f} {row.get(f)}" for f in split))
        blocks.append(Figure(name, figures.fig11_png(series, title=title, width_m=width, b_m=b,
                                                     times=times), name))
    if notes:
        blocks.append(Bullets(tuple(notes)))
    return Section("Fig. 11: P2 and S over time", tuple(blocks))


# ------------------------------------------------------------------ mechanisms
def motion_table(ctx: ReportContext) -> pl.DataFrame:
    """analyze.motions' table per strategy (and split field): motions.csv and its section."""
    by = ("strategy", *ctx.pooling.split)
    return ctx.once("sections.motions", lambda: sort_split(
        motions.motions_table(with_split_columns(ctx.trials, by), by=by), (*by, "motion")))


def motions_section(trials: pl.DataFrame, ctx: ReportContext) -> Section | None:
    table = motion_table(ctx)
    if not table.height:
        return None
    split = ctx.pooling.split
    rows = [{**{f: r.get(f) for f in split}, **s}
            for r, s in zip(table.to_dicts(), motions.summary_rows(table))]
    return Section("What each motion does (Fig. 6), measured", (
        Paragraph(MOTIONS_NOTE), dict_table(rows, with_split(motions.SUMMARY_COLUMNS, split)),
        Paragraph("Every column, with intervals: motions.csv.")))


def s_undefined_section(trials: pl.DataFrame, ctx: ReportContext) -> Section | None:
    split = ctx.pooling.split
    by = ("strategy", *split)
    table = sort_split(motions.s_undefined_table(with_split_columns(trials, by), by=by), by)
    if not table.height:
        return None
    return Section("Where S is undefined", (
        Paragraph(UNDEFINED_NOTE), dict_table(table.to_dicts(), with_split(UNDEFINED_COLUMNS, split))))


# ------------------------------------------------------------------ the files
def disagreements_section(trials: pl.DataFrame, ctx: ReportContext) -> Section | None:
    cols = ["file", "outcome", "recorder_outcome", "recorder_termination_reason"]
    rows = trials.filter(pl.col("recorder_disagrees").fill_null(False)).select(cols).to_dicts()
    if not rows:
        return None
    return Section("Where the recorder's own opinion differs", (dict_table(rows, cols),))


def not_ok_section(trials: pl.DataFrame, ctx: ReportContext) -> Section | None:
    cols = ["file", "status", "error"]
    rows = trials.filter(pl.col("status") != "ok").select(cols).to_dicts()
    if not rows:
        return None
    return Section("Files not fully analysed", (dict_table(rows, cols),))
