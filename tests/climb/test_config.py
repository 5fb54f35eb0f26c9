import pytest

from climb.config import TrialConfig, field_paths, load_config
from climb.errors import ConfigError


def test_defaults_are_the_papers():
    c = TrialConfig()
    assert (c.robot.length_m, c.robot.width_m, c.robot.height_m, c.robot.mass_kg) == (0.47, 0.33, 0.095, 19.53)
    assert c.robot.friction == 0.85 and c.robot.grouser_height_m == 0.02 and c.robot.grouser_band_m == 0.0825
    assert c.sphere.radius_m == 0.05 and c.sphere.mass_kg == pytest.approx(1.5708, abs=1e-3)
    assert c.control.omega_rad_s == 3.0 and c.control.region_b_m == 0.0825


@pytest.mark.parametrize("overrides, field", [
    ({"sphere.radius_m": -0.05}, "sphere.radius_m"),
    ({"control.strategy": "magic"}, "control.strategy"),
    ({"start.y0_m": 0.2}, "start.y0_m"),
    ({"start.y0_m": -0.1651}, "start.y0_m"),
    ({"robot.nonsense": 1}, "robot.nonsense"),
    ({"physics.friction_model": "ice"}, "physics.friction_model"),
    ({"robot.lateral_friction_ratio": 1.5}, "robot.lateral_friction_ratio"),
    ({"seed": -1}, "seed"),
    ({"robot.mass_kg": "heavy"}, "robot.mass_kg"),
    ({"duration_s": float("nan")}, "duration_s"),
    ({"sense.ground_points": "hull"}, "sense.ground_points"),
    ({"sense.contact_window": "forever"}, "sense.contact_window"),
    ({"pybullet.contact_stiffness_n_m": -1.0}, "pybullet.contact_stiffness_n_m"),
])
def test_bad_values_name_the_field(overrides, field):
    with pytest.raises(ConfigError) as e:
        TrialConfig().with_overrides(overrides)
    msg = str(e.value)
    assert field.split(".")[-1] in msg and "\n" not in msg


def test_sensing_defaults_and_choices_change_the_trial_id():
    c = TrialConfig()
    assert (c.sense.ground_points, c.sense.contact_window) == ("support_hull", "control_period")
    old = c.with_overrides({"sense.ground_points": "crawler_mean", "sense.contact_window": "last_step"})
    assert old.sense.ground_points == "crawler_mean" and old.trial_id != c.trial_id


def test_toml_unknown_key_and_section(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("[robot]\nlenght_m = 0.5\n")
    with pytest.raises(ConfigError, match=r"c\.toml.*lenght_m"):
        load_config(f)
    f.write_text("[robto]\nlength_m = 0.5\n")
    with pytest.raises(ConfigError, match="robto"):
        load_config(f)
    f.write_text("[robot\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(f)


def test_toml_and_overrides_compose(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('seed = 3\n[control]\nstrategy = "baseline"\n[start]\ny0_m = -0.1\n')
    c = load_config(f, {"start.x0_m": 0.2})
    assert (c.seed, c.control.strategy, c.start.y0_m, c.start.x0_m) == (3, "baseline", -0.1, 0.2)


def test_trial_id_is_a_hash_of_the_resolved_config():
    a, b = TrialConfig(), TrialConfig().with_overrides({"seed": 1})
    assert a.trial_id == TrialConfig().trial_id and a.trial_id != b.trial_id
    assert TrialConfig.from_dict(a.to_dict()).trial_id == a.trial_id
    assert "start.y0_m" in field_paths() and "seed" in field_paths()


def test_pybullet_fields_enter_the_trial_id_only_when_changed():
    """Issue 16 added [pybullet]: the default config keeps the id it had before (a
    constant: changing it breaks every earlier recording's name), a changed field enters
    the hash, and the canonical dict round-trips."""
    c = TrialConfig()
    assert c.trial_id == "859e204747c1" and "pybullet" not in c.canonical_dict()
    soft = c.with_overrides({"pybullet.contact_stiffness_n_m": 3e5})
    assert soft.canonical_dict()["pybullet"] == {"contact_stiffness_n_m": 3e5}
    assert soft.trial_id != c.trial_id
    assert TrialConfig.from_dict(soft.canonical_dict()).trial_id == soft.trial_id
