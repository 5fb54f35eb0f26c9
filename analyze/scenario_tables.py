"""Scenarios side by side: the sweep report's section when ``scenario`` is swept
(data/experiments/beyond.toml, docs/scenarios.md).

Pure polars over the trials table (analyze/ columns; the config column ``scenario`` names
each trial's scenario, null = the paper's world). Tables, one row per scenario in the
experiment's order:

1. success per strategy (analyze's outcome ``climbed``) with 95 % Wilson intervals;
2. how the other trials ended, per strategy: tipped, the failure modes of ``slid``
   (analyze.classify.FAILURE_MODES), carried back and undecided;
3. median time to climb (analyze's ``t_outcome_s`` over the climbed trials);
4. mechanisms, medians per scenario and strategy: share of the control steps in Motion 0
   (a contact point missing: drive forward), 1 (pivot), 2 and 3 (drive over), motion
   switches per trial, the first obstacle's travel and the robot's (XY, m), max tilt.
"""

from __future__ import annotations

from typing import cast

import polars as pl

from climb.analyze.classify import FAILURE_MODES
from climb.analyze.context import ReportContext
from climb.analyze.document import Block, Paragraph, Section, Table
from climb.analyze.tables import STRATEGY, SweptDesign, fmt_rate, success_table, with_success

SCENARIO = "scenario"
SHORT = {"riding_sphere": "riding", "sphere_ahead": "ahead", "slid_sideways": "sideways",
         "stalled": "stalled", "other": "other"}


def scenario_order(trials: pl.DataFrame, experiment: SweptDesign | None = None) -> list[str]:
    listed: list[str] = []
    if experiment is not None:
        for grid in experiment.grids:
            listed += [str(v) for v in grid.get(SCENARIO, ()) if str(v) not in listed]
    present = [s for s in trials[SCENARIO].unique().to_list() if s is not None]
    return [s for s in listed if s in present] + sorted(s for s in present if s not in listed)


def _strategies(trials: pl.DataFrame) -> list[str]:
    order = ["baseline", "fa", "fa_dwell"]
    present = [s for s in trials[STRATEGY].unique().to_list() if s is not None]
    return [s for s in order if s in present] + sorted(s for s in present if s not in order)


def scenario_tables(trials: pl.DataFrame, experiment: SweptDesign | None = None) -> tuple[list[str], list[list[str]],
                                                                            list[str], list[list[str]]]:
    """(success header, rows, endings header, rows) as strings."""
    scen = scenario_order(trials, experiment)
    strats = _strategies(trials)
    t = success_table(trials.filter(pl.col(SCENARIO).is_not_null()), [SCENARIO, STRATEGY])
    cell = {(r[SCENARIO], r[STRATEGY]): fmt_rate(r["k"], r["n"], r["ci_low"], r["ci_high"])
            for r in t.iter_rows(named=True)}
    df = with_success(trials)
    climbed_t = (df.filter(pl.col("success")).group_by([SCENARIO, STRATEGY])
                 .agg(pl.col("t_outcome_s").median().alias("t")))
    tmed = {(r[SCENARIO], r[STRATEGY]): r["t"] for r in climbed_t.iter_rows(named=True)}
    head1 = ["scenario"] + [f"{s}: climbed" for s in strats] + [f"{s}: median t climb (s)" for s in strats]
    rows1 = [[s] + [cell.get((s, st), "–") for st in strats]
             + [f"{tmed[(s, st)]:.1f}" if tmed.get((s, st)) is not None else "–" for st in strats] for s in scen]
    head2 = ["scenario", "strategy", "n", "climbed", "tipped"] + [SHORT[m] for m in FAILURE_MODES] + ["carried back", "undecided"]
    rows2 = []
    for s in scen:
        for st in strats:
            g = df.filter((pl.col(SCENARIO) == s) & (pl.col(STRATEGY) == st))
            if not g.height:
                continue
            out = g.get_column("outcome").to_list()
            fm = g.get_column("failure_mode").to_list()
            rows2.append([s, st, str(g.height), str(out.count("climbed")), str(out.count("tipped"))]
                         + [str(sum(1 for o, f in zip(out, fm) if o == "slid" and f == m)) for m in FAILURE_MODES]
                         + [str(out.count("carried_back")), str(sum(1 for o in out if o is None))])
    return head1, rows1, head2, rows2


MECH = (("share_motion_0", "m0", "{:.0%}"), ("share_motion_1", "m1", "{:.0%}"), ("share_motion_2", "m2", "{:.0%}"),
        ("share_motion_3", "m3", "{:.0%}"), ("motion_switches", "switches", "{:.0f}"),
        ("sphere_travel_m", "obstacle 0 travel m", "{:.2f}"), ("robot_travel_m", "robot travel m", "{:.2f}"),
        ("max_tilt_rad", "max tilt deg", "deg"))


def mechanism_table(trials: pl.DataFrame, experiment: SweptDesign | None = None) -> tuple[list[str], list[list[str]]]:
    import math

    head = ["scenario", "strategy"] + [m[1] for m in MECH]
    rows = []
    cols = [m[0] for m in MECH if m[0] in trials.columns]
    for s in scenario_order(trials, experiment):
        for st in _strategies(trials):
            g = trials.filter((pl.col(SCENARIO) == s) & (pl.col(STRATEGY) == st))
            if not g.height:
                continue
            row = [s, st]
            for col, _, fmt in MECH:
                v = g.get_column(col).median() if col in cols else None
                if v is None:
                    row.append("–")
                elif fmt == "deg":
                    row.append(f"{math.degrees(cast(float, v)):.0f}")
                else:
                    row.append(fmt.format(v))
            rows.append(row)
    return head, rows


INTRO = ("Success per scenario and strategy (analyze's outcome `climbed`: every obstacle in the "
         "path behind the robot, robot level on the ground; 95 % Wilson intervals), then how the "
         "other trials ended (riding = high-centred on the deciding obstacle, ahead = it stayed in "
         "front, sideways = it left by a side; docs/scenarios.md).")
MECH_NOTE = ("Mechanisms (medians over the trials): share of control steps in each of Fig. 7's "
             "motions (m0 = a contact point missing, drive forward; the baseline reports m0 always"
             "), motion switches, travel of the first obstacle and of the robot, "
             "maximum tilt from the world's vertical.")


def scenario_blocks(trials: pl.DataFrame, experiment: SweptDesign | None = None) -> list[Block]:
    """The section's blocks (module docstring)."""
    h1, r1, h2, r2 = scenario_tables(trials, experiment)
    h3, r3 = mechanism_table(trials, experiment)
    return [Paragraph(INTRO), Table.of(h1, r1), Table.of(h2, r2), Paragraph(MECH_NOTE), Table.of(h3, r3)]


def scenario_section(trials: pl.DataFrame, ctx: ReportContext) -> Section | None:
    """Scenarios side by side: a grid sweep with ``scenario`` swept."""
    d = ctx.design
    if d is None or d.paper or d.samples is not None or SCENARIO not in d.swept_fields \
            or SCENARIO not in trials.columns:
        return None
    return Section("Scenarios side by side (success and failure modes per scenario and strategy)",
                   tuple(scenario_blocks(trials, d)))
