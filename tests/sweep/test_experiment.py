"""Experiment files: grid expansion, validation with one-line errors naming the field."""

from __future__ import annotations

from pathlib import Path

import pytest

from climb.config import PAPER_Y0_M, TrialConfig
from climb.errors import SweepError
from climb.sweep.experiment import experiment_from_dict, load_experiment

REPO = Path(__file__).resolve().parents[2]
EXPERIMENTS = REPO / "data" / "experiments"


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "exp.toml"
    p.write_text(text)
    return p


def test_cartesian_product_applies_every_value_to_base(tmp_path):
    exp = load_experiment(write(tmp_path, """
name = "t"
[base]
duration_s = 2.0
control.rate_hz = 30
[grid]
"control.strategy" = ["baseline", "fa"]
start.y0_m = [-0.1, 0.0, 0.05]
seed = [0, 1]
"""))
    assert len(exp) == 12
    assert {c.control.strategy for c in exp.configs} == {"baseline", "fa"}
    assert sorted({c.start.y0_m for c in exp.configs}) == [-0.1, 0.0, 0.05]
    assert all(c.duration_s == 2.0 and c.control.rate_hz == 30.0 for c in exp.configs)
    assert len(set(exp.trial_ids)) == 12
    assert exp.swept_fields == ["control.strategy", "start.y0_m", "seed"]
    # last field varies fastest
    assert [c.seed for c in exp.configs[:2]] == [0, 1]


def test_array_of_grids_is_a_union_without_duplicates(tmp_path):
    exp = load_experiment(write(tmp_path, """
name = "oat"
[[grid]]
"robot.sprocket_radius_m" = [0.03, 0.0375]
seed = [0]
[[grid]]
"physics.friction_model" = ["pyramid", "cone"]
seed = [0]
"""))
    # default config (r = 0.0375, pyramid) appears in both grids: kept once
    assert len(exp) == 3
    assert set(exp.swept_fields) == {"robot.sprocket_radius_m", "physics.friction_model", "seed"}


def test_trial_ids_are_the_config_hash(tmp_path):
    exp = load_experiment(write(tmp_path, 'name = "t"\n[grid]\nseed = [4]\n'))
    assert exp.configs[0] == TrialConfig(seed=4)
    assert exp.trial_ids == [TrialConfig(seed=4).trial_id]


@pytest.mark.parametrize("body, needle", [
    ('name = "t"\n[grid]\n"start.y9_m" = [0.0]\n', "start.y9_m"),
    ('name = "t"\n[grid]\nseed = []\n', "seed = []"),
    ('name = "t"\n[grid]\nseed = 3\n', "must be a list"),
    ('name = "t"\n[grid]\nseed = [1, 1]\n', "listed twice"),
    ('name = "t"\n[grid]\n"start.y0_m" = [0.0, 0.5]\n', "start.y0_m = 0.5"),
    ('name = "t"\n[grid]\n"control.strategy" = ["fa", "fast"]\n', "control.strategy"),
    ('name = "t"\n[grid]\n"control.rate_hz" = ["fast"]\n', "control.rate_hz"),
    ('name = "t"\n[grid]\n"robot" = [1]\n', "'robot'"),
    ('name = "t"\n[base]\nrobot.mass = 3\n[grid]\nseed = [0]\n', "mass"),
    ('name = "t"\n', "missing [grid]"),
    ('[grid]\nseed = [0]\n', "missing name"),
    ('name = "t"\ngrids = 1\n[grid]\nseed = [0]\n', "unknown key 'grids'"),
    ('name = "t"\n[grid\n', "not valid TOML"),
])
def test_bad_files_give_one_line_naming_file_and_field(tmp_path, body, needle):
    p = write(tmp_path, body)
    with pytest.raises(SweepError) as err:
        load_experiment(p)
    msg = str(err.value)
    assert "\n" not in msg
    assert str(p) in msg
    assert needle in msg


def test_missing_file(tmp_path):
    with pytest.raises(SweepError, match="no such"):
        load_experiment(tmp_path / "nope.toml")


def test_base_overrides_apply_before_the_grid():
    exp = experiment_from_dict({"name": "t", "grid": {"seed": [0, 1]}}, "x",
                               base_overrides={"duration_s": 3.0, "seed": 7})
    assert [c.seed for c in exp.configs] == [0, 1]  # the grid wins on swept fields
    assert all(c.duration_s == 3.0 for c in exp.configs)


def test_shipped_paper_file_is_the_paper_grid():
    from climb.sweep.experiment import paper_experiment
    exp = load_experiment(EXPERIMENTS / "paper.toml")
    assert len(exp) == 54
    assert sorted({c.start.y0_m for c in exp.configs}) == sorted(PAPER_Y0_M)
    assert {c.seed for c in exp.configs} == {0, 1, 2}
    assert {c.control.strategy for c in exp.configs} == {"baseline", "fa"}
    assert set(exp.trial_ids) == set(paper_experiment().trial_ids)


@pytest.mark.parametrize("name", ["paper.toml", "sensitivity.toml", "smoke.toml"])
def test_shipped_experiment_files_validate(name):
    exp = load_experiment(EXPERIMENTS / name)
    assert len(exp) > 0


def test_sensitivity_covers_the_decisive_parameters_for_both_strategies():
    exp = load_experiment(EXPERIMENTS / "sensitivity.toml")
    for path in ("physics.friction_model", "robot.lateral_friction_ratio",
                 "robot.sprocket_radius_m", "start.x0_m", "control.rate_hz"):
        values = {getattr(getattr(c, path.split(".")[0]), path.split(".")[1]) for c in exp.configs}
        assert len(values) >= 2, path
    assert {c.control.strategy for c in exp.configs} == {"baseline", "fa"}
