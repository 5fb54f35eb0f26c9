"""The heat maps of a sweep report (analyze/heatmaps.py) on synthetic trial tables: the
one-at-a-time slices, the figures and where each half of Fig. 9 holds."""

from __future__ import annotations

import polars as pl

from climb.analyze.document import Figure
from climb.analyze.heatmaps import HeatMap, fig9_halves, heat_map_blocks, heat_maps, slice_for
from climb.analyze.render import blocks_html, blocks_markdown
from climb.sweep.experiment import experiment_from_dict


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
    blocks = heat_map_blocks(heat_maps(_sens_trials(exp), exp))
    md, html = blocks_markdown(blocks), blocks_html(blocks)
    figures = {b.blocks[i].name: b.blocks[i].png for b in blocks if hasattr(b, "blocks")
               for i in range(len(b.blocks)) if isinstance(b.blocks[i], Figure)}
    assert set(figures) == {"heatmap_robot_sprocket_radius_m", "heatmap_physics_friction_model"}
    assert all(png[:8] == b"\x89PNG\r\n\x1a\n" for png in figures.values())
    assert "figures/heatmap_robot_sprocket_radius_m.png" in md and "CI" in md
    # each map drawn once, embedded in the HTML where the Markdown links it
    assert md.count("figures/heatmap_physics_friction_model.png") == 1
    assert html.count('alt="physics.friction_model"') == 1 and "data:image/png;base64," in html


def test_fig9_halves_says_where_each_half_holds():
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
