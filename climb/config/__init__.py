"""The one validated configuration of a trial (`TrialConfig`); defaults are the paper's.

- `climb.config.sections`: one frozen, documented dataclass per concern, validated on
  construction, and `TrialConfig`, whose hash is the trial id;
- `climb.config.fields`: nested dicts with type checks -> the dataclasses (generic);
- `climb.config.loading`: TOML files, dotted overrides, field paths;
- `climb.config.scenarios`: scenario files laid over a config;
- `climb.config.catalog`: every field with its default, unit and docstring (`climb
  config`), and the closest names for a typo;
- `climb.config.cli`: the `climb config` command.
"""

from climb.config.loading import field_paths, field_value, load_config, load_toml
from climb.config.scenarios import SCENARIO_DIRS, apply_scenario, find_scenario
from climb.config.sections import (
    PAPER_Y0_M,
    STRATEGIES,
    ControlConfig,
    GroundConfig,
    MujocoConfig,
    OdeConfig,
    ObstacleConfig,
    PhysicsConfig,
    PybulletConfig,
    RobotConfig,
    SenseConfig,
    SphereConfig,
    StartConfig,
    TrialConfig,
)

__all__ = [
    "PAPER_Y0_M", "SCENARIO_DIRS", "STRATEGIES", "ControlConfig", "GroundConfig", "MujocoConfig",
    "OdeConfig", "ObstacleConfig", "PhysicsConfig", "PybulletConfig", "RobotConfig", "SenseConfig", "SphereConfig",
    "StartConfig", "TrialConfig", "apply_scenario", "field_paths", "field_value", "find_scenario",
    "load_config", "load_toml",
]
