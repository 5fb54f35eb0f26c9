"""The line every report opens with: what it found, over how many trials, how the trials
are split or pooled (analyze.pooling), and a warning when the sample is too small for
the claim.

What it found: for an uncertainty experiment the climb rate over the prior and the share
of models in which the paper's claim holds (analyze.uncertainty); else, when the trials
test one of the paper's findings, how many of them this run reproduces (the agreement
table, analyze.paper); else each strategy's climb rate (per group when a field splits
the trials).

The rule for "too small": a claim rests on 95 % intervals (each strategy's climb rate,
Wilson; the uncertainty report's cluster-robust rate, difference and claim intervals).
When the widest of them is wider than `MAX_WIDTH` (40 points), the line says that the
sample is too small for the claim, which interval and how wide. At a climb rate near
50 % that takes about 24 trials per strategy (and group).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import polars as pl

from climb.analyze.context import ReportContext
from climb.analyze.metrics import NOT_TRIALS
from climb.analyze.paper import agreement
from climb.analyze.paper_numbers import T_D2_S
from climb.analyze.tables import strategy_totals
from climb.analyze.uncertainty import uncertainty

#: The widest 95 % interval (a fraction: 0.4 = 40 points) a claim may rest on.
MAX_WIDTH = 0.40
RULE = (f"the rule: a claim needs every 95 % interval behind it at most {100 * MAX_WIDTH:.0f} "
        "points wide, about 24 trials per strategy at a 50 % rate")


@dataclass(frozen=True)
class Interval:
    """One interval a claim rests on: what it is, and its ends (fractions)."""

    what: str
    low: float
    high: float

    @property
    def width(self) -> float:
        return self.high - self.low


def verdict_sentence(rows: Sequence[dict[str, Any]], who: str = "this run") -> str:
    """One sentence from the agreement table's rows (item, paper, ours, verdict): how many
    of the paper's findings `who` reproduces, and which it does not."""
    judged = [r for r in rows if r.get("verdict") in ("agrees", "disagrees")]
    if not judged:
        return f"{who} tests none of the paper's findings"
    agree = [r["item"] for r in judged if r["verdict"] == "agrees"]
    disagree = [r["item"] for r in judged if r["verdict"] == "disagrees"]
    n = len(judged)
    if not disagree:
        return f"{who} reproduces all {n} of the paper's findings it tests"
    if not agree:
        return f"{who} reproduces none of the {n} paper findings it tests (the table says where it disagrees)"
    return (f"{who} reproduces {len(agree)} of the {n} paper findings it tests "
            f"({'; '.join(agree)}) and disagrees on the other {len(disagree)} (table below)")


def _pct(x: float) -> str:
    return f"{100 * x:.0f}"


def _rates(trials: pl.DataFrame, ctx: ReportContext) -> tuple[str, list[Interval]]:
    """Each strategy's climb rate (per split group): the text and its intervals."""
    parts: dict[str, list[str]] = {}
    intervals = []
    for group, sub in ctx.pooling.groups(trials):
        for r in strategy_totals(sub).iter_rows(named=True):
            if not r["n_analysed"]:
                continue
            who = f"{r['strategy']}" + (f" ({group})" if group else "")
            parts.setdefault(group, []).append(
                f"{r['strategy']} {r['climbed']}/{r['n_analysed']} "
                f"({_pct(r['ci_low'])}–{_pct(r['ci_high'])} %)")
            intervals.append(Interval(f"the climb rate of {who} ({r['climbed']}/{r['n_analysed']})",
                                      r["ci_low"], r["ci_high"]))
    if not parts:
        return "no trial with an outcome", []
    text = "; ".join((f"{g}: " if g else "") + ", ".join(p) for g, p in parts.items())
    return f"climbed (95 % Wilson CI): {text}", intervals


def _uncertainty(ctx: ReportContext) -> tuple[str, list[Interval]] | None:
    made = uncertainty(ctx)
    if made is None:
        return None
    vs = made[1]
    parts, intervals = [], []
    for v in vs:
        r = v.rate
        s = f"{v.strategy} climbs in {_pct(r.rate)} % ({_pct(r.low)}–{_pct(r.high)} %)"
        intervals.append(Interval(f"the climb rate of {v.strategy} over the prior", r.low, r.high))
        if v.vs_baseline is not None and v.claim is not None and v.claim.models:
            d, c = v.vs_baseline, v.claim
            s += (f", {100 * d.diff:+.0f} points vs baseline ({100 * d.low:+.0f} to {100 * d.high:+.0f}); "
                  f"the paper's claim holds in {c.holds} of {c.models} models "
                  f"({_pct(c.low)}–{_pct(c.high)} %)")
            intervals += [Interval(f"{v.strategy} − baseline", d.low, d.high),
                          Interval(f"the share of models in which {v.strategy}'s claim holds",
                                   c.low, c.high)]
        parts.append(s)
    models = max((v.models for v in vs), default=0)
    draws = max((v.rate.clusters for v in vs), default=0)
    return (f"over the prior ({models} models from {draws} sampled draws, 95 % CIs): "
            + "; ".join(parts)), intervals


def _paper(ctx: ReportContext) -> str | None:
    groups = [g for g in agreement(ctx) if any(r["verdict"] in ("agrees", "disagrees") for r in g.rows)]
    if not groups:
        return None
    # groups with the same verdict share one sentence
    same: dict[str, list[str]] = {}
    for g in groups:
        same.setdefault(verdict_sentence(g.rows, "this run"), []).append(g.label)
    text = "; ".join(sentence if labels == [""] else
                     f"with {' and with '.join(labels)}: {sentence}" if len(same) > 1 else
                     f"in each group ({'; '.join(labels)}) {sentence}"
                     for sentence, labels in same.items())
    at_start = [r["ours"] for g in groups for r in g.rows
                if r["item"].endswith("P2 enters D2") and "P2 starts in D2" in r["ours"]]
    if at_start:
        text += (f"; in the Fig. 11 trials P2 starts in D2 (in D2 from the first sample): "
                 f"there is no D2 entry to compare with the paper's {T_D2_S} s")
    return text


def _trial_count(trials: pl.DataFrame) -> str:
    n = trials.filter(~pl.col("status").is_in(list(NOT_TRIALS))).height if trials.height else 0
    per = (trials.filter(~pl.col("status").is_in(list(NOT_TRIALS))).group_by("strategy")
           .agg(pl.len().alias("n")).sort("strategy").to_dicts()) if n else []
    each = ", ".join(f"{r['strategy']} {r['n']}" for r in per)
    return f"{n} trial(s)" + (f" ({each})" if per else "")


def verdict_line(trials: pl.DataFrame, ctx: ReportContext) -> str:
    """The report's first line (module docstring)."""
    found: list[str] = []
    unc = _uncertainty(ctx)
    if unc is not None:
        found.append(unc[0])
        intervals = unc[1]
    paper = _paper(ctx)
    if paper is not None:
        found.append(paper)
    rates, rate_intervals = _rates(trials, ctx)
    if unc is None:
        intervals = rate_intervals
        found.append(rates)
    line = "Verdict: " + "; ".join(found) + f". {_trial_count(trials)}"
    pooled = ctx.pooling.sentence()
    line += f"; {pooled}." if pooled else "."
    if not intervals:
        return line + " No trial has an outcome: nothing to claim."
    widest = max(intervals, key=lambda i: i.width)
    if widest.width > MAX_WIDTH:
        line += (f" Too few trials for this verdict: the 95 % interval of {widest.what} spans "
                 f"{100 * widest.width:.0f} points ({RULE}).")
    return line
