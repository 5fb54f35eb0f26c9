"""The scenario section of the sweep report (analyze/scenario_tables.py), on a small trials table."""

import polars as pl

from climb.analyze.render import blocks_html, blocks_markdown
from climb.analyze.scenario_tables import mechanism_table, scenario_blocks, scenario_tables


def _trials():
    rows = []
    for scen, strat, outcomes in (("slope-10", "baseline", ["climbed", "climbed", "slid"]),
                                  ("slope-10", "fa", ["slid", "slid", "tipped"]),
                                  ("box", "baseline", ["climbed", "climbed", "climbed"]),
                                  ("box", "fa", ["climbed", None, "slid", "carried_back"])):
        for i, o in enumerate(outcomes):
            rows.append({"scenario": scen, "control.strategy": strat, "outcome": o,
                         "failure_mode": "riding_sphere" if o == "slid" else None,
                         "t_outcome_s": 5.0 + i if o == "climbed" else None, "share_motion_0": 1.0,
                         "share_motion_1": 0.0, "share_motion_2": 0.0, "share_motion_3": 0.0,
                         "motion_switches": 3, "sphere_travel_m": 0.2, "robot_travel_m": 0.5,
                         "max_tilt_rad": 0.4})
    return pl.DataFrame(rows)


def test_success_and_endings_per_scenario_and_strategy():
    h1, r1, h2, r2 = scenario_tables(_trials())
    assert h1[:3] == ["scenario", "baseline: climbed", "fa: climbed"]
    by = {r[0]: r for r in r1}
    assert by["slope-10"][1].startswith("2/3 (67 %, CI") and by["slope-10"][2].startswith("0/3 (0 %")
    assert by["box"][3] == "6.0"  # baseline's median time to climb: 5, 6, 7
    end = {(r[0], r[1]): r for r in r2}
    fa_slope = dict(zip(h2, end[("slope-10", "fa")]))
    assert fa_slope["tipped"] == "1" and fa_slope["riding"] == "2" and fa_slope["climbed"] == "0"
    assert dict(zip(h2, end[("box", "fa")]))["undecided"] == "1"
    assert dict(zip(h2, end[("box", "fa")]))["carried back"] == "1"
    assert dict(zip(h2, end[("box", "fa")]))["climbed"] == "1"


def test_mechanisms_and_markdown():
    head, rows = mechanism_table(_trials())
    assert rows[0][:2] == ["box", "baseline"] and dict(zip(head, rows[0]))["max tilt deg"] == "23"
    blocks = scenario_blocks(_trials())
    md, html = blocks_markdown(blocks), blocks_html(blocks)
    assert md.count("| slope-10 |") >= 3 and "<table>" in html
