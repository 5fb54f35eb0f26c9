"""The batch report: trials table -> trials.parquet, trials.csv, motions.csv, summary.md,
report.html, figures/*.png, written in one pass.

    >>> from climb.analyze.report import write_report
    >>> write_report(trials, Path("data/report"))

The report is one `analyze.document.Document`: a lead (the verdict line,
`analyze.verdict`; where it comes from; the experiment; the number of recordings) and the
sections of `SECTIONS`, each a function ``(trials, context) -> Section | None`` that
decides itself whether it applies to these trials (`analyze.context.ReportContext`:
title, provenance, the sweep's experiment, the Fig. 11 choice, extra sections). Both
files are rendered from that one document (`analyze.render`), so summary.md and
report.html hold the same sections in the same order; every file is written whole or not
at all (climb/outfiles.py). The only input read here is each Fig. 11 trial's own
recording (its time series).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import polars as pl

from climb.analyze import sections
from climb.analyze.benchmark_tables import benchmark_section
from climb.analyze.context import DEFAULT_TITLE, ReportContext, SweepDesign
from climb.analyze.document import Block, Bullets, Document, Paragraph, Section
from climb.analyze.engine_tables import engine_section
from climb.analyze.heatmaps import heat_map_section
from climb.analyze.metrics import NOT_TRIALS
from climb.analyze.paper import agreement_section, paper_section
from climb.analyze.pooling import ENGINE, sort_split
from climb.analyze.render import markdown_table, write_document
from climb.analyze.scenario_tables import scenario_section
from climb.analyze.stop_tables import stop_section
from climb.analyze.tables import with_strategy_labels
from climb.analyze.uncertainty import uncertainty_section
from climb.analyze.verdict import verdict_line
from climb.errors import AnalyzeError
from climb.outfiles import describe_os_error, write_output
from climb.provenance import Provenance, provenance_lines
from climb.provenance import provenance as make_provenance

SectionFn = Callable[[pl.DataFrame, ReportContext], "Section | None"]

#: Every report's sections, in order; each returns None where it does not apply.
SECTIONS: tuple[SectionFn, ...] = (
    agreement_section,             # the trials test a finding of the paper
    sections.fig9_paper_section,   # the paper's grid was run: Fig. 9 beside the paper's
    paper_section,                 # climb paper: the Fig. 9 / Fig. 11 tables
    uncertainty_section,           # an uncertainty experiment
    stop_section,                  # a [stop] design: when and why it stopped
    benchmark_section,             # a [random] benchmark
    engine_section,                # a grid sweep over physics.engine
    scenario_section,              # a grid sweep over scenario
    heat_map_section,              # any grid sweep
    sections.outcomes_section,
    sections.offsets_section,
    sections.failure_modes_section,
    sections.fig9_section,         # any other set of trials: Fig. 9 after the counts
    sections.fig11_section,
    sections.motions_section,
    sections.s_undefined_section,
    sections.disagreements_section,
    sections.not_ok_section,
)

__all__ = ["SECTIONS", "ReportContext", "Section", "SweepDesign", "build_document",
           "report_context", "summary_table_text", "write_report"]


def summary_table_text(trials: pl.DataFrame, verdict: bool = False) -> str:
    """The counts table as Markdown (what `climb analyze` prints), split as the report's;
    with `verdict`, the report's verdict line first."""
    ctx = ReportContext(with_strategy_labels(trials))
    t = sections.summary_table(ctx)
    table = markdown_table(t.header, t.rows)
    return f"{verdict_line(ctx.trials, ctx)}\n\n{table}" if verdict else table


def engine_versions(trials: pl.DataFrame) -> str:
    """"pybullet 3.2.7 (54 trials), mujoco 3.3.0 (54 trials)": each engine with the
    version its recordings name (column engine_version), or "" without either column."""
    if ENGINE not in trials.columns or "engine_version" not in trials.columns or not trials.height:
        return ""
    t = trials.filter(~pl.col("status").is_in(list(NOT_TRIALS))).with_columns(
        pl.col(ENGINE).fill_null("pybullet"), pl.col("engine_version").fill_null("unknown"))
    g = sort_split(t.group_by(ENGINE, "engine_version").agg(pl.len().alias("n")), (ENGINE, "engine_version"))
    return ", ".join(f"{r[ENGINE]} {r['engine_version']} ({r['n']} trial{'' if r['n'] == 1 else 's'})"
                     for r in g.iter_rows(named=True))


def _lead(ctx: ReportContext) -> list[Block]:
    view = ctx.trials
    prov = ctx.provenance
    if prov is None:
        # a recording from before physics.engine existed was made with pybullet
        prov = make_provenance(
            engines=view.get_column(ENGINE).fill_null("pybullet").unique().to_list()
            if ENGINE in view.columns and view.height else [],
            recorded_with=view.get_column("climb_version").drop_nulls().unique().to_list()
            if "climb_version" in view.columns else [])
    facts = provenance_lines(prov)
    recorded = engine_versions(view)
    if recorded:
        facts.append(f"engines of the recordings: {recorded}")
    foreign = view.filter(pl.col("status").is_in(list(NOT_TRIALS))).height if view.height else 0
    n = (f"{view.height - foreign}" if not foreign else
         f"{view.height - foreign} (and {foreign} file(s) that are not climb trials)")
    lead: list[Block] = [Paragraph(verdict_line(view, ctx), style="verdict"),
                         Bullets(tuple(facts), style="provenance")]
    if ctx.design is not None:
        lead.append(Paragraph(ctx.design.header()))
    lead.append(Paragraph(f"{n} recording(s)."))
    return lead


def build_document(ctx: ReportContext) -> Document:
    """The report of `ctx.trials`: the lead, then every section of `SECTIONS` that applies,
    then `ctx.extra`."""
    found = [s for s in (fn(ctx.trials, ctx) for fn in SECTIONS) if s is not None]
    return Document(ctx.title, tuple(_lead(ctx)), (*found, *ctx.extra))


def report_context(trials: pl.DataFrame, *, title: str = DEFAULT_TITLE,
                   extra_sections: Sequence[Section] = (),
                   fig11_files: Sequence[str | Path] | None = None,
                   provenance: Provenance | None = None,
                   read_recording: Callable[[str], Any] | None = None,
                   design: SweepDesign | None = None) -> ReportContext:
    """The context of the report of `trials` (see `write_report` for the arguments)."""
    return ReportContext(with_strategy_labels(trials), title=title, provenance=provenance,
                         design=design, read_recording=read_recording, extra=tuple(extra_sections),
                         fig11_files=None if fig11_files is None else tuple(str(f) for f in fig11_files))


def write_report(trials: pl.DataFrame, out_dir: Path, *, title: str = DEFAULT_TITLE,
                 extra_sections: Sequence[Section] = (),
                 fig11_files: Sequence[str | Path] | None = None,
                 provenance: Provenance | None = None,
                 read_recording: Callable[[str], Any] | None = None,
                 design: SweepDesign | None = None,
                 context: ReportContext | None = None) -> Path:
    """Write trials.parquet, trials.csv, motions.csv, summary.md, report.html and
    figures/*.png into `out_dir`; return the path of report.html.

    trials: `analyze.batch.analyze_paths`'s DataFrame. fig11_files: recordings to draw
    Fig. 11 for (default: the fa trial(s) at y0 = -0.1425 in the paper's world, at most
    3), each a `file` of `trials`. extra_sections: appended at the end (analyze.document).
    provenance: where the report comes from (default: this process, `climb.provenance`).
    read_recording: how a Fig. 11 trial's `file` is read (default
    `climb.trialfile.read_trial`; ROS 2 bags pass their converted recordings,
    climb.ros2.analysis). design: the experiment of a sweep (sweep/analysis.py): its own
    sections lead, its sampled fields bin the offsets. context: `report_context`'s (then
    the other keywords are not used), for a caller that reads what the sections computed.
    """
    out_dir = Path(out_dir)
    ctx = context if context is not None else report_context(
        trials, title=title, extra_sections=extra_sections, fig11_files=fig11_files,
        provenance=provenance, read_recording=read_recording, design=design)
    doc = build_document(ctx)
    names: set[str] = set()
    for fig in doc.figures():
        if fig.name in names:
            raise AnalyzeError(f"{out_dir}: two figures of the report are named {fig.name!r}")
        names.add(fig.name)
    try:
        (out_dir / "figures").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise AnalyzeError(f"{out_dir}: cannot write the report ({describe_os_error(exc)})") from exc
    # each file whole or absent (climb/outfiles.py): a full disk leaves no empty table
    write_output(out_dir / "trials.parquet", trials.write_parquet, what="the trials table",
                 error=AnalyzeError)
    write_output(out_dir / "trials.csv", trials.write_csv, what="the trials table",
                 error=AnalyzeError)
    motions = sections.motion_table(ctx)
    write_output(out_dir / "motions.csv", motions.write_csv, what="the motions table",
                 error=AnalyzeError)
    return write_document(doc, out_dir, md_name="summary.md", md_what="the summary",
                          html_what="the report", error=AnalyzeError)
