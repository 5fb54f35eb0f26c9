"""The batch report: trials table -> trials.parquet, trials.csv, summary.md, report.html,
figures/*.png.

    >>> from analyze.report import Section, write_report
    >>> write_report(trials, Path("data/report"),
    ...              extra_sections=[Section("Sensitivity", markdown="...", html="<p>...</p>",
    ...                                      figures={"heat_friction": png_bytes})])

Tables and comparisons are pure functions of the trials DataFrame (`counts_table`,
`paper_comparison`); figures come from `analyze.figures`. The only input read here is
each Fig. 11 trial's own recording (its time series). report.html is one self-contained
file (figures embedded as base64 PNG, no external links needed) and every string that
comes from a recording is escaped with html.escape.
"""

from __future__ import annotations

import base64
import html
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import polars as pl

from climb.analyze import figures, motions
from climb.analyze.metrics import STOPPED_STATUSES, trial_series
from climb.analyze.stats import wilson_interval
from climb.config import PAPER_Y0_M
from climb.errors import AnalyzeError
from climb.trialfile import read_trial

FIG11_Y0_M = -0.1425
FIG11_STRATEGY = "fa"
#: How far (s) our Fig. 11 times may be from the paper's and still "agree".
TIMING_TOLERANCE_S = 1.0
MAX_FIG11 = 3


@dataclass(frozen=True)
class Section:
    """An extra report section (e.g. the sweep's sensitivity heat maps).

    heading: plain text; markdown: body for summary.md; html: body for report.html
    (trusted HTML: escape file-derived strings yourself); figures: name -> PNG bytes,
    written to figures/<name>.png, linked from summary.md and embedded in report.html.
    """

    heading: str
    markdown: str = ""
    html: str = ""
    figures: dict[str, bytes] = field(default_factory=dict)


# ------------------------------------------------------------------ pure tables
def counts_table(trials: pl.DataFrame) -> pl.DataFrame:
    """Outcome counts per (strategy, y0_m), with the climbed rate and its 95 % Wilson CI.

    Columns: strategy, y0_m, n_files, n_analysed (an outcome was decided), climbed,
    slid, tipped, undecided (no outcome decided in a trial that ran its course), stopped
    (interrupted, timeout or failed: no outcome, not in the rate), not_ok (another status
    than ok or stopped), rate, ci_low, ci_high.
    """
    return _outcome_counts(trials, ["strategy", "y0_m"])


def _outcome_counts(trials: pl.DataFrame, by: list[str]) -> pl.DataFrame:
    g = (trials.group_by(*by)
         .agg(pl.len().alias("n_files"),
              pl.col("outcome").is_not_null().sum().alias("n_analysed"),
              (pl.col("outcome") == "climbed").sum().alias("climbed"),
              (pl.col("outcome") == "slid").sum().alias("slid"),
              (pl.col("outcome") == "tipped").sum().alias("tipped"),
              (pl.col("outcome").is_null() & ~_stopped()).sum().alias("undecided"),
              _stopped().sum().alias("stopped"),
              (~pl.col("status").is_in(["ok", *STOPPED_STATUSES])).sum().alias("not_ok"))
         .sort(*by, nulls_last=True))
    return _with_rates(g)


def _stopped() -> pl.Expr:
    """Trials the recorder stopped before they ran their course (no outcome, counted apart)."""
    return pl.col("status").is_in(list(STOPPED_STATUSES))


def _with_rates(g: pl.DataFrame) -> pl.DataFrame:
    ks = g.get_column("climbed").fill_null(0).to_list()
    ns = g.get_column("n_analysed").fill_null(0).to_list()
    cis = [wilson_interval(int(k), int(n)) for k, n in zip(ks, ns)]
    return g.with_columns(
        pl.Series("rate", [k / n if n else None for k, n in zip(ks, ns)], dtype=pl.Float64),
        pl.Series("ci_low", [c[0] for c in cis], dtype=pl.Float64),
        pl.Series("ci_high", [c[1] for c in cis], dtype=pl.Float64))


def strategy_totals(trials: pl.DataFrame) -> pl.DataFrame:
    """Counts per strategy over all offsets (same columns as `counts_table`, no y0_m)."""
    return _outcome_counts(trials, ["strategy"])


def failure_modes_table(trials: pl.DataFrame) -> pl.DataFrame:
    """How the slid trials failed, per strategy."""
    return (trials.filter(pl.col("outcome") == "slid")
            .group_by("strategy", "failure_mode").agg(pl.len().alias("n"))
            .sort("strategy", "failure_mode", nulls_last=True))


def _offset_failed(counts: pl.DataFrame, strategy: str) -> dict[float, bool]:
    """Offset -> True when most of its decided trials did not climb."""
    sub = counts.filter((pl.col("strategy") == strategy) & (pl.col("n_analysed") > 0))
    return {round(float(r["y0_m"]), 6): r["climbed"] * 2 < r["n_analysed"]
            for r in sub.iter_rows(named=True) if r["y0_m"] is not None}


def paper_comparison(trials: pl.DataFrame, fig11_rows: Sequence[dict[str, Any]] = (),
                     tolerance_s: float = TIMING_TOLERANCE_S) -> list[dict[str, str]]:
    """Rows (item, paper, ours, verdict) of where this reproduction agrees with the paper.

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
        ours = (f"slid (majority) at {len(failed)} of {len(covered)} paper offsets tested"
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
    failed = trials.filter((pl.col("strategy") == "baseline")
                           & pl.col("outcome").is_in(["slid", "tipped"]))
    if failed.height:
        reached = int(failed.get_column("t_enter_d1_d2_s").is_not_null().sum())
        out.append({"item": "Fig. 9, baseline failures",
                    "paper": "the sphere never reached the climbable region (D1 ∩ D2)",
                    "ours": f"P2 reached D1 ∩ D2 in {reached} of {failed.height} failed "
                            "baseline trial(s)",
                    "verdict": "agrees" if reached == 0 else "disagrees"})
    out.extend(_fig11_rows(fig11_rows, tolerance_s))
    return out


def _median(values: list[float | None]) -> float | None:
    v = sorted(x for x in values if x is not None and math.isfinite(x))
    if not v:
        return None
    m = len(v) // 2
    return v[m] if len(v) % 2 else (v[m - 1] + v[m]) / 2


def _d2_time(row: dict[str, Any]) -> float | None:
    """The D2 entry to compare with the paper's 4.5 s: the one that led to S < 0, else the first."""
    t = row.get("t_d2_before_s_negative_s")
    return t if t is not None else row.get("t_enter_d2_s")


def _fig11_rows(rows: Sequence[dict[str, Any]], tol: float) -> list[dict[str, str]]:
    label = f"Fig. 11 ({FIG11_STRATEGY}, y0 = {FIG11_Y0_M})"
    if not rows:
        return [{"item": label, "paper": "D2 entry ~4.5 s, S < 0 ~5.2 s, then climbs over",
                 "ours": "no such trial in this set", "verdict": "no data"}]
    n = len(rows)
    t_d2 = _median([_d2_time(r) for r in rows])
    t_first = _median([r.get("t_enter_d2_s") for r in rows])
    t_neg = _median([r.get("t_s_negative_s") for r in rows])
    climbed = sum(1 for r in rows if r.get("outcome") == "climbed")

    def timing(t: float | None, ref: float) -> tuple[str, str]:
        if t is None:
            return "never", "disagrees"
        return f"{t:.2f} s", "agrees" if abs(t - ref) <= tol else "disagrees"

    s1, v1 = timing(t_d2, figures.PAPER_T_D2_S)
    s2, v2 = timing(t_neg, figures.PAPER_T_S_NEG_S)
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


# --------------------------------------------------------------------- rendering
def _fmt(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.4g}"
    return str(v)


def _md_table(rows: list[dict[str, Any]], columns: Sequence[str]) -> str:
    def cell(v: Any) -> str:
        return _fmt(v).replace("|", "\\|").replace("\n", " ")
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(cell(r.get(c)) for c in columns) + " |" for r in rows]
    return "\n".join(lines)


def _html_table(rows: list[dict[str, Any]], columns: Sequence[str]) -> str:
    head = "".join(f"<th>{html.escape(c)}</th>" for c in columns)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(_fmt(r.get(c)))}</td>" for c in columns)
                   + "</tr>" for r in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _ci_rows(df: pl.DataFrame) -> list[dict[str, Any]]:
    rows = df.to_dicts()
    for r in rows:
        r["climbed rate (95 % CI)"] = ("" if r.get("rate") is None else
                                       f"{r['rate']:.2f} ({r['ci_low']:.2f}-{r['ci_high']:.2f})")
    return rows


COUNT_COLUMNS = ("strategy", "y0_m", "n_files", "climbed", "slid", "tipped", "undecided",
                 "stopped", "not_ok", "climbed rate (95 % CI)")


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


def summary_table_text(trials: pl.DataFrame) -> str:
    """The counts table as markdown (what `climb analyze` prints)."""
    return _md_table(_ci_rows(counts_table(trials)), COUNT_COLUMNS)


def _select_fig11(trials: pl.DataFrame) -> pl.DataFrame:
    if trials.height == 0:
        return trials
    sel = trials.filter((pl.col("strategy") == FIG11_STRATEGY)
                        & ((pl.col("y0_m") - FIG11_Y0_M).abs() < 1e-6)
                        & pl.col("status").is_in(["ok", "incomplete"]))
    return sel.sort("seed", "file", nulls_last=True).head(MAX_FIG11)


def write_report(trials: pl.DataFrame, out_dir: Path, *, title: str = "climb: trial analysis",
                 extra_sections: Sequence[Section] = (),
                 fig11_files: Sequence[str | Path] | None = None) -> Path:
    """Write trials.parquet, trials.csv, summary.md, report.html and figures/*.png into
    `out_dir`; return the path of report.html.

    trials: `analyze.batch.analyze_paths`'s DataFrame. fig11_files: recordings to draw
    Fig. 11 for (default: the fa trial(s) at y0 = -0.1425, at most 3), each must be a
    `file` of `trials`. extra_sections are appended (see `Section`).
    """
    out_dir = Path(out_dir)
    fig_dir = out_dir / "figures"
    motion_table = motions.motions_table(trials)
    undefined = motions.s_undefined_table(trials)
    try:
        fig_dir.mkdir(parents=True, exist_ok=True)
        trials.write_parquet(out_dir / "trials.parquet")
        trials.write_csv(out_dir / "trials.csv")
        motion_table.write_csv(out_dir / "motions.csv")
    except OSError as exc:
        raise AnalyzeError(f"{out_dir}: cannot write the report ({exc.strerror or exc})") from exc

    counts = counts_table(trials)
    totals = strategy_totals(trials)
    figs: dict[str, bytes] = {"fig9_climbed_per_offset": figures.fig9_png(counts)}
    if fig11_files is None:
        fig11 = _select_fig11(trials)
    else:
        wanted = {str(f) for f in fig11_files}
        fig11 = trials.filter(pl.col("file").is_in(list(wanted)))
    fig11_rows = fig11.to_dicts()
    fig11_notes: list[str] = []
    fig11_names: list[str] = []
    for i, row in enumerate(fig11_rows):
        try:
            rec = read_trial(row["file"], topics={"/stability", "/command"})
            series = trial_series(rec)
        except Exception as exc:  # noqa: BLE001 - a bad file must not stop the report
            fig11_notes.append(f"{row['file']}: no Fig. 11 ({' '.join(str(exc).split())[:150]})")
            continue
        width = row.get("robot.width_m") or 0.33
        b = row.get("control.region_b_m") or 0.0825
        times = {"P2 in D2": _d2_time(row),
                 "P2 in D1∩D2": row.get("t_enter_d1_d2_s"), "S < 0": row.get("t_s_negative_s"),
                 f"{row.get('outcome') or 'no outcome'}": row.get("t_outcome_s")}
        name = f"fig11_trial{i + 1}"
        ttl = (f"{Path(row['file']).name}: strategy {row.get('strategy')}, y0 = {row.get('y0_m')}, "
               f"seed {row.get('seed')}, outcome {row.get('outcome')}")
        figs[name] = figures.fig11_png(series, title=ttl, width_m=width, b_m=b, times=times)
        fig11_names.append(name)
    comparison = paper_comparison(trials, fig11_rows)

    for sec in extra_sections:
        for name in sec.figures:
            if name in figs:
                raise AnalyzeError(f"extra section {sec.heading!r}: figure name {name!r} is taken")
        figs.update(sec.figures)
    for name, png in figs.items():
        (fig_dir / f"{name}.png").write_bytes(png)

    not_ok = trials.filter(pl.col("status") != "ok").select("file", "status", "error").to_dicts()
    disagree = trials.filter(pl.col("recorder_disagrees").fill_null(False)).select(
        "file", "outcome", "recorder_outcome", "recorder_termination_reason").to_dicts()
    fm = failure_modes_table(trials).to_dicts()
    ctx = dict(title=title, counts=_ci_rows(counts), totals=_ci_rows(totals), fm=fm,
               motions=motions.summary_rows(motion_table) if motion_table.height else [],
               undefined=undefined.to_dicts() if undefined.height else [],
               comparison=comparison, not_ok=not_ok, disagree=disagree, n=trials.height,
               fig11_names=fig11_names, fig11_notes=fig11_notes, extra=list(extra_sections))
    (out_dir / "summary.md").write_text(_summary_md(ctx), encoding="utf-8")
    report = out_dir / "report.html"
    report.write_text(_report_html(ctx, figs), encoding="utf-8")
    return report


def _summary_md(c: dict[str, Any]) -> str:
    tot_cols = [col for col in COUNT_COLUMNS if col != "y0_m"]
    parts = [f"# {c['title']}", "", f"{c['n']} recording(s).", "",
             "## Outcomes per strategy", "", _md_table(c["totals"], tot_cols), "",
             "## Outcomes per strategy and initial offset", "",
             _md_table(c["counts"], COUNT_COLUMNS), "",
             "## How the slid trials failed", "", _md_table(c["fm"], ["strategy", "failure_mode", "n"]), "",
             "## Fig. 9: climbed per offset, with and without the strategy", "",
             "![Fig. 9](figures/fig9_climbed_per_offset.png)", "",
             "## Fig. 11: P2 and S over time", ""]
    if c["fig11_names"]:
        parts += [f"![{n}](figures/{n}.png)" for n in c["fig11_names"]]
    else:
        parts.append(f"No {FIG11_STRATEGY} trial at y0 = {FIG11_Y0_M} in this set.")
    parts += [*(f"- {note}" for note in c["fig11_notes"]), ""]
    if c["motions"]:
        parts += ["## What each motion does (Fig. 6), measured", "", MOTIONS_NOTE, "",
                  _md_table(c["motions"], motions.SUMMARY_COLUMNS), "",
                  "Every column, with intervals: motions.csv.", ""]
    if c["undefined"]:
        parts += ["## Where S is undefined", "", UNDEFINED_NOTE, "",
                  _md_table(c["undefined"], UNDEFINED_COLUMNS), ""]
    parts += ["## Agreement with the paper", "",
              _md_table(c["comparison"], ["item", "paper", "ours", "verdict"]), ""]
    if c["disagree"]:
        parts += ["## Where the recorder's own opinion differs", "",
                  _md_table(c["disagree"], ["file", "outcome", "recorder_outcome",
                                            "recorder_termination_reason"]), ""]
    if c["not_ok"]:
        parts += ["## Files not fully analysed", "", _md_table(c["not_ok"], ["file", "status", "error"]), ""]
    for sec in c["extra"]:
        parts += [f"## {sec.heading}", "", sec.markdown, ""]
        parts += [f"![{n}](figures/{n}.png)" for n in sec.figures] + [""]
    return "\n".join(parts)


_CSS = """body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:0.5em 0 1.5em;font-size:0.85em}
td,th{border:1px solid #ccc;padding:3px 6px;text-align:left}th{background:#f3f3f3}
img{max-width:100%;border:1px solid #eee}td.agrees{background:#e4f5e0}
.verdict-agrees{background:#e4f5e0}.verdict-disagrees{background:#fbe3e3}"""


def _img(name: str, png: bytes) -> str:
    data = base64.b64encode(png).decode("ascii")
    return f'<figure><img alt="{html.escape(name)}" src="data:image/png;base64,{data}"></figure>'


def _report_html(c: dict[str, Any], figs: dict[str, bytes]) -> str:
    esc = html.escape
    tot_cols = [col for col in COUNT_COLUMNS if col != "y0_m"]
    comp_rows = "".join(
        f'<tr class="verdict-{esc(r["verdict"].replace(" ", "-"))}"><td>{esc(r["item"])}</td>'
        f'<td>{esc(r["paper"])}</td><td>{esc(r["ours"])}</td><td>{esc(r["verdict"])}</td></tr>'
        for r in c["comparison"])
    parts = [
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{esc(c['title'])}</title><style>{_CSS}</style></head><body>",
        f"<h1>{esc(c['title'])}</h1><p>{c['n']} recording(s).</p>",
        "<h2>Outcomes per strategy</h2>", _html_table(c["totals"], tot_cols),
        "<h2>Outcomes per strategy and initial offset</h2>", _html_table(c["counts"], COUNT_COLUMNS),
        "<h2>How the slid trials failed</h2>", _html_table(c["fm"], ["strategy", "failure_mode", "n"]),
        "<h2>Fig. 9: climbed per offset, with and without the strategy</h2>",
        _img("fig9", figs["fig9_climbed_per_offset"]),
        "<h2>Fig. 11: P2 and S over time</h2>",
    ]
    if c["fig11_names"]:
        parts += [_img(n, figs[n]) for n in c["fig11_names"]]
    else:
        parts.append(f"<p>No {esc(FIG11_STRATEGY)} trial at y0 = {FIG11_Y0_M} in this set.</p>")
    parts += [f"<p>{esc(note)}</p>" for note in c["fig11_notes"]]
    if c["motions"]:
        parts += ["<h2>What each motion does (Fig. 6), measured</h2>", f"<p>{esc(MOTIONS_NOTE)}</p>",
                  _html_table(c["motions"], motions.SUMMARY_COLUMNS),
                  "<p>Every column, with intervals: motions.csv.</p>"]
    if c["undefined"]:
        parts += ["<h2>Where S is undefined</h2>", f"<p>{esc(UNDEFINED_NOTE)}</p>",
                  _html_table(c["undefined"], UNDEFINED_COLUMNS)]
    parts += ["<h2>Agreement with the paper</h2>",
              "<table><thead><tr><th>item</th><th>paper</th><th>ours</th><th>verdict</th></tr>"
              f"</thead><tbody>{comp_rows}</tbody></table>"]
    if c["disagree"]:
        parts += ["<h2>Where the recorder's own opinion differs</h2>",
                  _html_table(c["disagree"], ["file", "outcome", "recorder_outcome",
                                              "recorder_termination_reason"])]
    if c["not_ok"]:
        parts += ["<h2>Files not fully analysed</h2>",
                  _html_table(c["not_ok"], ["file", "status", "error"])]
    for sec in c["extra"]:
        parts += [f"<h2>{esc(sec.heading)}</h2>", sec.html]
        parts += [_img(n, figs[n]) for n in sec.figures]
    parts.append("</body></html>")
    return "\n".join(parts)
