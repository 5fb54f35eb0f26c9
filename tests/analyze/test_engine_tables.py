"""The engines side-by-side section of the sweep report (analyze/engine_tables.py), on a small
hand-made trials table: one column per engine, one-at-a-time slices, counts right."""

import polars as pl

from climb.analyze.engine_tables import engine_tables, parameter_slices
from climb.analyze.render import blocks_html, blocks_markdown
from climb.sweep.experiment import load_experiment


def _experiment(tmp_path):
    p = tmp_path / "e.toml"
    p.write_text('name = "e"\n[[grid]]\n"physics.engine" = ["pybullet", "mujoco"]\n'
                 '"robot.lateral_friction_ratio" = [0.5, 1.0]\n"control.strategy" = ["baseline", "fa"]\n'
                 '"start.y0_m" = [-0.1425, 0.0]\nseed = [0]\n')
    return load_experiment(p)


def _trials(exp):
    rows = []
    for c in exp.configs:
        climbed = (c.physics.engine == "pybullet") == (c.control.strategy == "baseline")
        rows.append({"trial_id": c.trial_id, "physics.engine": c.physics.engine,
                     "robot.lateral_friction_ratio": c.robot.lateral_friction_ratio,
                     "control.strategy": c.control.strategy, "strategy": c.control.strategy,
                     "start.y0_m": c.start.y0_m, "seed": c.seed, "status": "ok",
                     "outcome": "climbed" if climbed else "slid",
                     "failure_mode": None if climbed else "riding_sphere",
                     "t_outcome_s": 5.0 if climbed else 20.0, "final_sphere_load_n": 0.0 if climbed else 150.0,
                     "sphere_travel_m": 0.5, "robot_travel_m": 0.4, "max_tilt_rad": 0.3, "motion_switches": 0,
                     "share_motion_1": 0.0, "share_motion_2": 0.0, "share_motion_3": 0.0})
    return pl.DataFrame(rows)


def test_slices_hold_the_other_parameters_at_base(tmp_path):
    exp = _experiment(tmp_path)
    slices = parameter_slices(_trials(exp), exp)
    assert [(f, v, d.height) for f, v, d in slices] == [("base config", "", 8),
                                                          ("robot.lateral_friction_ratio", 1.0, 8)]


def test_tables_put_the_engines_side_by_side(tmp_path):
    exp = _experiment(tmp_path)
    sections = engine_tables(_trials(exp), exp)
    tables = {s.title: (s.title, s.blocks[0].text, list(s.blocks[1].header), [list(r) for r in s.blocks[1].rows])
              for s in sections}
    _, _, header, rows = tables["Success per setting, engines side by side"]
    assert header[2:4] == ["pybullet: climbed (95 % CI)", "mujoco: climbed (95 % CI)"]
    assert header[4:] == ["pybullet = mujoco: same outcome (paired worlds)",
                          "pybullet − mujoco: points (95 % Newcombe)"]
    base = {r[1]: r[2:] for r in rows if r[0] == "base config"}
    assert base["baseline"][0].startswith("2/2") and base["baseline"][1].startswith("0/2")
    assert base["fa"][0].startswith("0/2") and base["fa"][1].startswith("2/2")
    _, _, header, rows = tables["Failure modes (base config)"]
    assert ["baseline", "riding_sphere", "0", "2"] in rows and ["fa", "riding_sphere", "2", "0"] in rows
    md, html = blocks_markdown(sections, 3), blocks_html(sections, 3)
    assert "### Per offset (base config)" in md and "<table>" in html


def test_every_setting_has_the_engines_paired_agreement_and_difference(tmp_path):
    exp = _experiment(tmp_path)
    t = _trials(exp)
    # make the engines agree on one of the two baseline offsets at k = 1.0
    flip = ((pl.col("physics.engine") == "mujoco") & (pl.col("control.strategy") == "baseline")
            & (pl.col("robot.lateral_friction_ratio") == 1.0) & (pl.col("start.y0_m") == 0.0))
    t = t.with_columns(pl.when(flip).then(pl.lit("climbed")).otherwise(pl.col("outcome")).alias("outcome"))
    tables = {s.title: (s.title, s.blocks[0].text, s.blocks[1].header, [list(r) for r in s.blocks[1].rows])
              for s in engine_tables(t, exp)}
    _, intro, _, rows = tables["Success per setting, engines side by side"]
    cells = {(r[0], r[1]): r[4:] for r in rows}
    assert cells[("base config", "baseline")][0].startswith("0/2 (0 %")  # never the same outcome
    assert cells[("base config", "baseline")][1].startswith("+100 [")
    assert cells[("base config", "fa")][1].startswith("-100 [")
    k1 = cells[("robot.lateral_friction_ratio = 1", "baseline")]
    assert k1[0].startswith("1/2 (50 %") and k1[1].startswith("+50 [")
    assert "start.y0_m, seed" in intro and "no counterpart" not in intro


def test_agreement_pairs_on_the_world_and_names_unpaired_trials():
    from climb.analyze.engine_tables import engine_agreement

    rows = pl.DataFrame({"physics.engine": ["pybullet", "mujoco", "pybullet", "mujoco", "pybullet"],
                         "world": [0, 0, 1, 1, 2], "start.y0_m": [0.0] * 5,
                         "outcome": ["climbed", "climbed", "climbed", "slid", "slid"]})
    ea = engine_agreement(rows, "pybullet", "mujoco", ["start.y0_m", "world"])
    c = ea.counts
    assert (c.both, c.only_a, c.only_b, c.neither, ea.unpaired) == (1, 1, 0, 0, 1)
    assert c.same / c.n == 0.5 and ea.agreement_cell().startswith("1/2 (50 %")
    # without the world every trial has the same key: one pair, the rest repeat it
    assert engine_agreement(rows, "pybullet", "mujoco", ["start.y0_m"]).unpaired == 3


def test_engines_experiment_runs_ode_with_its_own_uncertain_parameters():
    """data/experiments/engines.toml: the k and r sweeps in all three engines; ODE's ERP, CFM
    and surface layer only in ODE (pyramid friction only, so no cone for ODE)."""
    from collections import Counter
    from pathlib import Path

    exp = load_experiment(Path(__file__).resolve().parents[2] / "data" / "experiments" / "engines.toml")
    engines = Counter(c.physics.engine for c in exp.configs)
    assert set(engines) == {"pybullet", "mujoco", "ode"} and engines["ode"] == 1584
    ode = [c for c in exp.configs if c.physics.engine == "ode"]
    assert {c.ode.erp for c in ode} == {0.1, 0.2, 0.8} and {c.ode.cfm for c in ode} == {0.0, 1e-5}
    assert {c.ode.contact_surface_layer_m for c in ode} == {0.0, 0.001}
    assert {c.robot.lateral_friction_ratio for c in ode} == {0.2, 0.3, 0.5, 0.7, 1.0}
    assert all(c.physics.friction_model == "pyramid" for c in ode)
    others = [c for c in exp.configs if c.physics.engine != "ode"]
    assert all("ode" not in c.canonical_dict() for c in others)
