"""The replay draws the robot's path in its strategy's colour, the reports' palette."""

from __future__ import annotations

from pathlib import Path

from climb.palette import BUILTIN_COLOURS, rgb255
from climb.replay.columns import replay_data
from climb.replay.rerun_io import trajectory_rgb
from climb.trialfile import read_trial

ROOT = Path(__file__).resolve().parents[2]


def test_robot_path_takes_the_strategy_colour():
    sample = next((ROOT / "data" / "samples").glob("fa_*.mcap"))
    data = replay_data(read_trial(sample))
    assert data.strategy == "fa"
    assert trajectory_rgb("robot", data.strategy) == rgb255(BUILTIN_COLOURS["fa"])
    assert trajectory_rgb("robot", "baseline") == rgb255(BUILTIN_COLOURS["baseline"])
    assert trajectory_rgb("sphere", "fa") != trajectory_rgb("robot", "fa")
