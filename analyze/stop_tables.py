"""The ``[stop]`` section of a sweep report: when and why the study stopped, and per engine
and comparison the interval valid under the stopping rule beside the naive one.

The rule is analyze/sequential.py's, replayed over the report's trials (`evaluate_stop`:
the same looks and decisions the sweep made, from the outcomes alone), so the section says
exactly what the run decided; `stop_report` computes it once per report.
"""

from __future__ import annotations

import polars as pl

from climb.analyze.context import ReportContext
from climb.analyze.document import Paragraph, Section, Table
from climb.analyze.sequential import BEST_OTHER, METHOD, StopReport, decision_text, evaluate_stop, stop_fields


def stop_report(ctx: ReportContext) -> StopReport | None:
    """The rule's state over the report's trials; None unless the sweep had a [stop]."""
    d = ctx.design
    if d is None or d.stop is None:
        return None
    spec = d.stop
    from climb.strategies.registry import strategy_label

    names = {n: strategy_label(n) for pair in spec.compare for n in pair if n != BEST_OTHER}
    group, pair = stop_fields(d.grid_fields)
    return ctx.once("stop", lambda: evaluate_stop(ctx.trials, spec, group_fields=group,
                                                  pair_fields=pair, names=names))


def _pts(x: float) -> str:
    return f"{100 * x:+.1f}"


def why_text(r: StopReport) -> str:
    """When and why the study stopped (or why it has not)."""
    s = r.spec
    if r.reason == "decided":
        text = (f"Stopped after {r.stopped_at} of at most {s.max_worlds} worlds (look "
                f"{len(r.looks)}, a look every {s.batch} worlds): every comparison decided "
                "in every engine.")
    elif r.reason == "max":
        text = (f"Ran to max = {s.max_worlds} worlds ({len(r.looks)} looks): "
                f"{len(r.undecided)} of {len(r.comparisons)} comparisons still undecided; "
                "raise max (and [random] samples) to go on, the recorded worlds are kept.")
    else:
        last = r.looks[-1] if r.looks else 0
        text = (f"Not stopped yet: {last} worlds looked at (of at most {s.max_worlds}), "
                f"{len(r.undecided)} of {len(r.comparisons)} comparisons undecided; the same "
                "command goes on from there.")
    end = r.stopped_at if r.stopped_at is not None else (r.looks[-1] if r.looks else 0)
    if r.worlds_recorded > end:
        text += (f" {r.worlds_recorded - end} world(s) recorded after that are not used by "
                 "the rule.")
    return text


def method_text(r: StopReport) -> str:
    s = r.spec
    level = f"{100 * (1 - s.alpha):g} %"
    margin = (f"; within ±{100 * s.margin:g} points: the interval inside (−margin, margin)"
              if s.margin > 0 else "; margin 0: only a direction decides")
    return (f"Rule: {METHOD}, alpha = {s.alpha:g} per comparison and engine, on the paired "
            f"difference of climb rates (A − B per world; B = {BEST_OTHER}: the per-world "
            f"best of the other strategies). Decided: A better when the interval's lower end "
            f"is above 0, B better when its upper end is below 0{margin}. The anytime-valid "
            f"{level} interval holds whatever made the study stop and over any resume; the "
            f"naive {level} interval (Newcombe, paired) assumes the number of worlds was fixed "
            "in advance and is not valid under the looks. Differences in points (percentage "
            "points of climb rate).")


HEADER = ("A vs B", "worlds", "both / only A / only B / neither", "A − B (points)",
          "anytime-valid interval", "naive interval (Newcombe)", "decision", "decided at (worlds)")


def stop_table(r: StopReport) -> Table:
    from climb.analyze.benchmark_tables import label

    has_group = any(c.group for c in r.comparisons)
    head = ((", ".join(f for f, _ in r.comparisons[0].group),) if has_group and r.comparisons
            else ())
    rows = []
    for c in r.comparisons:
        a, b = label(c.a), (c.b if c.b == BEST_OTHER else label(c.b))
        rows.append([*((c.group_text,) if has_group else ()), f"{a} vs {b}", str(c.worlds),
                     c.counts.cells(), _pts(c.estimate), f"[{_pts(c.low)}, {_pts(c.high)}]",
                     f"[{_pts(c.naive[0])}, {_pts(c.naive[1])}]",
                     decision_text(c.decision, a, b, r.spec.margin),
                     "–" if c.decided_at is None else str(c.decided_at)])
    return Table.of((*head, *HEADER), rows)


def stop_lines(r: StopReport) -> list[str]:
    """The section in a few lines (`climb sweep` prints them)."""
    from climb.analyze.benchmark_tables import label

    out = [f"[stop] {r.summary()}"]
    for c in r.comparisons:
        a, b = label(c.a), (c.b if c.b == BEST_OTHER else label(c.b))
        where = f"{c.group_text}: " if c.group else ""
        out.append(f"  {where}{a} - {b}: {_pts(c.estimate)} points, anytime-valid "
                   f"[{_pts(c.low)}, {_pts(c.high)}], naive [{_pts(c.naive[0])}, "
                   f"{_pts(c.naive[1])}], {decision_text(c.decision, a, b, r.spec.margin)}"
                   f" ({c.worlds} worlds)")
    return out


def stop_section(trials: pl.DataFrame, ctx: ReportContext) -> Section | None:
    """The sweep report's section of an experiment with [stop] (None otherwise)."""
    r = stop_report(ctx)
    if r is None:
        return None
    return Section("Stopping rule: when the answer was decided",
                   (Paragraph(why_text(r), style="strong"), stop_table(r), Paragraph(method_text(r))))
