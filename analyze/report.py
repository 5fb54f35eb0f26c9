"""The batch report: trials table -> trials.parquet, trials.csv, summary.md, report.html,
figures/*.png.

    >>> from climb.analyze.report import Section, write_report
    >>> write_report(trials, Path("data/report"),
    ...              extra_sections=[Section("Sensitivity", markdown="...", html="<p>...</p>",
    ...                                      figures={"heat_friction": png_bytes})])

Tables and comparisons are pure functions of the trials DataFrame (`analyze.tables`,
`analyze.paper`); figures come from `analyze.figures`. The only input read here is
each Fig. 11 trial's own recording (its time series). report.html is one self-contained
file (figures embedded as base64 PNG, no external links needed) and every string that
comes from a recording is escaped with html.escape. `put_up_front` inserts a section
right after the title of a written report (the sweep's own section leads).
"""

from __future__ import annotations

import base64
import html
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import polars as pl

from climb.analyze import figures, motions
from climb.analyze.metrics import NOT_TRIALS, trial_series
from climb.analyze.paper import FIG11_STRATEGY, FIG11_Y0_M, agreement_rows, d2_time, select_fig11
from climb.analyze.tables import (binned_counts_table, cells, counts_table, failure_modes_table,
                                  html_table, markdown_table, strategy_totals)
from climb.errors import AnalyzeError
from climb.outfiles import describe_os_error, write_bytes, write_output, write_text
from climb.trialfile import read_trial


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


# --------------------------------------------------------------------- rendering
def _md_table(rows: list[dict[str, Any]], columns: Sequence[str]) -> str:
    return markdown_table(columns, cells(rows, columns))


def _html_table(rows: list[dict[str, Any]], columns: Sequence[str]) -> str:
    return html_table(columns, cells(rows, columns))


def _ci_rows(df: pl.DataFrame) -> list[dict[str, Any]]:
    rows = df.to_dicts()
    for r in rows:
        r["climbed rate (95 % CI)"] = ("" if r.get("rate") is None else
                                       f"{r['rate']:.2f} ({r['ci_low']:.2f}-{r['ci_high']:.2f})")
    return rows


COUNT_COLUMNS = ("strategy", "y0_m", "n_files", "climbed", "carried_back", "slid", "tipped", "undecided",
                 "stopped", "not_ok", "climbed rate (95 % CI)")
OUTCOMES_NOTE = ("Outcomes are climb analyze's classification of the recorded poses "
                 "(analyze/classify.py). carried_back: the sphere ended behind the robot only "
                 "because the robot rode it backward, ending more than carried_back_m (0.1 m) "
                 "behind its start: not a "
                 "climb. Undecided: a recording that ended early without a decision. Stopped: "
                 "the recorder stopped the trial (interrupted, timeout or failed): no outcome, "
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


def summary_table_text(trials: pl.DataFrame) -> str:
    """The counts table as markdown (what `climb analyze` prints)."""
    return _md_table(_ci_rows(counts_table(trials)), COUNT_COLUMNS)


def write_report(trials: pl.DataFrame, out_dir: Path, *, title: str = "climb: trial analysis",
                 extra_sections: Sequence[Section] = (),
                 fig11_files: Sequence[str | Path] | None = None,
                 read_recording: Callable[[str], Any] | None = None,
                 sampled_fields: Sequence[str] = ()) -> Path:
    """Write trials.parquet, trials.csv, summary.md, report.html and figures/*.png into
    `out_dir`; return the path of report.html.

    trials: `analyze.batch.analyze_paths`'s DataFrame. fig11_files: recordings to draw
    Fig. 11 for (default: the fa trial(s) at y0 = -0.1425, at most 3), each must be a
    `file` of `trials`. extra_sections are appended (see `Section`). read_recording: how a
    Fig. 11 trial's `file` is read (default `climb.trialfile.read_trial`; ROS 2 bags pass
    their converted recordings, climb.ros2.analysis). sampled_fields: the
    config fields drawn at random (a [random] experiment); when the offset start.y0_m is
    one, the per-offset table and Fig. 9 bin it (`analyze.tables.binned_counts_table`)
    instead of listing each sampled value once.
    """
    out_dir = Path(out_dir)
    fig_dir = out_dir / "figures"
    motion_table = motions.motions_table(trials)
    undefined = motions.s_undefined_table(trials)
    try:
        fig_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise AnalyzeError(f"{out_dir}: cannot write the report ({describe_os_error(exc)})") from exc
    # each file whole or absent (climb/outfiles.py): a full disk leaves no empty table
    write_output(out_dir / "trials.parquet", trials.write_parquet, what="the trials table",
                 error=AnalyzeError)
    write_output(out_dir / "trials.csv", trials.write_csv, what="the trials table",
                 error=AnalyzeError)
    write_output(out_dir / "motions.csv", motion_table.write_csv, what="the motions table",
                 error=AnalyzeError)

    counts = counts_table(trials)
    totals = strategy_totals(trials)
    y0_binned = "start.y0_m" in sampled_fields
    shown = binned_counts_table(trials) if y0_binned else counts
    figs: dict[str, bytes] = {"fig9_climbed_per_offset": figures.fig9_png(shown)}
    if fig11_files is None:
        fig11 = select_fig11(trials)
    else:
        wanted = {str(f) for f in fig11_files}
        fig11 = trials.filter(pl.col("file").is_in(list(wanted)))
    fig11_rows = fig11.to_dicts()
    fig11_notes: list[str] = []
    fig11_names: list[str] = []
    for i, row in enumerate(fig11_rows):
        try:
            rec = (read_recording(row["file"]) if read_recording is not None
                   else read_trial(row["file"], topics={"/stability", "/command"}))
            series = trial_series(rec)
        except Exception as exc:  # noqa: BLE001 - a bad file must not stop the report
            fig11_notes.append(f"{row['file']}: no Fig. 11 ({' '.join(str(exc).split())[:150]})")
            continue
        width = row.get("robot.width_m") or 0.33
        b = row.get("control.region_b_m") or 0.0825
        times = {"P2 in D2": d2_time(row),
                 "P2 in D1∩D2": row.get("t_enter_d1_d2_s"), "S < 0": row.get("t_s_negative_s"),
                 f"{row.get('outcome') or 'no outcome'}": row.get("t_outcome_s")}
        name = f"fig11_trial{i + 1}"
        ttl = (f"{Path(row['file']).name}: strategy {row.get('strategy')}, y0 = {row.get('y0_m')}, "
               f"seed {row.get('seed')}, outcome {row.get('outcome')}")
        figs[name] = figures.fig11_png(series, title=ttl, width_m=width, b_m=b, times=times)
        fig11_names.append(name)
    comparison = agreement_rows(trials, fig11_rows)

    for sec in extra_sections:
        for name in sec.figures:
            if name in figs:
                raise AnalyzeError(f"extra section {sec.heading!r}: figure name {name!r} is taken")
        figs.update(sec.figures)
    for name, png in figs.items():
        write_bytes(fig_dir / f"{name}.png", png, what="a figure", error=AnalyzeError)

    not_ok = trials.filter(pl.col("status") != "ok").select("file", "status", "error").to_dicts()
    foreign = trials.filter(pl.col("status").is_in(list(NOT_TRIALS))).height
    n_trials = (f"{trials.height - foreign}" if not foreign else
                f"{trials.height - foreign} (and {foreign} file(s) that are not climb trials)")
    disagree = trials.filter(pl.col("recorder_disagrees").fill_null(False)).select(
        "file", "outcome", "recorder_outcome", "recorder_termination_reason").to_dicts()
    fm = failure_modes_table(trials).to_dicts()
    count_rows = _ci_rows(shown)
    if y0_binned:  # the table shows each bin's range, the figure its midpoint
        for r in count_rows:
            r["y0_m"] = r.pop("y0_bin")
    ctx = dict(title=title, counts=count_rows, totals=_ci_rows(totals), fm=fm,
               motions=motions.summary_rows(motion_table) if motion_table.height else [],
               undefined=undefined.to_dicts() if undefined.height else [],
               comparison=comparison, not_ok=not_ok, disagree=disagree, n=n_trials,
               fig11_names=fig11_names, fig11_notes=fig11_notes, extra=list(extra_sections))
    write_text(out_dir / "summary.md", _summary_md(ctx), what="the summary", error=AnalyzeError)
    report = out_dir / "report.html"
    write_text(report, _report_html(ctx, figs), what="the report", error=AnalyzeError)
    return report


def _summary_md(c: dict[str, Any]) -> str:
    tot_cols = [col for col in COUNT_COLUMNS if col != "y0_m"]
    parts = [f"# {c['title']}", "", f"{c['n']} recording(s).", "",
             "## Outcomes per strategy", "", OUTCOMES_NOTE, "", _md_table(c["totals"], tot_cols), "",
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
        "<h2>Outcomes per strategy</h2>", f"<p>{esc(OUTCOMES_NOTE)}</p>", _html_table(c["totals"], tot_cols),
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


FRONT_BEGIN = "<!-- climb sweep: front matter -->"
FRONT_END = "<!-- /climb sweep: front matter -->"


def put_up_front(out_dir: Path, heading: str, markdown: str, html_body: str,
                 figures: dict[str, bytes]) -> None:
    """Insert a section right after the title of summary.md and report.html (which
    `write_report` wrote), and write its figures to figures/NAME.png.

    `markdown` links figures as ``figures/NAME.png``, `html_body` marks where each goes
    with ``<!--fig:NAME-->`` (embedded as base64, as the report's own); figures not
    placed are appended.

    `write_report` appends extra sections at the end; the paper comparison must lead. The section is delimited by HTML comments, so re-running replaces it.
    Where no title is found the section goes first.
    """
    fig_dir = out_dir / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    for name, png in figures.items():
        (fig_dir / f"{name}.png").write_bytes(png)
    md_block = "\n".join([FRONT_BEGIN, f"## {heading}", "", markdown, "",
                          *(f"![{n}](figures/{n}.png)" for n in figures
                            if f"(figures/{n}.png)" not in markdown), FRONT_END, ""])
    for name, png in figures.items():  # self-contained HTML: embed at <!--fig:NAME-->
        img = _img(name, png)
        marker = f"<!--fig:{name}-->"
        html_body = html_body.replace(marker, img) if marker in html_body else html_body + img
    html_block = f"{FRONT_BEGIN}<h2>{html.escape(heading)}</h2>{html_body}{FRONT_END}"
    strip = re.compile(re.escape(FRONT_BEGIN) + ".*?" + re.escape(FRONT_END) + "\n?", re.S)
    md_path, html_path = out_dir / "summary.md", out_dir / "report.html"
    if md_path.exists():
        text = strip.sub("", md_path.read_text(encoding="utf-8"))
        m = re.search(r"^# .*\n(\n[^#\n].*\n)?", text, re.M)
        at = m.end() if m else 0
        md_path.write_text(text[:at] + "\n" + md_block + text[at:], encoding="utf-8")
    if html_path.exists():
        text = strip.sub("", html_path.read_text(encoding="utf-8"))
        m = re.search(r"</h1>(<p>[^<]*</p>)?", text)
        at = m.end() if m else (text.find("<body>") + len("<body>") if "<body>" in text else 0)
        html_path.write_text(text[:at] + html_block + text[at:], encoding="utf-8")
