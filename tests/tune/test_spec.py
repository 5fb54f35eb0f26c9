"""Tuning files (tune/spec.py): a valid one loads; each mistake stops `climb tune` before
anything runs with one line naming the file, the field and the value."""

from __future__ import annotations

from pathlib import Path

import pytest

from climb.cli import main
from climb.errors import TuneError
from climb.tune.spec import load_tuning

REPO = Path(__file__).resolve().parents[2]

GOOD = """\
name = "t"
family = "family"
[study]
trials = 3
[pruning]
stages = [1]
[params]
steer_inner = { uniform = [-1.0, 1.0] }
recoveries = { int = [0, 2] }
turn_outward = { choice = [true, false] }
use_sphere_centre = false
[base]
duration_s = 2.0
[random]
samples = 2
seed = 1
"start.y0_m" = { uniform = [-0.1, 0.1] }
"""


def write(tmp_path, text: str) -> Path:
    f = tmp_path / "t.toml"
    f.write_text(text)
    return f


def test_a_good_file_loads(tmp_path):
    spec = load_tuning(write(tmp_path, GOOD))
    assert spec.family == "climb.strategies.family:ClimbFamily"
    assert [p.name for p in spec.params] == ["steer_inner", "recoveries", "turn_outward"]
    assert spec.fixed == {"use_sphere_centre": False}
    assert spec.stages == (1, 2) and spec.samples == 2 and spec.trials_per_world == 1
    assert spec.defaults()["use_sphere_centre"] is False and spec.defaults()["steer_outer"] == 1.0
    assert len(spec.experiment("baseline")) == 2


def test_the_shipped_tuning_file_loads():
    spec = load_tuning(REPO / "data/experiments/tune.toml")
    assert spec.samples == 60 and spec.trials_per_world == 3   # every world in 3 engines
    exp = spec.experiment(spec.family)
    assert {c.physics.engine for c in exp.configs} == {"pybullet", "mujoco", "ode"}
    assert {c.physics.friction_model for c in exp.configs if c.physics.engine == "ode"} == {"pyramid"}
    assert "cone" in {c.physics.friction_model for c in exp.configs}
    assert spec.stages[-1] == 60 and spec.sampler == "tpe"


def test_the_fingerprint_ignores_the_budget_but_not_the_worlds(tmp_path):
    a = load_tuning(write(tmp_path, GOOD)).fingerprint()
    assert load_tuning(write(tmp_path, GOOD.replace("trials = 3", "trials = 9"))).fingerprint() == a
    assert load_tuning(write(tmp_path, GOOD.replace("seed = 1", "seed = 2"))).fingerprint() != a


@pytest.mark.parametrize("old, new, expected", [
    ('name = "t"', 'nam = "t"', "unknown key 'nam'; did you mean name?"),
    ('family = "family"', 'family = "nope"', "family = 'nope': control.strategy = 'nope': not a registered strategy"),
    ('family = "family"', 'family = "baseline"', "Baseline is no family"),
    ("trials = 3", "trials = 0", "[study] trials = 0: must be an integer >= 1"),
    ("trials = 3", 'sampler = "grid"', "[study] sampler = 'grid': must be one of tpe, cmaes"),
    ("trials = 3", "trails = 3", "[study]: unknown key 'trails'; did you mean trials?"),
    ("stages = [1]", "stages = [2, 1]", "[pruning] stages = [2, 1]: give increasing numbers"),
    ("stages = [1]", "stages = [5]", "[pruning] stages = [5]: 5 worlds, but [random] samples = 2"),
    ("stages = [1]", 'pruner = "hyperband"', "[pruning] pruner = 'hyperband'"),
    ("steer_inner = { uniform = [-1.0, 1.0] }", "steer_inner = { uniform = [-2.0, 1.0] }",
     "[params] steer_inner: value -2.0 outside the family's range [-1.0, 1.0]"),
    ("steer_inner = { uniform = [-1.0, 1.0] }", "steer_iner = { uniform = [-1.0, 1.0] }",
     "[params] 'steer_iner' is not a parameter of ClimbFamily; did you mean steer_inner?"),
    ("steer_inner = { uniform = [-1.0, 1.0] }", "steer_inner = { uniform = [1.0, -1.0] }",
     "[params] steer_inner: uniform = [1.0, -1.0]: need [low, high], numbers, low < high"),
    ("steer_inner = { uniform = [-1.0, 1.0] }", "steer_inner = { normal = [0.0, 1.0] }",
     "[params] steer_inner = {'normal': [0.0, 1.0]}: give exactly one of"),
    ("recoveries = { int = [0, 2] }", "recoveries = { uniform = [0.0, 2.0] }",
     "[params] recoveries: uniform = [0.0, 2.0]: recoveries is an int parameter"),
    ("turn_outward = { choice = [true, false] }", "turn_outward = { choice = [1, 0] }",
     "[params] turn_outward: value 1 must be a boolean"),
    ("use_sphere_centre = false", 'use_sphere_centre = "no"',
     "[params] use_sphere_centre: value 'no' must be a boolean"),
    ("[random]", "[randm]", "unknown key 'randm'; did you mean random?"),
    ('"start.y0_m" = { uniform = [-0.1, 0.1] }', '"start.y0" = { uniform = [-0.1, 0.1] }',
     "[random] unknown config field 'start.y0'; did you mean start.y0_m?"),
    ("duration_s = 2.0", 'control.strategy = "fa"', "[base] control.strategy: the tuner sets the strategy"),
])
def test_bad_files_give_one_line_naming_file_field_and_value(tmp_path, capsys, old, new, expected):
    assert old in GOOD
    f = write(tmp_path, GOOD.replace(old, new))
    assert main(["tune", str(f), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith(f"climb tune: error: {f}"), err[0]
    assert expected in err[0], err[0]
    assert not (tmp_path / "out").exists()


def test_a_grid_may_not_set_the_strategy(tmp_path):
    with pytest.raises(TuneError, match=r"\[grid\] control.strategy: the tuner sets the strategy"):
        load_tuning(write(tmp_path, GOOD + '[grid]\n"control.strategy" = ["fa"]\n'))


def test_a_missing_file_and_a_missing_random_table(tmp_path, capsys):
    assert main(["tune", str(tmp_path / "none.toml")]) == 2
    assert "no such tuning file" in capsys.readouterr().err
    text = GOOD.split("[random]")[0]
    with pytest.raises(TuneError, match=r"missing \[random\]: the tuning worlds"):
        load_tuning(write(tmp_path, text))


def test_resume_without_a_study_and_a_second_start_are_refused(tmp_path, capsys):
    f = write(tmp_path, GOOD)
    assert main(["tune", str(f), "--out", str(tmp_path / "o"), "--resume"]) == 2
    assert "--resume: no study in" in capsys.readouterr().err
    (tmp_path / "o").mkdir(exist_ok=True)
    (tmp_path / "o" / "study.db").write_bytes(b"")
    assert main(["tune", str(f), "--out", str(tmp_path / "o")]) == 2
    assert "holds a study already" in capsys.readouterr().err


def test_dry_run_prints_the_space(tmp_path, capsys):
    assert main(["tune", str(write(tmp_path, GOOD)), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "steer_inner: uniform [-1, 1]" in out and "use_sphere_centre = False (fixed)" in out
    assert "2 worlds x 1 = 2 trials of 2 s" in out


def test_candidates_are_full_parameter_sets_inside_the_space(tmp_path):
    text = GOOD.replace("[base]", "[[candidates]]\nsteer_inner = -0.5\n\n[[candidates]]\n"
                                  "recoveries = 2\nturn_outward = false\n\n[base]")
    spec = load_tuning(write(tmp_path, text))
    assert spec.candidates == ({"steer_inner": -0.5, "recoveries": 0, "turn_outward": True},
                               {"steer_inner": 0.5, "recoveries": 2, "turn_outward": False})
    # they choose what is tried first, not what a candidate's value means
    assert spec.fingerprint() == load_tuning(write(tmp_path, GOOD)).fingerprint()


@pytest.mark.parametrize("table, expected", [
    ("steer_inner = 2.0", "[[candidates]] #1: steer_inner: value 2.0 outside the family's range"),
    ("steer_inner = 0.9\nrecoveries = 3", "[[candidates]] #1: recoveries = 3: outside its range in [params] [0, 2]"),
    ("use_sphere_centre = true", "[[candidates]] #1: 'use_sphere_centre' is fixed in [params]"),
    ("stear_inner = 0.1", "[[candidates]] #1: 'stear_inner' is not a tuned parameter"),
    ("turn_outward = 1", "[[candidates]] #1: turn_outward: value 1 must be a boolean"),
])
def test_bad_candidates_give_one_line(tmp_path, capsys, table, expected):
    f = write(tmp_path, GOOD.replace("[base]", f"[[candidates]]\n{table}\n\n[base]"))
    assert main(["tune", str(f), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expected in err[0], err
    assert not (tmp_path / "out").exists()


def test_samples_and_engines_make_a_smaller_study_of_the_same_worlds():
    """Issue 33 item 5: --samples N (the first N worlds, as climb sweep --samples) and
    --engines; the pruning stages at N worlds or more fall away."""
    full = load_tuning(REPO / "data/experiments/tune.toml")
    small = load_tuning(REPO / "data/experiments/tune.toml", samples=3, engines=("pybullet",))
    assert small.samples == 3 and small.trials_per_world == 1 and small.stages == (3,)
    exp, exp_full = small.experiment(small.family), full.experiment(full.family)
    assert {c.physics.engine for c in exp.configs} == {"pybullet"}
    first3 = {c.trial_id for c in exp_full.configs
              if exp_full.worlds[c.trial_id] < 3 and c.physics.engine == "pybullet"}
    assert {c.trial_id for c in exp.configs} == first3        # the same worlds' trials
    assert small.fingerprint() != full.fingerprint()           # another study
    two = load_tuning(REPO / "data/experiments/tune.toml", samples=10, engines=("ode", "mujoco"))
    assert two.stages == (6, 10) and two.trials_per_world == 2


@pytest.mark.parametrize("args, needle", [
    (["--samples", "0"], "--samples 0: give 1 to 60"),
    (["--samples", "61"], "--samples 61: give 1 to 60"),
    (["--engines", "pybulet"], "'pybulet' is not an engine; did you mean pybullet?"),
    (["--engines", "ode,ode"], "listed twice"),
])
def test_bad_samples_or_engines_are_one_line(args, needle, capsys):
    assert main(["tune", str(REPO / "data/experiments/tune.toml"), *args, "--dry-run"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and needle in err and err.startswith("climb tune: error: ")


def test_the_dry_run_of_a_small_study(capsys):
    assert main(["tune", str(REPO / "data/experiments/tune.toml"), "--samples", "3",
                 "--engines", "pybullet,mujoco", "--dry-run"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[1].strip() == "per candidate: 3 worlds x 2 = 6 trials of 20 s, stages 3 worlds"


def test_the_smoke_tuning_file_loads():
    spec = load_tuning(REPO / "data/experiments/tune-smoke.toml")
    assert spec.samples == 3 and spec.trials_per_world == 1 and spec.trials == 3
    assert len(spec.candidates) == 1
    assert {c.physics.engine for c in spec.experiment(spec.family).configs} == {"pybullet"}
