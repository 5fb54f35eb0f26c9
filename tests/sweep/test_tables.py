"""Pure parts on synthetic trial tables: success rates + Wilson CIs, the paper counts,
the heat-map slices, swept columns, and the front-matter insertion into the report."""

from __future__ import annotations

import polars as pl
import pytest

from climb.config import PAPER_Y0_M
from climb.sweep.analysis import FRONT_BEGIN, put_up_front, swept_columns
from climb.sweep.experiment import experiment_from_dict
from climb.sweep.heatmap import heat_map_markdown, heat_maps, slice_for
from climb.sweep.paper import counts_lines, fig9_counts, paper_experiment
from climb.sweep.stats import _wilson, wilson_interval
from climb.sweep.tables import success_table


def paper_like_trials(baseline_climbs_at: set[float]) -> pl.DataFrame:
    rows = []
    for c in paper_experiment().configs:
        s, y0 = c.control.strategy, c.start.y0_m
        climbed = s == "fa" or y0 in baseline_climbs_at
        if s == "fa" and y0 == PAPER_Y0_M[0] and c.seed == 2:
            climbed = False  # one failure: offset still counts (2 of 3)
        rows.append({"trial_id": c.trial_id, "control.strategy": s, "start.y0_m": y0,
                     "seed": c.seed, "outcome": "climbed" if climbed else "slid"})
    return pl.DataFrame(rows)


def test_wilson_matches_the_textbook_values():
    lo, hi = wilson_interval(3, 3)
    assert lo == pytest.approx(0.4385, abs=1e-3) and hi == pytest.approx(1.0)
    lo, hi = _wilson(2, 3)
    assert (lo, hi) == pytest.approx((0.2077, 0.9385), abs=1e-3)
    assert wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError):
        wilson_interval(4, 3)


def test_success_table_counts_and_intervals():
    df = pl.DataFrame({"g": ["a", "a", "a", "b"], "outcome": ["climbed", "slid", None, "climbed"]})
    t = success_table(df, ["g"])
    assert t["n"].to_list() == [3, 1] and t["k"].to_list() == [1, 1]
    assert t["rate"].to_list() == pytest.approx([1 / 3, 1.0])
    assert all(lo <= r <= hi for lo, r, hi in zip(t["ci_low"], t["rate"], t["ci_high"]))


def test_fig9_counts_against_the_paper():
    trials = paper_like_trials({-0.1425, -0.1225, -0.1025})
    c = fig9_counts(trials).sort("control.strategy")
    assert c["offsets_majority"].to_list() == [3, 9]
    assert c["offsets_all"].to_list() == [3, 8]
    assert c["paper_offsets"].to_list() == [3, 9]
    assert c["k"].to_list() == [9, 26] and c["n"].to_list() == [27, 27]
    text = "\n".join(counts_lines(trials))
    assert "baseline" in text and "3/9" in text and "26/27" in text and "CI" in text
    assert c["carried_back"].to_list() == [0, 0]


def test_fig9_counts_carried_back_trials_are_not_climbs():
    trials = paper_like_trials(set(PAPER_Y0_M)).with_columns(
        pl.when((pl.col("control.strategy") == "baseline") & (pl.col("seed") > 0))
        .then(pl.lit("carried_back")).otherwise(pl.col("outcome")).alias("outcome"))
    c = fig9_counts(trials).sort("control.strategy")
    assert c["k"].to_list() == [9, 26] and c["carried_back"].to_list() == [18, 0]
    assert c["offsets_majority"].to_list() == [0, 9]
    assert "carried back" in counts_lines(trials)[0] and "18/27" in "\n".join(counts_lines(trials))


def _sens_experiment():
    return experiment_from_dict({"name": "s", "grid": [
        {"robot.sprocket_radius_m": [0.03, 0.0375], "control.strategy": ["baseline", "fa"],
         "start.y0_m": [-0.1, 0.0], "seed": [0, 1]},
        {"physics.friction_model": ["pyramid", "cone"], "control.strategy": ["baseline", "fa"],
         "start.y0_m": [-0.1, 0.0], "seed": [0, 1]}]}, "t")


def _sens_trials(exp):
    rows = []
    for c in exp.configs:
        ok = c.control.strategy == "fa" and c.robot.sprocket_radius_m > 0.031 \
            and c.physics.friction_model == "pyramid"
        rows.append({"trial_id": c.trial_id, "outcome": "climbed" if ok else "slid",
                     "control.strategy": c.control.strategy, "start.y0_m": c.start.y0_m,
                     "seed": c.seed, "robot.sprocket_radius_m": c.robot.sprocket_radius_m,
                     "physics.friction_model": c.physics.friction_model})
    return pl.DataFrame(rows)


def test_heat_map_slices_hold_the_other_parameters_at_base():
    exp = _sens_experiment()
    assert len(exp) == 24  # base point shared by both grids, counted once
    trials = _sens_trials(exp)
    rows, averaged = slice_for(trials, exp, "robot.sprocket_radius_m")
    assert set(rows["physics.friction_model"]) == {"pyramid"} and not averaged
    assert rows.height == 16
    maps = {hm.field: hm for hm in heat_maps(trials, exp)}
    assert set(maps) == {"robot.sprocket_radius_m", "physics.friction_model"}
    cone_fa = maps["physics.friction_model"].overall.filter(
        (pl.col("control.strategy") == "fa") & (pl.col("physics.friction_model") == "cone"))
    assert cone_fa["k"].to_list() == [0] and cone_fa["n"].to_list() == [4]
    cells = maps["robot.sprocket_radius_m"].table
    assert cells.height == 2 * 2 * 2 and set(cells["n"]) == {2}


def test_heat_map_section_has_a_figure_and_ci_per_parameter():
    exp = _sens_experiment()
    md, html, figures = heat_map_markdown(heat_maps(_sens_trials(exp), exp), "header")
    assert set(figures) == {"heatmap_robot_sprocket_radius_m", "heatmap_physics_friction_model"}
    assert all(png[:8] == b"\x89PNG\r\n\x1a\n" for png in figures.values())
    assert "figures/heatmap_robot_sprocket_radius_m.png" in md and "CI" in md
    assert "<!--fig:heatmap_physics_friction_model-->" in html


def test_swept_columns_fill_missing_values_from_the_experiment():
    exp = _sens_experiment()
    c0, c1 = exp.configs[0], exp.configs[1]
    trials = pl.DataFrame({"trial_id": [c0.trial_id, c1.trial_id], "outcome": ["climbed", None],
                           "start.y0_m": [c0.start.y0_m, None]})
    out = swept_columns(trials, exp)
    assert out["start.y0_m"].to_list() == [c0.start.y0_m, c1.start.y0_m]
    assert out["robot.sprocket_radius_m"].to_list() == [c0.robot.sprocket_radius_m,
                                                         c1.robot.sprocket_radius_m]
    assert out["sweep"].to_list() == ["s", "s"]


def test_front_matter_goes_right_after_the_title_and_is_replaced_on_rerun(tmp_path):
    (tmp_path / "summary.md").write_text("# Title\n\n3 recording(s).\n\n## Outcomes\n\nx\n")
    (tmp_path / "report.html").write_text("<html><body><h1>T</h1><p>3 recording(s).</p>"
                                          "<h2>Outcomes</h2></body></html>")
    for _ in range(2):
        put_up_front(tmp_path, "Paper", "table here ![f](figures/f.png)", "<p>t</p><!--fig:f-->",
                     {"f": b"\x89PNG fake"})
    md = (tmp_path / "summary.md").read_text()
    assert md.count(FRONT_BEGIN) == 1
    assert md.index("## Paper") < md.index("## Outcomes") and md.index("# Title") < md.index("## Paper")
    assert md.count("figures/f.png") == 1
    html = (tmp_path / "report.html").read_text()
    assert html.count("<h2>Paper</h2>") == 1 and html.index("<h2>Paper</h2>") < html.index("Outcomes")
    assert "data:image/png;base64," in html and "<!--fig:f-->" not in html
    assert (tmp_path / "figures" / "f.png").read_bytes() == b"\x89PNG fake"


def test_climbed_within_counts_only_climbs_before_the_limit():
    from climb.sweep.paper import climbed_within

    trials = pl.DataFrame({"control.strategy": ["fa", "fa", "fa", "baseline"],
                           "outcome": ["climbed", "climbed", "slid", "climbed"],
                           "t_outcome_s": [4.0, 12.0, 3.0, 20.0]})
    w = climbed_within(trials, (5.0, 20.0))
    got = {(r["control.strategy"], r["limit_s"]): (r["k"], r["n"]) for r in w.iter_rows(named=True)}
    assert got == {("fa", 5.0): (1, 3), ("fa", 20.0): (2, 3), ("baseline", 5.0): (0, 1), ("baseline", 20.0): (1, 1)}


def test_fig9_halves_says_where_each_half_holds():
    from climb.sweep.heatmap import HeatMap, fig9_halves

    rows = []
    for k_ratio, base_climbs in ((0.5, 3), (1.0, 1)):  # climbed offsets of 3 for baseline
        for i, y0 in enumerate((-0.14, -0.08, 0.0)):
            rows.append({"control.strategy": "baseline", "robot.lateral_friction_ratio": k_ratio, "start.y0_m": y0,
                         "k": 3 if i < base_climbs else 1, "n": 4})
            rows.append({"control.strategy": "fa", "robot.lateral_friction_ratio": k_ratio, "start.y0_m": y0,
                         "k": 4 if k_ratio == 0.5 else (2 if i else 4), "n": 4})
    hm = HeatMap("robot.lateral_friction_ratio", pl.DataFrame(rows), pl.DataFrame(), [])
    got = {r["value"]: (r["baseline"], r["fa"], r["baseline_half"], r["fa_half"]) for r in fig9_halves([hm])}
    assert got == {0.5: (3, 3, False, True), 1.0: (1, 1, True, False)}
