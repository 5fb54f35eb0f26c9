"""Issue 21 items 4 and 7: a control rate the physics step does not divide is refused
(never recorded as one value and run as another); values no robot's world can mean are
one-line errors; the trial wall-clock limit is a validated field that keeps old ids."""

from __future__ import annotations

import pytest

from climb.config import TrialConfig
from climb.errors import ConfigError


@pytest.mark.parametrize("rate, nearest", [(100, "120 or 80 Hz"), (150, "240 or 120 Hz"),
                                           (200, "240 or 120 Hz"), (60.5, "80 or 60 Hz"),
                                           (130, "240 or 120 Hz")])
def test_a_rate_the_physics_step_does_not_divide_is_refused(rate, nearest):
    with pytest.raises(ConfigError) as info:
        TrialConfig().with_overrides({"control.rate_hz": rate})
    msg = str(info.value)
    assert "control.rate_hz" in msg and f"nearest valid rates: {nearest}" in msg and "\n" not in msg


@pytest.mark.parametrize("rate", [10, 15, 20, 30, 40, 60, 80, 120, 240])
def test_every_divisor_rate_runs_as_asked(rate):
    from climb.record.runner import control_substeps

    cfg = TrialConfig().with_overrides({"control.rate_hz": rate})
    assert control_substeps(cfg) * cfg.physics.timestep_s * rate == pytest.approx(1.0)


def test_another_timestep_moves_the_valid_rates():
    cfg = TrialConfig().with_overrides({"physics.timestep_s": 0.001, "control.rate_hz": 100})
    assert cfg.control.rate_hz == 100
    with pytest.raises(ConfigError, match="nearest valid rates"):
        TrialConfig().with_overrides({"physics.timestep_s": 0.001, "control.rate_hz": 300})


@pytest.mark.parametrize("field, value, words", [
    ("physics.timestep_s", 1e-9, "must be in [1e-05, 0.01] s"),
    ("start.settle_s", 1e9, "settling takes at most 60 s"),
    ("sphere.radius_m", 1e9, "outside any robot's world"),
    ("sphere.radius_m", 1e-6, "outside any robot's world"),
    ("sphere.density_kg_m3", 1e9, "outside any robot's world"),
    ("wall_limit_s", -1.0, "must be a number >= 0"),
    ("wall_limit_s", float("inf"), "must be a number >= 0"),
])
def test_values_no_robot_world_means_are_one_line_errors(field, value, words):
    with pytest.raises(ConfigError) as info:
        TrialConfig().with_overrides({field: value})
    assert field.split(".")[-1] in str(info.value) and words in str(info.value)
    assert "\n" not in str(info.value)


def test_obstacle_sizes_and_densities_are_bounded():
    from climb.config.sections import ObstacleConfig

    with pytest.raises(ConfigError, match="obstacles.length_m = 100.0: outside"):
        ObstacleConfig(shape="box", length_m=100.0, width_m=0.1, height_m=0.1)
    with pytest.raises(ConfigError, match="obstacles.density_kg_m3"):
        ObstacleConfig(shape="sphere", radius_m=0.05, density_kg_m3=1e7)


def test_wall_limit_enters_the_trial_id_only_when_set():
    default = TrialConfig()
    assert "wall_limit_s" not in default.canonical_dict()
    assert default.trial_id == "859e204747c1"  # the id it had before the field existed
    assert default.wall_limit_used_s == 60.0  # a hung 20 s trial stops within a minute
    assert TrialConfig().with_overrides({"duration_s": 5.0}).wall_limit_used_s == 30.0
    set_ = TrialConfig().with_overrides({"wall_limit_s": 5.0})
    assert set_.wall_limit_used_s == 5.0 and set_.canonical_dict()["wall_limit_s"] == 5.0
    assert set_.trial_id != default.trial_id
