"""The space file: what it takes, and one line naming the file and the field for anything else."""

from __future__ import annotations

import pytest

from climb.calibrate.space import load_space, space_from_dict
from climb.errors import CalibrateError


def good(**extra):
    return {"base": {"physics": {"engine": "mujoco"}, "robot.friction": 0.9},
            "space": {"ground.friction": {"uniform": [0.5, 1.5]},
                      "mujoco.contact_timeconst_s": {"log_uniform": [0.01, 0.04]},
                      "control.rate_hz": {"choice": [30.0, 60.0]}}, **extra}


def test_a_space_file_reads_base_fields_and_ranges(tmp_path):
    s = space_from_dict(good(objective={"horizon_s": 3.0}), "s.toml")
    assert s.name == "s" and s.engine == "mujoco" and s.base.robot.friction == 0.9
    assert [(f.path, f.kind) for f in s.fields] == [
        ("ground.friction", "uniform"), ("mujoco.contact_timeconst_s", "loguniform"), ("control.rate_hz", "choice")]
    assert s.objective.horizon_s == 3.0 and s.objective.heading_arm_m == s.base.robot.length_m / 2
    assert s.base_values() == {"ground.friction": 1.0, "mujoco.contact_timeconst_s": 0.01, "control.rate_hz": 60.0}
    f = s.fields[1]
    assert f.from_unit(f.to_unit(0.02)) == pytest.approx(0.02) and f.to_unit(0.01) == 0.0


def test_engine_and_set_overrides_apply_to_the_base():
    s = space_from_dict({"space": {"ground.friction": {"uniform": [0.5, 1.5]}}}, "s.toml",
                        overrides={"robot.mass_kg": 20.0}, engine="ode")
    assert s.engine == "ode" and s.base.robot.mass_kg == 20.0


@pytest.mark.parametrize("data, needle", [
    ({**good(), "spaec": {}}, "unknown key 'spaec'; did you mean space?"),
    ({"base": {}}, "missing [space]"),
    ({"space": {}}, "[space] is empty"),
    ({"space": {"ground.frction": {"uniform": [0.5, 1.5]}}}, "did you mean ground.friction?"),
    ({"space": {"ground.friction": {"uniform": [1.5, 0.5]}}}, "need [low, high], numbers, low < high"),
    ({"space": {"ground.friction": {"loguniform": [0.0, 1.0]}}}, "0 < low < high"),
    ({"space": {"ground.friction": {"normal": [1.0, 0.1]}}}, "unknown distribution 'normal'"),
    ({"space": {"ground.friction": {"uniform": [0.5, 9.0]}}}, "the range reaches a value the model refuses"),
    ({"space": {"mujoco.impratio": {"uniform": [1.0, 10.0]}}}, "acts only in mujoco"),
    ({"space": {"physics.solver_iterations": {"uniform": [10.0, 50.0]}}}, "a int field takes { choice"),
    ({"space": {"control.rate_hz": {"uniform": [10.0, 60.0]}}}, "give { choice = [...] } of rates"),
    ({"space": {"seed": {"choice": [0, 1]}}}, "not a model parameter"),
    ({"space": {"ground.friction": {"uniform": [0.5, 1.5]}}, "objective": {"horizon": 3}},
     "[objective] unknown key 'horizon'; did you mean horizon_s?"),
    ({"space": {"ground.friction": {"uniform": [0.5, 1.5]}}, "objective": {"horizon_s": -1}}, "must be a number > 0"),
    ({"base": {"robot": {"mass_kg": -1}}, "space": {"ground.friction": {"uniform": [0.5, 1.5]}}}, "robot.mass_kg"),
])
def test_bad_space_files_are_one_line(data, needle):
    with pytest.raises(CalibrateError) as err:
        space_from_dict(data, "bad.toml")
    assert needle in str(err.value), str(err.value)
    assert "\n" not in str(err.value) and "bad.toml" in str(err.value) or "robot.mass_kg" in str(err.value)


def test_a_missing_space_file_is_one_line(tmp_path):
    with pytest.raises(CalibrateError, match="no such file"):
        load_space(tmp_path / "nope.toml")


def test_the_fingerprint_follows_the_model_the_ranges_and_the_objective():
    a = space_from_dict(good(), "s.toml").fingerprint()
    assert a == space_from_dict(good(), "s.toml").fingerprint()
    other = good()
    other["space"]["ground.friction"] = {"uniform": [0.5, 1.4]}
    assert space_from_dict(other, "s.toml").fingerprint() != a
    assert space_from_dict(good(objective={"horizon_s": 2.0}), "s.toml").fingerprint() != a
