"""The sweep's analysis step (sweep/analysis.py): swept columns completed from the experiment."""

from __future__ import annotations

import polars as pl

from climb.sweep.analysis import swept_columns
from climb.sweep.experiment import experiment_from_dict


def _sens_experiment():
    return experiment_from_dict({"name": "s", "grid": [
        {"robot.sprocket_radius_m": [0.03, 0.0375], "control.strategy": ["baseline", "fa"],
         "start.y0_m": [-0.1, 0.0], "seed": [0, 1]},
        {"physics.friction_model": ["pyramid", "cone"], "control.strategy": ["baseline", "fa"],
         "start.y0_m": [-0.1, 0.0], "seed": [0, 1]}]}, "t")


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


def test_a_sweep_over_engines_and_scenarios_has_each_section_once(tmp_path):
    """Both engine and scenario swept: the engines side by side, the scenarios side by side
    and the heat maps, each heat map drawn once; summary.md and report.html hold the same
    sections in the same order; the experiment's own text is escaped in the HTML."""
    import html as html_mod
    import re

    from climb.sweep.analysis import analyze_sweep
    from climb.testing import scenario, write_trial

    exp = experiment_from_dict({
        "name": "es", "description": "engines <b>and</b> scenarios",
        "grid": {"physics.engine": ["pybullet", "mujoco"], "scenario": ["slope-0", "log-30deg"],
                 "control.strategy": ["baseline", "fa"], "start.y0_m": [-0.1425], "seed": [0]}},
        "es.toml")
    paths = [write_trial(tmp_path / "runs" / f"{c.file_stem}.mcap",
                         scenario("climbed" if c.control.strategy == "fa" else "riding_sphere",
                                  duration_s=3.0, config=c))
             for c in exp.configs]
    res = analyze_sweep(exp, paths, tmp_path / "out", workers=1)
    md = (tmp_path / "out" / "summary.md").read_text()
    page = res.report_path.read_text()
    heads = re.findall(r"^## (.*)$", md, re.M)
    assert heads.index("The engines side by side (mujoco, pybullet)") \
        < heads.index("Scenarios side by side (success and failure modes per scenario and strategy)") \
        < heads.index("Success rate over the swept parameters (heat maps)") < heads.index("Outcomes per strategy")
    for name in ("heatmap_physics_engine", "heatmap_scenario"):
        assert md.count(f"figures/{name}.png") == 1
        assert (tmp_path / "out" / "figures" / f"{name}.png").is_file()
    assert page.count('alt="physics.engine"') == 1 and page.count('alt="scenario"') == 1
    assert "<b>and</b>" not in page and "engines &lt;b&gt;and&lt;/b&gt; scenarios" in page
    md_heads = re.findall(r"^#{2,4} (.*)$", md, re.M)
    html_heads = [html_mod.unescape(h) for h in re.findall(r"<h[2-4]>(.*?)</h[2-4]>", page)]
    assert md_heads == html_heads
    md_tables = md.count("\n|---")
    assert md_tables == page.count("<table>") and md_tables > 10
