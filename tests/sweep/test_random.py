"""[random] worlds in experiment files: seeded, paired with every grid point, validated."""

from __future__ import annotations

from pathlib import Path

import pytest

from climb.errors import SweepError
from climb.sweep.experiment import load_experiment

REPO = Path(__file__).resolve().parents[2]
EXPERIMENTS = REPO / "data" / "experiments"

BODY = """
name = "r"
[base]
duration_s = 1.0
[random]
samples = {samples}
seed = {seed}
"sphere.radius_m" = {{ uniform = [0.04, 0.07] }}
"robot.track_model" = {{ choice = ["belt", "wheels"] }}
"ground.friction" = {{ normal = [0.8, 0.3], clip = [0.5, 1.0] }}
[grid]
"control.strategy" = ["baseline", "fa"]
"""


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "exp.toml"
    p.write_text(text)
    return p


def worlds(exp):
    """world -> the config fields that define it (everything but the strategy)."""
    out: dict[int, set] = {}
    for c in exp.configs:
        d = c.to_dict()
        d["control"] = {k: v for k, v in d["control"].items() if k != "strategy"}
        out.setdefault(exp.worlds[c.trial_id], set()).add(repr(sorted(d.items())))
    return out


def test_same_seed_same_worlds_other_seed_other_worlds(tmp_path):
    a = load_experiment(write(tmp_path, BODY.format(samples=20, seed=3)))
    b = load_experiment(write(tmp_path, BODY.format(samples=20, seed=3)))
    c = load_experiment(write(tmp_path, BODY.format(samples=20, seed=4)))
    assert a.trial_ids == b.trial_ids
    assert not set(a.trial_ids) & set(c.trial_ids)
    assert len(a) == 40 and sorted(set(a.worlds.values())) == list(range(20))


def test_every_world_is_run_with_every_strategy_identically(tmp_path):
    exp = load_experiment(write(tmp_path, BODY.format(samples=15, seed=1)))
    for w, defs in worlds(exp).items():
        assert len(defs) == 1, f"world {w}: strategies ran different worlds"
    strategies = {}
    for c in exp.configs:
        strategies.setdefault(exp.worlds[c.trial_id], []).append(c.control.strategy)
    assert all(v == ["baseline", "fa"] for v in strategies.values())
    # the distributions hold; each world drew its own trial seed
    assert all(0.04 <= c.sphere.radius_m <= 0.07 for c in exp.configs)
    assert all(0.5 <= c.ground.friction <= 1.0 for c in exp.configs)
    assert {c.robot.track_model for c in exp.configs} == {"belt", "wheels"}
    assert len({c.seed for c in exp.configs}) == 15
    assert "seed" in exp.swept_fields and "sphere.radius_m" in exp.sampled_fields


def test_more_samples_keep_the_earlier_worlds(tmp_path):
    small = load_experiment(write(tmp_path, BODY.format(samples=5, seed=9)))
    big = load_experiment(write(tmp_path, BODY.format(samples=12, seed=9)))
    assert big.trial_ids[:10] == small.trial_ids


def test_random_without_grid(tmp_path):
    exp = load_experiment(write(tmp_path, 'name = "r"\n[random]\nsamples = 4\nseed = 0\n'
                                          '"start.y0_m" = { uniform = [-0.1, 0.1] }\n'))
    assert len(exp) == 4 and all(-0.1 <= c.start.y0_m <= 0.1 for c in exp.configs)


@pytest.mark.parametrize("table, needle", [
    ('samples = 0\nseed = 1\n"sphere.radius_m" = { uniform = [0.04, 0.07] }', "samples = 0"),
    ('samples = 3\n"sphere.radius_m" = { uniform = [0.04, 0.07] }', "seed = None"),
    ('samples = 3\nseed = 1', "lists no field"),
    ('samples = 3\nseed = 1\n"sphere.colour" = { uniform = [0, 1] }', "unknown config field 'sphere.colour'"),
    ('samples = 3\nseed = 1\n"sphere.radius_m" = { uniform = [0.07, 0.04] }', "low < high"),
    ('samples = 3\nseed = 1\n"sphere.radius_m" = { normal = [0.05, 0] }', "sd > 0"),
    ('samples = 3\nseed = 1\n"sphere.radius_m" = { uniform = [0.04, 0.07], clip = [0, 1] }', "clip = [low, high] only with normal"),
    ('samples = 3\nseed = 1\n"sphere.radius_m" = { beta = [1, 2] }', "give exactly one of"),
    ('samples = 3\nseed = 1\n"sphere.radius_m" = 0.05', "give exactly one of"),
    ('samples = 3\nseed = 1\n"control.strategy" = { uniform = [0, 1] }', "also listed in [grid]"),
    ('samples = 30\nseed = 1\n"sphere.radius_m" = { uniform = [-0.01, 0.07] }', "sphere.radius_m"),
    ('samples = 3\nseed = 1\n"sphere.radius_m" = { loguniform = [0.0, 0.07] }', "0 < low < high"),
    ('samples = 3\nseed = 1\n"sphere.radius_m" = { loguniform = [0.07, 0.04] }', "0 < low < high"),
    ('samples = 3\nseed = 1\n"sphere.radius_m" = { loguniform = [0.04] }', "loguniform = [0.04]"),
])
def test_bad_random_tables_are_one_line(tmp_path, table, needle):
    text = f'name = "r"\n[random]\n{table}\n[grid]\n"control.strategy" = ["fa"]\n'
    with pytest.raises(SweepError) as err:
        load_experiment(write(tmp_path, text))
    assert needle in str(err.value) and "\n" not in str(err.value)


ENGINE_LIMITED = """
name = "r"
[random]
samples = 12
seed = 5
"sphere.radius_m" = {{ uniform = [0.04, 0.07] }}
"physics.friction_model" = {{ choice = ["pyramid", "cone"]{limit} }}
"start.x0_m" = {{ uniform = [0.05, 0.21] }}
[grid]
"physics.engine" = ["pybullet", "ode"]
"""


def test_an_unknown_limited_to_some_engines_keeps_the_base_value_in_the_others(tmp_path):
    exp = load_experiment(write(tmp_path, ENGINE_LIMITED.format(limit=', engines = ["pybullet", "mujoco"]')))
    by_engine: dict[str, dict[int, object]] = {}
    for c in exp.configs:
        by_engine.setdefault(c.physics.engine, {})[exp.worlds[c.trial_id]] = c
    assert len(exp) == 24 and set(by_engine) == {"pybullet", "ode"}
    assert {c.physics.friction_model for c in by_engine["ode"].values()} == {"pyramid"}
    assert {c.physics.friction_model for c in by_engine["pybullet"].values()} == {"pyramid", "cone"}
    for w, pb in by_engine["pybullet"].items():  # the other draws are the same in both engines
        ode = by_engine["ode"][w]
        assert (pb.sphere.radius_m, pb.start.x0_m, pb.seed) == (ode.sphere.radius_m, ode.start.x0_m, ode.seed)
    # the limit changes nothing where the unknown exists: pybullet's trials are the same ones
    # an unlimited table gives (it cannot be loaded with ODE, whose friction is a pyramid)
    plain = ENGINE_LIMITED.format(limit="").replace('"pybullet", "ode"', '"pybullet"')
    assert load_experiment(write(tmp_path, plain)).trial_ids == [
        c.trial_id for c in exp.configs if c.physics.engine == "pybullet"]
    with pytest.raises(SweepError, match="ODE's friction is a pyramid only"):
        load_experiment(write(tmp_path, ENGINE_LIMITED.format(limit="")))


@pytest.mark.parametrize("limit, needle", [
    (', engines = ["bullet"]', "engines = ['bullet']"),
    (', engines = []', "engines = []"),
    (', engines = "ode"', "engines = 'ode'"),
    (', engines = ["ode", "ode"]', "distinct engines"),
])
def test_bad_engine_limits_are_one_line(tmp_path, limit, needle):
    with pytest.raises(SweepError) as err:
        load_experiment(write(tmp_path, ENGINE_LIMITED.format(limit=limit)))
    assert needle in str(err.value) and "physics.friction_model" in str(err.value)
    assert "\n" not in str(err.value)


def test_loguniform_is_uniform_in_the_logarithm(tmp_path):
    import math

    exp = load_experiment(write(tmp_path, 'name = "r"\n[random]\nsamples = 400\nseed = 2\n'
                                          '"mujoco.contact_timeconst_s" = { loguniform = [0.01, 0.04] }\n'))
    v = [c.mujoco.contact_timeconst_s for c in exp.configs]
    assert all(0.01 <= x <= 0.04 for x in v)
    below = sum(x < 0.02 for x in v) / len(v)  # log-midpoint of [0.01, 0.04] is 0.02
    assert 0.42 < below < 0.58
    assert sum(x < 0.025 for x in v) / len(v) > 0.6  # a plain uniform would give 0.5
    assert math.isclose(exp.random.fields["mujoco.contact_timeconst_s"].params[1], 0.04)


def test_shipped_uncertainty_experiment():
    from climb.config import PAPER_Y0_M
    from climb.record.runner import control_substeps
    from climb.sweep.experiment import is_uncertainty_experiment

    exp = load_experiment(EXPERIMENTS / "uncertainty.toml")
    assert is_uncertainty_experiment(exp)
    assert not is_uncertainty_experiment(load_experiment(EXPERIMENTS / "benchmark.toml"))
    assert not is_uncertainty_experiment(load_experiment(EXPERIMENTS / "paper.toml"))
    n = exp.random.samples
    assert len(exp) == n * 3 * 9 * 4 and sorted(set(exp.worlds.values())) == list(range(n))
    # every draw runs in all three engines every strategy at the paper's nine offsets, with one
    # start seed and the same sampled parameters
    per_world: dict[int, set] = {}
    params: dict[int, set] = {}
    for c in exp.configs:
        w = exp.worlds[c.trial_id]
        per_world.setdefault(w, set()).add((c.physics.engine, c.control.strategy, c.start.y0_m))
        params.setdefault(w, set()).add((c.seed, c.robot.sprocket_radius_m, c.control.rate_hz,
                                         c.mujoco.contact_timeconst_s, c.pybullet.contact_stiffness_n_m))
    assert all(len(v) == 108 for v in per_world.values())
    assert all(len(v) == 1 for v in params.values())
    assert {c.start.y0_m for c in exp.configs} == set(PAPER_Y0_M)
    # the prior: every control rate is one the physics step divides exactly
    for c in exp.configs:
        sub = control_substeps(c)
        assert abs(sub * c.physics.timestep_s * c.control.rate_hz - 1.0) < 1e-9
        assert 0.3 <= c.robot.lateral_friction_ratio <= 0.7
        assert 0.025 <= c.robot.sprocket_radius_m <= 0.0375
    assert {c.physics.engine for c in exp.configs} == {"pybullet", "mujoco", "ode"}
    # the friction cone is an unknown of pybullet and MuJoCo only (ODE has the pyramid)
    assert {c.physics.friction_model for c in exp.configs if c.physics.engine == "ode"} == {"pyramid"}
    assert {c.physics.friction_model for c in exp.configs if c.physics.engine != "ode"} == {"pyramid", "cone"}


def test_a_field_in_its_own_stream_moves_no_other_draw(tmp_path):
    """`stream = N`: the field is drawn from its own generator, so adding it keeps every
    other field's draws and every world's trial seed (how uncertainty.toml got rolling
    resistance)."""
    before = load_experiment(write(tmp_path, BODY.format(samples=12, seed=5)))
    added = BODY.format(samples=12, seed=5).replace(
        "[grid]", '"sphere.rolling_friction" = { loguniform = [0.0005, 0.005], stream = 1 }\n[grid]')
    after = load_experiment(write(tmp_path, added))
    for a, b in zip(before.random.worlds(), after.random.worlds()):
        assert {k: v for k, v in b.items() if k != "sphere.rolling_friction"} == a
        assert 0.0005 <= b["sphere.rolling_friction"] <= 0.005
    with pytest.raises(SweepError, match="stream = -1: give an integer >= 1"):
        load_experiment(write(tmp_path, added.replace("stream = 1", "stream = -1")))


def test_the_uncertainty_prior_keeps_its_draws_with_rolling_resistance():
    """The shipped prior's 12 draws are the ones they were before rolling resistance
    entered it (data/experiments/uncertainty.toml, `stream = 1`), in every field and seed."""
    exp = load_experiment(EXPERIMENTS / "uncertainty.toml")
    dist = exp.random.fields["sphere.rolling_friction"]
    assert dist.kind == "loguniform" and dist.params == (0.0005, 0.005) and dist.stream == 1
    spec = exp.random
    import dataclasses

    without = dataclasses.replace(spec, fields={k: v for k, v in spec.fields.items()
                                                if k != "sphere.rolling_friction"})
    for a, b in zip(without.worlds(), spec.worlds()):
        assert {k: v for k, v in b.items() if k != "sphere.rolling_friction"} == a
    # two of the 2026-12-18 draws, as they were (docs/results.md's models)
    assert spec.world(0)["seed"] == without.world(0)["seed"]
    assert {c.sphere.rolling_friction for c in exp.configs} == {w["sphere.rolling_friction"] for w in spec.worlds()}


def test_sweep_with_a_missing_strategy_file_stops_before_running(tmp_path):
    with pytest.raises(SweepError, match="no such file"):
        load_experiment(write(tmp_path, 'name = "r"\n[grid]\n"control.strategy" = ["fa", "nope.py:X"]\n'))


@pytest.mark.parametrize("name, samples, per_world", [("benchmark.toml", 400, 5 * 3),
                                                      ("benchmark-tune.toml", 200, 4)])
def test_shipped_benchmarks(name, samples, per_world):
    exp = load_experiment(EXPERIMENTS / name)
    assert exp.random.samples == samples
    r = exp.random.fields
    assert (r["sphere.radius_m"].params, r["start.y0_m"].params) == ((0.04, 0.07), (-0.165, 0.165))
    assert r["start.x0_m"].params == (0.05, 0.21) and exp.base.start.yaw_jitter_deg == 10.0
    ys = [c.start.y0_m for c in exp.configs]
    assert min(ys) < -0.1 and max(ys) > 0.1  # both sides
    assert len(exp) == samples * per_world and "edge_steer" in exp.grids[0]["control.strategy"]


def test_the_contacts_benchmark_has_the_evaluation_worlds_and_robusts_trials():
    from climb.config import load_toml

    ev, co = (load_toml(EXPERIMENTS / n) for n in ("benchmark.toml", "benchmark-contacts.toml"))
    assert (co["base"], co["random"]) == (ev["base"], ev["random"])
    robust = {c.trial_id for c in load_experiment(EXPERIMENTS / "benchmark.toml", samples=5).configs
              if c.control.strategy == "robust"}
    both = load_experiment(EXPERIMENTS / "benchmark-contacts.toml", samples=5).configs
    assert robust == {c.trial_id for c in both if c.control.strategy == "robust"} and len(robust) == 15


def test_evaluation_and_tuning_worlds_differ():
    ev = load_experiment(EXPERIMENTS / "benchmark.toml")
    tu = load_experiment(EXPERIMENTS / "benchmark-tune.toml")
    assert ev.random.seed != tu.random.seed
    assert not {c.seed for c in ev.configs} & {c.seed for c in tu.configs}


@pytest.mark.slow
def test_climb_sweep_with_random_worlds_reports_the_paired_benchmark(tmp_path):
    import os
    import subprocess
    import sys

    import polars as pl

    exp = write(tmp_path, 'name = "rb"\n[base]\nduration_s = 1.0\n[random]\nsamples = 3\nseed = 5\n'
                          '"start.y0_m" = { uniform = [-0.15, 0.15] }\n'
                          '[grid]\n"control.strategy" = ["baseline", "edge_steer"]\n')
    res = subprocess.run([sys.executable, "-m", "climb.cli", "sweep", str(exp), "--out",
                          str(tmp_path / "out"), "--workers", "2"], capture_output=True, text=True,
                         timeout=300, cwd=REPO, env=dict(os.environ, PYTHONPATH=str(REPO)))
    assert res.returncode == 0, res.stderr
    assert "6 trials analysed (3 worlds)" in res.stdout and "baseline - edge_steer:" in res.stdout
    trials = pl.read_parquet(tmp_path / "out" / "trials.parquet")
    assert sorted(trials["world"].to_list()) == [0, 0, 1, 1, 2, 2]
    md = (tmp_path / "out" / "summary.md").read_text()
    assert md.index("## Benchmark: strategies on the same random worlds") < md.index("## Outcomes per strategy")
    assert "baseline vs edge_steer" in md and (tmp_path / "out" / "figures" / "benchmark-binned.png").exists()


def test_samples_takes_the_files_first_worlds_and_refuses_what_it_cannot(tmp_path, capsys):
    from climb.cli import main

    bench = Path(__file__).resolve().parents[2] / "data/experiments/benchmark.toml"
    whole = load_experiment(bench)
    first = load_experiment(bench, samples=7)
    ids = [c.trial_id for c in first.configs]
    assert len(ids) == 7 * len(whole) // whole.random.samples
    assert set(ids) <= {c.trial_id for c in whole.configs}          # the same trials
    assert {first.worlds[i] for i in ids} == set(range(7)) and all(whole.worlds[i] == first.worlds[i] for i in ids)
    for n, expected in [(401, "--samples 401: give 1 to 400"), (0, "--samples 0: give 1 to 400")]:
        assert main(["sweep", str(bench), "--samples", str(n), "--out", str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and expected in err[0], err
    smoke = bench.parent / "smoke.toml"
    assert main(["sweep", str(smoke), "--samples", "2", "--out", str(tmp_path / "o")]) == 2
    assert "has no [random] worlds" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_the_widened_familys_benchmark_has_the_evaluation_worlds_and_the_builtins_trials():
    from climb.config import load_toml

    ev, wide = (load_toml(EXPERIMENTS / n) for n in ("benchmark.toml", "benchmark-wide.toml"))
    assert (wide["base"], wide["random"]) == (ev["base"], ev["random"])
    builtin = {c.trial_id for c in load_experiment(EXPERIMENTS / "benchmark.toml", samples=3).configs}
    both = {c.trial_id for c in load_experiment(EXPERIMENTS / "benchmark-wide.toml", samples=3).configs}
    assert builtin < both and len(both - builtin) == 9     # 3 worlds x 3 engines of robust_wide
